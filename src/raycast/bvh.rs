//! `BoundaryBvh`: a bounding-volume hierarchy over the mesh's boundary faces, to find where a ray enters
//! the mesh, and where it re-enters after leaving a non-convex part. Triangles are tested with the same
//! Plücker signs as the traversal, so the boundary is watertight too: a ray through an edge or vertex
//! shared by boundary faces enters through exactly one of them.

use super::plucker::{Projected, RayFrame};
use crate::mesh::convexity::ConvexBoundary;
use crate::mesh::split::TET_FACES;
use crate::mesh::{FaceAdjacency, TetMesh};
use glam::{DVec3, Vec3};

pub use crate::layout::BvhNode;

pub struct BoundaryBvh {
    pub nodes: Vec<BvhNode>,
    /// Boundary faces as `4 * tet + face`, in leaf order.
    pub faces: Vec<u32>,
}

/// Where a ray enters the mesh: the boundary face, the parameter and the field's barycentric weights.
#[derive(Debug, Clone, Copy)]
pub struct Entry {
    pub tet_face: u32,
    pub t: f64,
    /// Weights of the face's vertices (in `TET_FACES` order), summing to 1.
    pub weights: [f64; 3],
    /// The face's vertices (global indices, `TET_FACES` order), their projections into the ray frame,
    /// and the weights before normalising (edge products, resolved non-negative): the walk goes on
    /// from these without projecting or multiplying again.
    pub ids: [u32; 3],
    pub proj: [Projected; 3],
    pub products: [f64; 3],
}

const LEAF_SIZE: usize = 4;

impl BoundaryBvh {
    pub fn build(mesh: &TetMesh, adjacency: &FaceAdjacency) -> BoundaryBvh {
        BoundaryBvh::over(mesh, adjacency.boundary_faces())
    }

    /// Over these faces (`4 * tet + face`), outward from their tets: a part of the mesh's boundary
    /// (`empty_space`'s visible part).
    pub fn over(mesh: &TetMesh, faces: &[u32]) -> BoundaryBvh {
        let pos = mesh.positions();
        let tri = |tf: u32| -> [Vec3; 3] {
            let t = mesh.tets()[(tf / 4) as usize];
            TET_FACES[(tf % 4) as usize].map(|k| Vec3::from_array(pos[t[k] as usize]))
        };
        let mut items: Vec<(u32, Vec3, Vec3, Vec3)> = faces
            .iter()
            .map(|&tf| {
                let [a, b, c] = tri(tf);
                (tf, a.min(b).min(c), a.max(b).max(c), (a + b + c) / 3.0)
            })
            .collect();
        let mut nodes = Vec::with_capacity(2 * items.len() / LEAF_SIZE + 1);
        // No faces, no nodes (an empty root's inverted box would not miss every ray).
        if !items.is_empty() {
            build_node(&mut items[..], 0, &mut nodes);
        }
        BoundaryBvh { nodes, faces: items.iter().map(|i| i.0).collect() }
    }

    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of_val(self.nodes.as_slice()) + std::mem::size_of_val(self.faces.as_slice())
    }

    /// The nearest boundary face the ray *enters* through at `t >= t_min` that comes after `after`
    /// = (t, tet_face) of the previous entry in (t, tet_face) order. Successive entries therefore strictly
    /// progress, even through a flat tet thinner than the re-entry slack. With `unique` (a convex mesh,
    /// which a ray enters at most once) the first such face found is the answer.
    ///
    /// Nodes are visited nearest box first, so the best hit so far prunes the rest early.
    pub fn first_entry(&self, mesh: &TetMesh, ray: &RayFrame, t_min: f64, after: (f64, u32), unique: bool) -> Option<Entry> {
        let inv = DVec3::ONE / ray.direction;
        let root = box_entry(self.nodes.first()?, ray, inv, t_min, f64::INFINITY)?;
        let mut best: Option<Entry> = None;
        // (node, where the ray enters its box)
        let mut stack = [(0u32, 0.0f64); 64];
        stack[0] = (0, root);
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let (index, enter) = stack[top];
            if let Some(b) = best {
                if enter > b.t + box_pad(enter, b.t) {
                    continue;
                }
            }
            let node = &self.nodes[index as usize];
            if node.count > 0 {
                for &tf in &self.faces[node.first_or_right as usize..(node.first_or_right + node.count) as usize] {
                    if let Some(e) = entering_hit(mesh, ray, tf) {
                        let key = (e.t, e.tet_face);
                        let later = key.0 > after.0 || (key.0 == after.0 && key.1 > after.1);
                        let nearer = best.is_none_or(|b| key.0 < b.t || (key.0 == b.t && key.1 < b.tet_face));
                        if e.t >= t_min && later && nearer {
                            if unique {
                                return Some(e);
                            }
                            best = Some(e);
                        }
                    }
                }
                continue;
            }
            // The left child directly follows its parent. Push the farther child first.
            let t_far = best.map_or(f64::INFINITY, |b| b.t);
            let (left, right) = (index + 1, node.first_or_right);
            let hit = |i: u32| box_entry(&self.nodes[i as usize], ray, inv, t_min, t_far).map(|t| (i, t));
            let (mut a, mut b) = (hit(left), hit(right));
            if let (Some(x), Some(y)) = (a, b) {
                if y.1 > x.1 {
                    (a, b) = (b, a);
                }
            }
            for child in [a, b].into_iter().flatten() {
                if top < stack.len() {
                    stack[top] = child;
                    top += 1;
                }
            }
        }
        best
    }
}

fn build_node(items: &mut [(u32, Vec3, Vec3, Vec3)], first: usize, nodes: &mut Vec<BvhNode>) -> usize {
    let (lo, hi) = items.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(l, h), i| (l.min(i.1), h.max(i.2)));
    let index = nodes.len();
    nodes.push(BvhNode { min: lo.to_array(), first_or_right: first as u32, max: hi.to_array(), count: items.len() as u32 });
    if items.len() <= LEAF_SIZE {
        return index;
    }
    let (clo, chi) = items.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(l, h), i| (l.min(i.3), h.max(i.3)));
    let extent = chi - clo;
    let axis = if extent.x >= extent.y && extent.x >= extent.z { 0 } else if extent.y >= extent.z { 1 } else { 2 };
    let mid = items.len() / 2;
    items.select_nth_unstable_by(mid, |a, b| a.3[axis].total_cmp(&b.3[axis]));
    let (left, right) = items.split_at_mut(mid);
    build_node(left, first, nodes);
    let right_index = build_node(right, first + mid, nodes);
    nodes[index].first_or_right = right_index as u32;
    nodes[index].count = 0;
    index
}

/// Where the ray enters `node`'s box within [t_min, t_max], if it meets it.
fn box_entry(node: &BvhNode, ray: &RayFrame, inv: DVec3, t_min: f64, t_max: f64) -> Option<f64> {
    let (mut enter, mut exit) = (t_min, t_max);
    for k in 0..3 {
        let (lo, hi) = (node.min[k] as f64, node.max[k] as f64);
        if ray.direction[k] == 0.0 {
            // Parallel to this slab: inside it (boundary included) or a miss.
            if ray.origin[k] < lo || ray.origin[k] > hi {
                return None;
            }
            continue;
        }
        let a = (lo - ray.origin[k]) * inv[k];
        let b = (hi - ray.origin[k]) * inv[k];
        let (near, far) = if a < b { (a, b) } else { (b, a) };
        if near > enter {
            enter = near;
        }
        if far < exit {
            exit = far;
        }
    }
    (enter <= exit + box_pad(enter, exit)).then_some(enter)
}

/// Boxes are f32: pad comparisons by their rounding so an entry exactly on a box face is not missed.
#[inline]
fn box_pad(a: f64, b: f64) -> f64 {
    1e-6 * (1.0 + a.abs().max(b.abs()))
}

/// The entry of a ray into a convex mesh (entered at most once) through boundary face `hint` (a
/// position in `faces`, the adjacency's boundary faces), one of its neighbours, or one of theirs:
/// where the previous pixel's ray entered, this one almost always does. The test is `entering_hit`,
/// the one the search uses, so the answer is the same; None sends the ray to the search.
pub fn entry_near(mesh: &TetMesh, boundary: &ConvexBoundary, faces: &[u32], ray: &RayFrame, hint: u32, t_min: f64) -> Option<(Entry, u32)> {
    let test = |i: u32| entering_hit(mesh, ray, faces[i as usize]).filter(|e| e.t >= t_min).map(|e| (e, i));
    let ring = boundary.neighbors.get(hint as usize)?;
    test(hint)
        .or_else(|| ring.iter().find_map(|&n| test(n)))
        .or_else(|| ring.iter().find_map(|&n| boundary.neighbors[n as usize].iter().filter(|&&m| m != hint).find_map(|&m| test(m))))
}

/// The ray's entry through boundary face `tf` (all edge signs negative: crossing against the outward
/// normal), with barycentric weights from the edge products.
pub fn entering_hit(mesh: &TetMesh, ray: &RayFrame, tf: u32) -> Option<Entry> {
    let t = mesh.tets()[(tf / 4) as usize];
    let ids = TET_FACES[(tf % 4) as usize].map(|k| t[k]);
    let q = ids.map(|i| ray.project(Vec3::from_array(mesh.positions()[i as usize]).as_dvec3()));
    let s = [ray.side(ids[1], q[1], ids[2], q[2]), ray.side(ids[2], q[2], ids[0], q[0]), ray.side(ids[0], q[0], ids[1], q[1])];
    if s.iter().any(|x| x.positive) {
        return None;
    }
    let products = s.map(|x| (-x.value).max(0.0));
    let sum = products[0] + products[1] + products[2];
    let weights = if sum > 0.0 { products.map(|x| x / sum) } else { [1.0 / 3.0; 3] };
    let t = q[0].z * weights[0] + q[1].z * weights[1] + q[2].z * weights[2];
    Some(Entry { tet_face: tf, t, weights, ids, proj: q, products })
}

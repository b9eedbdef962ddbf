//! Visibility order: which tets to composite first.
//!
//! **MPVO** (Williams 1992): two tets sharing a face are ordered by the side of the face's plane the eye
//! is on (for orthographic views, by the face normal against the view direction); any topological order
//! of these "in front of" relations draws every pixel's cells front to back, provided the mesh is convex.
//! The plane test is made once per face in a canonical vertex order (ascending global index), so both
//! tets of a face always agree and the relation is exactly antisymmetric.
//!
//! **Non-convex meshes**: a ray can leave the mesh and re-enter it; the cells on either side of such a gap
//! share no face, so MPVO alone does not order them (a concave cell can be drawn after what it hides).
//! As in XMPVO (Silva, Mitchell & Williams 1998), the boundary faces are sampled at every pixel centre
//! and sorted by depth along the pixel's ray; wherever the ray exits the mesh through a face of cell a
//! and next enters through a face of cell b, the constraint "a before b" is added. The renderer samples
//! exactly these rays, so the order is exact for the picture drawn. A convex mesh (`mesh::convexity`,
//! decided exactly) has no gaps, and the sampling is skipped.
//!
//! **Cycles**: non-Delaunay meshes (and three mutually overlapping cells) can have cyclic relations,
//! which no order satisfies. When the topological sort stalls, tetvr counts the cells in cycles (strongly
//! connected components of two or more cells), then breaks each stall by drawing the remaining cell
//! nearest the eye (by centroid depth) before the cells still in front of it, and reports how many
//! cycle breaks and how many broken relations that took.
//!
//! **Centroid sort**: tets by the view depth of their centroid (what VTK's projected-tetrahedra mapper
//! does): fast, no adjacency needed, approximate. `order_conflicts` counts the relations it violates.

use super::classify::Corner;
use super::raster::{clipped_bounds, covered_depths};
use super::screen::{ScreenTransform, ScreenVertex};
use crate::mesh::adjacency::BOUNDARY;
use crate::mesh::split::TET_FACES;
use crate::mesh::{FaceAdjacency, TetMesh};
use glam::{DVec3, Vec3};
use rayon::prelude::*;

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum VisibilitySort {
    Mpvo,
    Centroid,
}

#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct OrderStats {
    pub sort_ms: f64,
    /// Constraints between cells seen one behind the other through a gap of a non-convex mesh.
    pub gap_constraints: u64,
    /// Cells in visibility cycles (strongly connected components of two or more cells).
    pub cycle_cells: u64,
    /// The visibility cycles: each drawn as one block whose fragments are sorted per pixel.
    pub cycle_blocks: u64,
    /// Cycles drawn in a fixed order instead (the GPU projector's, which does not sort a block's
    /// fragments per pixel yet): each composites some crossing out of order.
    pub cycle_breaks: u64,
    /// Visibility relations (face and gap) the order violates; None when not measured (a centroid sort
    /// without adjacency).
    pub order_conflicts: Option<u64>,
}

/// The "in front of" relation between cells: per tet, the faces whose neighbour is behind it, its
/// number of neighbours in front, and the gap constraints.
pub struct VisibilityGraph {
    /// Bit k: the neighbour across face k is behind this tet (this tet is drawn first).
    behind: Vec<u8>,
    in_front: Vec<u32>,
    /// (front cell, back cell), sorted.
    gaps: Vec<(u32, u32)>,
}

/// Where the eye is relative to face `ids` (outward order): +1 outside, -1 inside, 0 on its plane.
/// Evaluated on the vertices in ascending index order, so the two tets of a face get exact opposites.
fn eye_side(positions: &[[f32; 3]], ids: [u32; 3], view: &ScreenTransform) -> i32 {
    let mut sorted = ids;
    let mut parity = 1;
    for (i, j) in [(0, 1), (1, 2), (0, 1)] {
        if sorted[i] > sorted[j] {
            sorted.swap(i, j);
            parity = -parity;
        }
    }
    let p = sorted.map(|v| Vec3::from_array(positions[v as usize]).as_dvec3());
    let n = (p[1] - p[0]).cross(p[2] - p[0]);
    let side = if view.perspective { n.dot(view.eye - p[0]) } else { -n.dot(view.forward) };
    if side > 0.0 {
        parity
    } else if side < 0.0 {
        -parity
    } else {
        0
    }
}

impl VisibilityGraph {
    /// The relations for this view; `convex`: the mesh is convex, so there are no gap constraints.
    pub fn build(mesh: &TetMesh, adjacency: &FaceAdjacency, convex: bool, view: &ScreenTransform, screen: &[ScreenVertex]) -> VisibilityGraph {
        let positions = mesh.positions();
        let (behind, mut in_front): (Vec<u8>, Vec<u32>) = mesh
            .tets()
            .par_iter()
            .enumerate()
            .map(|(t, ids)| {
                let (mut mask, mut count) = (0u8, 0u32);
                for (k, face) in TET_FACES.iter().enumerate() {
                    if adjacency.neighbor(t, k) == BOUNDARY {
                        continue;
                    }
                    match eye_side(positions, face.map(|i| ids[i]), view) {
                        1 => count += 1,
                        -1 => mask |= 1 << k,
                        _ => {}
                    }
                }
                (mask, count)
            })
            .unzip();
        let gaps = if convex { Vec::new() } else { gap_constraints(mesh, adjacency, view, screen) };
        for &(_, b) in &gaps {
            in_front[b as usize] += 1;
        }
        VisibilityGraph { behind, in_front, gaps }
    }

    pub fn memory_bytes(&self) -> usize {
        self.behind.len() + self.in_front.len() * 4 + self.gaps.len() * 8
    }

    /// The cells drawn right after `t`: neighbours behind it and gap constraints from it.
    fn successors<'a>(&'a self, adjacency: &'a FaceAdjacency, t: u32) -> impl Iterator<Item = u32> + 'a {
        let mask = self.behind[t as usize];
        let faces = (0..4).filter(move |k| mask & (1 << k) != 0).map(move |k| adjacency.neighbor(t as usize, k) / 4);
        let start = self.gaps.partition_point(|&(a, _)| a < t);
        let gaps = self.gaps[start..].iter().take_while(move |&&(a, _)| a == t).map(|&(_, b)| b);
        faces.chain(gaps)
    }

    /// A front-to-back order of all tets (Kahn's topological sort, the order itself serving as the
    /// queue). Where it stalls, every cell left has a cell in front of it that is also left: the
    /// cells in front of all the others left are a visibility cycle (a strongly connected component
    /// with no relation into it from the rest, `source_cycle`). Its cells go into the order together,
    /// as one block (by centroid depth among themselves), and the sort goes on behind them; the
    /// blocks are returned as ranges of the order. No order of the block's cells is right for every
    /// pixel, so the CPU's drawing sorts their fragments per pixel (`Projector::render`).
    /// Sequential with plain counters: at a few nanoseconds a relation it is cheaper than any
    /// parallel level-by-level version on a handful of cores.
    pub fn order(&self, mesh: &TetMesh, adjacency: &FaceAdjacency, view: &ScreenTransform, stats: &mut OrderStats) -> (Vec<u32>, Vec<std::ops::Range<usize>>) {
        let n = self.in_front.len();
        let mut remaining = self.in_front.clone();
        let mut order: Vec<u32> = Vec::with_capacity(n);
        order.extend((0..n as u32).filter(|&t| remaining[t as usize] == 0));
        let mut blocks = Vec::new();
        let mut head = 0;
        stats.gap_constraints = self.gaps.len() as u64;
        loop {
            while head < order.len() {
                let t = order[head];
                head += 1;
                for u in self.successors(adjacency, t) {
                    // A cell of a block is at zero already: it stays there.
                    let count = &mut remaining[u as usize];
                    if *count > 0 {
                        *count -= 1;
                        if *count == 0 {
                            order.push(u);
                        }
                    }
                }
            }
            if order.len() >= n {
                break;
            }
            let left: Vec<u32> = (0..n as u32).filter(|&t| remaining[t as usize] > 0).collect();
            let cycle = self.source_cycle(adjacency, &left, &remaining);
            stats.cycle_cells += cycle.len() as u64;
            stats.cycle_blocks += 1;
            for &t in &cycle {
                remaining[t as usize] = 0;
            }
            blocks.push(order.len()..order.len() + cycle.len());
            order.extend(centroid_order_of(mesh, view, cycle));
        }
        stats.order_conflicts = Some(0);
        (order, blocks)
    }

    /// For each block, the relations between its cells that its own order violates: what drawing
    /// it in that order, without the per-pixel sort, gets wrong.
    pub fn block_conflicts(&self, adjacency: &FaceAdjacency, order: &[u32], blocks: &[std::ops::Range<usize>]) -> Vec<u64> {
        blocks
            .iter()
            .map(|block| {
                let cells = &order[block.clone()];
                cells.iter().enumerate().map(|(i, &t)| self.successors(adjacency, t).filter(|u| cells[..i].contains(u)).count() as u64).sum()
            })
            .collect()
    }

    /// Of the cells `left` (each with a relation from another of them), the strongly connected
    /// component that no other of them is in front of: the last Tarjan finds (it finds them in
    /// reverse topological order), iteratively.
    fn source_cycle(&self, adjacency: &FaceAdjacency, left: &[u32], remaining: &[u32]) -> Vec<u32> {
        const NONE: u32 = u32::MAX;
        let local: std::collections::HashMap<u32, u32> = left.iter().enumerate().map(|(i, &t)| (t, i as u32)).collect();
        let succ = |i: u32| -> Vec<u32> {
            self.successors(adjacency, left[i as usize])
                .filter(|u| remaining[*u as usize] > 0)
                .filter_map(|u| local.get(&u).copied())
                .collect()
        };
        let m = left.len();
        let (mut index, mut low, mut on_stack) = (vec![NONE; m], vec![0u32; m], vec![false; m]);
        let (mut stack, mut next_index, mut last) = (Vec::new(), 0u32, Vec::new());
        for root in 0..m as u32 {
            if index[root as usize] != NONE {
                continue;
            }
            let mut calls: Vec<(u32, Vec<u32>, usize)> = vec![(root, succ(root), 0)];
            index[root as usize] = next_index;
            low[root as usize] = next_index;
            next_index += 1;
            stack.push(root);
            on_stack[root as usize] = true;
            while let Some((v, edges, at)) = calls.last_mut() {
                let v = *v;
                if *at < edges.len() {
                    let w = edges[*at];
                    *at += 1;
                    if index[w as usize] == NONE {
                        index[w as usize] = next_index;
                        low[w as usize] = next_index;
                        next_index += 1;
                        stack.push(w);
                        on_stack[w as usize] = true;
                        calls.push((w, succ(w), 0));
                    } else if on_stack[w as usize] {
                        low[v as usize] = low[v as usize].min(index[w as usize]);
                    }
                    continue;
                }
                calls.pop();
                if let Some((parent, _, _)) = calls.last() {
                    low[*parent as usize] = low[*parent as usize].min(low[v as usize]);
                }
                if low[v as usize] == index[v as usize] {
                    last.clear();
                    while let Some(w) = stack.pop() {
                        on_stack[w as usize] = false;
                        last.push(left[w as usize]);
                        if w == v {
                            break;
                        }
                    }
                }
            }
        }
        last
    }

    /// Relations `order` violates: a cell drawn after one that is behind it.
    pub fn conflicts(&self, adjacency: &FaceAdjacency, order: &[u32]) -> u64 {
        let mut position = vec![0u32; order.len()];
        for (i, &t) in order.iter().enumerate() {
            position[t as usize] = i as u32;
        }
        (0..order.len() as u32)
            .into_par_iter()
            .map(|t| self.successors(adjacency, t).filter(|&u| position[u as usize] < position[t as usize]).count() as u64)
            .sum()
    }
}

/// The view depth of each tet's centroid, front to back.
pub fn centroid_order(mesh: &TetMesh, view: &ScreenTransform) -> Vec<u32> {
    centroid_order_of(mesh, view, (0..mesh.tet_count() as u32).collect())
}

fn centroid_order_of(mesh: &TetMesh, view: &ScreenTransform, tets: Vec<u32>) -> Vec<u32> {
    let positions = mesh.positions();
    let forward = view.forward.as_vec3();
    let eye = view.eye.as_vec3();
    let mut keyed: Vec<u64> = tets
        .par_iter()
        .map(|&t| {
            let ids = mesh.tets()[t as usize];
            let c = ids.iter().fold(Vec3::ZERO, |acc, &v| acc + Vec3::from_array(positions[v as usize])) * 0.25;
            (depth_key((c - eye).dot(forward)) as u64) << 32 | t as u64
        })
        .collect();
    keyed.par_sort_unstable();
    keyed.into_iter().map(|k| k as u32).collect()
}

/// An f32 depth's bits made monotone as an unsigned integer (negative depths first).
pub(crate) fn depth_key(depth: f32) -> u32 {
    let bits = depth.to_bits();
    if bits >> 31 == 1 {
        !bits
    } else {
        bits | 0x8000_0000
    }
}

/// One boundary-face sample on a pixel's ray.
#[derive(Clone, Copy)]
struct BoundaryHit {
    pixel: u32,
    depth: f32,
    tet: u32,
    entering: bool,
}

/// Relative depth within which an exit and an entry on one pixel are the same surface met from both
/// sides (f32 depths interpolated over different corners round apart by a few 1e-7).
const COINCIDENT: f32 = 1e-5;

/// "a before b" wherever a pixel ray leaves the mesh through a face of a and next enters through b.
fn gap_constraints(mesh: &TetMesh, adjacency: &FaceAdjacency, view: &ScreenTransform, screen: &[ScreenVertex]) -> Vec<(u32, u32)> {
    let positions = mesh.positions();
    let mut hits: Vec<BoundaryHit> = adjacency
        .boundary_faces()
        .par_iter()
        .fold(Vec::new, |mut out, &code| {
            let (t, f) = ((code / 4) as usize, (code % 4) as usize);
            let ids = TET_FACES[f].map(|i| mesh.tets()[t][i]);
            let p = ids.map(|v| Vec3::from_array(positions[v as usize]).as_dvec3());
            let n = (p[1] - p[0]).cross(p[2] - p[0]);
            let entering = if view.perspective { n.dot(view.eye - p[0]) > 0.0 } else { n.dot(view.forward) < 0.0 };
            let v = ids.map(|i| screen[i as usize]);
            let mut push = |x: u32, y: u32, depth: f64| out.push(BoundaryHit { pixel: y * view.width + x, depth: depth as f32, tet: t as u32, entering });
            if v.iter().all(|q| q.clipped == 0) {
                let corners = [0, 1, 2].map(|k| Corner { x: v[k].x, y: v[k].y, key: ids[k], z_front: v[k].z, z_back: v[k].z, s_front: 0.0, s_back: 0.0 });
                covered_depths(&corners, view.width, view.height, view.perspective, &mut push);
                return out;
            }
            let Some((x0, y0, x1, y1)) = clipped_bounds(&p, view) else { return out };
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let (o, d) = view.ray(x, y);
                    if let Some(depth) = ray_triangle(o, d, &p) {
                        push(x, y, depth);
                    }
                }
            }
            out
        })
        .reduce(Vec::new, |mut a, mut b| {
            a.append(&mut b);
            a
        });
    hits.par_sort_unstable_by(|a, b| a.pixel.cmp(&b.pixel).then(a.depth.total_cmp(&b.depth)));
    let mut pairs: Vec<(u32, u32)> = hits
        .windows(2)
        .filter_map(|w| {
            let (a, b) = (&w[0], &w[1]);
            if a.pixel != b.pixel || a.tet == b.tet || a.entering == b.entering {
                return None;
            }
            if !a.entering {
                return Some((a.tet, b.tet));
            }
            // An entry just before an exit, within rounding: two parts meeting at coincident boundary
            // faces (duplicated points, a non-conforming interface). The ray leaves one part where it
            // enters the other, so the one it leaves comes first.
            (b.depth - a.depth <= COINCIDENT * b.depth.abs()).then_some((b.tet, a.tet))
        })
        .collect();
    pairs.par_sort_unstable();
    pairs.dedup();
    pairs
}

/// The ray parameter (>= 0) where `o + t d` meets triangle `p` (edges inclusive), if it does.
fn ray_triangle(o: DVec3, d: DVec3, p: &[DVec3; 3]) -> Option<f64> {
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let h = d.cross(e2);
    let det = e1.dot(h);
    if det == 0.0 {
        return None;
    }
    let s = o - p[0];
    let u = s.dot(h) / det;
    let q = s.cross(e1);
    let v = d.dot(q) / det;
    let t = e2.dot(q) / det;
    (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t >= 0.0).then_some(t)
}

//! The boundary's feature edges, as ParaView's Feature Edges filter finds them: an edge of the
//! boundary surface where the two faces meeting there turn by more than the feature angle (30°), and
//! every non-manifold edge (one, three or more boundary faces). What `--context outline` draws.

use super::split::TET_FACES;
use super::{FaceAdjacency, TetMesh};
use glam::DVec3;

/// ParaView's default feature angle, in degrees.
pub const FEATURE_ANGLE_DEG: f64 = 30.0;

#[derive(Debug, Clone, Default)]
pub struct FeatureEdges {
    /// `lo << 32 | hi` of each edge (vertex indices, lo < hi), sorted.
    keys: Vec<u64>,
}

fn key(a: u32, b: u32) -> u64 {
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    (lo as u64) << 32 | hi as u64
}

impl FeatureEdges {
    /// The edges of the boundary of `mesh` whose faces turn by more than `angle_deg`, and its
    /// non-manifold edges.
    pub fn build(mesh: &TetMesh, adjacency: &FaceAdjacency, angle_deg: f64) -> FeatureEdges {
        let p = |v: u32| DVec3::from_array(mesh.positions()[v as usize].map(f64::from));
        // (edge key, unit outward normal of one face on it), sorted so each edge's faces are adjacent.
        let mut sides: Vec<(u64, DVec3)> = Vec::with_capacity(adjacency.boundary_faces().len() * 3);
        for &tf in adjacency.boundary_faces() {
            let t = mesh.tets()[(tf / 4) as usize];
            let [a, b, c] = TET_FACES[(tf % 4) as usize].map(|k| t[k]);
            let n = (p(b) - p(a)).cross(p(c) - p(a)).normalize_or_zero();
            sides.extend([(key(a, b), n), (key(b, c), n), (key(c, a), n)]);
        }
        sides.sort_unstable_by_key(|s| s.0);
        let cos_limit = angle_deg.to_radians().cos();
        let keys = sides.chunk_by(|x, y| x.0 == y.0).filter(|faces| is_feature(faces.iter().map(|f| f.1), cos_limit)).map(|faces| faces[0].0).collect();
        FeatureEdges { keys }
    }

    /// These edges (vertex pairs in either order), found elsewhere: a distributed mesh's edges are
    /// decided where the faces of every rank meet (`distributed::interfaces`).
    pub fn from_edges(edges: impl IntoIterator<Item = (u32, u32)>) -> FeatureEdges {
        let mut keys: Vec<u64> = edges.into_iter().map(|(a, b)| key(a, b)).collect();
        keys.sort_unstable();
        keys.dedup();
        FeatureEdges { keys }
    }

    pub fn len(&self) -> usize {
        self.keys.len()
    }

    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    pub fn contains(&self, a: u32, b: u32) -> bool {
        self.keys.binary_search(&key(a, b)).is_ok()
    }

    /// Which edges of the face with vertices `ids` are feature edges: bit k for the edge opposite the
    /// face vertex of rank k (0: the smallest index), so the mask does not depend on the corner order.
    /// The GPU walk reads these masks packed into its cells (`layout::walk_cells`).
    pub fn face_mask(&self, ids: [u32; 3]) -> u32 {
        let mut mask = 0;
        for i in 0..3 {
            let (a, b) = (ids[(i + 1) % 3], ids[(i + 2) % 3]);
            if self.contains(a, b) {
                mask |= 1 << vertex_rank(ids, ids[i]);
            }
        }
        mask
    }

    pub fn memory_bytes(&self) -> usize {
        self.keys.len() * 8
    }
}

/// Whether an edge whose boundary faces have these unit normals is a feature edge: two faces turning
/// by more than the angle whose cosine is `cos_limit`, or any other number of faces (non-manifold).
pub fn is_feature(mut normals: impl Iterator<Item = DVec3>, cos_limit: f64) -> bool {
    match (normals.next(), normals.next(), normals.next()) {
        (Some(n1), Some(n2), None) => n1.dot(n2) < cos_limit,
        _ => true,
    }
}

/// The rank of `v` among the three face vertices `ids` (which hold it).
pub fn vertex_rank(ids: [u32; 3], v: u32) -> u32 {
    ids.iter().filter(|&&x| x < v).count() as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(n: u32) -> TetMesh {
        use crate::mesh::generate::structured::{structured_grid, GridSplit};
        structured_grid([n; 3], GridSplit::Six, |_| 0.0)
    }

    #[test]
    fn a_cubes_feature_edges_are_its_twelve_edges_and_nothing_on_its_flat_faces() {
        let mesh = cube(3);
        let adjacency = FaceAdjacency::build(&mesh).unwrap();
        let edges = FeatureEdges::build(&mesh, &adjacency, FEATURE_ANGLE_DEG);
        // 12 cube edges, 3 grid segments each.
        assert_eq!(edges.len(), 36);
        let (lo, hi) = mesh.bounds();
        let on_cube_edge = |v: u32| {
            let q = DVec3::from_array(mesh.positions()[v as usize].map(f64::from)) + mesh.origin();
            [q.x, q.y, q.z].iter().zip([lo.x, lo.y, lo.z].iter().zip([hi.x, hi.y, hi.z])).filter(|(c, (l, h))| (**c - **l).abs() < 1e-9 || (**c - *h).abs() < 1e-9).count() >= 2
        };
        for &k in &edges.keys {
            assert!(on_cube_edge((k >> 32) as u32) && on_cube_edge(k as u32), "edge {k:x} is not on a cube edge");
        }
        // A flat 90-degree turn is a feature at 30 degrees, not at 100.
        assert!(FeatureEdges::build(&mesh, &adjacency, 100.0).is_empty());
    }

    #[test]
    fn face_masks_name_edges_by_the_rank_of_the_opposite_vertex_in_any_corner_order() {
        let edges = FeatureEdges { keys: vec![key(3, 9)] };
        // The edge 3-9 is opposite vertex 5, rank 1 of {3, 5, 9}.
        for ids in [[3, 5, 9], [9, 3, 5], [5, 9, 3], [9, 5, 3]] {
            assert_eq!(edges.face_mask(ids), 0b010, "{ids:?}");
        }
        assert_eq!(edges.face_mask([1, 2, 4]), 0);
    }
}

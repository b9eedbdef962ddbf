//! Whether a mesh's domain is convex, decided exactly from its boundary.
//!
//! A ray that leaves a convex mesh cannot come back, so the ray caster needs no re-entry search and
//! cell projection needs no gap constraints. The test is Tietze's theorem for a polyhedral surface: a
//! closed, connected surface that is convex at every edge bounds a convex body. So the boundary must be
//! one connected piece in which every edge belongs to exactly two boundary faces, and at every edge the
//! far vertex of one face lies on the inner side of the other face's plane, or on it (a flat edge).
//! The sides come from exact orientation tests (`robust::orient3d`) on the stored coordinates, so a
//! mesh is never called convex when rounding would hide a reflex edge; a flat boundary tet (whose inner
//! side is undefined) makes the answer "not convex", which only costs the searches convexity saves.

use super::split::TET_FACES;
use super::{FaceAdjacency, TetMesh};
use rayon::prelude::*;

pub fn is_convex(mesh: &TetMesh, adjacency: &FaceAdjacency) -> bool {
    ConvexBoundary::build(mesh, adjacency).is_some()
}

/// The boundary of a convex mesh as a surface: for boundary face i (its position in
/// `FaceAdjacency::boundary_faces`), the three boundary faces across its edges. A ray's entry face is
/// then usually found next to the previous pixel's, without a search.
pub struct ConvexBoundary {
    pub neighbors: Vec<[u32; 3]>,
}

impl ConvexBoundary {
    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of_val(self.neighbors.as_slice())
    }

    /// None when the mesh is not convex.
    pub fn build(mesh: &TetMesh, adjacency: &FaceAdjacency) -> Option<ConvexBoundary> {
        let faces = adjacency.boundary_faces();
        if faces.is_empty() {
            return None;
        }
        // A boundary face's corners (outward order) and the tet vertex opposite it (on its inner side).
        let face = |i: u32| -> ([u32; 3], u32) {
            let tf = faces[i as usize];
            let (t, f) = (mesh.tets()[(tf / 4) as usize], (tf % 4) as usize);
            (TET_FACES[f].map(|k| t[k]), t[f])
        };
        // Every face's three edges, sorted so that the faces at one edge sit together.
        let mut edges: Vec<(u32, u32, u32)> = (0..faces.len() as u32)
            .into_par_iter()
            .flat_map_iter(|i| {
                let (v, _) = face(i);
                [(v[0], v[1]), (v[1], v[2]), (v[2], v[0])].map(|(a, b)| (a.min(b), a.max(b), i))
            })
            .collect();
        edges.par_sort_unstable();
        let same_edge = |x: &(u32, u32, u32), y: &(u32, u32, u32)| (x.0, x.1) == (y.0, y.1);
        let manifold = edges.len().is_multiple_of(2)
            && edges.par_chunks_exact(2).all(|p| same_edge(&p[0], &p[1]))
            && (1..edges.len() / 2).into_par_iter().all(|k| !same_edge(&edges[2 * k - 1], &edges[2 * k]));
        if !manifold {
            return None;
        }
        let convex_edges = edges.par_chunks_exact(2).all(|p| {
            let (f1, f2) = (face(p[0].2), face(p[1].2));
            let far = f2.0.into_iter().find(|&v| v != p[0].0 && v != p[0].1).unwrap_or(f2.0[0]);
            let side = |v: u32| orientation(mesh, f1.0, v);
            let inner = side(f1.1);
            let s = side(far);
            inner != 0.0 && (s == 0.0 || (s > 0.0) == (inner > 0.0))
        });
        if !convex_edges || !connected(faces.len(), edges.chunks_exact(2).map(|p| (p[0].2, p[1].2))) {
            return None;
        }
        // Manifold: each face has exactly three edges, each shared with one other face.
        let mut neighbors = vec![[0u32; 3]; faces.len()];
        let mut filled = vec![0u8; faces.len()];
        for p in edges.chunks_exact(2) {
            for (a, b) in [(p[0].2, p[1].2), (p[1].2, p[0].2)] {
                // Always true here (every face passed the orientation test, so its corners are
                // distinct); the guard keeps a broken input from indexing past the third slot.
                if let Some(slot) = neighbors[a as usize].get_mut(filled[a as usize] as usize) {
                    *slot = b;
                    filled[a as usize] += 1;
                }
            }
        }
        Some(ConvexBoundary { neighbors })
    }
}

/// The exact orientation of point `d` against the plane through `tri` (its sign only matters).
fn orientation(mesh: &TetMesh, tri: [u32; 3], d: u32) -> f64 {
    let c = |v: u32| {
        let p = mesh.positions()[v as usize];
        robust::Coord3D { x: p[0] as f64, y: p[1] as f64, z: p[2] as f64 }
    };
    robust::orient3d(c(tri[0]), c(tri[1]), c(tri[2]), c(d))
}

/// Whether `n` faces joined by `links` form one piece (union-find with path halving).
fn connected(n: usize, links: impl Iterator<Item = (u32, u32)>) -> bool {
    let mut parent: Vec<u32> = (0..n as u32).collect();
    let find = |parent: &mut Vec<u32>, mut x: u32| {
        while parent[x as usize] != x {
            let up = parent[parent[x as usize] as usize];
            parent[x as usize] = up;
            x = up;
        }
        x
    };
    let mut pieces = n;
    for (a, b) in links {
        let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
        if ra != rb {
            parent[ra as usize] = rb;
            pieces -= 1;
        }
    }
    pieces == 1
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate::{structured_grid, GridSplit};

    fn convex(mesh: &TetMesh) -> bool {
        is_convex(mesh, &FaceAdjacency::build(mesh).unwrap())
    }

    /// A mesh from world points (the grid's positions, shifted) and tets.
    fn rebuild(points: impl Iterator<Item = [f32; 3]>, tets: Vec<[u32; 4]>) -> TetMesh {
        let points: Vec<[f64; 3]> = points.map(|p| p.map(|c| c as f64)).collect();
        TetMesh::from_tets(&points, tets, Vec::new()).unwrap()
    }

    #[test]
    fn a_box_grid_is_convex_and_a_box_with_a_notch_or_a_second_box_is_not() {
        let grid = structured_grid([4, 3, 2], GridSplit::Five, |p| p.x as f32);
        assert!(convex(&grid));
        // Drop the tets of one corner cube (5 per cube, cube 0 first): a notch, so reflex edges.
        let notched = rebuild(grid.positions().iter().copied(), grid.tets()[5..].to_vec());
        assert!(!convex(&notched));
        // Two boxes side by side with a gap: every edge convex, but two pieces.
        let shift = grid.point_count() as u32;
        let points = grid.positions().iter().copied().chain(grid.positions().iter().map(|p| [p[0] + 10.0, p[1], p[2]]));
        let tets = grid.tets().iter().copied().chain(grid.tets().iter().map(|t| t.map(|v| v + shift))).collect();
        assert!(!convex(&rebuild(points, tets)));
    }

    #[test]
    fn a_convex_boundary_knows_the_three_faces_across_each_face_s_edges() {
        let grid = structured_grid([3, 2, 2], GridSplit::Six, |p| p.x as f32);
        let adjacency = FaceAdjacency::build(&grid).unwrap();
        let boundary = ConvexBoundary::build(&grid, &adjacency).unwrap();
        let corners = |i: u32| {
            let tf = adjacency.boundary_faces()[i as usize];
            let t = grid.tets()[(tf / 4) as usize];
            TET_FACES[(tf % 4) as usize].map(|k| t[k])
        };
        for (i, ring) in boundary.neighbors.iter().enumerate() {
            let mine = corners(i as u32);
            for &n in ring {
                assert_ne!(n as usize, i);
                assert!(boundary.neighbors[n as usize].contains(&(i as u32)), "face {i} and {n}: not mutual");
                assert_eq!(corners(n).iter().filter(|v| mine.contains(v)).count(), 2, "face {i} and {n}: no shared edge");
            }
        }
    }
}

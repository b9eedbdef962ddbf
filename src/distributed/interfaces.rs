//! Where the pieces meet, found by the ranks together (`rendezvous`): a boundary face of one piece
//! whose corners' keys match a boundary face of another piece is an interface, no boundary of the
//! mesh; a point on several pieces is counted once, by the lowest rank that has it; the mesh's
//! feature edges are decided where the faces of every rank that touch an edge meet, so an edge whose
//! two faces lie on different ranks turns or not exactly as in the whole mesh.

use super::comm::Comm;
use super::piece::PointKey;
use super::rendezvous::rendezvous;
use crate::mesh::feature_edges::{is_feature, FEATURE_ANGLE_DEG};
use crate::mesh::piece_boundary::PieceBoundary;
use crate::mesh::split::TET_FACES;
use crate::mesh::{FaceAdjacency, FeatureEdges};
use crate::TetMesh;
use crate::Result;
use glam::DVec3;

/// A face by its corners' keys, sorted.
type FaceKey = [u64; 9];
/// An edge by its ends' keys, sorted.
type EdgeKey = [u64; 6];

fn face_key(keys: &[PointKey], ids: [u32; 3]) -> FaceKey {
    let mut k = ids.map(|v| keys[v as usize]);
    k.sort_unstable();
    bytemuck::cast(k)
}

fn edge_key(keys: &[PointKey], a: u32, b: u32) -> EdgeKey {
    let (ka, kb) = (keys[a as usize], keys[b as usize]);
    let (lo, hi) = if ka <= kb { (ka, kb) } else { (kb, ka) };
    bytemuck::cast([lo, hi])
}

/// The face `tf` (tet * 4 + face) of `mesh`, as vertex indices.
fn face_vertices(mesh: &TetMesh, tf: u32) -> [u32; 3] {
    let t = mesh.tets()[(tf / 4) as usize];
    TET_FACES[(tf % 4) as usize].map(|k| t[k])
}

/// This piece's boundary among the others' (collective): its interfaces, its share of the mesh's
/// boundary, and with `outline` the whole mesh's feature edges on it.
pub fn piece_boundary(comm: &dyn Comm, mesh: &TetMesh, keys: &[PointKey], adjacency: &FaceAdjacency, outline: bool) -> Result<PieceBoundary> {
    let faces = adjacency.boundary_faces();
    let offers: Vec<(FaceKey, u32)> = faces.iter().map(|&tf| (face_key(keys, face_vertices(mesh, tf)), comm.rank())).collect();
    // Shared: offered by two ranks. (One rank never offers a face twice: its adjacency paired those.)
    let shared = rendezvous(comm, &offers, |_, o| vec![(o.len() > 1) as u32; o.len()])?;
    let (mut interfaces, mut outer_faces) = (Vec::new(), Vec::new());
    for (&tf, &s) in faces.iter().zip(&shared) {
        if s == 1 {
            interfaces.push(face_vertices(mesh, tf));
        } else {
            outer_faces.push(tf);
        }
    }
    let feature_edges = if outline { Some(feature_edges(comm, mesh, keys, &outer_faces)?) } else { None };
    Ok(PieceBoundary::new(interfaces, outer_faces, feature_edges))
}

/// The mesh's feature edges on this piece: each edge of each outer face is offered with the face's
/// normal; where an edge's faces meet, the same rule as `FeatureEdges::build` decides it.
fn feature_edges(comm: &dyn Comm, mesh: &TetMesh, keys: &[PointKey], outer_faces: &[u32]) -> Result<FeatureEdges> {
    let (origin, pos) = (mesh.origin(), mesh.positions());
    let p = |v: u32| DVec3::from_array(pos[v as usize].map(f64::from)) + origin;
    let mut edges = Vec::with_capacity(outer_faces.len() * 3);
    let mut offers: Vec<(EdgeKey, [f64; 3])> = Vec::with_capacity(outer_faces.len() * 3);
    for &tf in outer_faces {
        let [a, b, c] = face_vertices(mesh, tf);
        let n = (p(b) - p(a)).cross(p(c) - p(a)).normalize_or_zero().to_array();
        for (u, v) in [(a, b), (b, c), (c, a)] {
            edges.push((u, v));
            offers.push((edge_key(keys, u, v), n));
        }
    }
    let cos_limit = FEATURE_ANGLE_DEG.to_radians().cos();
    let feature = rendezvous(comm, &offers, |_, o| vec![is_feature(o.iter().map(|f| DVec3::from_array(f.1)), cos_limit) as u32; o.len()])?;
    Ok(FeatureEdges::from_edges(edges.into_iter().zip(feature).filter(|e| e.1 == 1).map(|e| e.0)))
}

/// The piece's points on its boundary (interfaces included), ascending: every point another rank
/// may share.
pub fn boundary_points(mesh: &TetMesh, adjacency: &FaceAdjacency) -> Vec<u32> {
    let mut on_boundary: Vec<u32> = adjacency.boundary_faces().iter().flat_map(|&tf| face_vertices(mesh, tf)).collect();
    on_boundary.sort_unstable();
    on_boundary.dedup();
    on_boundary
}

/// Which of the piece's points this rank counts (collective): a point on several pieces is counted
/// by the lowest rank that has it. Every shared point lies on the boundary of each piece holding it,
/// so only the boundary's points are offered.
pub fn counted_points(comm: &dyn Comm, mesh: &TetMesh, keys: &[PointKey], adjacency: &FaceAdjacency) -> Result<Vec<bool>> {
    let on_boundary = boundary_points(mesh, adjacency);
    let offers: Vec<(PointKey, u32)> = on_boundary.iter().map(|&v| (keys[v as usize], comm.rank())).collect();
    let lowest = rendezvous(comm, &offers, |_, o| vec![o.iter().map(|x| x.1).min().expect("offered"); o.len()])?;
    let mut counted = vec![true; mesh.point_count()];
    for (&v, &r) in on_boundary.iter().zip(&lowest) {
        counted[v as usize] = r == comm.rank();
    }
    Ok(counted)
}

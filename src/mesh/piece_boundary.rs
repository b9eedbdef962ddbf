//! A piece's boundary in a distributed mesh: of the faces where the walk leaves the piece, which are
//! interfaces (shared with another rank's piece, no boundary of the mesh) and which are the mesh's
//! own boundary, and the whole mesh's feature edges that lie on this piece. Context layers are drawn
//! at the mesh's boundary only, so a piece draws exactly what the whole mesh draws there. Built by
//! `distributed::interfaces` through the ranks' exchange of face keys.

use super::FeatureEdges;

#[derive(Debug, Clone, Default)]
pub struct PieceBoundary {
    /// Each interface face's vertices (this piece's indices), sorted; the list sorted.
    interfaces: Vec<[u32; 3]>,
    /// The mesh's boundary faces on this piece, as `FaceAdjacency::boundary_faces` names them (tet * 4 + face).
    pub outer_faces: Vec<u32>,
    /// The whole mesh's feature edges on this piece (for an outline).
    pub feature_edges: Option<FeatureEdges>,
}

fn sorted(mut ids: [u32; 3]) -> [u32; 3] {
    ids.sort_unstable();
    ids
}

impl PieceBoundary {
    pub fn new(interfaces: impl IntoIterator<Item = [u32; 3]>, outer_faces: Vec<u32>, feature_edges: Option<FeatureEdges>) -> PieceBoundary {
        let mut interfaces: Vec<[u32; 3]> = interfaces.into_iter().map(sorted).collect();
        interfaces.sort_unstable();
        PieceBoundary { interfaces, outer_faces, feature_edges }
    }

    /// Whether the face with these vertices (any order) is shared with another piece.
    pub fn is_interface(&self, ids: [u32; 3]) -> bool {
        self.interfaces.binary_search(&sorted(ids)).is_ok()
    }

    pub fn interface_count(&self) -> usize {
        self.interfaces.len()
    }

    pub fn memory_bytes(&self) -> usize {
        self.interfaces.len() * 12 + self.outer_faces.len() * 4 + self.feature_edges.as_ref().map_or(0, FeatureEdges::memory_bytes)
    }
}

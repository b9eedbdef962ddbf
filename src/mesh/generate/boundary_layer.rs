//! A CFD-style boundary-layer mesh: a 2D Delaunay triangulation of the wall (spade) extruded into thin
//! prism layers whose heights grow geometrically, each prism split conformingly into 3 tets. Near the wall
//! the tets are needles and flat plates with aspect ratios in the hundreds, as in real RANS meshes.

use crate::mesh::build::build;
use crate::mesh::cell_type::VTK_WEDGE;
use crate::mesh::raw_mesh::{RawField, RawMesh};
use crate::mesh::{Association, TetMesh};
use crate::Result;
use spade::{DelaunayTriangulation, Point2, Triangulation};

#[derive(Debug, Clone, Copy)]
pub struct BoundaryLayer {
    /// Wall points per side of the unit square wall [-1, 1]^2 (jittered grid).
    pub wall_points_per_side: u32,
    pub layers: u32,
    /// Height of the first layer above the wall.
    pub first_height: f64,
    /// Ratio of each layer's height to the one below.
    pub growth: f64,
}

impl Default for BoundaryLayer {
    fn default() -> Self {
        BoundaryLayer { wall_points_per_side: 24, layers: 20, first_height: 1e-4, growth: 1.3 }
    }
}

/// Build the mesh with point field `"u"`: a boundary-layer velocity profile tanh(z / delta), modulated along
/// the wall, so it varies fastest exactly where the cells are thinnest.
pub fn boundary_layer(spec: BoundaryLayer) -> Result<TetMesh> {
    let n = spec.wall_points_per_side.max(2);
    let mut wall = Vec::with_capacity((n * n) as usize);
    // A deterministic jitter (no RNG dependency): interior points move by up to 30% of the spacing.
    let h = 2.0 / (n - 1) as f64;
    for j in 0..n {
        for i in 0..n {
            let interior = i > 0 && j > 0 && i < n - 1 && j < n - 1;
            let hash = ((i * 7919 + j * 104_729) % 1000) as f64 / 1000.0 - 0.5;
            let hash2 = ((i * 15_485_863 + j * 32_452_843) % 997) as f64 / 997.0 - 0.5;
            let (dx, dy) = if interior { (0.6 * h * hash, 0.6 * h * hash2) } else { (0.0, 0.0) };
            wall.push(Point2::new(-1.0 + i as f64 * h + dx, -1.0 + j as f64 * h + dy));
        }
    }
    let tri = DelaunayTriangulation::<Point2<f64>>::bulk_load(wall)
        .map_err(|e| crate::Error::mesh(format!("wall triangulation failed: {e:?}")))?;
    let wall_points: Vec<Point2<f64>> = tri.vertices().map(|v| v.position()).collect();
    let per_layer = wall_points.len() as u64;
    let mut heights = vec![0.0];
    let mut dz = spec.first_height;
    for _ in 0..spec.layers {
        heights.push(heights.last().unwrap() + dz);
        dz *= spec.growth;
    }
    let delta = heights.last().copied().unwrap_or(1.0) * 0.3;
    let mut raw = RawMesh::default();
    let mut u = Vec::new();
    for &z in &heights {
        for p in &wall_points {
            raw.points.push([p.x, p.y, z]);
            u.push(((z / delta).tanh() * (1.0 + 0.2 * (3.0 * p.x).sin() * (2.0 * p.y).cos())) as f32);
        }
    }
    for layer in 0..spec.layers as u64 {
        for face in tri.inner_faces() {
            let v = face.vertices().map(|v| v.fix().index() as u64 + layer * per_layer);
            raw.push_cell(VTK_WEDGE, [v[0], v[1], v[2], v[0] + per_layer, v[1] + per_layer, v[2] + per_layer]);
        }
    }
    raw.fields.push(RawField { name: "u".into(), association: Association::Point, components: 1, values: u });
    build(raw)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::FaceAdjacency;

    #[test]
    fn extruded_prisms_split_conformingly_into_a_closed_slab() {
        let spec = BoundaryLayer { wall_points_per_side: 6, layers: 4, ..Default::default() };
        let mesh = boundary_layer(spec).unwrap();
        let adj = FaceAdjacency::build(&mesh).unwrap();
        // Boundary = wall and top (2 x triangles) + the four sides (2 triangles per side quad per layer).
        let triangles = mesh.tet_count() / (3 * 4);
        let side_quads = 4 * (6 - 1) * 4;
        assert_eq!(adj.boundary_faces().len(), 2 * triangles + 2 * side_quads);
        assert_eq!(mesh.report().cells_split, triangles * 4);
    }
}

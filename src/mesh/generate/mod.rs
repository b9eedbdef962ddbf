//! Meshes made in code, at any size, with analytic fields: for tests, benchmarks and the default scene.

pub mod boundary_layer;
pub mod structured;

pub use boundary_layer::{boundary_layer, BoundaryLayer};
pub use structured::{structured_grid, GridSplit};

use crate::TetMesh;

/// The built-in default scene: the wavelet field on a 32^3 grid of cubes, 5 tets each (163,840 tets).
pub fn default_scene() -> TetMesh {
    structured_grid([32, 32, 32], GridSplit::Five, structured::wavelet)
}

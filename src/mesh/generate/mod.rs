//! Meshes made in code, at any size, with analytic fields: for tests, benchmarks and the default scene.

pub mod boundary_layer;
pub mod structured;

pub use boundary_layer::{boundary_layer, BoundaryLayer};
pub use structured::{structured_grid, GridSplit};

//! Isosurfaces: Marching Tetrahedra with an interval-tree index, and mesh export.

pub mod export;
pub mod interval_tree;
pub mod marching_tets;

pub use interval_tree::IntervalTree;
pub use marching_tets::{extract, extract_keyed, IsoSurface, VertexKeys};

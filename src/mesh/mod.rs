//! The mesh model and what is derived from it on demand.

pub mod adjacency;
pub mod build;
pub mod cell_type;
pub mod convexity;
pub mod feature_edges;
pub mod generate;
pub mod locate;
pub mod order;
pub mod partition;
pub mod piece_boundary;
pub mod polyhedron;
pub mod quality;
pub mod raw_mesh;
pub mod split;
pub mod tetgen;
pub mod tet_mesh;

pub use adjacency::FaceAdjacency;
pub use feature_edges::FeatureEdges;
pub use raw_mesh::{Association, FieldSelection, RawMesh};
pub use tet_mesh::{BuildReport, Field, TetMesh};

//! tetvr: volume rendering, cell projection and isosurfaces for unstructured tetrahedral meshes.
//!
//! Data flows one way: a file is read (`io`) into a `TetMesh`; structures a method needs
//! (`FaceAdjacency`, quality fields) are built from it on demand. [`render`] is the pipeline every
//! front end takes: a scene, a renderer, frames.

pub mod camera;
pub mod distributed;
pub mod error;
#[cfg(feature = "gpu")]
pub mod gpu;
pub mod image;
pub mod io;
pub mod iso;
pub mod layout;
pub mod legend;
pub mod mesh;
pub mod movie;
pub mod optics;
pub mod orbit;
pub mod progress;
pub mod project;
pub mod raycast;
pub mod render;
pub mod stability;
pub mod text;

pub use error::{Error, Result};
pub use io::{load, write_vtu};
pub use mesh::{Association, FaceAdjacency, Field, FieldSelection, TetMesh};

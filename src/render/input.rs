//! A mesh to render and where it came from: a file, the built-in default scene, or a mesh made in code.

use crate::io::ReadOptions;
use crate::{FieldSelection, Result, TetMesh};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use web_time::Instant;

/// A loaded mesh with its label (the file, for messages and statistics) and load time. The mesh is
/// shared: scenes built from one input take no copy unless they derive a field (a quality metric,
/// cell data to point data, a log scale).
#[derive(Debug, Clone)]
pub struct Input {
    pub label: String,
    pub mesh: Arc<TetMesh>,
    pub load_ms: f64,
    /// The built-in default scene: its scene defaults to two isosurfaces and the outline.
    pub default_scene: bool,
    /// The file and how it was read, for the command that reads it again (`render::command`); None
    /// for the default scene and a mesh made in code.
    pub source: Option<(PathBuf, ReadOptions)>,
}

/// The built-in default scene's label.
pub const DEFAULT_SCENE_LABEL: &str = "built-in default scene (wavelet field on a 5-tets-per-cube grid)";

impl Input {
    /// Read `path` (any format `tetvr::io` reads), only the fields `fields` selects, at the step of a
    /// time series `options` picks (a `TimeStep` will do).
    pub fn load(path: &Path, fields: &FieldSelection, options: impl Into<ReadOptions>) -> Result<Input> {
        let start = Instant::now();
        let read = options.into();
        let mesh = crate::io::load_step(path, fields, read.clone())?;
        Ok(Input { label: path.display().to_string(), mesh: Arc::new(mesh), load_ms: start.elapsed().as_secs_f64() * 1e3, default_scene: false, source: Some((path.to_path_buf(), read)) })
    }

    /// Files' bytes given together, read by their names' extensions (`io::parse_files`: one file, or
    /// a TetGen pair): where there is no file system (the browser). The command that remakes a
    /// picture names the mesh as `io::parse_files` does.
    pub fn from_files(files: Vec<(PathBuf, Vec<u8>)>, fields: &FieldSelection) -> Result<Input> {
        let start = Instant::now();
        let (path, mesh) = crate::io::load_files(files, fields)?;
        Ok(Input { label: path.display().to_string(), mesh: Arc::new(mesh), load_ms: start.elapsed().as_secs_f64() * 1e3, default_scene: false, source: Some((path, ReadOptions::default())) })
    }

    /// The built-in default scene: VTK's wavelet on a 32^3 grid of cubes, 5 tets each.
    pub fn default_scene() -> Input {
        let start = Instant::now();
        let mesh = crate::mesh::generate::default_scene();
        Input { label: DEFAULT_SCENE_LABEL.to_string(), mesh: Arc::new(mesh), load_ms: start.elapsed().as_secs_f64() * 1e3, default_scene: true, source: None }
    }

    /// A mesh made in code (or converted from arrays), labelled `label`.
    pub fn from_mesh(mesh: impl Into<Arc<TetMesh>>, label: impl Into<String>) -> Input {
        Input { label: label.into(), mesh: mesh.into(), load_ms: 0.0, default_scene: false, source: None }
    }

    /// `path`, or the default scene where there is none.
    pub fn load_or_default(path: Option<&Path>, fields: &FieldSelection, options: impl Into<ReadOptions>) -> Result<Input> {
        match path {
            Some(path) => Input::load(path, fields, options),
            None => Ok(Input::default_scene()),
        }
    }
}

//! Readers (by file extension) and the `.vtu` writer.

pub mod cgns;
pub mod components;
mod cursor;
pub mod ensight;
pub mod exodus;
pub mod gmsh;
pub mod inputs;
// Only the CGNS reader runs a library in a child process (unused when it is not linked).
#[cfg_attr(not(cgns_linked), allow(dead_code))]
#[cfg(unix)]
mod isolated;
pub mod netcdf;
pub mod openfoam;
pub mod partitioned;
pub mod points_csv;
mod scalar;
pub mod surface;
pub mod tetgen_files;
pub mod vtk_legacy;
pub mod vtu;
pub mod vtu_write;

use crate::error::{Error, Result};
use crate::mesh::build::build;
use crate::mesh::{FieldSelection, RawMesh, TetMesh};
use std::path::{Path, PathBuf};

pub use partitioned::TimeStep;
pub use vtu_write::{write_pvtu, write_vtu, VtuOptions};

/// The formats tetvr reads, for `--help` and error messages.
pub const FORMATS: &str = ".vtu (VTK XML), .pvtu and .pvtk (their pieces), .pvd (a time series), .vtk (legacy VTK), .msh (Gmsh 4.1), .node/.ele (TetGen), .e .exo .ex2 .exii .g .gen (Exodus II), an OpenFOAM case (its directory, .foam file or controlDict), .case (EnSight Gold), .cgns (CGNS)";

fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| Error::io(path, e))
}

/// How a file is read beyond which fields: the time step, and choices one format makes.
#[derive(Debug, Clone, PartialEq)]
pub struct ReadOptions {
    /// Which step of a time series (`.pvd`, Exodus).
    pub step: TimeStep,
    /// Exodus: the nodal displacements are added to the coordinates times this (ParaView's default,
    /// 1); 0 leaves the coordinates as they are.
    pub displacement_scale: f64,
    /// OpenFOAM: keep the fields as cell values instead of interpolating them to the points (ParaView's
    /// default, and tetvr's).
    pub foam_cell_data: bool,
    /// CGNS: the base to read, by name (the first where None).
    pub base: Option<String>,
    /// CGNS: the only flow solution to read, by name (every one where None).
    pub solution: Option<String>,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions { step: TimeStep::First, displacement_scale: 1.0, foam_cell_data: false, base: None, solution: None }
    }
}

impl From<TimeStep> for ReadOptions {
    fn from(step: TimeStep) -> Self {
        ReadOptions { step, ..Default::default() }
    }
}

fn extension(path: &Path) -> String {
    path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase()
}

/// Read a file into the cell soup, decoding only the fields `fields` asks for (a time series: its first
/// step).
pub fn read_raw(path: &Path, fields: &FieldSelection) -> Result<RawMesh> {
    read_step(path, fields, TimeStep::First)
}

/// `read_raw`, with the time step of a series and the format's options.
pub fn read_step(path: &Path, fields: &FieldSelection, options: impl Into<ReadOptions>) -> Result<RawMesh> {
    let options = options.into();
    let (ext, step) = (extension(path), options.step);
    if openfoam::is_case(path) {
        return openfoam::read(path, fields, options);
    }
    match ext.as_str() {
        e if exodus::EXTENSIONS.contains(&e) => exodus::read(path, fields, options),
        "case" => ensight::read(path, fields, options),
        "cgns" => cgns::read(path, fields, options),
        "vtu" | "vtk" | "msh" => parse(path, &read_bytes(path)?, fields),
        "pvtu" => partitioned::read_pvtu(path, &read_bytes(path)?, fields),
        "pvtk" => partitioned::read_pvtk(path, &read_bytes(path)?, fields),
        "pvd" => partitioned::read_pvd(path, fields, step),
        "node" | "ele" => {
            let (node, ele) = tetgen_files::pair(path);
            tetgen_files::read(&node, &read_bytes(&node)?, &ele, &read_bytes(&ele)?, fields)
        }
        _ => Err(Error::format(path, None, format!("unknown file type '.{ext}': tetvr reads {FORMATS}"))),
    }
}

/// Read the bytes of a single-file mesh (`.vtu`, `.vtk`, `.msh`: the path's extension picks the reader
/// and names the file in errors) into the cell soup; what `read_step` does for those formats.
pub fn parse(path: &Path, data: &[u8], fields: &FieldSelection) -> Result<RawMesh> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    match ext.as_str() {
        "vtu" => vtu::read(path, data, fields),
        "vtk" => vtk_legacy::read(path, data, fields),
        "msh" => gmsh::read(path, data, fields),
        _ => Err(Error::format(path, None, format!("'.{ext}' is not a single-file mesh format: parse reads .vtu, .vtk and .msh"))),
    }
}

/// The formats read from bytes alone (`parse_files`), read in Rust: single files, and TetGen's pair
/// given together. The browser page reads these.
pub const BYTES_FORMATS: &str = ".vtu (VTK XML), .vtk (legacy VTK), .msh (Gmsh 4.1), .e .exo .ex2 .exii .g .gen (Exodus II, netCDF-3), .node with .ele (TetGen)";

/// Read one file's bytes into the cell soup, by `name`'s extension (`name` also labels errors), where
/// there is no file system to read more from (a browser): the single-file formats with a reader in
/// Rust. The others are refused, each with what it needs.
pub fn parse_bytes(name: &Path, data: Vec<u8>, fields: &FieldSelection) -> Result<RawMesh> {
    let ext = extension(name);
    match ext.as_str() {
        "vtu" | "vtk" | "msh" => parse(name, &data, fields),
        e if exodus::EXTENSIONS.contains(&e) => exodus::parse(name, data, fields),
        "cgns" => Err(Error::format(name, None, "CGNS is read through the CGNS library (C), which this build does not have: render it with the tetvr command line")),
        "node" | "ele" => Err(Error::format(name, None, "a TetGen mesh is a .node and an .ele file: give both together")),
        "pvtu" | "pvtk" | "pvd" | "case" | "foam" => Err(Error::format(
            name,
            None,
            format!("a '.{ext}' dataset spans several files, and only single files are read here ({BYTES_FORMATS}): render it with the tetvr command line, or save it as one .vtu (ParaView: File > Save Data)"),
        )),
        _ => Err(Error::format(name, None, format!("unknown file type '.{ext}': read here are {BYTES_FORMATS}"))),
    }
}

/// `parse_bytes` for the files given together (dropped on the page at once): one file, or a TetGen
/// `.node` and `.ele` pair (named by its `.ele`, as the command line names it). The name the mesh
/// goes by, and its cell soup.
pub fn parse_files(mut files: Vec<(PathBuf, Vec<u8>)>, fields: &FieldSelection) -> Result<(PathBuf, RawMesh)> {
    files.sort_by_key(|(name, _)| extension(name));
    match files.len() {
        1 => {
            let (name, data) = files.pop().expect("one file");
            let raw = parse_bytes(&name, data, fields)?;
            Ok((name, raw))
        }
        2 if extension(&files[0].0) == "ele" && extension(&files[1].0) == "node" => {
            let ((ele, ele_data), (node, node_data)) = (&files[0], &files[1]);
            Ok((ele.clone(), tetgen_files::read(node, node_data, ele, ele_data, fields)?))
        }
        _ => {
            let names: Vec<String> = files.iter().map(|(n, _)| n.display().to_string()).collect();
            Err(Error::Usage(format!("{}: give one file, or a TetGen .node and .ele pair", if names.is_empty() { "no files".into() } else { names.join(", ") })))
        }
    }
}

/// `parse_files`, then the checks and the build of `load`: the name the mesh goes by, and the mesh.
pub fn load_files(files: Vec<(PathBuf, Vec<u8>)>, fields: &FieldSelection) -> Result<(PathBuf, TetMesh)> {
    let (name, raw) = parse_files(files, fields)?;
    release_freed_memory();
    let mesh = build_checked(&name, raw, fields)?;
    Ok((name, mesh))
}

/// Check the requested fields and build the `TetMesh`: the second half of `load`, for any reader's
/// output.
pub fn build_checked(path: &Path, raw: RawMesh, fields: &FieldSelection) -> Result<TetMesh> {
    if let FieldSelection::Names(names) = fields {
        for n in names {
            if !raw.available_fields.iter().any(|(a, _)| a == n) {
                let have: Vec<String> = raw.available_fields.iter().map(|(a, s)| format!("'{a}' ({s})")).collect();
                return Err(Error::Usage(format!(
                    "{}: no field named '{n}'; the file has {}",
                    path.display(),
                    if have.is_empty() { "no fields".into() } else { have.join(", ") }
                )));
            }
        }
    }
    build(raw).map_err(|e| e.in_file(path))
}

/// Load a mesh: read, check that every requested field exists, validate and convert to a `TetMesh`.
pub fn load(path: &Path, fields: &FieldSelection) -> Result<TetMesh> {
    load_step(path, fields, TimeStep::First)
}

/// `load`, with the time step of a series and the format's options.
pub fn load_step(path: &Path, fields: &FieldSelection, options: impl Into<ReadOptions>) -> Result<TetMesh> {
    let raw = read_step(path, fields, options)?;
    release_freed_memory();
    build_checked(path, raw, fields)
}

/// Hands the reader's freed temporaries back to the system before the build allocates the mesh.
/// glibc keeps freed blocks under its (self-raising) mmap threshold in its heaps, where they count
/// in the process's memory: without this an OpenFOAM case's second load in one process (a time
/// step, a Python loop) peaked 5% higher than its first, and an Exodus netCDF-4 file's first load
/// (HDF5's freed buffers) 2% higher.
fn release_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim only returns free memory to the system; it touches no live allocation.
    unsafe {
        libc::malloc_trim(0);
    }
}

/// A file's time steps, in order: a `.pvd` collection's (with each step's files), an OpenFOAM case's
/// (with each step's directory) or an Exodus file's;
/// empty for a file with one dataset.
pub fn time_steps(path: &Path) -> Result<Vec<partitioned::Step>> {
    if openfoam::is_case(path) {
        return openfoam::steps(path);
    }
    match extension(path).as_str() {
        "pvd" => partitioned::collection_steps(path),
        "case" => ensight::steps(path),
        e if exodus::EXTENSIONS.contains(&e) => Ok(exodus::steps(path)?.into_iter().map(|time| partitioned::Step { time, files: Vec::new() }).collect()),
        _ => Ok(Vec::new()),
    }
}

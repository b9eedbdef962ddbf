//! Readers (by file extension) and the `.vtu` writer.

mod cursor;
pub mod gmsh;
pub mod inputs;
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
use std::path::Path;

pub use partitioned::TimeStep;
pub use vtu_write::{write_pvtu, write_vtu, VtuOptions};

/// The formats tetvr reads, for `--help` and error messages.
pub const FORMATS: &str = ".vtu (VTK XML), .pvtu and .pvtk (their pieces), .pvd (a time series), .vtk (legacy VTK), .msh (Gmsh 4.1), .node/.ele (TetGen)";

fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| Error::io(path, e))
}

/// Read a file into the cell soup, decoding only the fields `fields` asks for (a `.pvd` series: its first
/// step).
pub fn read_raw(path: &Path, fields: &FieldSelection) -> Result<RawMesh> {
    read_step(path, fields, TimeStep::First)
}

/// `read_raw`, with the time step of a `.pvd` series.
pub fn read_step(path: &Path, fields: &FieldSelection, step: TimeStep) -> Result<RawMesh> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    match ext.as_str() {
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

/// `load`, with the time step of a `.pvd` series.
pub fn load_step(path: &Path, fields: &FieldSelection, step: TimeStep) -> Result<TetMesh> {
    let raw = read_step(path, fields, step)?;
    build_checked(path, raw, fields)
}

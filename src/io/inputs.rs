//! Every kind of untrusted file tetvr reads, by name, from bytes: the entry points the fuzz targets
//! (`fuzz/`) and the corpus replay (`tests/fuzz_corpus.rs`) call, each the function the CLI calls on
//! that file's bytes, so what is fuzzed is what users run.
//!
//! The contract each holds, for any bytes: an `Ok` or an `Err` with a message naming the file (never a
//! panic, a hang or an abort), a peak heap of at most `HEAP_CONSTANT + HEAP_PER_BYTE * len` (zlib
//! compressed `.vtu` data may inflate by deflate's maximum ratio, `ZLIB_MAX_RATIO`, so a `.vtu` may also
//! hold that much more), and at most `TIME_CONSTANT + TIME_PER_BYTE * len` of time.

use crate::error::Result;
use crate::io::surface::parse_surface;
use crate::mesh::FieldSelection;
use crate::optics::TransferFunction;
use std::path::Path;
use std::time::Duration;

/// The kinds, as the fuzz targets and the corpus folders are named.
pub const INPUT_KINDS: [&str; 11] = ["vtu", "vtk", "msh", "tetgen", "pvtu", "stl", "obj", "ply", "off", "points_csv", "colormap_json"];

/// Heap any read may use regardless of its size.
pub const HEAP_CONSTANT: usize = 64 << 20;
/// Heap per input byte beyond that (values decoded to f64, cells, the mesh built from them).
pub const HEAP_PER_BYTE: usize = 256;
/// Deflate's largest expansion (RFC 1951: a 258-byte match per 2 bits, about 1032:1); a `.vtu` header
/// claiming more than this for a zlib block is refused before anything is allocated.
pub const ZLIB_MAX_RATIO: usize = 1032;
pub const TIME_CONSTANT: Duration = Duration::from_secs(1);
pub const TIME_PER_BYTE: Duration = Duration::from_micros(20);

/// The heap `kind` may use on `len` bytes.
pub fn heap_limit(kind: &str, len: usize) -> usize {
    let inflated = if kind == "vtu" { len.saturating_mul(ZLIB_MAX_RATIO) } else { 0 };
    HEAP_CONSTANT.saturating_add(HEAP_PER_BYTE.saturating_mul(len.saturating_add(inflated)))
}

/// Read `data` as a file of `kind` the way the CLI does (for meshes: read, validate and build the
/// `TetMesh` with every field, then its face adjacency, as `tetvr info` and every renderer do). The
/// `tetgen` kind is a `.node` and an `.ele` file joined by a NUL byte.
pub fn read_input(kind: &str, data: &[u8]) -> Result<()> {
    let all = FieldSelection::All;
    let name = |ext: &str| format!("input.{ext}");
    match kind {
        "vtu" | "vtk" | "msh" => {
            let path = name(kind);
            let raw = super::parse(Path::new(&path), data, &all)?;
            adjacency(Path::new(&path), super::build_checked(Path::new(&path), raw, &all)?)
        }
        "tetgen" => {
            let split = data.iter().position(|&b| b == 0).unwrap_or(data.len());
            let (node, ele) = (&data[..split], data.get(split + 1..).unwrap_or(&[]));
            let (node_path, ele_path) = (Path::new("input.node"), Path::new("input.ele"));
            let raw = super::tetgen_files::read(node_path, node, ele_path, ele, &all)?;
            adjacency(node_path, super::build_checked(node_path, raw, &all)?)
        }
        // The pieces it names are looked for beside it, in a folder that does not exist.
        "pvtu" => super::partitioned::read_pvtu(Path::new("no-such-folder/input.pvtu"), data, &all).map(drop),
        "stl" | "obj" | "ply" | "off" => parse_surface(Path::new(&name(kind)), data).map(drop),
        "points_csv" => super::points_csv::parse_points_csv(Path::new("input.csv"), data).map(drop),
        "colormap_json" => TransferFunction::from_paraview_json_bytes(Path::new("input.json"), data, (0.0, 1.0), 1.0, 1.0).map(drop),
        _ => Err(crate::Error::Usage(format!("no input kind '{kind}': the kinds are {}", INPUT_KINDS.join(", ")))),
    }
}

fn adjacency(path: &Path, mesh: crate::TetMesh) -> Result<()> {
    crate::FaceAdjacency::build(&mesh).map(drop).map_err(|e| e.in_file(path))
}

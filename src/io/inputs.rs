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
pub const INPUT_KINDS: [&str; 15] = ["vtu", "vtk", "msh", "tetgen", "pvtu", "exodus", "openfoam", "ensight", "cgns", "stl", "obj", "ply", "off", "points_csv", "colormap_json"];

/// What joins the files of a multi-file input (an OpenFOAM case, an EnSight case) into one fuzz input:
/// binary files hold NUL bytes, so a single one will not do.
pub const FILE_SEPARATOR: &[u8] = b"\0\x01\x02\x03\0";

/// The files `FILE_SEPARATOR` joins.
pub fn split_files(data: &[u8]) -> Vec<&[u8]> {
    let mut out = Vec::new();
    let mut rest = data;
    while let Some(k) = rest.windows(FILE_SEPARATOR.len()).position(|w| w == FILE_SEPARATOR) {
        out.push(&rest[..k]);
        rest = &rest[k + FILE_SEPARATOR.len()..];
    }
    out.push(rest);
    out
}

/// An EnSight case's files in memory: the geometry, then each variable file in the order asked for.
struct EnsightFiles<'a> {
    files: Vec<&'a [u8]>,
    next: std::cell::Cell<usize>,
}

impl super::ensight::Files for EnsightFiles<'_> {
    fn read(&self, name: &str) -> Result<(std::path::PathBuf, Vec<u8>)> {
        let k = self.next.get();
        self.next.set(k + 1);
        // An absolute name would replace the folder: errors name input/<name> whatever the name.
        Ok((Path::new("input").join(name.trim_start_matches(['/', '\\'])), self.files.get(k).copied().unwrap_or_default().to_vec()))
    }
}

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
/// `tetgen` kind is a `.node` and an `.ele` file joined by a NUL byte, the `openfoam` kind a case's
/// files joined by `FILE_SEPARATOR` (see `openfoam::parse`), the `ensight` kind a `.case` file, its
/// geometry and its variable files so joined.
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
        // netCDF-3 Exodus (netCDF-4 goes through libnetcdf, which only reads files on disk).
        "exodus" => {
            let path = Path::new("input.exo");
            let raw = super::exodus::parse(path, data.to_vec(), &all)?;
            adjacency(path, super::build_checked(path, raw, &all)?)
        }
        // An OpenFOAM case's files (see `openfoam::parse`).
        "openfoam" => {
            let path = Path::new("input");
            let raw = super::openfoam::parse(data)?;
            adjacency(path, super::build_checked(path, raw, &all)?)
        }
        "ensight" => {
            let path = Path::new("input.case");
            let files = split_files(data);
            let memory = EnsightFiles { files: files[1..].to_vec(), next: std::cell::Cell::new(0) };
            let raw = super::ensight::read_case(path, files[0], &memory, &all, super::TimeStep::First)?;
            adjacency(path, super::build_checked(path, raw, &all)?)
        }
        // The CGNS library reads only files: the bytes go to a temporary one (named input.cgns in errors).
        "cgns" => {
            static COUNT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
            let k = COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let dir = std::env::temp_dir().join(format!("tetvr-fuzz-cgns-{}-{k}", std::process::id()));
            std::fs::create_dir_all(&dir).map_err(|e| crate::Error::io(&dir, e))?;
            let path = dir.join("input.cgns");
            std::fs::write(&path, data).map_err(|e| crate::Error::io(&path, e))?;
            let raw = super::cgns::read(&path, &all, super::ReadOptions::default());
            let _ = std::fs::remove_dir_all(&dir);
            adjacency(&path, super::build_checked(&path, raw?, &all)?)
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

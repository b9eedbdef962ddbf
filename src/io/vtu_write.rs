//! Write a `TetMesh` (and any extra cell fields, e.g. quality) as `.vtu` with appended binary data,
//! zlib-compressed by default, so generated meshes and quality fields open in ParaView.

use crate::error::{Error, Result};
use crate::mesh::{Association, Field, TetMesh};
use base64::Engine;
use std::io::Write;
use std::path::Path;

#[derive(Debug, Clone, Copy)]
pub struct VtuOptions {
    pub compress: bool,
    /// Appended data as base64 text instead of raw bytes.
    pub base64: bool,
    /// Block headers as UInt64 instead of UInt32.
    pub header_u64: bool,
    /// Connectivity and offsets as Int64 instead of Int32.
    pub int64: bool,
}

impl Default for VtuOptions {
    fn default() -> Self {
        VtuOptions { compress: true, base64: false, header_u64: true, int64: true }
    }
}

const BLOCK: usize = 1 << 16;

struct Appended {
    opts: VtuOptions,
    bytes: Vec<u8>,
}

impl Appended {
    fn header(&self, values: &[usize]) -> Vec<u8> {
        let mut h = Vec::new();
        for &v in values {
            if self.opts.header_u64 {
                h.extend((v as u64).to_le_bytes());
            } else {
                h.extend((v as u32).to_le_bytes());
            }
        }
        h
    }

    /// Append one array's payload; returns its offset.
    fn push(&mut self, data: &[u8]) -> Result<usize> {
        let offset = self.bytes.len();
        let (header, body) = if self.opts.compress {
            let mut sizes = vec![];
            let mut body = Vec::new();
            for chunk in data.chunks(BLOCK) {
                let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
                z.write_all(chunk).and_then(|_| z.finish().map(|c| body.push(c))).map_err(|e| Error::Usage(format!("zlib: {e}")))?;
                sizes.push(body.last().unwrap().len());
            }
            let last = if data.len().is_multiple_of(BLOCK) && !data.is_empty() { BLOCK } else { data.len() % BLOCK };
            let mut h = vec![sizes.len(), BLOCK, last];
            h.extend(sizes);
            (self.header(&h), body.concat())
        } else {
            (self.header(&[data.len()]), data.to_vec())
        };
        if self.opts.base64 {
            let b64 = base64::engine::general_purpose::STANDARD;
            self.bytes.extend(b64.encode(header).bytes());
            self.bytes.extend(b64.encode(body).bytes());
        } else {
            self.bytes.extend(header);
            self.bytes.extend(body);
        }
        Ok(offset)
    }
}

fn le<T: Copy>(values: &[T], f: impl Fn(T) -> Vec<u8>) -> Vec<u8> {
    values.iter().flat_map(|&v| f(v)).collect()
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('"', "&quot;").replace('<', "&lt;").replace('>', "&gt;")
}

/// One named array of a piece: a field's values over the piece's points or cells.
struct PieceField<'a> {
    name: &'a str,
    association: Association,
    values: &'a [f32],
}

impl PieceField<'_> {
    fn of(f: &Field) -> PieceField<'_> {
        PieceField { name: &f.name, association: f.association, values: &f.values }
    }
}

/// Write `mesh` (and `extra` cell fields, e.g. quality) as one `.vtu`.
pub fn write_vtu(path: &Path, mesh: &TetMesh, extra: &[Field], opts: VtuOptions) -> Result<()> {
    let origin = mesh.origin();
    let world: Vec<f64> = mesh.positions().iter().flat_map(|p| (glam::Vec3::from_array(*p).as_dvec3() + origin).to_array()).collect();
    let fields: Vec<PieceField> = mesh.fields().iter().chain(extra).map(|f| PieceField::of(f)).collect();
    write_piece(path, &world, mesh.tets(), &fields, None, opts)
}

/// The name of the point array a partitioned file's pieces carry their global point ids in.
pub const GLOBAL_IDS: &str = "GlobalPointIds";

/// Write `mesh` split by `part_of` (each tet's part, 0..`parts`) as a `.pvtu`: one `.vtu` a part in
/// the folder named after it (as ParaView lays them out), each with its tets, the points they use,
/// every field, and the points' global ids (`GlobalPointIds`, named by the `.pvtu`), so a reader welds
/// the interfaces exactly. Returns the pieces' paths.
pub fn write_pvtu(path: &Path, mesh: &TetMesh, part_of: &[u32], parts: u32, opts: VtuOptions) -> Result<Vec<std::path::PathBuf>> {
    if part_of.len() != mesh.tet_count() || part_of.iter().any(|&p| p >= parts) {
        return Err(Error::Usage(format!("a partition of {} tets into {parts} parts, given {} part numbers", mesh.tet_count(), part_of.len())));
    }
    let mut by_part: Vec<Vec<u32>> = vec![Vec::new(); parts as usize];
    for (t, &p) in part_of.iter().enumerate() {
        by_part[p as usize].push(t as u32);
    }
    let mut sources = Vec::new();
    for (p, tets) in by_part.iter().enumerate() {
        let part = crate::mesh::partition::subset(mesh, tets);
        let world: Vec<f64> = part.points.iter().flatten().copied().collect();
        let fields: Vec<PieceField> = part.fields.iter().map(|f| PieceField::of(f)).collect();
        sources.push(place_piece(path, p, &world, &part.tets, &fields, Some(&part.ids), opts)?);
    }
    let names: Vec<(String, Association)> = mesh.fields().iter().map(|f| (f.name.clone(), f.association)).collect();
    write_pvtu_index(path, &names, &sources)?;
    Ok(sources.iter().map(|s| path.with_file_name(s)).collect())
}

/// Piece `p` of a `.pvtu` made elsewhere (`mesh`, with the global id of each of its points): written
/// to `out/out_<p>.vtu` beside `path`; returns that path relative to the `.pvtu`, for `write_pvtu_index`.
pub fn write_pvtu_piece(path: &Path, p: usize, mesh: &TetMesh, global_ids: &[u64], opts: VtuOptions) -> Result<std::path::PathBuf> {
    if global_ids.len() != mesh.point_count() {
        return Err(Error::Usage(format!("{} global ids for {} points", global_ids.len(), mesh.point_count())));
    }
    let origin = mesh.origin();
    let world: Vec<f64> = mesh.positions().iter().flat_map(|p| (glam::Vec3::from_array(*p).as_dvec3() + origin).to_array()).collect();
    let fields: Vec<PieceField> = mesh.fields().iter().map(|f| PieceField::of(f)).collect();
    place_piece(path, p, &world, mesh.tets(), &fields, Some(global_ids), opts)
}

/// Write piece `p` of `path` where `piece_path` puts it (making its folder); its relative path.
fn place_piece(path: &Path, p: usize, world: &[f64], tets: &[[u32; 4]], fields: &[PieceField], global_ids: Option<&[u64]>, opts: VtuOptions) -> Result<std::path::PathBuf> {
    let source = piece_path(path, p);
    let target = path.with_file_name(&source);
    if let Some(dir) = target.parent() {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    write_piece(&target, world, tets, fields, global_ids, opts)?;
    Ok(source)
}

/// Piece `p` of `path` (`out.pvtu`: `out/out_3.vtu`), relative to the `.pvtu`'s folder.
fn piece_path(path: &Path, p: usize) -> std::path::PathBuf {
    let stem = path.file_stem().map_or("piece".into(), |s| s.to_string_lossy().into_owned());
    Path::new(&stem).join(format!("{stem}_{p}.vtu"))
}

/// The `.pvtu` that names the pieces, their arrays (`fields`: name and association) and the global ids.
pub fn write_pvtu_index(path: &Path, fields: &[(String, Association)], sources: &[std::path::PathBuf]) -> Result<()> {
    let arrays = |association: Association| -> String {
        fields.iter().filter(|f| f.1 == association).map(|f| format!("<PDataArray type=\"Float32\" Name=\"{}\"/>", escape(&f.0))).collect()
    };
    let mut xml = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <PUnstructuredGrid GhostLevel=\"0\">\n");
    xml += &format!("    <PPointData GlobalIds=\"{GLOBAL_IDS}\">{}<PDataArray type=\"Int64\" Name=\"{GLOBAL_IDS}\"/></PPointData>\n", arrays(Association::Point));
    xml += &format!("    <PCellData>{}</PCellData>\n", arrays(Association::Cell));
    xml += "    <PPoints><PDataArray type=\"Float64\" NumberOfComponents=\"3\"/></PPoints>\n";
    for s in sources {
        xml += &format!("    <Piece Source=\"{}\"/>\n", escape(&s.to_string_lossy()));
    }
    xml += "  </PUnstructuredGrid>\n</VTKFile>\n";
    std::fs::write(path, xml).map_err(|e| Error::io(path, e))
}

/// One `.vtu`: world points (x, y, z flat), tets, fields, and optionally global point ids.
fn write_piece(path: &Path, world: &[f64], tets: &[[u32; 4]], fields: &[PieceField], global_ids: Option<&[u64]>, opts: VtuOptions) -> Result<()> {
    let mut app = Appended { opts, bytes: Vec::new() };
    let points = app.push(&le(world, |v: f64| v.to_le_bytes().to_vec()))?;
    let conn: Vec<u64> = tets.iter().flatten().map(|&v| v as u64).collect();
    let offs: Vec<u64> = (1..=tets.len() as u64).map(|i| 4 * i).collect();
    let int_bytes = |v: &[u64]| if opts.int64 { le(v, |x: u64| x.to_le_bytes().to_vec()) } else { le(v, |x: u64| (x as i32).to_le_bytes().to_vec()) };
    let connectivity = app.push(&int_bytes(&conn))?;
    let offsets = app.push(&int_bytes(&offs))?;
    let types = app.push(&vec![crate::mesh::cell_type::VTK_TETRA; tets.len()])?;
    let int_ty = if opts.int64 { "Int64" } else { "Int32" };
    let mut field_xml = [String::new(), String::new()];
    for f in fields {
        let offset = app.push(&le(f.values, |v: f32| v.to_le_bytes().to_vec()))?;
        let slot = if f.association == Association::Point { 0 } else { 1 };
        field_xml[slot] += &format!("        <DataArray type=\"Float32\" Name=\"{}\" format=\"appended\" offset=\"{offset}\"/>\n", escape(f.name));
    }
    if let Some(ids) = global_ids {
        let offset = app.push(&le(ids, |v: u64| v.to_le_bytes().to_vec()))?;
        field_xml[0] += &format!("        <DataArray type=\"Int64\" Name=\"{GLOBAL_IDS}\" format=\"appended\" offset=\"{offset}\"/>\n");
    }
    let mut xml = String::new();
    xml += "<?xml version=\"1.0\"?>\n";
    xml += &format!(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"{}\"{}>\n",
        if opts.header_u64 { "UInt64" } else { "UInt32" },
        if opts.compress { " compressor=\"vtkZLibDataCompressor\"" } else { "" }
    );
    xml += "  <UnstructuredGrid>\n";
    xml += &format!("    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n", world.len() / 3, tets.len());
    xml += &format!("      <PointData>\n{}      </PointData>\n", field_xml[0]);
    xml += &format!("      <CellData>\n{}      </CellData>\n", field_xml[1]);
    xml += &format!("      <Points>\n        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"appended\" offset=\"{points}\"/>\n      </Points>\n");
    xml += "      <Cells>\n";
    xml += &format!("        <DataArray type=\"{int_ty}\" Name=\"connectivity\" format=\"appended\" offset=\"{connectivity}\"/>\n");
    xml += &format!("        <DataArray type=\"{int_ty}\" Name=\"offsets\" format=\"appended\" offset=\"{offsets}\"/>\n");
    xml += &format!("        <DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"{types}\"/>\n");
    xml += "      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n";
    xml += &format!("  <AppendedData encoding=\"{}\">\n   _", if opts.base64 { "base64" } else { "raw" });
    let mut out = xml.into_bytes();
    out.extend(app.bytes);
    out.extend(b"\n  </AppendedData>\n</VTKFile>\n");
    std::fs::write(path, out).map_err(|e| Error::io(path, e))
}

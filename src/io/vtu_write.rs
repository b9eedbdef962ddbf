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

pub fn write_vtu(path: &Path, mesh: &TetMesh, extra: &[Field], opts: VtuOptions) -> Result<()> {
    let mut app = Appended { opts, bytes: Vec::new() };
    let origin = mesh.origin();
    let world: Vec<f64> = mesh
        .positions()
        .iter()
        .flat_map(|p| (glam::Vec3::from_array(*p).as_dvec3() + origin).to_array())
        .collect();
    let points = app.push(&le(&world, |v: f64| v.to_le_bytes().to_vec()))?;
    let conn: Vec<u64> = mesh.tets().iter().flatten().map(|&v| v as u64).collect();
    let offs: Vec<u64> = (1..=mesh.tet_count() as u64).map(|i| 4 * i).collect();
    let int_bytes = |v: &[u64]| if opts.int64 { le(v, |x: u64| x.to_le_bytes().to_vec()) } else { le(v, |x: u64| (x as i32).to_le_bytes().to_vec()) };
    let connectivity = app.push(&int_bytes(&conn))?;
    let offsets = app.push(&int_bytes(&offs))?;
    let types = app.push(&vec![crate::mesh::cell_type::VTK_TETRA; mesh.tet_count()])?;
    let int_ty = if opts.int64 { "Int64" } else { "Int32" };
    let mut field_xml = [String::new(), String::new()];
    for f in mesh.fields().iter().chain(extra) {
        let offset = app.push(&le(&f.values, |v: f32| v.to_le_bytes().to_vec()))?;
        let slot = if f.association == Association::Point { 0 } else { 1 };
        field_xml[slot] += &format!(
            "        <DataArray type=\"Float32\" Name=\"{}\" format=\"appended\" offset=\"{offset}\"/>\n",
            escape(&f.name)
        );
    }
    let mut xml = String::new();
    xml += "<?xml version=\"1.0\"?>\n";
    xml += &format!(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"{}\"{}>\n",
        if opts.header_u64 { "UInt64" } else { "UInt32" },
        if opts.compress { " compressor=\"vtkZLibDataCompressor\"" } else { "" }
    );
    xml += "  <UnstructuredGrid>\n";
    xml += &format!("    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n", mesh.point_count(), mesh.tet_count());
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

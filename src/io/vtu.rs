//! VTK XML unstructured grids (`.vtu`): `ascii`, inline `binary` (base64) and `appended` (raw or base64)
//! data, optionally zlib-compressed, with UInt32 or UInt64 block headers, either byte order, any integer
//! type for connectivity. Several `<Piece>`s are concatenated.
//!
//! The XML is parsed with quick-xml up to `<AppendedData>` only: what follows its `_` is raw bytes.
//! Arrays are first described, then decoded on demand, so unrequested fields are never decompressed.

use crate::error::{Error, Location, Result};
use crate::mesh::raw_mesh::{point_index, tuples_to_scalar, Association, FieldSelection, RawMesh, OUT_OF_RANGE};
use super::scalar::Scalar as Ty;
use base64::Engine;
use quick_xml::events::{BytesStart, Event};
use std::io::Read;
use std::path::Path;

/// VTK XML type names (and the old aliases ParaView still reads).
fn scalar_type(s: &str) -> Option<Ty> {
    Some(match s {
        "Int8" | "Char" => Ty::I8,
        "UInt8" | "UChar" => Ty::U8,
        "Int16" => Ty::I16,
        "UInt16" => Ty::U16,
        "Int32" | "Int" => Ty::I32,
        "UInt32" | "UInt" => Ty::U32,
        "Int64" | "IdType" => Ty::I64,
        "UInt64" => Ty::U64,
        "Float32" | "Float" => Ty::F32,
        "Float64" | "Double" => Ty::F64,
        _ => return None,
    })
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Section {
    Points,
    Cells,
    PointData,
    CellData,
    /// Grid-level `<FieldData>` (time values, global variables): metadata, not per point or cell.
    FieldData,
    Other,
}

/// Where an array's bytes are and how they are encoded.
#[derive(Clone)]
enum Payload<'a> {
    Ascii(&'a [u8]),
    /// Inline base64 text (header + data).
    Base64(&'a [u8]),
    /// Offset into the appended section.
    Appended(usize),
}

#[derive(Clone)]
struct ArrayDesc<'a> {
    name: String,
    ty: Ty,
    components: usize,
    payload: Payload<'a>,
    section: Section,
    at: usize,
}

struct Piece<'a> {
    points: usize,
    cells: usize,
    arrays: Vec<ArrayDesc<'a>>,
}

struct File<'a> {
    path: &'a Path,
    big_endian: bool,
    header: Ty,
    compressed: bool,
    /// Appended bytes after the `_`, and whether they are base64 text.
    appended: Option<(&'a [u8], bool)>,
    pieces: Vec<Piece<'a>>,
    /// The arrays of `<FieldData>` blocks, wherever they stand.
    field_data: Vec<ArrayDesc<'a>>,
}

fn attr(e: &BytesStart, key: &str) -> Option<String> {
    e.try_get_attribute(key).ok().flatten().map(|a| String::from_utf8_lossy(&a.value).into_owned())
}

pub fn read(path: &Path, data: &[u8], selection: &FieldSelection) -> Result<RawMesh> {
    let file = parse_structure(path, data)?;
    let mut raw = RawMesh::default();
    for piece in &file.pieces {
        append_piece(&file, piece, &mut raw, selection)?;
    }
    for a in &file.field_data {
        raw.metadata.push((a.name.clone(), file.values(a, None)?));
    }
    Ok(raw)
}

fn parse_structure<'a>(path: &'a Path, data: &'a [u8]) -> Result<File<'a>> {
    let err = |at: usize, m: String| Error::format(path, Some(Location::Byte(at)), m);
    // Only the XML before <AppendedData> is parsed as XML.
    let appended_at = find(data, b"<AppendedData");
    let xml = &data[..appended_at.unwrap_or(data.len())];
    let mut reader = quick_xml::Reader::from_reader(xml);
    let mut file = File { path, big_endian: false, header: Ty::U32, compressed: false, appended: None, pieces: Vec::new(), field_data: Vec::new() };
    let mut seen_root = false;
    let mut closed_root = false;
    let mut section = Section::Other;
    let mut current: Option<ArrayDesc> = None;
    // Elements nested inside the current DataArray (VTK writes <InformationKey> children after the data).
    let mut nested = 0usize;
    loop {
        let at = reader.buffer_position() as usize;
        let event = match reader.read_event() {
            Ok(e) => e,
            Err(e) => return Err(err(at, format!("malformed XML: {e}"))),
        };
        let empty = matches!(event, Event::Empty(_));
        match event {
            Event::Start(_) if current.is_some() => nested += 1,
            Event::Start(e) | Event::Empty(e) => {
                let tag = e.name();
                match tag.as_ref() {
                    b"VTKFile" => {
                        seen_root = true;
                        let ty = attr(&e, "type").unwrap_or_default();
                        if ty != "UnstructuredGrid" {
                            return Err(err(at, format!("VTKFile type '{ty}': tetvr reads UnstructuredGrid (.vtu)")));
                        }
                        file.big_endian = attr(&e, "byte_order").as_deref() == Some("BigEndian");
                        if let Some(h) = attr(&e, "header_type") {
                            file.header = match h.as_str() {
                                "UInt32" => Ty::U32,
                                "UInt64" => Ty::U64,
                                other => return Err(err(at, format!("header_type '{other}': expected UInt32 or UInt64"))),
                            };
                        }
                        match attr(&e, "compressor").as_deref() {
                            None | Some("") => {}
                            Some("vtkZLibDataCompressor") => file.compressed = true,
                            Some(other) => {
                                return Err(err(at, format!("compressor '{}' is not supported: save with zlib or no compression", super::cursor::clip(other))))
                            }
                        }
                    }
                    b"Piece" => {
                        let count = |k: &str| -> Result<usize> {
                            attr(&e, k).and_then(|v| v.trim().parse().ok()).ok_or_else(|| err(at, format!("<Piece> needs a numeric {k}")))
                        };
                        file.pieces.push(Piece { points: count("NumberOfPoints")?, cells: count("NumberOfCells")?, arrays: Vec::new() });
                    }
                    b"Points" => section = Section::Points,
                    b"Cells" => section = Section::Cells,
                    b"PointData" => section = Section::PointData,
                    b"CellData" => section = Section::CellData,
                    b"FieldData" => section = Section::FieldData,
                    b"DataArray" => {
                        let ty_name = attr(&e, "type").unwrap_or_default();
                        if section == Section::FieldData && scalar_type(&ty_name).is_none() {
                            // Field data may hold strings (names, units): metadata tetvr does not show.
                            continue;
                        }
                        let ty = scalar_type(&ty_name).ok_or_else(|| err(at, format!("DataArray type '{ty_name}' is not a numeric type")))?;
                        let components = attr(&e, "NumberOfComponents").and_then(|v| v.parse().ok()).unwrap_or(1);
                        let format = attr(&e, "format").unwrap_or_else(|| "ascii".into());
                        let payload = match format.as_str() {
                            "ascii" => Payload::Ascii(&[]),
                            "binary" => Payload::Base64(&[]),
                            "appended" => Payload::Appended(
                                attr(&e, "offset").and_then(|v| v.trim().parse().ok()).ok_or_else(|| err(at, "appended DataArray without a numeric offset".into()))?,
                            ),
                            other => return Err(err(at, format!("DataArray format '{other}': expected ascii, binary or appended"))),
                        };
                        let desc = ArrayDesc { name: attr(&e, "Name").unwrap_or_default(), ty, components, payload, section, at };
                        if empty {
                            push_array(&mut file, desc, path, at)?;
                        } else {
                            current = Some(desc);
                        }
                    }
                    _ => {}
                }
            }
            Event::Text(t) if nested == 0 && !t.iter().all(u8::is_ascii_whitespace) => {
                if let Some(desc) = current.as_mut() {
                    let text = &xml[at..at + t.len()];
                    desc.payload = match desc.payload {
                        Payload::Ascii(b"") => Payload::Ascii(text),
                        Payload::Base64(b"") => Payload::Base64(text),
                        ref p => p.clone(),
                    };
                }
            }
            Event::End(_) if nested > 0 => nested -= 1,
            Event::End(e) => match e.name().as_ref() {
                b"DataArray" => {
                    if let Some(desc) = current.take() {
                        push_array(&mut file, desc, path, at)?;
                    }
                }
                b"Points" | b"Cells" | b"PointData" | b"CellData" | b"FieldData" => section = Section::Other,
                b"VTKFile" => closed_root = true,
                _ => {}
            },
            Event::Eof => break,
            _ => {}
        }
    }
    if !seen_root {
        return Err(err(0, "not a VTK XML file: no <VTKFile> element".into()));
    }
    if appended_at.is_none() && !closed_root {
        return Err(err(xml.len(), "the file ends before </VTKFile>: it is truncated".into()));
    }
    if let Some(start) = appended_at {
        let rest = &data[start..];
        let close = find(rest, b">").ok_or_else(|| err(start, "unterminated <AppendedData> tag".into()))?;
        let tag = String::from_utf8_lossy(&rest[..close]);
        let base64 = !(tag.contains("\"raw\"") || tag.contains("'raw'"));
        let underscore = find(&rest[close..], b"_").ok_or_else(|| err(start, "<AppendedData> without the '_' that starts its data".into()))?;
        let body = &rest[close + underscore + 1..];
        let body = if base64 { &body[..find(body, b"<").unwrap_or(body.len())] } else { body };
        file.appended = Some((body, base64));
    }
    if file.pieces.is_empty() {
        return Err(err(0, "no <Piece> in the file".into()));
    }
    Ok(file)
}

fn push_array<'a>(file: &mut File<'a>, desc: ArrayDesc<'a>, path: &Path, at: usize) -> Result<()> {
    if desc.section == Section::FieldData {
        file.field_data.push(desc);
        return Ok(());
    }
    let piece = file
        .pieces
        .last_mut()
        .ok_or_else(|| Error::format(path, Some(Location::Byte(at)), "DataArray outside a <Piece>"))?;
    piece.arrays.push(desc);
    Ok(())
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

impl File<'_> {
    fn err(&self, a: &ArrayDesc, m: impl std::fmt::Display) -> Error {
        Error::format(self.path, Some(Location::Byte(a.at)), format!("DataArray '{}': {m}", a.name))
    }

    /// Decode an array to f64 values, checking it holds exactly `expected` values when given.
    fn values(&self, a: &ArrayDesc, expected: Option<usize>) -> Result<Vec<f64>> {
        self.values_as(a, expected, |v| v)
    }

    /// The connectivity, straight to u32 (`RawMesh`'s), without an f64 copy of the largest array.
    fn point_indices(&self, a: &ArrayDesc) -> Result<Vec<u32>> {
        self.values_as(a, None, |v| if v < 0.0 { OUT_OF_RANGE } else { point_index(v as u64) })
    }

    /// `values`, each value converted as it is decoded.
    fn values_as<T>(&self, a: &ArrayDesc, expected: Option<usize>, convert: impl Fn(f64) -> T) -> Result<Vec<T>> {
        // No capacity from `expected`: it is the file's word, and the data may hold far less.
        let mut out = Vec::new();
        self.each_value(a, |v| out.push(convert(v)))?;
        if let Some(n) = expected {
            if out.len() != n {
                return Err(self.err(a, format!("has {} values, expected {n}", out.len())));
            }
        }
        Ok(out)
    }

    /// Every value of an array, in order, to `sink`: a compressed array a zlib block at a time, so
    /// no array is ever held whole as its file type next to what it becomes.
    fn each_value(&self, a: &ArrayDesc, mut sink: impl FnMut(f64)) -> Result<()> {
        match a.payload {
            Payload::Ascii(text) => {
                let text = std::str::from_utf8(text).map_err(|_| self.err(a, "ascii data is not text"))?;
                for t in text.split_ascii_whitespace() {
                    sink(t.parse::<f64>().map_err(|_| self.err(a, format!("'{}' is not a number", super::cursor::clip(t))))?);
                }
                Ok(())
            }
            Payload::Base64(text) => self.decode_bytes(a, &decode_base64(text).map_err(|m| self.err(a, m))?, sink),
            Payload::Appended(offset) => {
                let (body, is_base64) = self.appended.ok_or_else(|| self.err(a, "format is appended but the file has no <AppendedData>"))?;
                let start = body.get(offset..).ok_or_else(|| self.err(a, format!("offset {offset} is past the appended data ({} bytes)", body.len())))?;
                if is_base64 {
                    let end = self.next_offset(offset).map(|n| n - offset).unwrap_or(start.len()).min(start.len());
                    self.decode_bytes(a, &decode_base64(&start[..end]).map_err(|m| self.err(a, m))?, sink)
                } else {
                    self.decode_bytes(a, start, sink)
                }
            }
        }
    }

    fn next_offset(&self, offset: usize) -> Option<usize> {
        self.pieces
            .iter()
            .flat_map(|p| &p.arrays)
            .chain(&self.field_data)
            .filter_map(|a| match a.payload {
                Payload::Appended(o) if o > offset => Some(o),
                _ => None,
            })
            .min()
    }

    fn header_value(&self, bytes: &[u8], index: usize, a: &ArrayDesc) -> Result<usize> {
        let s = self.header.size();
        let b = bytes.get(index * s..(index + 1) * s).ok_or_else(|| self.err(a, "data ends inside its header"))?;
        Ok(self.header.decode(b, self.big_endian) as usize)
    }

    /// Header + (possibly compressed) data to values, each to `sink`.
    fn decode_bytes(&self, a: &ArrayDesc, bytes: &[u8], mut sink: impl FnMut(f64)) -> Result<()> {
        let hs = self.header.size();
        let s = a.ty.size();
        if !self.compressed {
            let n = self.header_value(bytes, 0, a)?;
            let data = bytes.get(hs..hs.saturating_add(n)).ok_or_else(|| self.err(a, format!("header says {n} bytes but fewer follow")))?;
            if !data.len().is_multiple_of(s) {
                return Err(self.err(a, format!("{} bytes is not a whole number of {:?} values", data.len(), a.ty)));
            }
            data.chunks_exact(s).for_each(|b| sink(a.ty.decode(b, self.big_endian)));
            return Ok(());
        }
        let blocks = self.header_value(bytes, 0, a)?;
        let block_size = self.header_value(bytes, 1, a)?;
        let last_size = self.header_value(bytes, 2, a)?;
        if blocks > bytes.len() / hs {
            return Err(self.err(a, format!("its header claims {blocks} zlib blocks, more than its {} bytes can describe", bytes.len())));
        }
        let mut offset = hs * (3 + blocks);
        // Nothing is allocated on the header's word: deflate expands at most ZLIB_MAX_RATIO to 1.
        let claimed_compressed = (0..blocks).try_fold(0usize, |sum, b| self.header_value(bytes, 3 + b, a).map(|c| sum.saturating_add(c)))?;
        let compressed = claimed_compressed.min(bytes.len().saturating_sub(offset));
        let claimed = blocks.saturating_sub(1).saturating_mul(block_size).saturating_add(last_size);
        if claimed > compressed.saturating_mul(super::inputs::ZLIB_MAX_RATIO).saturating_add(1024) {
            return Err(self.err(a, format!("its header claims {claimed} bytes from {compressed} compressed bytes, more than zlib can inflate (1032 to 1)")));
        }
        // One block inflated at a time; a value cut by a block's end waits in `carry` for the next.
        let mut block = Vec::new();
        let mut carry = Vec::with_capacity(s);
        for b in 0..blocks {
            let csize = self.header_value(bytes, 3 + b, a)?;
            let chunk = bytes.get(offset..offset.saturating_add(csize)).ok_or_else(|| self.err(a, format!("compressed block {b} runs past the data")))?;
            let expect = if b + 1 == blocks && last_size != 0 { last_size } else { block_size };
            block.clear();
            // One byte more than the header says, to notice a block that inflates further.
            flate2::read::ZlibDecoder::new(chunk)
                .take(expect as u64 + 1)
                .read_to_end(&mut block)
                .map_err(|e| self.err(a, format!("zlib block {b}: {e}")))?;
            if block.len() != expect {
                return Err(self.err(a, format!("zlib block {b} inflates to {} bytes, its header says {expect}", block.len())));
            }
            let mut rest = &block[..];
            if !carry.is_empty() {
                let fill = (s - carry.len()).min(rest.len());
                carry.extend_from_slice(&rest[..fill]);
                rest = &rest[fill..];
                if carry.len() == s {
                    sink(a.ty.decode(&carry, self.big_endian));
                    carry.clear();
                }
            }
            let whole = rest.len() / s * s;
            rest[..whole].chunks_exact(s).for_each(|v| sink(a.ty.decode(v, self.big_endian)));
            carry.extend_from_slice(&rest[whole..]);
            offset += csize;
        }
        if !carry.is_empty() {
            return Err(self.err(a, format!("{claimed} bytes is not a whole number of {:?} values", a.ty)));
        }
        Ok(())
    }
}

/// Base64 that may be several padded runs back to back (VTK encodes the header and the data separately).
fn decode_base64(text: &[u8]) -> Result<Vec<u8>, String> {
    let clean: Vec<u8> = text.iter().copied().filter(|b| !b.is_ascii_whitespace()).collect();
    let mut out = Vec::with_capacity(clean.len() / 4 * 3);
    let mut start = 0;
    while start < clean.len() {
        let mut end = start;
        while end < clean.len() && clean[end] != b'=' {
            end += 1;
        }
        while end < clean.len() && clean[end] == b'=' {
            end += 1;
        }
        base64::engine::general_purpose::STANDARD
            .decode_vec(&clean[start..end], &mut out)
            .map_err(|e| format!("bad base64: {e}"))?;
        start = end;
    }
    Ok(out)
}

fn append_piece(file: &File, piece: &Piece, raw: &mut RawMesh, selection: &FieldSelection) -> Result<()> {
    let find_array = |section: Section, name: Option<&str>| {
        piece.arrays.iter().find(|a| a.section == section && name.is_none_or(|n| a.name == n))
    };
    let missing = |what: &str| Error::format(file.path, None, format!("a <Piece> has no {what} array"));
    let first_point = raw.points.len() as u32;
    let pts = find_array(Section::Points, None).ok_or_else(|| missing("Points"))?;
    if pts.components != 3 {
        return Err(file.err(pts, format!("points need 3 components, the file gives {}", pts.components)));
    }
    // Straight into the soup's points, three values at a time.
    let (mut xyz, mut k, mut count) = ([0.0; 3], 0, 0usize);
    file.each_value(pts, |v| {
        count += 1;
        xyz[k] = v;
        k += 1;
        if k == 3 {
            raw.points.push(xyz);
            k = 0;
        }
    })?;
    if count != 3 * piece.points {
        return Err(file.err(pts, format!("has {count} values, expected {}", 3 * piece.points)));
    }

    let conn_desc = find_array(Section::Cells, Some("connectivity")).ok_or_else(|| missing("connectivity"))?;
    let off_desc = find_array(Section::Cells, Some("offsets")).ok_or_else(|| missing("offsets"))?;
    let types_desc = find_array(Section::Cells, Some("types")).ok_or_else(|| missing("types"))?;
    let conn = file.point_indices(conn_desc)?;
    let offsets = file.values(off_desc, Some(piece.cells))?;
    let types = file.values(types_desc, Some(piece.cells))?;
    if raw.cell_offsets.is_empty() {
        raw.cell_offsets.push(0);
    }
    let base = raw.connectivity.len();
    let mut prev = 0usize;
    for (i, (&o, &t)) in offsets.iter().zip(&types).enumerate() {
        let o = o as usize;
        if o < prev || o > conn.len() {
            return Err(file.err(off_desc, format!("offset {o} of cell {i} is out of order or past the {} connectivity entries", conn.len())));
        }
        prev = o;
        raw.cell_types.push(u8::try_from(t as i64).map_err(|_| file.err(types_desc, format!("cell {i}: type {t} is not a VTK cell type")))?);
        raw.cell_offsets.push(crate::mesh::raw_mesh::offset(base + o));
    }
    if raw.connectivity.is_empty() && first_point == 0 {
        raw.connectivity = conn;
    } else {
        raw.connectivity.extend(conn.iter().map(|&v| v.checked_add(first_point).unwrap_or(OUT_OF_RANGE)));
    }

    for (section, assoc, n) in [(Section::PointData, Association::Point, piece.points), (Section::CellData, Association::Cell, piece.cells)] {
        for a in piece.arrays.iter().filter(|a| a.section == section) {
            let decode = || -> Result<(usize, Vec<f64>)> { Ok((a.components, file.values(a, Some(n * a.components))?)) };
            if file.pieces.len() == 1 || !raw.available_fields.iter().any(|(name, s)| name == &a.name && *s == assoc) {
                raw.offer_values(selection, &a.name, assoc, decode)?;
            } else if selection.wants(&a.name) {
                // Later pieces extend the field the first piece started.
                let (components, values) = decode()?;
                if let Some(e) = raw.exact.iter_mut().find(|e| e.0 == a.name && e.1 == assoc) {
                    e.2.extend(values);
                } else if let Some(f) = raw.fields.iter_mut().find(|f| f.name == a.name && f.association == assoc) {
                    f.values.extend(tuples_to_scalar(values.into_iter(), components));
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    /// A zlib array in blocks of `block` bytes (VTK's layout: UInt32 header of block count, block size,
    /// last block's size, then each block's compressed size), base64 as an inline `binary` array.
    fn zlib_base64(bytes: &[u8], block: usize) -> String {
        let chunks: Vec<&[u8]> = bytes.chunks(block).collect();
        let compressed: Vec<Vec<u8>> = chunks
            .iter()
            .map(|c| {
                let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
                z.write_all(c).unwrap();
                z.finish().unwrap()
            })
            .collect();
        let last = if bytes.len().is_multiple_of(block) { block } else { bytes.len() % block };
        let mut header: Vec<u32> = vec![chunks.len() as u32, block as u32, last as u32];
        header.extend(compressed.iter().map(|c| c.len() as u32));
        let mut out: Vec<u8> = header.iter().flat_map(|v| v.to_le_bytes()).collect();
        out.extend(compressed.concat());
        base64::engine::general_purpose::STANDARD.encode(out)
    }

    #[test]
    fn values_cut_by_a_zlib_blocks_end_decode_whole() {
        let points: Vec<f32> = vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let conn: Vec<i64> = vec![0, 1, 2, 3];
        let p: Vec<u8> = points.iter().flat_map(|v| v.to_le_bytes()).collect();
        let c: Vec<u8> = conn.iter().flat_map(|v| v.to_le_bytes()).collect();
        let xml = format!(
            r#"<VTKFile type="UnstructuredGrid" byte_order="LittleEndian" compressor="vtkZLibDataCompressor"><UnstructuredGrid><Piece NumberOfPoints="4" NumberOfCells="1">
<Points><DataArray type="Float32" NumberOfComponents="3" format="binary">{}</DataArray></Points>
<Cells><DataArray type="Int64" Name="connectivity" format="binary">{}</DataArray>
<DataArray type="Int64" Name="offsets" format="ascii">4</DataArray><DataArray type="UInt8" Name="types" format="ascii">10</DataArray></Cells>
</Piece></UnstructuredGrid></VTKFile>"#,
            zlib_base64(&p, 7),
            zlib_base64(&c, 5)
        );
        let raw = read(Path::new("t.vtu"), xml.as_bytes(), &FieldSelection::All).unwrap();
        assert_eq!(raw.points, vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        assert_eq!(raw.connectivity, vec![0, 1, 2, 3]);
        // The same bytes one short: the last value is cut, and the array is refused by name.
        let short = xml.replace(&zlib_base64(&c, 5), &zlib_base64(&c[..31], 5));
        let e = read(Path::new("t.vtu"), short.as_bytes(), &FieldSelection::All).unwrap_err().to_string();
        assert!(e.contains("connectivity") && e.contains("not a whole number of"), "{e}");
        // A piece claiming far more points than its data holds is refused, with nothing reserved for them.
        let claims = xml.replace("NumberOfPoints=\"4\"", "NumberOfPoints=\"999999999999999\"");
        let e = read(Path::new("t.vtu"), claims.as_bytes(), &FieldSelection::All).unwrap_err().to_string();
        assert!(e.contains("has 12 values, expected 2999999999999997"), "{e}");
    }
}

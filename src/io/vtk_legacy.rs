//! Legacy VTK (`.vtk`) unstructured grids, ASCII and BINARY (big-endian), file versions up to 5.1
//! (OFFSETS/CONNECTIVITY cells), with SCALARS, VECTORS, NORMALS, TENSORS and FIELD blocks.

use super::cursor::{clip, Cursor};
use super::scalar::Scalar;
use crate::error::Result;
use crate::mesh::raw_mesh::{offset, point_index, Association, FieldSelection, RawMesh};
use std::path::Path;

/// Dataset-level FIELD arrays up to this many values are kept as metadata (time values, globals).
const MAX_METADATA_VALUES: usize = 1 << 16;

/// An array name as VTK writes it: `%XX` (two hex digits) stands for the byte 0xXX, so names with spaces
/// survive the whitespace-separated format ("Nodal%20Stress" is "Nodal Stress"), as vtkDataReader reads it.
fn decode_name(token: &str) -> String {
    let bytes = token.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = bytes.get(i + 1..i + 3).and_then(|h| std::str::from_utf8(h).ok()).and_then(|h| u8::from_str_radix(h, 16).ok());
        match (bytes[i], hex) {
            (b'%', Some(b)) => {
                out.push(b);
                i += 3;
            }
            (c, _) => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Legacy VTK type names.
fn scalar_type(name: &str) -> Option<Scalar> {
    Some(match name.to_ascii_lowercase().as_str() {
        "bit" | "unsigned_char" => Scalar::U8,
        "char" => Scalar::I8,
        "unsigned_short" => Scalar::U16,
        "short" => Scalar::I16,
        "unsigned_int" => Scalar::U32,
        "int" | "vtkidtype" => Scalar::I32,
        "unsigned_long" | "vtktypeuint64" => Scalar::U64,
        "long" | "vtktypeint64" => Scalar::I64,
        "float" => Scalar::F32,
        "double" => Scalar::F64,
        _ => return None,
    })
}

struct Reader<'a> {
    c: Cursor<'a>,
    binary: bool,
}

impl<'a> Reader<'a> {
    fn scalar_type(&mut self) -> Result<Scalar> {
        let t = self.c.token("a data type")?;
        scalar_type(t).ok_or_else(|| self.c.error(format!("unknown data type '{}'", clip(t))))
    }

    /// `n` numbers of type `ty` as f64 (exact for every integer index a mesh can hold).
    fn numbers(&mut self, n: usize, ty: Scalar, what: &str) -> Result<Vec<f64>> {
        if self.binary {
            let bytes = self.c.bytes(n * ty.size(), true, what)?;
            Ok(bytes.chunks_exact(ty.size()).map(|b| ty.decode(b, true)).collect())
        } else {
            (0..n)
                .map(|_| {
                    let t = self.c.token(what)?;
                    t.parse::<f64>().map_err(|_| self.c.error(format!("{what}: expected a number, found '{}'", clip(t))))
                })
                .collect()
        }
    }

    fn skip_numbers(&mut self, n: usize, ty: Scalar, what: &str) -> Result<()> {
        if self.binary {
            self.c.bytes(n * ty.size(), true, what)?;
        } else {
            for _ in 0..n {
                self.c.token(what)?;
            }
        }
        Ok(())
    }

    fn indices(&mut self, n: usize, ty: Scalar, what: &str) -> Result<Vec<u64>> {
        self.indices_as(n, ty, what, |v| v)
    }

    /// Point indices for the connectivity: as `indices`, each stored as u32 (see `RawMesh`).
    fn point_indices(&mut self, n: usize, ty: Scalar, what: &str) -> Result<Vec<u32>> {
        self.indices_as(n, ty, what, point_index)
    }

    fn indices_as<T>(&mut self, n: usize, ty: Scalar, what: &str, convert: impl Fn(u64) -> T) -> Result<Vec<T>> {
        let values = self.numbers(n, ty, what)?;
        values
            .into_iter()
            .map(|v| if v >= 0.0 && v.fract() == 0.0 { Ok(convert(v as u64)) } else { Err(self.c.error(format!("{what}: invalid index {v}"))) })
            .collect()
    }

    fn count(&mut self, what: &str) -> Result<usize> {
        self.c.parse::<usize>(what)
    }
}

pub fn read(path: &Path, data: &[u8], selection: &FieldSelection) -> Result<RawMesh> {
    let mut c = Cursor::new(path, data);
    let header = c.line();
    if !header.starts_with("# vtk DataFile Version") {
        return Err(c.error("not a legacy VTK file: the first line must be '# vtk DataFile Version x.x'"));
    }
    let version: f64 = header.rsplit(' ').next().and_then(|v| v.parse().ok()).unwrap_or(3.0);
    c.line(); // title
    let mode = c.token("ASCII or BINARY")?.to_ascii_uppercase();
    let binary = match mode.as_str() {
        "ASCII" => false,
        "BINARY" => true,
        other => return Err(c.error(format!("expected ASCII or BINARY, found '{}'", clip(other)))),
    };
    c.expect("DATASET")?;
    let kind = c.token("a dataset type")?;
    if !kind.eq_ignore_ascii_case("UNSTRUCTURED_GRID") {
        return Err(c.error(format!("dataset type {kind} is not a tet mesh: tetvr reads UNSTRUCTURED_GRID")));
    }
    let mut r = Reader { c, binary };
    let mut raw = RawMesh::default();
    let mut cells: Option<(Vec<u32>, Vec<u32>)> = None;
    let mut association: Option<(Association, usize)> = None;
    while let Some(keyword) = r.c.try_token() {
        match keyword.to_ascii_uppercase().as_str() {
            "POINTS" => {
                let n = r.count("the point count")?;
                let ty = r.scalar_type()?;
                let xyz = r.numbers(3 * n, ty, "POINTS")?;
                raw.points = xyz.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
            }
            "CELLS" => cells = Some(read_cells(&mut r, version)?),
            "CELL_TYPES" => {
                let n = r.count("the cell count")?;
                let types = r.indices(n, if binary { Scalar::I32 } else { Scalar::F64 }, "CELL_TYPES")?;
                raw.cell_types = types
                    .iter()
                    .map(|&t| u8::try_from(t).map_err(|_| r.c.error(format!("cell type {t} is not a VTK cell type"))))
                    .collect::<Result<_>>()?;
            }
            "POINT_DATA" => association = Some((Association::Point, r.count("the point data count")?)),
            "CELL_DATA" => association = Some((Association::Cell, r.count("the cell data count")?)),
            "SCALARS" => {
                let (assoc, n) = data_block(&r, association, "SCALARS")?;
                let name = decode_name(r.c.token("an array name")?);
                let ty = r.scalar_type()?;
                // An optional component count, then an optional LOOKUP_TABLE line.
                let mut components = 1;
                let mut next = r.c.token("LOOKUP_TABLE or data")?;
                if let Ok(k) = next.parse::<usize>() {
                    components = k;
                    next = r.c.token("LOOKUP_TABLE or data")?;
                }
                if next.eq_ignore_ascii_case("LOOKUP_TABLE") {
                    r.c.token("a lookup table name")?;
                    read_field(&mut r, &mut raw, selection, &name, assoc, n, components, ty)?;
                } else if r.binary {
                    return Err(r.c.error(format!("SCALARS {name}: expected LOOKUP_TABLE, found '{}'", clip(next))));
                } else {
                    // No LOOKUP_TABLE line (allowed by VTK 5.1 writers): the token was the first value.
                    let mut values = vec![next.parse::<f64>().map_err(|_| r.c.error(format!("SCALARS {name}: expected a number, found '{}'", clip(next))))?];
                    values.extend(r.numbers(n * components - 1, ty, &name)?);
                    raw.offer_values(selection, &name, assoc, || Ok((components, values)))?;
                }
            }
            kw @ ("VECTORS" | "NORMALS" | "TENSORS") => {
                let (assoc, n) = data_block(&r, association, kw)?;
                let name = decode_name(r.c.token("an array name")?);
                let ty = r.scalar_type()?;
                let k = if kw == "TENSORS" { 9 } else { 3 };
                read_field(&mut r, &mut raw, selection, &name, assoc, n, k, ty)?;
            }
            "TEXTURE_COORDINATES" => {
                let (_, n) = data_block(&r, association, "TEXTURE_COORDINATES")?;
                r.c.token("an array name")?;
                let dim = r.count("the dimension")?;
                let ty = r.scalar_type()?;
                r.skip_numbers(n * dim, ty, "TEXTURE_COORDINATES")?;
            }
            "COLOR_SCALARS" => {
                let (_, n) = data_block(&r, association, "COLOR_SCALARS")?;
                r.c.token("an array name")?;
                let k = r.count("the component count")?;
                r.skip_numbers(n * k, if binary { Scalar::U8 } else { Scalar::F64 }, "COLOR_SCALARS")?;
            }
            "LOOKUP_TABLE" => {
                r.c.token("a lookup table name")?;
                let n = r.count("the table size")?;
                r.skip_numbers(4 * n, if binary { Scalar::U8 } else { Scalar::F64 }, "LOOKUP_TABLE")?;
            }
            "FIELD" => {
                r.c.token("a field data name")?;
                let arrays = r.count("the array count")?;
                for _ in 0..arrays {
                    let name = decode_name(r.c.token("an array name")?);
                    let components = r.count("the component count")?;
                    let tuples = r.count("the tuple count")?;
                    let ty = r.scalar_type()?;
                    match association {
                        Some((assoc, n)) if tuples == n => {
                            read_field(&mut r, &mut raw, selection, &name, assoc, n, components, ty)?
                        }
                        // Dataset-level FIELD data (before POINTS): time values and such, kept as metadata.
                        None if components * tuples <= MAX_METADATA_VALUES => {
                            let values = r.numbers(components * tuples, ty, &name)?;
                            raw.metadata.push((name, values));
                        }
                        _ => r.skip_numbers(components * tuples, ty, &name)?,
                    }
                }
            }
            "METADATA" => {
                // INFORMATION blocks up to a blank line: no mesh content.
                r.c.line();
                while !r.c.line().trim().is_empty() {}
            }
            other => return Err(r.c.error(format!("unexpected keyword '{}'", clip(other)))),
        }
    }
    let (offsets, connectivity) = cells.ok_or_else(|| r.c.error("no CELLS section"))?;
    if raw.cell_types.len() != offsets.len() - 1 {
        return Err(r.c.error(format!(
            "CELL_TYPES has {} entries but CELLS has {} cells",
            raw.cell_types.len(),
            offsets.len() - 1
        )));
    }
    raw.cell_offsets = offsets;
    raw.connectivity = connectivity;
    Ok(raw)
}

fn data_block(r: &Reader, association: Option<(Association, usize)>, kw: &str) -> Result<(Association, usize)> {
    association.ok_or_else(|| r.c.error(format!("{kw} before POINT_DATA or CELL_DATA")))
}

#[allow(clippy::too_many_arguments)]
fn read_field(
    r: &mut Reader,
    raw: &mut RawMesh,
    selection: &FieldSelection,
    name: &str,
    assoc: Association,
    n: usize,
    components: usize,
    ty: Scalar,
) -> Result<()> {
    if selection.wants(name) {
        let values = r.numbers(n * components, ty, name)?;
        raw.offer_values(selection, name, assoc, || Ok((components, values)))
    } else {
        r.skip_numbers(n * components, ty, name)?;
        raw.available_fields.push((name.to_string(), assoc));
        Ok(())
    }
}

fn read_cells(r: &mut Reader, version: f64) -> Result<(Vec<u32>, Vec<u32>)> {
    let a = r.count("the cell count")?;
    let b = r.count("the cell list size")?;
    if version >= 5.0 {
        // CELLS <offsets count> <connectivity size>, then OFFSETS and CONNECTIVITY arrays.
        r.c.expect("OFFSETS")?;
        let ty = r.scalar_type()?;
        let offsets = r.indices(a, ty, "OFFSETS")?;
        r.c.expect("CONNECTIVITY")?;
        let ty = r.scalar_type()?;
        let connectivity = r.point_indices(b, ty, "CONNECTIVITY")?;
        if offsets.first() != Some(&0) || offsets.windows(2).any(|w| w[0] > w[1]) || offsets.last().map(|&o| o as usize) != Some(b) {
            return Err(r.c.error("OFFSETS must start at 0, never decrease and end at the CONNECTIVITY size"));
        }
        return Ok((offsets.into_iter().map(|o| offset(o as usize)).collect(), connectivity));
    }
    // CELLS <cells> <size>: each cell is its node count followed by its nodes.
    let list = r.point_indices(b, if r.binary { Scalar::I32 } else { Scalar::F64 }, "CELLS")?;
    // Each cell holds at least its count: no more than `b` cells fit in the list just read.
    let mut offsets = Vec::with_capacity(a.min(b) + 1);
    let mut connectivity = Vec::with_capacity(b.saturating_sub(a));
    offsets.push(0);
    let mut i = 0;
    for cell in 0..a {
        let n = *list.get(i).ok_or_else(|| r.c.error(format!("CELLS: the list ends at cell {cell} of {a}")))? as usize;
        let nodes = list.get(i + 1..i + 1 + n).ok_or_else(|| r.c.error(format!("CELLS: cell {cell} runs past the list size {b}")))?;
        connectivity.extend_from_slice(nodes);
        offsets.push(offset(connectivity.len()));
        i += 1 + n;
    }
    if i != b {
        return Err(r.c.error(format!("CELLS: the list size is {b} but the cells use {i}")));
    }
    Ok((offsets, connectivity))
}

#[cfg(test)]
mod tests {
    use super::decode_name;

    #[test]
    fn percent_escapes_in_array_names_decode_as_vtk_writes_them() {
        assert_eq!(decode_name("Nodal%20Stress"), "Nodal Stress");
        assert_eq!(decode_name("a%25b%2fc"), "a%b/c");
        // Not an escape: kept as written.
        assert_eq!(decode_name("100%"), "100%");
        assert_eq!(decode_name("x%zz"), "x%zz");
        assert_eq!(decode_name("Pressure"), "Pressure");
    }
}

//! Gmsh `.msh` 4.1, ASCII and binary: nodes, elements, and `$NodeData` / `$ElementData` fields.
//! Other sections (entities, physical names, partitions) are skipped.

use super::cursor::{clip, Cursor};
use crate::error::Result;
use crate::mesh::raw_mesh::{tuples_to_scalar, Association, FieldSelection, RawMesh};
use std::collections::HashMap;
use std::path::Path;

/// Gmsh element type to (node count, VTK cell type). Higher-order volume types map to VTK types whose
/// corner nodes come first, which is all tetvr keeps.
fn element_type(t: i64) -> Option<(usize, u8)> {
    Some(match t {
        1 => (2, 3),
        2 => (3, 5),
        3 => (4, 9),
        4 => (4, 10),
        5 => (8, 12),
        6 => (6, 13),
        7 => (5, 14),
        8 => (3, 21),
        9 => (6, 22),
        10 => (9, 28),
        11 => (10, 24),
        12 => (27, 29),
        13 => (18, 32),
        14 => (14, 74),
        15 => (1, 1),
        16 => (8, 23),
        17 => (20, 25),
        18 => (15, 26),
        19 => (13, 27),
        20 => (9, 69),
        21 => (10, 69),
        22 => (12, 69),
        23 => (15, 69),
        24 => (15, 69),
        25 => (21, 69),
        26 => (4, 68),
        27 => (5, 68),
        28 => (6, 68),
        29 => (20, 71),
        30 => (35, 71),
        31 => (56, 71),
        92 => (64, 72),
        93 => (125, 72),
        _ => return None,
    })
}

struct Reader<'a> {
    c: Cursor<'a>,
    binary: bool,
    size_t: usize,
    swap: bool,
}

impl<'a> Reader<'a> {
    fn int(&mut self, what: &str) -> Result<i64> {
        if self.binary {
            let b = self.c.bytes(4, false, what)?;
            let v = if self.swap { i32::from_be_bytes(b.try_into().unwrap()) } else { i32::from_le_bytes(b.try_into().unwrap()) };
            Ok(v as i64)
        } else {
            self.c.parse(what)
        }
    }

    fn size(&mut self, what: &str) -> Result<u64> {
        if self.binary {
            let b = self.c.bytes(self.size_t, false, what)?;
            let mut a = [0u8; 8];
            if self.swap {
                a[8 - b.len()..].copy_from_slice(b);
                Ok(u64::from_be_bytes(a))
            } else {
                a[..b.len()].copy_from_slice(b);
                Ok(u64::from_le_bytes(a))
            }
        } else {
            self.c.parse(what)
        }
    }

    fn double(&mut self, what: &str) -> Result<f64> {
        if self.binary {
            let b: [u8; 8] = self.c.bytes(8, false, what)?.try_into().unwrap();
            Ok(if self.swap { f64::from_be_bytes(b) } else { f64::from_le_bytes(b) })
        } else {
            self.c.parse(what)
        }
    }

    /// Binary values start on the line after their section's header.
    fn start_binary(&mut self) {
        if self.binary {
            self.c.line();
        }
    }

    /// The newline between a section's last binary value and its `$End...` line.
    fn end_section(&mut self, name: &str) -> Result<()> {
        self.c.expect(&format!("$End{name}"))
    }
}

/// Map Gmsh tags (1-based, possibly sparse) to dense indices.
struct TagMap(HashMap<u64, u32>);

impl TagMap {
    fn get(&self, tag: u64, c: &Cursor, what: &str) -> Result<u32> {
        self.0.get(&tag).copied().ok_or_else(|| c.error(format!("{what} {tag} is not defined")))
    }
}

pub fn read(path: &Path, data: &[u8], selection: &FieldSelection) -> Result<RawMesh> {
    let mut c = Cursor::new(path, data);
    c.expect("$MeshFormat")?;
    let version = c.token("the format version")?;
    if !version.starts_with("4.") {
        return Err(c.error(format!("Gmsh format version {version}: tetvr reads version 4.1 (save as MSH 4.1)")));
    }
    let file_type: u32 = c.parse("the file type (0 ascii, 1 binary)")?;
    let size_t: usize = c.parse("the data size")?;
    if size_t != 4 && size_t != 8 {
        return Err(c.error(format!("data size {size_t}: expected 4 or 8")));
    }
    let binary = file_type == 1;
    let mut swap = false;
    if binary {
        let one = c.bytes(4, true, "the endianness marker")?;
        swap = match one {
            [1, 0, 0, 0] => false,
            [0, 0, 0, 1] => true,
            _ => return Err(c.error_at_byte("bad binary endianness marker (expected the integer 1)")),
        };
    }
    c.expect("$EndMeshFormat")?;
    let mut r = Reader { c, binary, size_t, swap };
    let mut raw = RawMesh::default();
    let mut nodes: Option<TagMap> = None;
    let mut elements: Option<TagMap> = None;
    while let Some(section) = r.c.try_token() {
        match section {
            "$Nodes" => nodes = Some(read_nodes(&mut r, &mut raw)?),
            "$Elements" => {
                let map = nodes.as_ref().ok_or_else(|| r.c.error("$Elements before $Nodes"))?;
                elements = Some(read_elements(&mut r, &mut raw, map)?);
            }
            "$NodeData" | "$ElementData" => {
                let (assoc, map) = if section == "$NodeData" {
                    (Association::Point, nodes.as_ref().ok_or_else(|| r.c.error("$NodeData before $Nodes"))?)
                } else {
                    (Association::Cell, elements.as_ref().ok_or_else(|| r.c.error("$ElementData before $Elements"))?)
                };
                let count = if assoc == Association::Point { raw.points.len() } else { raw.cell_count() };
                read_data(&mut r, &mut raw, selection, assoc, map, count, &section[1..])?;
            }
            s if s.starts_with('$') && !s.starts_with("$End") => {
                let end = format!("$End{}", &s[1..]);
                r.c.skip_past(end.as_bytes())?;
            }
            other => return Err(r.c.error(format!("expected a section such as $Nodes, found '{}'", clip(other)))),
        }
    }
    if nodes.is_none() {
        return Err(r.c.error("no $Nodes section"));
    }
    Ok(raw)
}

fn read_nodes(r: &mut Reader, raw: &mut RawMesh) -> Result<TagMap> {
    r.start_binary();
    let blocks = r.size("the entity block count")?;
    let total = r.size("the node count")? as usize;
    r.size("the minimum node tag")?;
    r.size("the maximum node tag")?;
    // A node takes at least 8 bytes ("1\n0 0 0\n"; 32 in binary).
    let total = r.c.plausible(total, 8, "the node count")?;
    raw.points.reserve(total);
    let mut map = HashMap::with_capacity(total);
    for _ in 0..blocks {
        r.int("the entity dimension")?;
        r.int("the entity tag")?;
        let parametric = r.int("the parametric flag")?;
        let n = r.size("the block's node count")? as usize;
        let first = raw.points.len();
        for k in 0..n {
            let tag = r.size("a node tag")?;
            if map.insert(tag, (first + k) as u32).is_some() {
                return Err(r.c.error(format!("node tag {tag} is defined twice")));
            }
        }
        for _ in 0..n {
            let p = [r.double("x")?, r.double("y")?, r.double("z")?];
            for _ in 0..if parametric != 0 { 3 } else { 0 } {
                r.double("a parametric coordinate")?;
            }
            raw.points.push(p);
        }
    }
    if raw.points.len() != total {
        return Err(r.c.error(format!("$Nodes declares {total} nodes but its blocks hold {}", raw.points.len())));
    }
    r.end_section("Nodes")?;
    Ok(TagMap(map))
}

fn read_elements(r: &mut Reader, raw: &mut RawMesh, nodes: &TagMap) -> Result<TagMap> {
    r.start_binary();
    let blocks = r.size("the entity block count")?;
    let total = r.size("the element count")? as usize;
    r.size("the minimum element tag")?;
    r.size("the maximum element tag")?;
    // An element takes at least 4 bytes (its tag and one node, in ASCII).
    let total = r.c.plausible(total, 4, "the element count")?;
    let mut map = HashMap::with_capacity(total);
    let mut conn = Vec::new();
    for _ in 0..blocks {
        r.int("the entity dimension")?;
        r.int("the entity tag")?;
        let ty = r.int("the element type")?;
        let n = r.size("the block's element count")? as usize;
        let (k, vtk) = element_type(ty).ok_or_else(|| r.c.error(format!("unknown Gmsh element type {ty}")))?;
        for _ in 0..n {
            let tag = r.size("an element tag")?;
            conn.clear();
            for _ in 0..k {
                let node = r.size("a node tag")?;
                conn.push(nodes.get(node, &r.c, "node")? as u64);
            }
            if map.insert(tag, raw.cell_count() as u32).is_some() {
                return Err(r.c.error(format!("element tag {tag} is defined twice")));
            }
            raw.push_cell(vtk, conn.iter().copied());
        }
    }
    if raw.cell_count() != total {
        return Err(r.c.error(format!("$Elements declares {total} elements but its blocks hold {}", raw.cell_count())));
    }
    r.end_section("Elements")?;
    Ok(TagMap(map))
}

/// `$NodeData` / `$ElementData`: string tags (the first is the view name), real tags, integer tags
/// (time step, component count, entity count, ...), then one (tag, values...) row per entity.
fn read_data(
    r: &mut Reader,
    raw: &mut RawMesh,
    selection: &FieldSelection,
    assoc: Association,
    map: &TagMap,
    count: usize,
    section: &str,
) -> Result<()> {
    // The tag header is ASCII even in binary files.
    // Each string tag takes a line (at least its newline): a count the file cannot hold would loop on
    // at its end.
    let n_strings: usize = r.c.parse("the string tag count")?;
    let n_strings = r.c.plausible(n_strings, 1, "the string tag count")?;
    let mut name = String::new();
    for i in 0..n_strings {
        let line = r.c.line();
        let line = if line.trim().is_empty() { r.c.line() } else { line };
        if i == 0 {
            name = line.trim().trim_matches('"').to_string();
        }
    }
    let n_reals: usize = r.c.parse("the real tag count")?;
    for _ in 0..n_reals {
        r.c.parse::<f64>("a real tag")?;
    }
    let n_ints: usize = r.c.parse("the integer tag count")?;
    let ints: Vec<i64> = (0..n_ints).map(|_| r.c.parse::<i64>("an integer tag")).collect::<Result<_>>()?;
    let components = *ints.get(1).ok_or_else(|| r.c.error(format!("{section} '{name}': no component count")))? as usize;
    let rows = *ints.get(2).ok_or_else(|| r.c.error(format!("{section} '{name}': no entity count")))? as usize;
    if !matches!(components, 1 | 3 | 9) {
        return Err(r.c.error(format!("{section} '{name}': {components} components; Gmsh data has 1, 3 or 9")));
    }
    let rows = r.c.plausible(rows, 2 * components, &format!("{section} '{name}': the entity count"))?;
    r.start_binary();
    let wanted = selection.wants(&name);
    let mut values = vec![f64::NAN; if wanted { count * components } else { 0 }];
    for _ in 0..rows {
        let tag = if r.binary { r.int("an entity tag")? as u64 } else { r.c.parse("an entity tag")? };
        let index = map.get(tag, &r.c, if assoc == Association::Point { "node" } else { "element" })? as usize;
        for k in 0..components {
            let v = r.double("a value")?;
            if wanted {
                values[index * components + k] = v;
            }
        }
    }
    r.end_section(section)?;
    if wanted && rows != count {
        return Err(r.c.error(format!("{section} '{name}' has {rows} values but the mesh has {count} {assoc}s")));
    }
    raw.offer_field(selection, &name, assoc, || Ok((components, tuples_to_scalar(values.into_iter(), components))))
}

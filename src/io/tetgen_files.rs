//! TetGen `.node` / `.ele` pairs. Node attributes become point fields `attribute_<k>`, tet attributes
//! (TetGen's region numbers) cell fields `region_<k>`. Numbering may start at 0 or 1, as TetGen allows.

use super::cursor::Cursor;
use crate::error::{Error, Result};
use crate::mesh::cell_type::{VTK_QUADRATIC_TETRA, VTK_TETRA};
use crate::mesh::raw_mesh::{Association, FieldSelection, RawMesh};
use std::path::{Path, PathBuf};

/// The `.node` and `.ele` files of a pair, given either one.
pub fn pair(path: &Path) -> (PathBuf, PathBuf) {
    (path.with_extension("node"), path.with_extension("ele"))
}

pub fn read(node_path: &Path, node: &[u8], ele_path: &Path, ele: &[u8], selection: &FieldSelection) -> Result<RawMesh> {
    let mut raw = RawMesh::default();
    let mut c = Cursor::new(node_path, node).with_comments(b'#');
    let n: usize = c.parse("the point count")?;
    let dim: usize = c.parse("the dimension")?;
    if dim != 3 {
        return Err(c.error(format!("dimension {dim}: tetvr reads 3D meshes")));
    }
    let n_attr: usize = c.parse("the attribute count")?;
    let markers: usize = c.parse("the boundary marker flag (0 or 1)")?;
    // A point line holds at least its number and three coordinates (8 bytes), and 2 per attribute.
    let n = c.plausible(n, 8 + 2 * n_attr.min(1 << 20), "the point count")?;
    let n_attr = c.plausible(n_attr, 2 * n.max(1), "the attribute count")?;
    let mut attrs = vec![Vec::with_capacity(n); n_attr];
    let mut base = 0u64;
    for i in 0..n {
        let id: u64 = c.parse("a point number")?;
        if i == 0 {
            if id > 1 {
                return Err(c.error(format!("the first point is numbered {id}: numbering must start at 0 or 1")));
            }
            base = id;
        } else if id != base + i as u64 {
            return Err(c.error(format!("point number {id} out of sequence (expected {})", base + i as u64)));
        }
        raw.points.push([c.parse("x")?, c.parse("y")?, c.parse("z")?]);
        for a in attrs.iter_mut() {
            a.push(c.parse::<f64>("a point attribute")? as f32);
        }
        if markers != 0 {
            c.parse::<i64>("a boundary marker")?;
        }
    }
    for (k, values) in attrs.into_iter().enumerate() {
        raw.offer_field(selection, &format!("attribute_{k}"), Association::Point, || Ok((1, values)))?;
    }

    let mut c = Cursor::new(ele_path, ele).with_comments(b'#');
    let n_tets: usize = c.parse("the tet count")?;
    let per: usize = c.parse("the nodes per tet (4 or 10)")?;
    let vtk = match per {
        4 => VTK_TETRA,
        10 => VTK_QUADRATIC_TETRA,
        _ => return Err(c.error(format!("{per} nodes per tet: expected 4 or 10"))),
    };
    let n_attr: usize = c.parse("the attribute count")?;
    // A tet line holds at least its number and its nodes (2 bytes each), and 2 per attribute.
    let n_tets = c.plausible(n_tets, 2 * (1 + per), "the tet count")?;
    let n_attr = c.plausible(n_attr, 2 * n_tets.max(1), "the attribute count")?;
    let mut regions = vec![Vec::with_capacity(n_tets); n_attr];
    let mut nodes = [0u64; 10];
    for i in 0..n_tets {
        c.parse::<u64>("a tet number")?;
        for slot in nodes.iter_mut().take(per) {
            let v: u64 = c.parse("a node number")?;
            *slot = v.checked_sub(base).ok_or_else(|| {
                Error::mesh(format!("tet {i}: node {v} is below the first node number {base}")).in_file(ele_path)
            })?;
        }
        raw.push_cell(vtk, nodes[..per].iter().copied());
        for r in regions.iter_mut() {
            r.push(c.parse::<f64>("a tet attribute")? as f32);
        }
    }
    for (k, values) in regions.into_iter().enumerate() {
        raw.offer_field(selection, &format!("region_{k}"), Association::Cell, || Ok((1, values)))?;
    }
    Ok(raw)
}

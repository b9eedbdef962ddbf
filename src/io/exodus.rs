//! Exodus II (`.e .exo .ex2 .exii .g .gen`): Sandia's finite-element format on netCDF, as MOOSE,
//! Sierra, Cubit, deal.II and libMesh write it.
//!
//! What is read, following ParaView's Exodus readers:
//! * element blocks of tets, hexes, wedges and pyramids (higher-order ones keep their corners); shells,
//!   beams, 2D and polyhedral (NFACED) blocks are skipped and counted;
//! * coordinates in either layout (`coord`, or `coordx coordy coordz`), connectivity 1-based;
//! * nodal variables in either layout (`vals_nod_var`, or `vals_nod_varN`), element variables per block
//!   following the truth table (`elem_var_tab`), global variables as metadata, all at one time step;
//! * X/Y/Z-suffixed variables (`VX VY VZ`, `DISPL_X DISPL_Y DISPL_Z`) combined into one vector;
//! * the first nodal vector whose name starts with "DIS" added to the coordinates (scaled by
//!   `ReadOptions::displacement_scale`; 0 leaves them as they are).

use super::components::{combine, Variable};
use super::netcdf::NcFile;
use super::{ReadOptions, TimeStep};
use crate::error::{Error, Result};
use crate::mesh::cell_type::{VTK_HEXAHEDRON, VTK_PYRAMID, VTK_QUADRATIC_TETRA, VTK_TETRA, VTK_WEDGE};
use crate::mesh::{Association, FieldSelection, RawMesh};
use std::path::Path;

/// The extensions Exodus files carry.
pub const EXTENSIONS: [&str; 6] = ["e", "exo", "ex2", "exii", "g", "gen"];

pub fn read(path: &Path, selection: &FieldSelection, options: ReadOptions) -> Result<RawMesh> {
    read_file(path, &NcFile::open(path)?, selection, options)
}

/// An Exodus file's bytes (netCDF-3), for the fuzz targets.
pub fn parse(path: &Path, data: Vec<u8>, selection: &FieldSelection) -> Result<RawMesh> {
    read_file(path, &NcFile::from_bytes(path, data)?, selection, ReadOptions::default())
}

/// The times of an Exodus file's steps, in the file's order (empty when it has none).
pub fn steps(path: &Path) -> Result<Vec<f64>> {
    times(path, &NcFile::open(path)?)
}

fn times(path: &Path, nc: &NcFile) -> Result<Vec<f64>> {
    let records = nc.header.records();
    if records == 0 || nc.header.var("time_whole").is_none() {
        return Ok((0..records).map(|r| r as f64).collect());
    }
    let t = nc.values("time_whole", &[])?;
    if let Some(i) = t.iter().position(|v| !v.is_finite()) {
        return Err(Error::format(path, None, format!("time step {i} has time {}", t[i])));
    }
    Ok(t)
}

fn error(path: &Path, message: impl Into<String>) -> Error {
    Error::format(path, None, message)
}

/// What an Exodus element type becomes: a VTK volume cell by its node count, or skipped.
fn cell_type(elem_type: &str, nodes: u64) -> std::result::Result<u8, &'static str> {
    let t = elem_type.trim().to_ascii_uppercase();
    let family = |p: &str| t.starts_with(p);
    let code = if family("TET") {
        match nodes {
            4 => VTK_TETRA,
            10 => VTK_QUADRATIC_TETRA,
            _ => 71, // Lagrange tet: corners first, the rest dropped
        }
    } else if family("HEX") {
        match nodes {
            8 => VTK_HEXAHEDRON,
            20 => 25,
            27 => 29,
            _ => 72,
        }
    } else if family("WEDGE") {
        match nodes {
            6 => VTK_WEDGE,
            15 => 26,
            18 => 32,
            _ => 73,
        }
    } else if family("PYRA") {
        match nodes {
            5 => VTK_PYRAMID,
            13 => 27,
            _ => 74,
        }
    } else if family("NFACED") {
        return Err("polyhedral (NFACED)");
    } else if family("SHELL") || family("QUAD") || family("TRI") || family("NSIDED") {
        return Err("surface");
    } else if family("BEAM") || family("BAR") || family("TRUSS") || family("EDGE") || family("ROD") {
        return Err("line");
    } else if family("SPHERE") || family("CIRCLE") || family("POINT") {
        return Err("point");
    } else {
        return Err("unknown");
    };
    Ok(code)
}

/// One element block.
struct Block {
    /// 1-based, as the `connectN` and `vals_elem_varKebN` names number it.
    number: usize,
    name: String,
    elements: u64,
    /// The VTK cell type, or why the block is skipped.
    cell: std::result::Result<u8, &'static str>,
    elem_type: String,
}

fn blocks(path: &Path, nc: &NcFile) -> Result<Vec<Block>> {
    let h = &nc.header;
    let count = h.dim("num_el_blk").unwrap_or(0);
    let names = if h.var("eb_names").is_some() { nc.strings("eb_names")? } else { Vec::new() };
    let status = if h.var("eb_status").is_some() { nc.values("eb_status", &[])? } else { Vec::new() };
    let ids = if h.var("eb_prop1").is_some() { nc.values("eb_prop1", &[])? } else { Vec::new() };
    let mut out = Vec::new();
    // A block with elements has its own dimension, so no more blocks than dimensions need looking at.
    for b in 1..=count.min(h.dims.len() as u64) as usize {
        let elements = h.dim(&format!("num_el_in_blk{b}")).unwrap_or(0);
        if elements == 0 || status.get(b - 1) == Some(&0.0) {
            continue;
        }
        let connect = format!("connect{b}");
        let var = h.var(&connect).ok_or_else(|| error(path, format!("element block {b} has {elements} elements but no variable '{connect}'")))?;
        let shape = h.shape(var);
        if shape.len() != 2 || shape[0] != elements || shape[1] == 0 {
            return Err(error(path, format!("'{connect}' has shape {shape:?}; block {b} needs ({elements}, nodes per element)")));
        }
        let elem_type = var.text_attr("elem_type").unwrap_or("").trim().to_string();
        let id = ids.get(b - 1).map_or(b as i64, |&v| v as i64);
        let name = names.get(b - 1).filter(|n| !n.is_empty()).cloned().unwrap_or_else(|| format!("block {id}"));
        out.push(Block { number: b, name, elements, cell: cell_type(&elem_type, shape[1]), elem_type });
    }
    Ok(out)
}

fn read_file(path: &Path, nc: &NcFile, selection: &FieldSelection, options: ReadOptions) -> Result<RawMesh> {
    let h = &nc.header;
    let dims = h.dim("num_dim").ok_or_else(|| error(path, "no 'num_dim' dimension: not an Exodus II file"))? as usize;
    if !(1..=3).contains(&dims) {
        return Err(error(path, format!("num_dim is {dims}; Exodus meshes have 1 to 3")));
    }
    let nodes = h.dim("num_nodes").unwrap_or(0);
    let times = times(path, nc)?;
    let step = pick_step(path, &times, options.step)?;
    let mut raw = RawMesh { points: coordinates(path, nc, dims, nodes)?, ..Default::default() };
    let blocks = blocks(path, nc)?;
    for b in &blocks {
        let connect = nc.values(&format!("connect{}", b.number), &[])?;
        let per = connect.len() / b.elements.max(1) as usize;
        match b.cell {
            Ok(code) => {
                for (e, cell) in connect.chunks(per.max(1)).enumerate() {
                    if let Some(&bad) = cell.iter().find(|&&v| !(v >= 1.0 && v.fract() == 0.0)) {
                        return Err(error(path, format!("{} element {}: node number {bad} (Exodus numbers nodes from 1)", b.name, e + 1)));
                    }
                    raw.push_cell(code, cell.iter().map(|&v| v as u64 - 1));
                }
            }
            Err(kind) => {
                // Kept as empty cells so the element variables' values stay aligned; `build` skips them.
                (0..b.elements).for_each(|_| raw.push_cell(0, [0u32; 0]));
                raw.warnings.push(format!("{} ({}, {} elements) skipped: {kind} elements are not volumes", b.name, if b.elem_type.is_empty() { "no elem_type" } else { &b.elem_type }, b.elements));
            }
        }
    }
    if let Some(r) = step {
        let at = At { path, nc, dims, step: r };
        nodal_variables(&at, &mut raw, selection, nodes, options.displacement_scale)?;
        element_variables(&at, &mut raw, selection, &blocks)?;
        global_variables(nc, &mut raw, r)?;
        raw.metadata.push(("TimeValue".into(), vec![times[r as usize]]));
    }
    Ok(raw)
}

/// The step `step` picks among `times`; None when the file has no steps (only the first is then
/// allowed).
fn pick_step(path: &Path, times: &[f64], step: TimeStep) -> Result<Option<u64>> {
    if times.is_empty() {
        return match step {
            TimeStep::First => Ok(None),
            _ => Err(Error::Usage(format!("{}: the file has no time steps, so --time and --step do not apply", path.display()))),
        };
    }
    step.pick(times).map(|i| Some(i as u64)).ok_or_else(|| step.past_the_end(path, times.len()))
}

fn coordinates(path: &Path, nc: &NcFile, dims: usize, nodes: u64) -> Result<Vec<[f64; 3]>> {
    let axis = |k: usize| -> Result<Vec<f64>> {
        if k >= dims {
            return Ok(vec![0.0; nodes as usize]);
        }
        let v = if nc.header.var("coord").is_some() {
            nc.values("coord", &[k as u64])?
        } else {
            let name = ["coordx", "coordy", "coordz"][k];
            nc.header.var(name).ok_or_else(|| error(path, format!("no coordinates: neither 'coord' nor '{name}'")))?;
            nc.values(name, &[])?
        };
        if v.len() as u64 != nodes {
            return Err(error(path, format!("coordinate {k} has {} values for {nodes} nodes", v.len())));
        }
        Ok(v)
    };
    let (x, y, z) = (axis(0)?, axis(1)?, axis(2)?);
    Ok((0..nodes as usize).map(|i| [x[i], y[i], z[i]]).collect())
}

fn names(nc: &NcFile, var: &str) -> Result<Vec<String>> {
    if nc.header.var(var).is_some() {
        nc.strings(var)
    } else {
        Ok(Vec::new())
    }
}

/// What the variable readers share: the file, its dimension count and node count, and the step.
struct At<'a> {
    path: &'a Path,
    nc: &'a NcFile,
    dims: usize,
    step: u64,
}

fn nodal_variables(at: &At, raw: &mut RawMesh, selection: &FieldSelection, nodes: u64, scale: f64) -> Result<()> {
    let At { path, nc, dims, step } = *at;
    let names = names(nc, "name_nod_var")?;
    let component = |k: usize| -> Result<Vec<f64>> {
        let v = if nc.header.var("vals_nod_var").is_some() { nc.values("vals_nod_var", &[step, k as u64])? } else { nc.values(&format!("vals_nod_var{}", k + 1), &[step])? };
        if v.len() as u64 != nodes {
            return Err(error(path, format!("nodal variable '{}' has {} values for {nodes} nodes", names[k], v.len())));
        }
        Ok(v)
    };
    let variables = combine(&names, dims);
    let displacement = variables.iter().find(|v| v.components.len() > 1 && v.name.to_ascii_uppercase().starts_with("DIS"));
    if let (Some(d), true) = (displacement, scale != 0.0) {
        for (axis, &k) in d.components.iter().enumerate() {
            for (p, u) in raw.points.iter_mut().zip(component(k)?) {
                p[axis] += scale * u;
            }
        }
        raw.warnings.push(format!("coordinates displaced by '{}' x {scale} at this step (--no-displacements to turn off)", d.name));
    }
    for v in &variables {
        raw.offer_values(selection, &v.name, Association::Point, || interleave(v.components.iter().map(|&k| component(k)).collect::<Result<_>>()?))?;
    }
    report_combined(raw, &variables, &names, "nodal");
    Ok(())
}

/// Components as separate arrays to tuples.
fn interleave(components: Vec<Vec<f64>>) -> Result<(usize, Vec<f64>)> {
    let n = components.len();
    let len = components.first().map_or(0, Vec::len);
    Ok((n, (0..len).flat_map(|i| components.iter().map(move |c| c[i])).collect()))
}

fn report_combined(raw: &mut RawMesh, variables: &[Variable], names: &[String], kind: &str) {
    for v in variables.iter().filter(|v| v.components.len() > 1) {
        let parts: Vec<&str> = v.components.iter().map(|&k| names[k].as_str()).collect();
        raw.warnings.push(format!("{kind} variables {} combined into the vector '{}'", parts.join(", "), v.name));
    }
}

fn element_variables(at: &At, raw: &mut RawMesh, selection: &FieldSelection, blocks: &[Block]) -> Result<()> {
    let At { path, nc, dims, step } = *at;
    let names = names(nc, "name_elem_var")?;
    let h = &nc.header;
    let table = if h.var("elem_var_tab").is_some() { nc.values("elem_var_tab", &[])? } else { Vec::new() };
    let defined = |k: usize, b: &Block| -> bool {
        let in_table = table.is_empty() || table.get((b.number - 1) * names.len() + k).is_some_and(|&t| t != 0.0);
        in_table && h.var(&format!("vals_elem_var{}eb{}", k + 1, b.number)).is_some()
    };
    let variables = combine(&names, dims);
    for v in &variables {
        let missing: Vec<&str> = blocks.iter().filter(|b| b.cell.is_ok() && !v.components.iter().all(|&k| defined(k, b))).map(|b| b.name.as_str()).collect();
        if !missing.is_empty() {
            raw.warnings.push(format!("element variable '{}' not read: the truth table leaves it off {}", v.name, missing.join(", ")));
            continue;
        }
        let cells = raw.cell_count();
        let component = |k: usize| -> Result<Vec<f64>> {
            let mut all = Vec::with_capacity(cells);
            for b in blocks {
                if b.cell.is_ok() {
                    let values = nc.values(&format!("vals_elem_var{}eb{}", k + 1, b.number), &[step])?;
                    if values.len() as u64 != b.elements {
                        return Err(error(path, format!("element variable '{}' has {} values on {} of {} elements", names[k], values.len(), b.name, b.elements)));
                    }
                    all.extend(values);
                } else {
                    all.resize(all.len() + b.elements as usize, 0.0);
                }
            }
            Ok(all)
        };
        raw.offer_values(selection, &v.name, Association::Cell, || interleave(v.components.iter().map(|&k| component(k)).collect::<Result<_>>()?))?;
    }
    report_combined(raw, &variables, &names, "element");
    Ok(())
}

fn global_variables(nc: &NcFile, raw: &mut RawMesh, step: u64) -> Result<()> {
    let names = names(nc, "name_glo_var")?;
    if names.is_empty() || nc.header.var("vals_glo_var").is_none() {
        return Ok(());
    }
    let values = nc.values("vals_glo_var", &[step])?;
    raw.metadata.extend(names.into_iter().zip(values).map(|(n, v)| (n, vec![v])));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn element_types_map_to_vtk_cells_by_node_count() {
        assert_eq!(cell_type("TETRA", 4), Ok(VTK_TETRA));
        assert_eq!(cell_type("tetra10", 10), Ok(VTK_QUADRATIC_TETRA));
        assert_eq!(cell_type("TETRA14", 14), Ok(71));
        assert_eq!(cell_type("HEX27", 27), Ok(29));
        assert_eq!(cell_type("WEDGE", 6), Ok(VTK_WEDGE));
        assert_eq!(cell_type("PYRAMID14", 14), Ok(74));
        assert_eq!(cell_type("SHELL4", 4), Err("surface"));
        assert_eq!(cell_type("BEAM2", 2), Err("line"));
        assert_eq!(cell_type("", 4), Err("unknown"));
    }
}

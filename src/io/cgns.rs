//! CGNS (`.cgns`, ADF or HDF5 inside) through Debian's CGNS library (`libcgns-dev`), linked when
//! `build.rs` finds it (one clear message naming the package when it did not).
//!
//! One base is read (`ReadOptions::base`, else the first). Its zones are merged, the points they share
//! (exact coordinates) welded: unstructured zones' TETRA_4, PYRA_5, PENTA_6, HEXA_8 sections, MIXED ones
//! and higher-order ones (corners kept), and NGON_n / NFACE_n polyhedra (split by `mesh::polyhedron`);
//! structured zones become hexahedra. Surface and line sections are skipped and counted. Every
//! `FlowSolution` (or only `ReadOptions::solution`) at Vertex or CellCenter gives point or cell fields,
//! rind layers stripped; X/Y/Z-suffixed fields combine into vectors (`VelocityX` ... -> `Velocity`).

use super::ReadOptions;
#[cfg(not(cgns_linked))]
use crate::error::Error;
use crate::error::Result;
use crate::mesh::{FieldSelection, RawMesh};
use std::path::Path;

/// The library asserts on some malformed files (an ADF header, fuzzing found): it runs in a child
/// process, so such a file is an error, not the end of tetvr.
#[cfg(cgns_linked)]
pub fn read(path: &Path, selection: &FieldSelection, options: ReadOptions) -> Result<RawMesh> {
    super::isolated::in_child(path, "CGNS", || linked::read(path, selection, &options))
}

#[cfg(not(cgns_linked))]
pub fn read(path: &Path, _selection: &FieldSelection, _options: ReadOptions) -> Result<RawMesh> {
    Err(Error::format(path, None, "this tetvr was built without the CGNS library: install libcgns-dev (Debian) and rebuild to read .cgns files"))
}

/// The VTK cell of a CGNS element type and its node count (corners first); Err for a surface, line or
/// point type (skipped), None for NGON_n, NFACE_n and MIXED, which are not one type.
#[cfg_attr(not(cgns_linked), allow(dead_code))]
fn cell_of(code: i32) -> Option<std::result::Result<(u8, usize), usize>> {
    use crate::mesh::cell_type::{VTK_HEXAHEDRON, VTK_PYRAMID, VTK_QUADRATIC_TETRA, VTK_TETRA, VTK_WEDGE};
    Some(match code {
        10 => Ok((VTK_TETRA, 4)),
        11 => Ok((VTK_QUADRATIC_TETRA, 10)),
        29 => Ok((71, 16)),
        30 => Ok((71, 20)),
        12 => Ok((VTK_PYRAMID, 5)),
        13 => Ok((74, 14)),
        21 => Ok((27, 13)),
        14 => Ok((VTK_WEDGE, 6)),
        15 => Ok((26, 15)),
        16 => Ok((32, 18)),
        17 => Ok((VTK_HEXAHEDRON, 8)),
        18 => Ok((25, 20)),
        19 => Ok((29, 27)),
        2 => Err(1),
        3 => Err(2),
        4 => Err(3),
        24 => Err(4),
        5 => Err(3),
        6 => Err(6),
        7 => Err(4),
        8 => Err(8),
        9 => Err(9),
        25 => Err(9),
        26 => Err(10),
        27 => Err(12),
        28 => Err(16),
        _ => return None,
    })
}

#[cfg(cgns_linked)]
mod linked {
    use super::cell_of;
    use crate::error::{Error, Result};
    use crate::io::components::combine;
    use crate::io::ReadOptions;
    use crate::mesh::polyhedron::POLYHEDRON;
    use crate::mesh::raw_mesh::PointWelder;
    use crate::mesh::{Association, FieldSelection, RawMesh};
    use std::collections::HashMap;
    use std::ffi::{c_char, c_int, CStr, CString};
    use std::path::Path;
    use std::sync::Mutex;

    #[cfg(cgns_size_64)]
    type CgSize = i64;
    #[cfg(not(cgns_size_64))]
    type CgSize = i32;

    const CG_MODE_READ: c_int = 0;
    const REAL_DOUBLE: c_int = 4;
    const STRUCTURED: c_int = 2;
    const VERTEX: c_int = 2;
    const CELL_CENTER: c_int = 3;
    const MIXED: c_int = 20;
    const NGON: c_int = 22;
    const NFACE: c_int = 23;

    #[link(name = "cgns")]
    extern "C" {
        fn cg_open(path: *const c_char, mode: c_int, file: *mut c_int) -> c_int;
        fn cg_close(file: c_int) -> c_int;
        fn cg_get_error() -> *const c_char;
        fn cg_nbases(file: c_int, n: *mut c_int) -> c_int;
        fn cg_base_read(file: c_int, b: c_int, name: *mut c_char, cell_dim: *mut c_int, phys_dim: *mut c_int) -> c_int;
        fn cg_nzones(file: c_int, b: c_int, n: *mut c_int) -> c_int;
        fn cg_zone_read(file: c_int, b: c_int, z: c_int, name: *mut c_char, size: *mut CgSize) -> c_int;
        fn cg_zone_type(file: c_int, b: c_int, z: c_int, ty: *mut c_int) -> c_int;
        fn cg_coord_read(file: c_int, b: c_int, z: c_int, name: *const c_char, ty: c_int, rmin: *const CgSize, rmax: *const CgSize, out: *mut f64) -> c_int;
        fn cg_nsections(file: c_int, b: c_int, z: c_int, n: *mut c_int) -> c_int;
        fn cg_section_read(file: c_int, b: c_int, z: c_int, s: c_int, name: *mut c_char, ty: *mut c_int, start: *mut CgSize, end: *mut CgSize, nbndry: *mut c_int, parent: *mut c_int) -> c_int;
        fn cg_ElementDataSize(file: c_int, b: c_int, z: c_int, s: c_int, size: *mut CgSize) -> c_int;
        fn cg_elements_read(file: c_int, b: c_int, z: c_int, s: c_int, elements: *mut CgSize, parent: *mut CgSize) -> c_int;
        fn cg_poly_elements_read(file: c_int, b: c_int, z: c_int, s: c_int, elements: *mut CgSize, offsets: *mut CgSize, parent: *mut CgSize) -> c_int;
        fn cg_npe(ty: c_int, npe: *mut c_int) -> c_int;
        fn cg_nsols(file: c_int, b: c_int, z: c_int, n: *mut c_int) -> c_int;
        fn cg_sol_info(file: c_int, b: c_int, z: c_int, s: c_int, name: *mut c_char, location: *mut c_int) -> c_int;
        fn cg_nfields(file: c_int, b: c_int, z: c_int, s: c_int, n: *mut c_int) -> c_int;
        fn cg_field_info(file: c_int, b: c_int, z: c_int, s: c_int, f: c_int, ty: *mut c_int, name: *mut c_char) -> c_int;
        fn cg_field_read(file: c_int, b: c_int, z: c_int, s: c_int, name: *const c_char, ty: c_int, rmin: *const CgSize, rmax: *const CgSize, out: *mut f64) -> c_int;
    }

    /// The library keeps global state: one call at a time.
    static LOCK: Mutex<()> = Mutex::new(());

    type Name = [c_char; 64];

    fn text(name: &Name) -> String {
        unsafe { CStr::from_ptr(name.as_ptr()) }.to_string_lossy().into_owned()
    }

    struct File<'a> {
        path: &'a Path,
        id: c_int,
        /// What the user should know of the choices made (bases, solutions), for the load report.
        notes: std::cell::RefCell<Vec<String>>,
    }

    impl Drop for File<'_> {
        fn drop(&mut self) {
            unsafe { cg_close(self.id) };
        }
    }

    impl File<'_> {
        fn check(&self, code: c_int, what: &str) -> Result<()> {
            if code == 0 {
                return Ok(());
            }
            let message = unsafe { CStr::from_ptr(cg_get_error()) }.to_string_lossy().into_owned();
            Err(Error::format(self.path, None, format!("the CGNS library failed {what}: {message}")))
        }
    }

    /// Sizes from the file are trusted no further than this: a count past it is refused before anything
    /// is allocated (the library itself holds the file's own limits).
    fn plausible(path: &Path, n: i64, what: &str) -> Result<usize> {
        const MAX: i64 = 1 << 34;
        if !(0..MAX).contains(&n) {
            return Err(Error::format(path, None, format!("{what} is {n}")));
        }
        Ok(n as usize)
    }

    pub fn read(path: &Path, selection: &FieldSelection, options: &ReadOptions) -> Result<RawMesh> {
        let _lock = LOCK.lock().unwrap_or_else(|e| e.into_inner());
        let c_path = CString::new(path.as_os_str().as_encoded_bytes()).map_err(|_| Error::format(path, None, "the path holds a NUL byte"))?;
        let mut id = 0;
        if unsafe { cg_open(c_path.as_ptr(), CG_MODE_READ, &mut id) } != 0 {
            let message = unsafe { CStr::from_ptr(cg_get_error()) }.to_string_lossy().into_owned();
            return Err(Error::format(path, None, format!("not a CGNS file the CGNS library can open: {message}")));
        }
        let f = File { path, id, notes: Default::default() };
        let base = pick_base(&f, options)?;
        let mut raw = RawMesh { warnings: f.notes.take(), ..Default::default() };
        let mut welder = PointWelder::default();
        let mut zones = Vec::new();
        let mut n = 0;
        f.check(unsafe { cg_nzones(f.id, base.0, &mut n) }, "counting zones")?;
        for z in 1..=n {
            zones.push(read_zone(&f, base.0, z, &mut raw, &mut welder)?);
        }
        if zones.is_empty() {
            return Err(Error::format(path, None, format!("base '{}' has no zones", base.1)));
        }
        solutions(&f, base.0, &zones, &mut raw, selection, options)?;
        if zones.len() > 1 {
            raw.warnings.push(format!("base '{}': {} zones merged ({} shared points welded)", base.1, zones.len(), raw.welded_points));
        }
        Ok(raw)
    }

    /// The base `options` names (or the first), with every base listed in a note when there are several.
    fn pick_base(f: &File, options: &ReadOptions) -> Result<(c_int, String)> {
        let mut n = 0;
        f.check(unsafe { cg_nbases(f.id, &mut n) }, "counting bases")?;
        let mut names = Vec::new();
        for b in 1..=n {
            let mut name: Name = [0; 64];
            let (mut cell_dim, mut phys_dim) = (0, 0);
            f.check(unsafe { cg_base_read(f.id, b, name.as_mut_ptr(), &mut cell_dim, &mut phys_dim) }, "reading a base")?;
            names.push(text(&name));
        }
        let k = match &options.base {
            Some(want) => names.iter().position(|n| n == want).ok_or_else(|| Error::Usage(format!("{}: no base named '{want}'; the file has {}", f.path.display(), names.join(", "))))?,
            None if names.is_empty() => return Err(Error::format(f.path, None, "no bases")),
            None => 0,
        };
        if names.len() > 1 {
            let others: Vec<&str> = names.iter().enumerate().filter(|&(i, _)| i != k).map(|(_, n)| n.as_str()).collect();
            f.notes.borrow_mut().push(format!("base '{}' read; the file also has {} (--base NAME reads another)", names[k], others.join(", ")));
        }
        Ok((k as c_int + 1, names[k].clone()))
    }

    /// A zone as read: its name, where its points start in the soup, and its cells' count.
    struct Zone {
        name: String,
        number: c_int,
        first_point: usize,
        points: usize,
        /// Each of its cells' index in the soup, in the order its cell-centred data runs.
        cells: Vec<usize>,
        /// Structured: the vertex counts per direction.
        structured: Option<[usize; 3]>,
    }

    fn read_zone(f: &File, b: c_int, z: c_int, raw: &mut RawMesh, welder: &mut PointWelder) -> Result<Zone> {
        let mut name: Name = [0; 64];
        let mut size = [0 as CgSize; 9];
        let mut ty = 0;
        f.check(unsafe { cg_zone_read(f.id, b, z, name.as_mut_ptr(), size.as_mut_ptr()) }, "reading a zone")?;
        f.check(unsafe { cg_zone_type(f.id, b, z, &mut ty) }, "reading a zone's type")?;
        let name = text(&name);
        let structured = ty == STRUCTURED;
        let points = if structured {
            (0..3).try_fold(1usize, |a, k| Ok::<_, Error>(a.saturating_mul(plausible(f.path, size[k] as i64, "a structured zone's size")?)))?
        } else {
            plausible(f.path, size[0] as i64, &format!("zone '{name}''s vertex count"))?
        };
        let coord = |axis: &str| -> Result<Vec<f64>> {
            let c = CString::new(axis).expect("no NUL");
            let mut out = vec![0f64; points];
            let (rmin, rmax): (Vec<CgSize>, Vec<CgSize>) = if structured { (vec![1; 3], size[..3].to_vec()) } else { (vec![1], vec![points as CgSize]) };
            let code = unsafe { cg_coord_read(f.id, b, z, c.as_ptr(), REAL_DOUBLE, rmin.as_ptr(), rmax.as_ptr(), out.as_mut_ptr()) };
            if code != 0 {
                return if axis == "CoordinateZ" { Ok(vec![0.0; points]) } else { Err(f.check(code, &format!("reading zone '{name}''s {axis}")).unwrap_err()) };
            }
            Ok(out)
        };
        let (x, y, zs) = (coord("CoordinateX")?, coord("CoordinateY")?, coord("CoordinateZ")?);
        let first_point = raw.points.len();
        let at = welder.push_part(raw, (0..points).map(|i| [x[i], y[i], zs[i]]));
        let mut zone = Zone { name, number: z, first_point, points, cells: Vec::new(), structured: None };
        if structured {
            let dims = [size[0] as usize, size[1] as usize, size[2] as usize];
            let idx = |i: usize, j: usize, k: usize| at[i + dims[0] * (j + dims[1] * k)];
            for k in 0..dims[2].saturating_sub(1) {
                for j in 0..dims[1].saturating_sub(1) {
                    for i in 0..dims[0].saturating_sub(1) {
                        zone.cells.push(raw.cell_count());
                        let c = [idx(i, j, k), idx(i + 1, j, k), idx(i + 1, j + 1, k), idx(i, j + 1, k), idx(i, j, k + 1), idx(i + 1, j, k + 1), idx(i + 1, j + 1, k + 1), idx(i, j + 1, k + 1)];
                        raw.push_cell(crate::mesh::cell_type::VTK_HEXAHEDRON, c);
                    }
                }
            }
            zone.structured = Some(dims);
        } else {
            sections(f, b, &mut zone, &at, raw)?;
        }
        Ok(zone)
    }

    /// One section's elements: (first element number, type, data, offsets for the polygonal types).
    struct Section {
        start: i64,
        ty: c_int,
        data: Vec<CgSize>,
        offsets: Vec<CgSize>,
    }

    fn sections(f: &File, b: c_int, zone: &mut Zone, at: &[u32], raw: &mut RawMesh) -> Result<()> {
        let z = zone.number;
        let mut n = 0;
        f.check(unsafe { cg_nsections(f.id, b, z, &mut n) }, "counting sections")?;
        let mut all = Vec::new();
        for s in 1..=n {
            let mut name: Name = [0; 64];
            let (mut ty, mut start, mut end, mut nbndry, mut parent) = (0, 0 as CgSize, 0 as CgSize, 0, 0);
            f.check(unsafe { cg_section_read(f.id, b, z, s, name.as_mut_ptr(), &mut ty, &mut start, &mut end, &mut nbndry, &mut parent) }, "reading a section")?;
            let count = plausible(f.path, end as i64 - start as i64 + 1, &format!("section '{}''s element count", text(&name)))?;
            let mut size = 0 as CgSize;
            f.check(unsafe { cg_ElementDataSize(f.id, b, z, s, &mut size) }, "sizing a section")?;
            let mut data = vec![0 as CgSize; plausible(f.path, size as i64, "a section's data size")?];
            let mut offsets = Vec::new();
            if matches!(ty, MIXED | NGON | NFACE) {
                offsets = vec![0 as CgSize; count + 1];
                f.check(unsafe { cg_poly_elements_read(f.id, b, z, s, data.as_mut_ptr(), offsets.as_mut_ptr(), std::ptr::null_mut()) }, "reading a section's elements")?;
            } else {
                f.check(unsafe { cg_elements_read(f.id, b, z, s, data.as_mut_ptr(), std::ptr::null_mut()) }, "reading a section's elements")?;
            }
            all.push(Section { start: start as i64, ty, data, offsets });
        }
        // Cells run in element-number order, as cell-centred data does.
        all.sort_by_key(|s| s.start);
        let zone_name = zone.name.clone();
        let node = |v: CgSize| -> Result<u32> { (v >= 1 && (v as usize) <= at.len()).then(|| at[v as usize - 1]).ok_or_else(|| Error::format(f.path, None, format!("zone '{zone_name}': node {v} is not one of its {} nodes", at.len()))) };
        let faces: HashMap<i64, Vec<CgSize>> = all
            .iter()
            .filter(|s| s.ty == NGON)
            .flat_map(|s| (0..s.offsets.len().saturating_sub(1)).map(move |e| (s.start + e as i64, s.data.get(s.offsets[e] as usize..s.offsets[e + 1] as usize).unwrap_or_default().to_vec())))
            .collect();
        let mut skipped = 0usize;
        for s in &all {
            match s.ty {
                NGON => {}
                NFACE => {
                    for e in 0..s.offsets.len().saturating_sub(1) {
                        let cell = s.data.get(s.offsets[e] as usize..s.offsets[e + 1] as usize).unwrap_or_default();
                        let mut stream = vec![cell.len() as u32];
                        for &face in cell {
                            let nodes = faces.get(&(face.abs() as i64)).ok_or_else(|| Error::format(f.path, None, format!("zone '{}': NFACE_n names face {face}, which no NGON_n section holds", zone.name)))?;
                            stream.push(nodes.len() as u32);
                            // A negative face number: the face points the other way for this cell.
                            let ordered: Vec<CgSize> = if face < 0 { nodes.iter().rev().copied().collect() } else { nodes.clone() };
                            for v in ordered {
                                stream.push(node(v)?);
                            }
                        }
                        zone.cells.push(raw.cell_count());
                        raw.push_cell(POLYHEDRON, stream);
                    }
                }
                MIXED => {
                    for e in 0..s.offsets.len().saturating_sub(1) {
                        let el = s.data.get(s.offsets[e] as usize..s.offsets[e + 1] as usize).unwrap_or_default();
                        let Some((&ty, nodes)) = el.split_first() else { continue };
                        skipped += push(f, zone, raw, ty as c_int, nodes, &node)? as usize;
                    }
                }
                ty => {
                    let mut npe = 0;
                    f.check(unsafe { cg_npe(ty, &mut npe) }, "sizing an element type")?;
                    let npe = npe.max(1) as usize;
                    for nodes in s.data.chunks_exact(npe) {
                        skipped += push(f, zone, raw, ty, nodes, &node)? as usize;
                    }
                }
            }
        }
        if skipped > 0 {
            raw.warnings.push(format!("zone '{}': {skipped} surface, line or point elements skipped", zone.name));
        }
        Ok(())
    }

    /// One element of a fixed type; true where it is skipped (not a volume).
    fn push(f: &File, zone: &mut Zone, raw: &mut RawMesh, ty: c_int, nodes: &[CgSize], node: &dyn Fn(CgSize) -> Result<u32>) -> Result<bool> {
        match cell_of(ty) {
            Some(Ok((code, n))) => {
                if nodes.len() < n {
                    return Err(Error::format(f.path, None, format!("zone '{}': an element of type {ty} has {} nodes, not {n}", zone.name, nodes.len())));
                }
                // At most 27 nodes (HEXA_27): no allocation per element.
                let mut c = [0u32; 27];
                for (slot, &v) in c.iter_mut().zip(&nodes[..n]) {
                    *slot = node(v)?;
                }
                zone.cells.push(raw.cell_count());
                raw.push_cell(code, c[..n].iter().copied());
                Ok(false)
            }
            Some(Err(_)) => Ok(true),
            None => Err(Error::format(f.path, None, format!("zone '{}': element type {ty} is not one tetvr reads", zone.name))),
        }
    }

    /// Every flow solution's fields (or only `options.solution`'s), as point or cell fields over all
    /// zones.
    fn solutions(f: &File, b: c_int, zones: &[Zone], raw: &mut RawMesh, selection: &FieldSelection, options: &ReadOptions) -> Result<()> {
        // Every (solution, location, field) some zone has.
        let mut found: Vec<(String, Association, String)> = Vec::new();
        let mut names_seen = Vec::new();
        for zone in zones {
            let mut n = 0;
            f.check(unsafe { cg_nsols(f.id, b, zone.number, &mut n) }, "counting solutions")?;
            for s in 1..=n {
                let mut name: Name = [0; 64];
                let mut location = 0;
                f.check(unsafe { cg_sol_info(f.id, b, zone.number, s, name.as_mut_ptr(), &mut location) }, "reading a solution")?;
                let sol = text(&name);
                if !names_seen.contains(&sol) {
                    names_seen.push(sol.clone());
                }
                if options.solution.as_ref().is_some_and(|want| want != &sol) {
                    continue;
                }
                let association = match location {
                    VERTEX => Association::Point,
                    CELL_CENTER => Association::Cell,
                    _ => continue,
                };
                let mut nf = 0;
                f.check(unsafe { cg_nfields(f.id, b, zone.number, s, &mut nf) }, "counting fields")?;
                for k in 1..=nf {
                    let mut fname: Name = [0; 64];
                    let mut ty = 0;
                    f.check(unsafe { cg_field_info(f.id, b, zone.number, s, k, &mut ty, fname.as_mut_ptr()) }, "reading a field")?;
                    let key = (sol.clone(), association, text(&fname));
                    if !found.contains(&key) {
                        found.push(key);
                    }
                }
            }
        }
        if let Some(want) = &options.solution {
            if !names_seen.contains(want) {
                return Err(Error::Usage(format!("{}: no flow solution named '{want}'; the base has {}", f.path.display(), if names_seen.is_empty() { "none".into() } else { names_seen.join(", ") })));
            }
        }
        if names_seen.len() > 1 && options.solution.is_none() {
            raw.warnings.push(format!("flow solutions read: {} (--solution NAME reads one)", names_seen.join(", ")));
        }
        // Fields of one name and location from several solutions: the first solution's wins.
        let mut taken: Vec<(Association, String)> = Vec::new();
        let mut by_location: Vec<(Association, Vec<(String, String)>)> = vec![(Association::Point, Vec::new()), (Association::Cell, Vec::new())];
        for (sol, association, name) in &found {
            if taken.contains(&(*association, name.clone())) {
                raw.warnings.push(format!("{association} field '{name}' of solution '{sol}' not read: an earlier solution has one of that name"));
                continue;
            }
            taken.push((*association, name.clone()));
            by_location.iter_mut().find(|(a, _)| a == association).expect("both").1.push((sol.clone(), name.clone()));
        }
        for (association, fields) in by_location {
            let names: Vec<String> = fields.iter().map(|(_, n)| n.clone()).collect();
            for v in combine(&names, 3) {
                let parts: Vec<(String, String)> = v.components.iter().map(|&k| fields[k].clone()).collect();
                let missing = zones.iter().find(|z| parts.iter().any(|(sol, name)| field_in(f, b, z, sol, name, association).ok().flatten().is_none()));
                if let Some(z) = missing {
                    raw.warnings.push(format!("{association} field '{}' not read: zone '{}' lacks it", v.name, z.name));
                    continue;
                }
                let n = if association == Association::Point { raw.points.len() } else { raw.cell_count() };
                raw.offer_values(selection, &v.name, association, || {
                    let mut components = Vec::new();
                    for (sol, name) in &parts {
                        let mut all = vec![0f64; n];
                        for z in zones {
                            let s = field_in(f, b, z, sol, name, association)?.expect("checked above");
                            let values = read_field(f, b, z, s, name, association)?;
                            match association {
                                Association::Point => all[z.first_point..z.first_point + z.points].copy_from_slice(&values),
                                Association::Cell => {
                                    if values.len() != z.cells.len() {
                                        return Err(Error::format(f.path, None, format!("zone '{}': cell field '{name}' has {} values for {} cells", z.name, values.len(), z.cells.len())));
                                    }
                                    for (&c, v) in z.cells.iter().zip(values) {
                                        all[c] = v;
                                    }
                                }
                            }
                        }
                        components.push(all);
                    }
                    let width = components.len();
                    Ok((width, (0..n).flat_map(|i| components.iter().map(move |c| c[i])).collect()))
                })?;
            }
        }
        Ok(())
    }

    /// The solution index holding field `name` of solution `sol` in zone `z`.
    fn field_in(f: &File, b: c_int, z: &Zone, sol: &str, name: &str, association: Association) -> Result<Option<c_int>> {
        let mut n = 0;
        f.check(unsafe { cg_nsols(f.id, b, z.number, &mut n) }, "counting solutions")?;
        for s in 1..=n {
            let mut sname: Name = [0; 64];
            let mut location = 0;
            f.check(unsafe { cg_sol_info(f.id, b, z.number, s, sname.as_mut_ptr(), &mut location) }, "reading a solution")?;
            let right_location = (location == VERTEX) == (association == Association::Point);
            if text(&sname) != sol || !right_location {
                continue;
            }
            let mut nf = 0;
            f.check(unsafe { cg_nfields(f.id, b, z.number, s, &mut nf) }, "counting fields")?;
            for k in 1..=nf {
                let mut fname: Name = [0; 64];
                let mut ty = 0;
                f.check(unsafe { cg_field_info(f.id, b, z.number, s, k, &mut ty, fname.as_mut_ptr()) }, "reading a field")?;
                if text(&fname) == name {
                    return Ok(Some(s));
                }
            }
        }
        Ok(None)
    }

    /// One field's core values (rind stripped): the library's range is in the core's indices, so the
    /// rind layers lie outside 1..n and are not read.
    fn read_field(f: &File, b: c_int, z: &Zone, s: c_int, name: &str, association: Association) -> Result<Vec<f64>> {
        let c = CString::new(name).map_err(|_| Error::format(f.path, None, "a field name holds a NUL byte"))?;
        let (rmin, rmax, n): (Vec<CgSize>, Vec<CgSize>, usize) = match (z.structured, association) {
            (Some(d), Association::Point) => (vec![1; 3], d.iter().map(|&v| v as CgSize).collect(), z.points),
            (Some(d), Association::Cell) => (vec![1; 3], d.iter().map(|&v| (v.max(1) - 1) as CgSize).collect(), z.cells.len()),
            (None, Association::Point) => (vec![1], vec![z.points as CgSize], z.points),
            (None, Association::Cell) => (vec![1], vec![z.cells.len() as CgSize], z.cells.len()),
        };
        let mut out = vec![0f64; n];
        f.check(unsafe { cg_field_read(f.id, b, z.number, s, c.as_ptr(), REAL_DOUBLE, rmin.as_ptr(), rmax.as_ptr(), out.as_mut_ptr()) }, &format!("reading field '{name}' of zone '{}'", z.name))?;
        Ok(out)
    }
}

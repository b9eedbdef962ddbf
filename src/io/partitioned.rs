//! Datasets in several files, as parallel solvers and ParaView write them: `.pvtu` (the pieces of one
//! mesh, one `.vtu` each), `.pvtk` (the same for legacy `.vtk` pieces) and `.pvd` (a collection of
//! datasets over time steps and parts).
//!
//! Pieces are merged into one cell soup. Points on the interfaces between pieces appear in each piece
//! that touches them; they are welded, by the global point ids where the file names an array of them
//! (`GlobalIds` on `<PPointData>`), else by exact coordinates, so the face adjacency has no internal
//! boundary and the merged mesh renders as the same mesh in one piece would. Ghost cells (nonzero
//! `vtkGhostType`) are dropped: they are copies of a neighbour's cells.

use super::{read_bytes, read_raw};
use crate::error::{Error, Result};
use crate::mesh::{Association, FieldSelection, RawMesh};
use quick_xml::events::Event;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Which dataset of a `.pvd` time series to read.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum TimeStep {
    /// The first step, as ParaView opens a series.
    #[default]
    First,
    /// The step whose time is nearest this one (the earlier on a tie).
    Time(f64),
    /// The n-th step (0-based), in time order.
    Index(usize),
}

impl TimeStep {
    /// The error for a step past the `count` a file has.
    pub fn past_the_end(self, path: &Path, count: usize) -> Error {
        let what = match self {
            TimeStep::Index(n) => format!("--step {n}"),
            _ => "a time step".into(),
        };
        Error::Usage(format!("{}: {what}, but the file has {count} steps (0 to {})", path.display(), count.saturating_sub(1)))
    }

    /// The index this picks among `times` (in the file's order); None past the end or with no times.
    pub fn pick(self, times: &[f64]) -> Option<usize> {
        match self {
            TimeStep::First => (!times.is_empty()).then_some(0),
            TimeStep::Index(n) => (n < times.len()).then_some(n),
            TimeStep::Time(t) => (0..times.len()).min_by(|&a, &b| (times[a] - t).abs().total_cmp(&(times[b] - t).abs())),
        }
    }
}

/// One time step of a series: its time and, for a collection, the files of its parts.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Step {
    pub time: f64,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub files: Vec<PathBuf>,
}

const GHOST: &str = "vtkGhostType";

/// Global point ids are read as f64: whole numbers below this are exact.
const MAX_ID: f64 = 9_007_199_254_740_992.0;

fn attr(e: &quick_xml::events::BytesStart, key: &str) -> Option<String> {
    e.try_get_attribute(key).ok().flatten().map(|a| String::from_utf8_lossy(&a.value).into_owned())
}

/// Every element `tag` of an XML file with the attributes `keys` (None where absent), and the
/// `VTKFile` type.
fn elements(path: &Path, data: &[u8], tag: &[u8], keys: &[&str]) -> Result<(String, Vec<Vec<Option<String>>>)> {
    let mut reader = quick_xml::Reader::from_reader(data);
    let (mut ty, mut out) = (String::new(), Vec::new());
    loop {
        let at = reader.buffer_position() as usize;
        match reader.read_event() {
            Ok(Event::Start(e)) | Ok(Event::Empty(e)) => {
                if e.name().as_ref() == b"VTKFile" {
                    ty = attr(&e, "type").unwrap_or_default();
                } else if e.name().as_ref() == b"File" {
                    // A .pvtk's root: <File version="pvtk-1.0" dataType="vtkUnstructuredGrid" ...>.
                    ty = attr(&e, "dataType").unwrap_or_default();
                } else if e.name().as_ref() == tag {
                    out.push(keys.iter().map(|k| attr(&e, k)).collect());
                }
            }
            Ok(Event::Eof) => break,
            Ok(_) => {}
            Err(e) => return Err(Error::format(path, Some(crate::error::Location::Byte(at)), format!("malformed XML: {e}"))),
        }
    }
    Ok((ty, out))
}

/// A `.pvtu`: its pieces, read and merged.
pub fn read_pvtu(path: &Path, data: &[u8], selection: &FieldSelection) -> Result<RawMesh> {
    PieceIndex::pvtu(path, data)?.read(0..usize::MAX, selection)
}

/// A `.pvtk` (vtkPDataSetWriter's index of legacy pieces): its pieces, read and merged.
pub fn read_pvtk(path: &Path, data: &[u8], selection: &FieldSelection) -> Result<RawMesh> {
    PieceIndex::pvtk(path, data)?.read(0..usize::MAX, selection)
}

/// The pieces of a partitioned dataset (a `.pvtu`, a `.pvtk`, a `.pvd` step), listed without
/// reading them: what a distributed run deals out to its ranks, each reading only its own.
#[derive(Debug, Clone, PartialEq)]
pub struct PieceIndex {
    pub path: PathBuf,
    pub files: Vec<PathBuf>,
    /// The point array of global ids the index names (`<PPointData GlobalIds=...>`).
    pub global_ids: Option<String>,
    /// The extensions a piece may have.
    allowed: &'static [&'static str],
    /// A `.pvd` step's time.
    time: Option<f64>,
}

impl PieceIndex {
    /// The pieces of `path` where it is a partitioned dataset (`.pvtu`, `.pvtk`, `.pvd`: the step
    /// `step` picks); None for a single-file mesh.
    pub fn of(path: &Path, step: TimeStep) -> Result<Option<PieceIndex>> {
        match path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase().as_str() {
            "pvtu" => Ok(Some(PieceIndex::pvtu(path, &read_bytes(path)?)?)),
            "pvtk" => Ok(Some(PieceIndex::pvtk(path, &read_bytes(path)?)?)),
            "pvd" => PieceIndex::pvd(path, step).map(Some),
            _ => Ok(None),
        }
    }

    fn pvtu(path: &Path, data: &[u8]) -> Result<PieceIndex> {
        let (ty, pieces) = elements(path, data, b"Piece", &["Source"])?;
        if ty != "PUnstructuredGrid" {
            return Err(Error::format(path, None, format!("VTKFile type '{ty}': a .pvtu holds a PUnstructuredGrid")));
        }
        let (_, point_data) = elements(path, data, b"PPointData", &["GlobalIds"])?;
        let global_ids = point_data.into_iter().find_map(|a| a[0].clone());
        Ok(PieceIndex { path: path.into(), files: piece_files(path, pieces, "Source")?, global_ids, allowed: &["vtu"], time: None })
    }

    fn pvtk(path: &Path, data: &[u8]) -> Result<PieceIndex> {
        let (ty, pieces) = elements(path, data, b"Piece", &["fileName"])?;
        if ty != "vtkUnstructuredGrid" {
            return Err(Error::format(path, None, format!("dataType '{ty}': tetvr reads a .pvtk of vtkUnstructuredGrid pieces")));
        }
        Ok(PieceIndex { path: path.into(), files: piece_files(path, pieces, "fileName")?, global_ids: None, allowed: &["vtk"], time: None })
    }

    fn pvd(path: &Path, step: TimeStep) -> Result<PieceIndex> {
        let steps = collection_steps(path)?;
        let times: Vec<f64> = steps.iter().map(|s| s.time).collect();
        let chosen = &steps[step.pick(&times).ok_or_else(|| step.past_the_end(path, times.len()))?];
        Ok(PieceIndex { path: path.into(), files: chosen.files.clone(), global_ids: None, allowed: &["vtu", "pvtu"], time: Some(chosen.time) })
    }

    /// Each piece's weight for dealing them out: its cell count where its header gives one (a
    /// `.vtu`'s `<Piece NumberOfCells>`), else its size in bytes; and whether all are cell counts.
    pub fn weights(&self) -> Result<(Vec<u64>, bool)> {
        let mut all_cells = true;
        let weights = self
            .files
            .iter()
            .map(|f| match header_cells(f)? {
                Some(cells) => Ok(cells),
                None => {
                    all_cells = false;
                    Ok(std::fs::metadata(f).map_err(|e| Error::Io { path: f.clone(), error: e })?.len())
                }
            })
            .collect::<Result<Vec<u64>>>()?;
        Ok((weights, all_cells))
    }

    /// The pieces `which` (clipped to those there are) read and merged, with the global point ids
    /// (where the index names them) kept exactly in `exact`, one per point of the merged soup.
    pub fn read(&self, which: std::ops::Range<usize>, selection: &FieldSelection) -> Result<RawMesh> {
        let files = &self.files[which.start.min(self.files.len())..which.end.min(self.files.len())];
        if files.is_empty() {
            return Err(Error::Usage(format!("{}: no pieces in {which:?} of its {}", self.path.display(), self.files.len())));
        }
        let mut raw = merge_files(&self.path, files, self.allowed, selection, self.global_ids.as_deref())?;
        if let Some(time) = self.time {
            raw.metadata.push(("TimeValue".into(), vec![time]));
        }
        Ok(raw)
    }
}

/// The cell count a `.vtu` piece's header gives (`<Piece NumberOfCells="...">` in its first 64 KiB).
fn header_cells(path: &Path) -> Result<Option<u64>> {
    if !path.extension().is_some_and(|e| e.eq_ignore_ascii_case("vtu")) {
        return Ok(None);
    }
    use std::io::Read;
    let mut head = Vec::new();
    std::fs::File::open(path).and_then(|f| f.take(64 << 10).read_to_end(&mut head)).map_err(|e| Error::Io { path: path.into(), error: e })?;
    const KEY: &[u8] = b"NumberOfCells=\"";
    let Some(at) = head.windows(KEY.len()).position(|w| w == KEY) else { return Ok(None) };
    let digits: Vec<u8> = head[at + KEY.len()..].iter().copied().take_while(u8::is_ascii_digit).collect();
    Ok(std::str::from_utf8(&digits).ok().and_then(|d| d.parse().ok()))
}

/// The files `<Piece>` elements name in their attribute `key` (read by `elements`), beside `path`.
fn piece_files(path: &Path, pieces: Vec<Vec<Option<String>>>, key: &str) -> Result<Vec<PathBuf>> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let files: Vec<PathBuf> = pieces
        .into_iter()
        .map(|a| {
            let name = a[0].clone().ok_or_else(|| Error::format(path, None, format!("a <Piece> without a {key}")))?;
            if name.chars().any(char::is_control) {
                return Err(Error::format(path, None, format!("a <Piece {key}={:?}> holds a control character: not a file name", super::cursor::clip(&name))));
            }
            Ok(dir.join(name))
        })
        .collect::<Result<_>>()?;
    if files.is_empty() {
        return Err(Error::format(path, None, format!("no <Piece {key}=...> in the file")));
    }
    Ok(files)
}

/// The time steps of a `.pvd` collection, in time order, each with the files of its parts.
pub fn collection_steps(path: &Path) -> Result<Vec<Step>> {
    let data = read_bytes(path)?;
    let (ty, sets) = elements(path, &data, b"DataSet", &["timestep", "file"])?;
    if ty != "Collection" {
        return Err(Error::format(path, None, format!("VTKFile type '{ty}': a .pvd holds a Collection")));
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut steps: Vec<Step> = Vec::new();
    for set in sets {
        let file = set[1].clone().ok_or_else(|| Error::format(path, None, "a <DataSet> without a file"))?;
        let time = match &set[0] {
            None => 0.0,
            Some(t) => t.trim().parse::<f64>().ok().filter(|t| t.is_finite()).ok_or_else(|| Error::format(path, None, format!("<DataSet file=\"{file}\">: timestep '{t}' is not a number")))?,
        };
        match steps.iter_mut().find(|s| s.time == time) {
            Some(s) => s.files.push(dir.join(file)),
            None => steps.push(Step { time, files: vec![dir.join(file)] }),
        }
    }
    if steps.is_empty() {
        return Err(Error::format(path, None, "no <DataSet> in the collection"));
    }
    steps.sort_by(|a, b| a.time.total_cmp(&b.time));
    Ok(steps)
}

/// A `.pvd`: the step `step` picks, its parts read and merged.
pub fn read_pvd(path: &Path, selection: &FieldSelection, step: TimeStep) -> Result<RawMesh> {
    PieceIndex::pvd(path, step)?.read(0..usize::MAX, selection)
}

/// Read each file (with the ghost marks and global ids the merge needs) and merge them. Only the
/// extensions `allowed` may be pieces (so a collection cannot name itself).
fn merge_files(path: &Path, files: &[PathBuf], allowed: &[&str], selection: &FieldSelection, global_ids: Option<&str>) -> Result<RawMesh> {
    // The ghost marks as a field, the global ids kept exactly (f32 holds integers only below 2^24).
    let fields = match selection {
        FieldSelection::None => FieldSelection::Names(vec![GHOST.into()]),
        FieldSelection::Names(n) => FieldSelection::Names(n.iter().cloned().chain([GHOST.to_string()]).collect()),
        other => other.clone(),
    };
    let piece_selection = FieldSelection::WithExact { fields: Box::new(fields), exact: global_ids.into_iter().map(String::from).collect() };
    let mut pieces = Vec::with_capacity(files.len());
    for f in files {
        let ext = f.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        if !allowed.contains(&ext.as_str()) {
            return Err(Error::format(path, None, format!("piece {}: a piece here is {}", f.display(), allowed.join(" or "))));
        }
        pieces.push(read_raw(f, &piece_selection).map_err(|e| e.in_file(f))?);
    }
    // The ghost marks and global ids are the merge's, unless asked for by name.
    let asked = |name: &str| matches!(selection, FieldSelection::Names(n) if n.iter().any(|m| m == name));
    let keep = |name: &str| (name != GHOST && Some(name) != global_ids) || asked(name);
    merge(path, pieces, global_ids, &keep)
}

/// Concatenate pieces into one soup: points, cells, fields; ghost cells dropped, interface points
/// welded (connectivity points at the first copy; the unused copies are dropped by `build`).
fn merge(path: &Path, pieces: Vec<RawMesh>, global_ids: Option<&str>, keep: &dyn Fn(&str) -> bool) -> Result<RawMesh> {
    let mut out = RawMesh { available_fields: pieces[0].available_fields.clone(), metadata: pieces[0].metadata.clone(), ..Default::default() };
    out.available_fields.retain(|(n, _)| keep(n));
    let names: Vec<(String, Association, usize)> = pieces[0].fields.iter().filter(|f| keep(&f.name)).map(|f| (f.name.clone(), f.association, f.components)).collect();
    let mut values: Vec<Vec<f32>> = vec![Vec::new(); names.len()];
    let mut first_of: HashMap<[u64; 3], u64> = HashMap::new();
    let mut first_of_id: HashMap<u64, u64> = HashMap::new();
    let mut welded = 0usize;
    let mut merged_ids: Vec<f64> = Vec::new();
    for (k, piece) in pieces.into_iter().enumerate() {
        let field = |name: &str| piece.fields.iter().find(|f| f.name == name);
        let ghost = field(GHOST).filter(|f| f.association == Association::Cell);
        let ids = global_ids.and_then(|name| piece.exact.iter().find(|e| e.0 == name && e.1 == Association::Point)).map(|e| e.2.as_slice());
        if let Some(bad) = ids.and_then(|ids| ids.iter().find(|v| !(v.fract() == 0.0 && (0.0..MAX_ID).contains(*v)))) {
            return Err(Error::format(path, None, format!("piece {k}: global point id {bad} is not a whole number from 0 to 2^53: the '{}' array must hold point ids", global_ids.unwrap_or_default())));
        }
        // Where each of this piece's points lands in the merged list.
        let base = out.points.len() as u64;
        let mut at = Vec::with_capacity(piece.points.len());
        for (i, p) in piece.points.iter().enumerate() {
            let new = base + i as u64;
            let first = match ids {
                Some(ids) => *first_of_id.entry(ids[i] as u64).or_insert(new),
                None => *first_of.entry(p.map(f64::to_bits)).or_insert(new),
            };
            welded += (first != new) as usize;
            at.push(first);
        }
        out.points.extend_from_slice(&piece.points);
        merged_ids.extend(ids.unwrap_or_default());
        let kept: Vec<usize> = (0..piece.cell_count()).filter(|&c| ghost.is_none_or(|g| g.values[c] == 0.0)).collect();
        for &c in &kept {
            out.push_cell(piece.cell_types[c], piece.cell(c).iter().map(|&v| at.get(v as usize).copied().unwrap_or(u64::MAX)));
        }
        for (slot, (name, association, _)) in names.iter().enumerate() {
            let f = field(name).filter(|f| f.association == *association).ok_or_else(|| {
                Error::format(path, None, format!("piece {k} has no {association} field '{name}' (piece 0 has it): every piece needs the same fields"))
            })?;
            match association {
                Association::Point => values[slot].extend_from_slice(&f.values),
                Association::Cell => values[slot].extend(kept.iter().map(|&c| f.values[c])),
            }
        }
        out.warnings.extend(piece.warnings);
    }
    for ((name, association, components), values) in names.into_iter().zip(values) {
        out.fields.push(crate::mesh::raw_mesh::RawField { name, association, components, values });
    }
    out.welded_points = welded;
    let mut ids = (merged_ids.len() == out.points.len()).then_some(merged_ids);
    if out.cell_types.iter().any(|&t| t != crate::mesh::cell_type::VTK_TETRA) {
        in_global_order(&mut out, ids.as_deref_mut());
    }
    if let (Some(name), Some(ids)) = (global_ids, ids) {
        out.exact.push((name.to_string(), Association::Point, ids));
    }
    Ok(out)
}

/// Renumber the soup's points in an order every subset of the pieces agrees on: by global id, else
/// by exact coordinates. Splitting a hex or wedge cuts each quad face through its smallest point
/// index, so a face two pieces share is cut the same way by any rank that reads either piece (and by
/// one process reading all), and the tets conform across the interface.
fn in_global_order(out: &mut RawMesh, ids: Option<&mut [f64]>) {
    let mut order: Vec<u32> = (0..out.points.len() as u32).collect();
    match &ids {
        Some(ids) => order.sort_by(|&a, &b| ids[a as usize].total_cmp(&ids[b as usize]).then(a.cmp(&b))),
        None => {
            let key = |i: u32| out.points[i as usize];
            order.sort_by(|&a, &b| {
                let (p, q) = (key(a), key(b));
                p[0].total_cmp(&q[0]).then(p[1].total_cmp(&q[1])).then(p[2].total_cmp(&q[2])).then(a.cmp(&b))
            });
        }
    }
    let mut new_index = vec![0u32; order.len()];
    for (new, &old) in order.iter().enumerate() {
        new_index[old as usize] = new as u32;
    }
    out.points = order.iter().map(|&i| out.points[i as usize]).collect();
    if let Some(ids) = ids {
        let sorted: Vec<f64> = order.iter().map(|&i| ids[i as usize]).collect();
        ids.copy_from_slice(&sorted);
    }
    for c in &mut out.connectivity {
        // An index past the points is the builder's to refuse, by name.
        if let Some(&n) = new_index.get(*c as usize) {
            *c = n;
        }
    }
    for f in out.fields.iter_mut().filter(|f| f.association == Association::Point) {
        f.values = order.iter().map(|&i| f.values[i as usize]).collect();
    }
}

//! EnSight Gold (`.case`): the case file names a geometry file and variable files, ASCII or C binary,
//! with time sets whose file names fill `*` wildcards from `filename start number` / `filename
//! increment` (or `filename numbers`).
//!
//! Unstructured parts are read: `tetra4 pyramid5 penta6 hexa8` and their quadratic forms (corners
//! kept), `nfaced` polyhedra (split by `mesh::polyhedron`); points, bars, triangles, quads and
//! `nsided` are skipped and counted. Several parts are merged, points they share (exact coordinates)
//! welded. Scalars and vectors per node and per element become point and cell fields; a variable that
//! misses a part is left out with a warning. Structured (`block`) parts and Fortran binary files are
//! refused by name.

use super::partitioned::Step;
use super::{ReadOptions, TimeStep};
use crate::error::{Error, Location, Result};
use crate::mesh::cell_type::{VTK_HEXAHEDRON, VTK_PYRAMID, VTK_QUADRATIC_TETRA, VTK_TETRA, VTK_WEDGE};
use crate::mesh::polyhedron::POLYHEDRON;
use crate::mesh::{Association, FieldSelection, RawMesh};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A variable the case file lists.
#[derive(Debug, Clone)]
struct Variable {
    name: String,
    file: String,
    per_node: bool,
    components: usize,
    time_set: Option<u32>,
}

#[derive(Debug, Clone, Default)]
struct TimeSet {
    times: Vec<f64>,
    numbers: Vec<u64>,
}

#[derive(Debug, Clone, Default)]
struct Case {
    geometry: String,
    geometry_set: Option<u32>,
    variables: Vec<Variable>,
    sets: HashMap<u32, TimeSet>,
}

fn case_error(path: &Path, line: usize, message: impl Into<String>) -> Error {
    Error::format(path, Some(Location::Line(line)), message)
}

/// Parse the case file.
fn case(path: &Path, text: &str) -> Result<Case> {
    let mut c = Case::default();
    let mut section = String::new();
    let mut set: Option<u32> = None;
    // Time set values may run over several lines: the key that is being continued.
    let mut continuing: Option<&'static str> = None;
    for (k, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        if !line.contains(':') && line.chars().all(|ch| ch.is_ascii_uppercase() || ch == ' ') {
            section = line.to_string();
            continuing = None;
            continue;
        }
        let (key, value) = match line.split_once(':') {
            Some((k, v)) => (k.trim().to_ascii_lowercase(), v.trim()),
            None => (String::new(), line),
        };
        let numbers = |s: &str| -> Result<Vec<f64>> { s.split_whitespace().map(|w| w.parse::<f64>().map_err(|_| case_error(path, k + 1, format!("'{w}' is not a number")))).collect() };
        match section.as_str() {
            "FORMAT" if key == "type" && !value.to_ascii_lowercase().contains("gold") => {
                return Err(case_error(path, k + 1, format!("type '{value}': tetvr reads EnSight Gold")));
            }
            "GEOMETRY" if key == "model" => {
                // model: [ts] [fs] filename [change_coords_only]
                let words: Vec<&str> = value.split_whitespace().collect();
                let lead = words.iter().take_while(|w| w.parse::<u32>().is_ok()).count().min(2);
                let file = words.get(lead).ok_or_else(|| case_error(path, k + 1, "model: names no file"))?;
                c.geometry = file.to_string();
                c.geometry_set = if lead > 0 { words[0].parse().ok() } else { None };
            }
            "VARIABLE" => {
                let (per_node, components) = match key.as_str() {
                    "scalar per node" => (true, 1),
                    "vector per node" => (true, 3),
                    "scalar per element" => (false, 1),
                    "vector per element" => (false, 3),
                    _ => continue, // constants, tensors, complex: not read
                };
                let words: Vec<&str> = value.split_whitespace().collect();
                // [ts] [fs] description filename
                let lead = words.iter().take_while(|w| w.parse::<u32>().is_ok()).count().min(words.len().saturating_sub(2));
                let (Some(name), Some(file)) = (words.get(lead), words.last()) else {
                    return Err(case_error(path, k + 1, format!("{key}: expected [time set] description filename")));
                };
                c.variables.push(Variable { name: name.to_string(), file: file.to_string(), per_node, components, time_set: if lead > 0 { words[0].parse().ok() } else { None } });
            }
            "TIME" => {
                fn entry(c: &mut Case, set: Option<u32>) -> &mut TimeSet {
                    c.sets.entry(set.unwrap_or(1)).or_default()
                }
                match key.as_str() {
                    "time set" => {
                        set = value.split_whitespace().next().and_then(|w| w.parse().ok());
                        continuing = None;
                    }
                    "number of steps" => continuing = None,
                    "filename start number" => {
                        let start = numbers(value)?.first().copied().unwrap_or(0.0) as u64;
                        entry(&mut c, set).numbers = vec![start];
                    }
                    "filename increment" => {
                        let inc = numbers(value)?.first().copied().unwrap_or(1.0) as u64;
                        let e = entry(&mut c, set);
                        let start = e.numbers.first().copied().unwrap_or(0);
                        e.numbers = vec![start, inc];
                    }
                    "filename numbers" => {
                        entry(&mut c, set).numbers = numbers(value)?.into_iter().map(|v| v as u64).collect();
                        entry(&mut c, set).numbers.insert(0, u64::MAX);
                        continuing = Some("numbers");
                    }
                    "time values" => {
                        entry(&mut c, set).times = numbers(value)?;
                        continuing = Some("times");
                    }
                    "" => match continuing {
                        Some("times") => entry(&mut c, set).times.extend(numbers(value)?),
                        Some("numbers") => entry(&mut c, set).numbers.extend(numbers(value)?.into_iter().map(|v| v as u64)),
                        _ => {}
                    },
                    _ => {}
                }
            }
            _ => {}
        }
    }
    if c.geometry.is_empty() {
        return Err(Error::format(path, None, "no GEOMETRY model: line"));
    }
    Ok(c)
}

impl TimeSet {
    /// The file number of step `k`: from an explicit list, or start + k x increment.
    fn number(&self, k: usize) -> u64 {
        match self.numbers.as_slice() {
            [u64::MAX, list @ ..] => list.get(k).copied().unwrap_or(k as u64),
            [start, inc] => start + inc * k as u64,
            [start] => start + k as u64,
            _ => k as u64,
        }
    }
}

/// `name` with its `*` run replaced by `number`, zero-padded to the run's width.
fn fill(name: &str, number: u64) -> String {
    let Some(start) = name.find('*') else { return name.to_string() };
    let width = name[start..].chars().take_while(|&c| c == '*').count();
    format!("{}{:0width$}{}", &name[..start], number, &name[start + width..])
}

/// Where the bytes of the case's files come from: the disk beside the case file, or memory.
pub trait Files {
    fn read(&self, name: &str) -> Result<(PathBuf, Vec<u8>)>;
}

struct Beside(PathBuf);

impl Files for Beside {
    fn read(&self, name: &str) -> Result<(PathBuf, Vec<u8>)> {
        let path = self.0.join(name);
        let data = std::fs::read(&path).map_err(|e| Error::io(&path, e))?;
        Ok((path, data))
    }
}

pub fn read(path: &Path, selection: &FieldSelection, options: ReadOptions) -> Result<RawMesh> {
    let text = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_path_buf();
    read_case(path, &text, &Beside(dir), selection, options.step)
}

/// The case's time steps (its geometry's time set, else the first variable's).
pub fn steps(path: &Path) -> Result<Vec<Step>> {
    let text = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let c = case(path, &String::from_utf8_lossy(&text))?;
    Ok(time_set(&c).map(|s| s.times.iter().map(|&time| Step { time, files: Vec::new() }).collect()).unwrap_or_default())
}

fn time_set(c: &Case) -> Option<&TimeSet> {
    let id = c.geometry_set.or_else(|| c.variables.iter().find_map(|v| v.time_set))?;
    c.sets.get(&id)
}

/// The case file's bytes and its files' from `files`: what `read` does, and the fuzz target's entry.
pub fn read_case(path: &Path, text: &[u8], files: &dyn Files, selection: &FieldSelection, step: TimeStep) -> Result<RawMesh> {
    let c = case(path, &String::from_utf8_lossy(text))?;
    let (k, time) = match time_set(&c) {
        Some(set) if !set.times.is_empty() => {
            let k = step.pick(&set.times).ok_or_else(|| step.past_the_end(path, set.times.len()))?;
            (k, Some(set.times[k]))
        }
        _ if step != TimeStep::First => return Err(Error::Usage(format!("{}: the case has no time steps, so --time and --step do not apply", path.display()))),
        _ => (0, None),
    };
    let name_at = |file: &str, set: Option<u32>| match set.and_then(|s| c.sets.get(&s)) {
        Some(ts) => fill(file, ts.number(k)),
        None => file.to_string(),
    };
    let (geo_path, geo) = files.read(&name_at(&c.geometry, c.geometry_set))?;
    let geometry = Geometry::parse(&geo_path, &geo)?;
    let mut raw = geometry.raw;
    for v in &c.variables {
        let association = if v.per_node { Association::Point } else { Association::Cell };
        let name = v.name.clone();
        let parts = &geometry.parts;
        let mut missing = None;
        raw.offer_values(selection, &name, association, || {
            let (vp, data) = files.read(&name_at(&v.file, v.time_set))?;
            let values = variable(&vp, &data, parts, v, geometry.binary)?;
            match values {
                Ok(values) => Ok((v.components, values)),
                Err(part) => {
                    missing = Some(part);
                    Ok((v.components, Vec::new()))
                }
            }
        })?;
        if let Some(part) = missing {
            raw.fields.retain(|f| f.name != name);
            raw.available_fields.retain(|(n, _)| n != &name);
            raw.warnings.push(format!("variable '{name}' not read: it has no values on part {part}"));
        }
    }
    if let Some(t) = time {
        raw.metadata.push(("TimeValue".into(), vec![t]));
    }
    Ok(raw)
}

/// One element block of a part: its EnSight type, count and where its cells start in the soup.
#[derive(Debug, Clone)]
struct Block {
    kind: String,
    count: usize,
}

#[derive(Debug, Clone)]
struct Part {
    number: i64,
    points: usize,
    blocks: Vec<Block>,
}

struct Geometry {
    raw: RawMesh,
    parts: Vec<Part>,
    /// None for ASCII, else whether the binary file is little-endian.
    binary: Option<bool>,
}

/// Tokens of an ASCII file or 80-byte strings and 4-byte numbers of a C binary one.
struct Reader<'a> {
    path: &'a Path,
    data: &'a [u8],
    pos: usize,
    /// None: ASCII; Some(true): little-endian binary.
    little: Option<bool>,
}

impl Reader<'_> {
    fn error(&self, message: impl Into<String>) -> Error {
        match self.little {
            Some(_) => Error::format(self.path, Some(Location::Byte(self.pos)), message),
            None => Error::format(self.path, Some(Location::Line(1 + self.data[..self.pos].iter().filter(|&&b| b == b'\n').count())), message),
        }
    }

    fn at_end(&mut self) -> bool {
        if self.little.is_none() {
            while self.pos < self.data.len() && self.data[self.pos].is_ascii_whitespace() {
                self.pos += 1;
            }
        }
        self.pos >= self.data.len()
    }

    /// The next keyword of the part being read, lower-cased; None where the part ends, at the end of the
    /// file (`kw` left empty) or at the next "part" (`kw` set to it, for the caller's loop over parts).
    fn in_part(&mut self, kw: &mut String) -> Result<Option<String>> {
        kw.clear();
        if self.at_end() {
            return Ok(None);
        }
        let word = self.keyword()?.to_ascii_lowercase();
        if word == "part" {
            *kw = word;
            return Ok(None);
        }
        Ok(Some(word))
    }

    /// A line of text (ASCII) or an 80-byte string (binary), trimmed.
    fn line(&mut self) -> Result<String> {
        let bytes = if self.little.is_some() {
            let end = self.pos.checked_add(80).filter(|&e| e <= self.data.len()).ok_or_else(|| self.error("the file ends inside an 80-byte string"))?;
            let b = &self.data[self.pos..end];
            self.pos = end;
            b
        } else {
            let rest = &self.data[self.pos..];
            let n = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
            self.pos += (n + 1).min(rest.len());
            &rest[..n]
        };
        let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
        Ok(String::from_utf8_lossy(&bytes[..end]).trim().to_string())
    }

    /// A keyword line, skipping empty lines in ASCII.
    fn keyword(&mut self) -> Result<String> {
        loop {
            let l = self.line()?;
            if !l.is_empty() || self.little.is_some() || self.pos >= self.data.len() {
                return Ok(l);
            }
        }
    }

    fn ascii_token(&mut self) -> Result<String> {
        while self.pos < self.data.len() && self.data[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        let start = self.pos;
        while self.pos < self.data.len() && !self.data[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        if start == self.pos {
            return Err(self.error("the file ends where a number is expected"));
        }
        Ok(String::from_utf8_lossy(&self.data[start..self.pos]).into_owned())
    }

    fn int(&mut self) -> Result<i64> {
        match self.little {
            Some(little) => {
                let b: [u8; 4] = self.data.get(self.pos..self.pos + 4).ok_or_else(|| self.error("the file ends where an integer is expected"))?.try_into().unwrap();
                self.pos += 4;
                Ok(if little { i32::from_le_bytes(b) } else { i32::from_be_bytes(b) } as i64)
            }
            None => {
                let t = self.ascii_token()?;
                t.parse::<i64>().map_err(|_| self.error(format!("'{t}' is not an integer")))
            }
        }
    }

    /// A count of items of at least `bytes` each, refused where the file cannot hold that many.
    fn count(&mut self, bytes: usize, what: &str) -> Result<usize> {
        let n = self.int()?;
        let left = self.data.len() - self.pos;
        let per = if self.little.is_some() { bytes } else { 2 };
        if n < 0 || n as usize > left / per {
            return Err(self.error(format!("{what} {n} is more than the {left} bytes left can hold")));
        }
        Ok(n as usize)
    }

    /// `n` integers, each to `sink` as it is decoded (the largest arrays are never held as the file's).
    fn each_int(&mut self, n: usize, mut sink: impl FnMut(&Self, i64) -> Result<()>) -> Result<()> {
        let Some(little) = self.little else {
            for _ in 0..n {
                let v = self.int()?;
                sink(self, v)?;
            }
            return Ok(());
        };
        let end = n.checked_mul(4).and_then(|b| b.checked_add(self.pos)).filter(|&e| e <= self.data.len()).ok_or_else(|| self.error(format!("the file ends inside {n} integers")))?;
        let bytes = &self.data[self.pos..end];
        for c in bytes.chunks_exact(4) {
            sink(self, if little { i32::from_le_bytes(c.try_into().unwrap()) } else { i32::from_be_bytes(c.try_into().unwrap()) } as i64)?;
        }
        self.pos = end;
        Ok(())
    }

    /// `n` floats, each to `sink`.
    fn each_float(&mut self, n: usize, mut sink: impl FnMut(f64)) -> Result<()> {
        let Some(little) = self.little else {
            for _ in 0..n {
                let t = self.ascii_token()?;
                sink(t.parse::<f64>().map_err(|_| self.error(format!("'{t}' is not a number")))?);
            }
            return Ok(());
        };
        let end = n.checked_mul(4).and_then(|b| b.checked_add(self.pos)).filter(|&e| e <= self.data.len()).ok_or_else(|| self.error(format!("the file ends inside {n} values")))?;
        for c in self.data[self.pos..end].chunks_exact(4) {
            sink(if little { f32::from_le_bytes(c.try_into().unwrap()) } else { f32::from_be_bytes(c.try_into().unwrap()) } as f64);
        }
        self.pos = end;
        Ok(())
    }

    fn ints(&mut self, n: usize) -> Result<Vec<i64>> {
        let mut out = Vec::new();
        self.each_int(n, |_, v| {
            out.push(v);
            Ok(())
        })?;
        Ok(out)
    }

    fn floats(&mut self, n: usize) -> Result<Vec<f64>> {
        let mut out = Vec::new();
        self.each_float(n, |v| out.push(v))?;
        Ok(out)
    }
}

/// Open the geometry file: C binary (its first 80 bytes say so) or ASCII.
fn geometry_reader<'a>(path: &'a Path, data: &'a [u8]) -> Result<Reader<'a>> {
    let head = String::from_utf8_lossy(&data[..data.len().min(80)]).to_ascii_lowercase();
    if head.starts_with("fortran binary") {
        return Err(Error::format(path, None, "Fortran binary EnSight files are not supported; write C binary or ASCII"));
    }
    let binary = head.starts_with("c binary");
    Ok(Reader { path, data, pos: if binary { 80 } else { 0 }, little: binary.then_some(true) })
}

/// The VTK cell of an EnSight element type (corners first), or None for one tetvr skips.
fn cell_of(kind: &str) -> Option<(u8, usize)> {
    let k = kind.strip_prefix("g_").unwrap_or(kind);
    Some(match k {
        "tetra4" => (VTK_TETRA, 4),
        "tetra10" => (VTK_QUADRATIC_TETRA, 10),
        "pyramid5" => (VTK_PYRAMID, 5),
        "pyramid13" => (27, 13),
        "penta6" => (VTK_WEDGE, 6),
        "penta15" => (26, 15),
        "hexa8" => (VTK_HEXAHEDRON, 8),
        "hexa20" => (25, 20),
        _ => return None,
    })
}

/// Nodes per element of the skipped fixed-size types.
fn skipped_nodes(kind: &str) -> Option<usize> {
    Some(match kind.strip_prefix("g_").unwrap_or(kind) {
        "point" => 1,
        "bar2" => 2,
        "bar3" => 3,
        "tria3" => 3,
        "tria6" => 6,
        "quad4" => 4,
        "quad8" => 8,
        _ => return None,
    })
}

impl Geometry {
    fn parse(path: &Path, data: &[u8]) -> Result<Geometry> {
        let mut r = geometry_reader(path, data)?;
        if r.little.is_some() {
            // The byte order: the first part's number is small in the right one. Its "part" string
            // follows the five header strings, and the extents' 6 floats where there are extents.
            let is_part = |at: usize| data.get(at..at + 80).is_some_and(|b| b.starts_with(b"part") && b[4..].iter().all(|&c| c == 0 || c == b' '));
            if let Some(at) = [400, 504].into_iter().find(|&at| is_part(at)) {
                if let Some(b) = data.get(at + 80..at + 84) {
                    let le = i32::from_le_bytes(b.try_into().unwrap());
                    r.little = Some((0..1 << 24).contains(&le));
                }
            }
        }
        let binary = r.little;
        r.line()?;
        r.line()?;
        let node_ids = r.keyword()?.to_ascii_lowercase();
        let element_ids = r.keyword()?.to_ascii_lowercase();
        let given = |s: &str| s.contains("given") || s.contains("ignore");
        let (node_ids, element_ids) = (given(&node_ids), given(&element_ids));
        let mut raw = RawMesh::default();
        let mut parts = Vec::new();
        let mut skipped: HashMap<String, usize> = HashMap::new();
        let mut welder = crate::mesh::raw_mesh::PointWelder::default();
        let mut kw = r.keyword()?;
        if kw.eq_ignore_ascii_case("extents") {
            r.floats(6)?;
            kw = r.keyword()?;
        }
        while !kw.is_empty() {
            if !kw.eq_ignore_ascii_case("part") {
                return Err(r.error(format!("expected 'part', found '{kw}'")));
            }
            let number = r.int()?;
            if r.little.is_none() {
                r.line()?; // the rest of the number's line
            }
            r.line()?; // the description
            // A part may be empty (VTK's writer ends with one): the next "part" or the end follows.
            let Some(what) = r.in_part(&mut kw)? else {
                parts.push(Part { number, points: 0, blocks: Vec::new() });
                continue;
            };
            if what.starts_with("block") {
                return Err(r.error(format!("part {number} is structured ('{what}'): tetvr reads unstructured parts")));
            }
            if what != "coordinates" {
                return Err(r.error(format!("part {number}: expected 'coordinates', found '{what}'")));
            }
            let n = r.count(12, "the node count")?;
            if node_ids {
                r.each_int(n, |_, _| Ok(()))?;
            }
            // x, then y, then z, each straight into the soup's points.
            let start = raw.points.len();
            raw.points.reserve(n);
            r.each_float(n, |x| raw.points.push([x, 0.0, 0.0]))?;
            for axis in 1..3 {
                let mut i = start;
                r.each_float(n, |v| {
                    raw.points[i][axis] = v;
                    i += 1;
                })?;
            }
            // Each part's points, welded to an earlier part's where the coordinates are equal.
            let at = welder.weld_part(&mut raw, start);
            let mut blocks = Vec::new();
            while let Some(kind) = r.in_part(&mut kw)? {
                let count = r.count(4, &format!("part {number}: the {kind} element count"))?;
                if element_ids {
                    r.each_int(count, |_, _| Ok(()))?;
                }
                let not_a_node = |r: &Reader, v: i64| r.error(format!("part {number}: {kind} node {v} is not one of its {n} nodes"));
                let local = |r: &Reader, v: i64| -> Result<u32> { (v >= 1 && (v as usize) <= n).then(|| at[v as usize - 1]).ok_or_else(|| not_a_node(r, v)) };
                if let Some((code, nodes)) = cell_of(&kind) {
                    let total = count.checked_mul(nodes).ok_or_else(|| r.error("too many nodes"))?;
                    raw.connectivity.reserve(total);
                    raw.cell_offsets.reserve(count + 1);
                    let mut cell = [0u32; 27];
                    let mut k = 0;
                    r.each_int(total, |r, v| {
                        cell[k] = local(r, v)?;
                        k += 1;
                        if k == nodes {
                            raw.push_cell(code, cell[..nodes].iter().copied());
                            k = 0;
                        }
                        Ok(())
                    })?;
                } else if kind.trim_start_matches("g_") == "nfaced" {
                    let faces = r.ints(count)?;
                    let total: usize = faces.iter().map(|&f| f.max(0) as usize).sum();
                    if total > data.len() {
                        return Err(r.error(format!("part {number}: nfaced elements claim {total} faces")));
                    }
                    let sizes = r.ints(total)?;
                    let mut k = 0;
                    for &f in &faces {
                        let mut stream = vec![f.max(0) as u32];
                        for &s in &sizes[k..k + f.max(0) as usize] {
                            let s = usize::try_from(s).ok().filter(|&s| s <= data.len()).ok_or_else(|| r.error(format!("part {number}: a face of {s} nodes")))?;
                            stream.push(s as u32);
                            for v in r.ints(s)? {
                                stream.push(local(&r, v)?);
                            }
                        }
                        k += f.max(0) as usize;
                        raw.push_cell(POLYHEDRON, stream);
                    }
                } else if kind.trim_start_matches("g_") == "nsided" {
                    let sizes = r.ints(count)?;
                    let total: usize = sizes.iter().map(|&s| s.max(0) as usize).sum();
                    if total > data.len() {
                        return Err(r.error(format!("part {number}: nsided elements claim {total} nodes")));
                    }
                    r.ints(total)?;
                    (0..count).for_each(|_| raw.push_cell(0, [0u32; 0]));
                    *skipped.entry(kind.clone()).or_default() += count;
                } else if let Some(nodes) = skipped_nodes(&kind) {
                    r.ints(count * nodes)?;
                    (0..count).for_each(|_| raw.push_cell(0, [0u32; 0]));
                    *skipped.entry(kind.clone()).or_default() += count;
                } else {
                    return Err(r.error(format!("part {number}: unknown element type '{kind}'")));
                }
                blocks.push(Block { kind, count });
            }
            parts.push(Part { number, points: n, blocks });
        }
        if parts.is_empty() {
            return Err(Error::format(path, None, "no parts"));
        }
        let mut kinds: Vec<_> = skipped.into_iter().collect();
        kinds.sort();
        for (kind, n) in kinds {
            raw.warnings.push(format!("{n} {kind} elements skipped: not volumes"));
        }
        if parts.len() > 1 {
            raw.warnings.push(format!("{} parts merged ({} shared points welded)", parts.len(), raw.welded_points));
        }
        Ok(Geometry { raw, parts, binary })
    }
}

/// A variable file's values over every part, in the soup's order (points, or cells block by block):
/// Err(part) where a part has none. It is binary, with the same byte order, where the geometry is
/// (`little`), and has no "C Binary" line.
fn variable(path: &Path, data: &[u8], parts: &[Part], v: &Variable, little: Option<bool>) -> Result<std::result::Result<Vec<f64>, i64>> {
    let mut r = Reader { path, data, pos: 0, little };
    r.line()?;
    let mut by_part: HashMap<i64, Vec<Vec<f64>>> = HashMap::new();
    let mut kw = r.keyword()?;
    while !kw.is_empty() {
        if !kw.eq_ignore_ascii_case("part") {
            return Err(r.error(format!("expected 'part', found '{kw}'")));
        }
        let number = r.int()?;
        if r.little.is_none() {
            r.line()?;
        }
        let part = parts.iter().find(|p| p.number == number).ok_or_else(|| r.error(format!("part {number} is not in the geometry")))?;
        let mut blocks = Vec::new();
        while let Some(what) = r.in_part(&mut kw)? {
            let n = if v.per_node {
                if what != "coordinates" {
                    return Err(r.error(format!("part {number}: expected 'coordinates', found '{what}'")));
                }
                part.points
            } else {
                part.blocks.iter().find(|b| b.kind == what).map(|b| b.count).ok_or_else(|| r.error(format!("part {number} has no {what} elements")))?
            };
            let values = r.floats(n * v.components)?;
            // Components come as all x, then all y, then all z: interleave them.
            let tuples: Vec<f64> = (0..n).flat_map(|i| (0..v.components).map(move |c| (i, c))).map(|(i, c)| values[c * n + i]).collect();
            blocks.push((what, tuples));
        }
        let ordered = if v.per_node {
            blocks.into_iter().map(|b| b.1).collect()
        } else {
            let mut out = Vec::new();
            for b in &part.blocks {
                match blocks.iter().find(|(k, _)| k == &b.kind) {
                    Some((_, values)) => out.push(values.clone()),
                    // Skipped element types carry no values the mesh keeps.
                    None if cell_of(&b.kind).is_none() && !b.kind.ends_with("nfaced") => out.push(vec![0.0; b.count * v.components]),
                    None => return Ok(Err(number)),
                }
            }
            out
        };
        by_part.insert(number, ordered);
    }
    let mut all = Vec::new();
    for p in parts {
        match by_part.remove(&p.number) {
            Some(blocks) => blocks.into_iter().for_each(|b| all.extend(b)),
            None => return Ok(Err(p.number)),
        }
    }
    Ok(Ok(all))
}

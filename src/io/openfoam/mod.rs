//! OpenFOAM case directories: `constant/polyMesh` (points, faces, owner, neighbour, boundary), the
//! `volScalarField` and `volVectorField` files of each time directory, and decomposed cases
//! (`processor*/`), read as pieces and welded. A case is named by its directory, its `.foam` /
//! `.OpenFOAM` marker file or its `system/controlDict`.
//!
//! Cells are assembled from their faces (an owner's face points out of it, a neighbour's is reversed):
//! tets, hexahedra, prisms and pyramids are recognised and split as in any other format, every other
//! cell is a polyhedron split by `mesh::polyhedron`.
//!
//! Fields are cell values. As ParaView's reader does by default, they are interpolated to the points:
//! an interior point takes the inverse-distance-weighted mean of the cells around it (distance from the
//! cell's centre, its corners' mean); a boundary point takes the plain mean of the boundary faces around
//! it, each face its patch's `value` where the `boundaryField` gives one (fixedValue, calculated, ...)
//! and its cell's value where not (zeroGradient, symmetry), so walls show their boundary condition.
//! Empty and processor patches count as no boundary. (ParaView 5.11 gives the same point values on
//! `fixtures/openfoam`.) `ReadOptions::foam_cell_data` keeps the cell values instead.

pub mod foam_file;

use super::partitioned::Step;
use super::ReadOptions;
use crate::error::{Error, Result};
use crate::mesh::cell_type::{VTK_HEXAHEDRON, VTK_PYRAMID, VTK_TETRA, VTK_WEDGE};
use crate::mesh::cell_type::Shape;
use crate::mesh::polyhedron::{self, POLYHEDRON};
use crate::mesh::{Association, FieldSelection, RawMesh};
use crate::mesh::raw_mesh::point_index;
use foam_file::{find, Element, Parser};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Whether `path` names an OpenFOAM case: a directory with `constant/` or `system/`, a `.foam` or
/// `.OpenFOAM` file, or a `controlDict`.
pub fn is_case(path: &Path) -> bool {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    path.is_dir() && (path.join("constant").is_dir() || path.join("system").is_dir()) || ext == "foam" || ext == "openfoam" || path.file_name().is_some_and(|n| n == "controlDict")
}

/// The case directory `path` names.
fn case_dir(path: &Path) -> PathBuf {
    if path.is_dir() {
        return path.to_path_buf();
    }
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if path.file_name().is_some_and(|n| n == "controlDict") {
        parent.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_path_buf()
    } else {
        parent.to_path_buf()
    }
}

/// The `.gz` twin of a case file (`writeCompression on`).
fn gz(path: &Path) -> PathBuf {
    PathBuf::from(format!("{}.gz", path.display()))
}

/// Whether the case has this file, plain or gzipped.
fn has(path: &Path) -> bool {
    path.exists() || gz(path).exists()
}

/// A file of the case, or its `.gz` twin, decompressed.
fn read_file(path: &Path) -> Result<Vec<u8>> {
    if path.is_file() {
        return std::fs::read(path).map_err(|e| Error::io(path, e));
    }
    let gz = gz(path);
    if gz.is_file() {
        use std::io::Read;
        let mut out = Vec::new();
        flate2::read::GzDecoder::new(std::fs::File::open(&gz).map_err(|e| Error::io(&gz, e))?).read_to_end(&mut out).map_err(|e| Error::format(&gz, None, format!("gzip: {e}")))?;
        return Ok(out);
    }
    Err(Error::format(path, None, "no such file (nor a .gz of it) in the case"))
}

/// The first 4 KiB of a case file (its header, for its class), without reading or inflating the rest.
fn read_head(path: &Path) -> Result<Vec<u8>> {
    use std::io::Read;
    let mut out = Vec::new();
    let io = |e| Error::io(path, e);
    if path.is_file() {
        std::fs::File::open(path).map_err(io)?.take(4096).read_to_end(&mut out).map_err(io)?;
    } else {
        let gz = gz(path);
        let file = std::fs::File::open(&gz).map_err(|e| Error::io(&gz, e))?;
        // A truncated stream is fine here: only the header is wanted.
        let _ = flate2::read::GzDecoder::new(file).take(4096).read_to_end(&mut out);
    }
    Ok(out)
}

/// The processor directories of a decomposed case, in processor order (empty for a reconstructed one).
fn processors(case: &Path) -> Vec<PathBuf> {
    let mut out: Vec<(u64, PathBuf)> = std::fs::read_dir(case)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| Some((e.file_name().to_str()?.strip_prefix("processor")?.parse::<u64>().ok()?, e.path())))
        .collect();
    out.sort();
    out.into_iter().map(|(_, p)| p).collect()
}

/// The (sub)cases whose meshes make the case: itself, or its processors where it has no reconstructed
/// mesh (as ParaView's "Reconstructed case" default prefers the reconstructed one).
fn parts(case: &Path) -> Result<Vec<PathBuf>> {
    let has_mesh = |d: &Path| has(&d.join("constant/polyMesh/owner"));
    if has_mesh(case) {
        return Ok(vec![case.to_path_buf()]);
    }
    let procs = processors(case);
    if !procs.is_empty() {
        return Ok(procs);
    }
    Err(Error::format(case, None, "not an OpenFOAM case with a mesh: no constant/polyMesh/owner and no processor*/ directories"))
}

/// The time directories of a (sub)case, by time.
fn times(dir: &Path) -> Vec<(f64, PathBuf)> {
    let mut out: Vec<(f64, PathBuf)> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.path().is_dir())
        .filter_map(|e| Some((e.file_name().to_str()?.parse::<f64>().ok().filter(|t| t.is_finite())?, e.path())))
        .collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// A case's time steps (the first part's time directories), each with its directory.
pub fn steps(path: &Path) -> Result<Vec<Step>> {
    let case = case_dir(path);
    let parts = parts(&case)?;
    Ok(times(&parts[0]).into_iter().map(|(time, dir)| Step { time, files: vec![dir] }).collect())
}

/// One patch of `constant/polyMesh/boundary`.
#[derive(Debug, Clone)]
struct Patch {
    name: String,
    /// Processor and empty patches hold no boundary values.
    valueless: bool,
    start: usize,
    count: usize,
}

/// One (sub)case's mesh.
struct PolyMesh {
    points: Vec<[f64; 3]>,
    /// Face `f`'s points: `face_points[face_offsets[f]..face_offsets[f + 1]]`. Every label in u32
    /// (`foam_file::MAX_LABEL`): a 5M-cell mesh's faces and owners are its largest arrays.
    face_offsets: Vec<u32>,
    face_points: Vec<u32>,
    owner: Vec<u32>,
    neighbour: Vec<u32>,
    patches: Vec<Patch>,
    cells: usize,
    /// `pointProcAddressing`: each point's number in the whole case (a decomposed case's processor).
    global_ids: Option<Vec<u32>>,
    /// Once the cells are assembled only the patches' faces and owners are needed (by the fields):
    /// `face_offsets` and `owner` then start at these faces (see `keep_patch_faces`).
    faces_from: usize,
    owners_from: usize,
}

fn labels(path: &Path, data: &[u8]) -> Result<Vec<u32>> {
    Parser::new(path, data)?.labels()
}

/// The mesh files: points, faces, owner, neighbour, boundary (None where absent). A case's are read
/// one at a time as `PolyMesh::parse` comes to them, each freed once parsed; the fuzz targets give
/// their bytes.
struct MeshFiles {
    points: MeshFile,
    faces: MeshFile,
    owner: MeshFile,
    neighbour: MeshFile,
    boundary: Option<MeshFile>,
}

struct MeshFile {
    path: PathBuf,
    bytes: Option<Vec<u8>>,
}

impl MeshFile {
    fn load(self) -> Result<(PathBuf, Vec<u8>)> {
        let bytes = match self.bytes {
            Some(b) => b,
            None => read_file(&self.path)?,
        };
        Ok((self.path, bytes))
    }

    /// The file's list of labels, its bytes freed once parsed.
    fn labels(self) -> Result<(PathBuf, Vec<u32>)> {
        let (path, bytes) = self.load()?;
        let labels = labels(&path, &bytes)?;
        Ok((path, labels))
    }
}

/// The points file's (x y z) list, its bytes freed once parsed.
fn parse_points(file: MeshFile) -> Result<(PathBuf, Vec<[f64; 3]>)> {
    let (path, bytes) = file.load()?;
    let points = Parser::new(&path, &bytes)?.list(Element::Scalars(3))?;
    drop(bytes);
    if points.width != 3 || points.offsets.is_some() {
        return Err(Error::format(&path, None, "points are not a list of (x y z)"));
    }
    // The (x y z) triples in place, without a second copy of the largest array but one.
    let mut values = points.values;
    values.shrink_to_fit();
    let points = bytemuck::allocation::try_cast_vec(values).unwrap_or_else(|(_, values)| values.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect());
    Ok((path, points))
}

/// A faces-file label that is not a whole number below it: past every point, so the range check in
/// `PolyMesh::parse` names it.
const NOT_A_LABEL: u32 = u32::MAX;

/// The faces file: each face's offset into its point labels, and the labels (`NOT_A_LABEL` where a
/// label is not a whole number in u32's range); its bytes freed once parsed.
fn parse_faces(file: MeshFile) -> Result<(PathBuf, Vec<u32>, Vec<u32>)> {
    let (path, bytes) = file.load()?;
    let mut parser = Parser::new(&path, &bytes)?;
    if parser.header.class == "faceCompactList" {
        let offsets = parser.labels()?;
        let values = parser.labels()?;
        let ok = offsets.first() == Some(&0) && offsets.last().map(|&o| o as usize) == Some(values.len()) && offsets.windows(2).all(|w| w[0] <= w[1]);
        if !ok && !offsets.is_empty() {
            return Err(Error::format(&path, None, "the faceCompactList offsets do not start at 0, rise and end at the label count"));
        }
        return Ok((path, if offsets.is_empty() { vec![0] } else { offsets }, values));
    }
    let f = parser.list(Element::Label)?;
    drop(parser);
    drop(bytes);
    let offsets = f.offsets.unwrap_or_else(|| vec![0]);
    if f.values.len() > foam_file::MAX_LABEL as usize {
        return Err(Error::format(&path, None, format!("{} face points is more than tetvr's limit of {}", f.values.len(), foam_file::MAX_LABEL)));
    }
    let point_labels = f.values.iter().map(|&v| if v >= 0.0 && v.fract() == 0.0 && v < NOT_A_LABEL as f64 { v as u32 } else { NOT_A_LABEL }).collect();
    Ok((path, offsets.into_iter().map(|o| o as u32).collect(), point_labels))
}

impl MeshFiles {
    /// The mesh of `part` at time directory `time` (a moving mesh's own polyMesh there, else
    /// constant's).
    fn of(part: &Path, time: Option<&Path>) -> MeshFiles {
        let constant = part.join("constant/polyMesh");
        let moved = time.map(|t| t.join("polyMesh")).filter(|d| has(&d.join("points")));
        let file = |name: &str| {
            let in_time = moved.as_ref().map(|d| d.join(name)).filter(|p| has(p));
            MeshFile { path: in_time.unwrap_or_else(|| constant.join(name)), bytes: None }
        };
        let boundary = Some(file("boundary")).filter(|f| has(&f.path));
        MeshFiles { points: file("points"), faces: file("faces"), owner: file("owner"), neighbour: file("neighbour"), boundary }
    }
}

impl PolyMesh {
    /// The mesh from its files, each file's bytes freed once parsed.
    fn parse(files: MeshFiles) -> Result<PolyMesh> {
        let MeshFiles { points, faces, owner, neighbour, boundary } = files;
        // The faces, the largest file, alone first; then the points beside the owners and
        // neighbours (each parse is one thread's work). So the peak holds the faces' bytes and
        // labels, or the faces' labels with the other files being parsed, never both. (The faces
        // beside the owners peak 4% higher, for 3% of the time.)
        let (fp, offsets, face_points) = parse_faces(faces)?;
        let (points, cells) = rayon::join(|| parse_points(points), || Ok::<_, Error>((owner.labels()?, neighbour.labels()?)));
        let ((pp, points), ((op, owner), (_, neighbour))) = (points?, cells?);
        if let Some(k) = offsets.windows(2).position(|w| w[1] - w[0] < 3) {
            return Err(Error::format(&fp, None, format!("face {k} has {} points; a face needs 3 or more", offsets[k + 1] - offsets[k])));
        }
        if let Some(&bad) = face_points.iter().find(|&&v| v as usize >= points.len()) {
            let shown = if bad == NOT_A_LABEL { "not a whole number from 0 to 4294967294".to_string() } else { bad.to_string() };
            return Err(Error::format(&fp, None, format!("point label {shown} is out of range (the mesh has {} points)", points.len())));
        }
        let n_faces = offsets.len() - 1;
        if n_faces >= OWNED as usize {
            return Err(Error::format(&fp, None, format!("{n_faces} faces is more than tetvr's limit of {}", OWNED - 1)));
        }
        if owner.len() != n_faces || neighbour.len() > n_faces {
            return Err(Error::format(&op, None, format!("{} owners and {} neighbours for {n_faces} faces: every face needs an owner, internal ones a neighbour", owner.len(), neighbour.len())));
        }
        let cells = owner.iter().chain(&neighbour).map(|&c| c as usize + 1).max().unwrap_or(0);
        if cells > n_faces {
            return Err(Error::format(&op, None, format!("cell label {} with only {n_faces} faces", cells - 1)));
        }
        let patches = match boundary.map(MeshFile::load).transpose()? {
            Some((bp, bd)) => patches(&bp, &bd, n_faces)?,
            None => Vec::new(),
        };
        if points.len() > foam_file::MAX_LABEL as usize {
            return Err(Error::format(&pp, None, format!("{} points is more than tetvr's limit of {}", points.len(), foam_file::MAX_LABEL)));
        }
        Ok(PolyMesh { points, face_offsets: offsets, face_points, owner, neighbour, patches, cells, global_ids: None, faces_from: 0, owners_from: 0 })
    }

    fn face(&self, f: usize) -> &[u32] {
        let f = f - self.faces_from;
        &self.face_points[self.face_offsets[f] as usize..self.face_offsets[f + 1] as usize]
    }

    fn owner_of(&self, face: usize) -> u32 {
        self.owner[face - self.owners_from]
    }

    /// Free the interior faces' owners and neighbours, once `cell_faces` holds them: the fields need
    /// only the patches' faces, which follow the interior ones.
    fn drop_interior_owners(&mut self) {
        let first = self.patches.iter().map(|p| p.start).min().unwrap_or(self.owner.len());
        self.owner = self.owner[first..].to_vec();
        self.owners_from = first;
        self.neighbour = Vec::new();
    }

    /// Free the interior faces' points too, once the cells are assembled.
    fn keep_patch_faces(&mut self) {
        let first = self.owners_from;
        let base = self.face_offsets[first];
        self.face_offsets = self.face_offsets[first..].iter().map(|&o| o - base).collect();
        self.face_points = self.face_points[base as usize..].to_vec();
        self.faces_from = first;
    }

    /// Each cell's faces, in face order: `faces[offsets[c]..offsets[c + 1]]`, each a face number with
    /// `OWNED` set where the cell owns it (one u32 an entry: these are a load's largest array). The
    /// offsets fit u32 too: there are fewer than `OWNED` faces, each in at most two cells.
    fn cell_faces(&self) -> (Vec<u32>, Vec<u32>) {
        // Each cell's end offset, then the entries placed back to front (the neighbours' last face
        // first, then the owners'), each cell's offset counting down to its start: the faces come
        // out in face order with a single array of offsets.
        let mut at = vec![0u32; self.cells + 1];
        for &c in self.owner.iter().chain(&self.neighbour) {
            at[c as usize] += 1;
        }
        let mut end = 0;
        for a in &mut at[..self.cells] {
            end += *a;
            *a = end;
        }
        at[self.cells] = end;
        let mut out = vec![0u32; at[self.cells] as usize];
        let owned = self.owner.iter().enumerate().map(|(f, &c)| (f as u32 | OWNED, c));
        let neighbours = self.neighbour.iter().enumerate().map(|(f, &c)| (f as u32, c));
        for (entry, c) in owned.chain(neighbours).rev() {
            at[c as usize] -= 1;
            out[at[c as usize] as usize] = entry;
        }
        (at, out)
    }
}

/// The bit of a `cell_faces` entry that says the cell owns the face; face numbers lie below it.
const OWNED: u32 = 1 << 31;

fn patches(path: &Path, data: &[u8], n_faces: usize) -> Result<Vec<Patch>> {
    let mut p = Parser::new(path, data)?;
    // polyBoundaryMesh: N ( name { type ...; nFaces n; startFace s; } ... ), parsed as entries inside.
    let t = p.entries_in_list()?;
    let mut out = Vec::new();
    for (name, v) in t {
        let Some(d) = &v.dict else { continue };
        let num = |k: &str| find(d, k).and_then(|v| v.numbers.first().copied()).filter(|n| *n >= 0.0 && n.fract() == 0.0).map(|n| n as usize);
        let (Some(start), Some(count)) = (num("startFace"), num("nFaces")) else {
            return Err(p.error(format!("patch '{name}' lacks startFace or nFaces")));
        };
        if start.checked_add(count).is_none_or(|e| e > n_faces) {
            return Err(p.error(format!("patch '{name}' (faces {start}..{}) is past the mesh's {n_faces} faces", start.saturating_add(count))));
        }
        let kind = find(d, "type").and_then(|v| v.word(0)).unwrap_or("");
        out.push(Patch { name, valueless: kind.starts_with("processor") || kind == "empty", start, count });
    }
    Ok(out)
}

/// The VTK cell a recognised shape is.
fn vtk_code(shape: Shape) -> u8 {
    match shape {
        Shape::Tet => VTK_TETRA,
        Shape::Hex => VTK_HEXAHEDRON,
        Shape::Wedge => VTK_WEDGE,
        _ => VTK_PYRAMID,
    }
}

/// A case's time directory for each part, and the step's time.
fn step_dirs(path: &Path, parts: &[PathBuf], options: &ReadOptions) -> Result<Option<(f64, Vec<PathBuf>)>> {
    let all = times(&parts[0]);
    if all.is_empty() {
        return match options.step {
            super::TimeStep::First => Ok(None),
            _ => Err(Error::Usage(format!("{}: the case has no time directories, so --time and --step do not apply", path.display()))),
        };
    }
    let t: Vec<f64> = all.iter().map(|s| s.0).collect();
    let k = options.step.pick(&t).ok_or_else(|| options.step.past_the_end(path, t.len()))?;
    let name = all[k].1.file_name().expect("a directory").to_os_string();
    Ok(Some((all[k].0, parts.iter().map(|p| p.join(&name)).collect())))
}

pub fn read(path: &Path, selection: &FieldSelection, options: ReadOptions) -> Result<RawMesh> {
    let case = case_dir(path);
    let parts = parts(&case)?;
    let step = step_dirs(path, &parts, &options)?;
    let mut meshes = Vec::with_capacity(parts.len());
    for (k, part) in parts.iter().enumerate() {
        let time = step.as_ref().map(|s| s.1[k].as_path());
        let mut mesh = PolyMesh::parse(MeshFiles::of(part, time))?;
        if parts.len() > 1 {
            let addressing = part.join("constant/polyMesh/pointProcAddressing");
            if let Ok(data) = read_file(&addressing) {
                let ids = labels(&addressing, &data)?;
                if ids.len() != mesh.points.len() {
                    return Err(Error::format(&addressing, None, format!("{} point numbers for {} points", ids.len(), mesh.points.len())));
                }
                mesh.global_ids = Some(ids);
            }
        }
        meshes.push(mesh);
    }
    let fields = match &step {
        Some((_, dirs)) => FieldFiles::list(dirs)?,
        None => FieldFiles::default(),
    };
    let mut raw = assemble(&mut meshes)?;
    raw.fields_from(&meshes, &fields, selection, options.foam_cell_data)?;
    if let Some((time, _)) = step {
        raw.raw.metadata.push(("TimeValue".into(), vec![time]));
    }
    if parts.len() > 1 {
        raw.raw.warnings.push(format!("decomposed case: {} processors read as pieces and welded ({} shared points)", parts.len(), raw.raw.welded_points));
    }
    Ok(raw.raw)
}

/// A case from bytes, for the fuzz targets: `points`, `faces`, `owner`, `neighbour`, `boundary` and a
/// `volScalarField` or `volVectorField`, joined by `inputs::FILE_SEPARATOR` (missing ones empty), read
/// with the field kept per cell.
pub fn parse(data: &[u8]) -> Result<RawMesh> {
    let mut parts = super::inputs::split_files(data).into_iter();
    let mut next = |name: &str| MeshFile { path: PathBuf::from(format!("input/{name}")), bytes: Some(parts.next().unwrap_or_default().to_vec()) };
    let files = MeshFiles { points: next("points"), faces: next("faces"), owner: next("owner"), neighbour: next("neighbour"), boundary: Some(next("boundary")) };
    let (field_path, field) = next("0/f").load()?;
    let mut mesh = PolyMesh::parse(files)?;
    let mut assembled = assemble(std::slice::from_mut(&mut mesh))?;
    if !field.is_empty() {
        let width = match Parser::new(&field_path, &field)?.header.class.as_str() {
            "volVectorField" => 3,
            _ => 1,
        };
        let values = field_values(&field_path, &field, &mesh, width)?;
        let scalar = crate::mesh::raw_mesh::tuples_to_scalar(values.cells.into_iter(), width);
        assembled.raw.fields.push(crate::mesh::raw_mesh::RawField { name: "f".into(), association: Association::Cell, components: width, values: scalar });
    }
    Ok(assembled.raw)
}

/// The whole case as one cell soup, with what the fields need to follow it.
struct Assembled {
    raw: RawMesh,
    /// Each part's points' numbers in `raw.points`.
    point_at: Vec<PointNumbers>,
}

/// A part's points' numbers in the soup: none kept for a single part, whose points keep theirs.
struct PointNumbers(Vec<u32>);

impl PointNumbers {
    fn of(&self, v: u32) -> u32 {
        if self.0.is_empty() {
            v
        } else {
            self.0[v as usize]
        }
    }
}

/// The parts' cells as one soup. Their points move into it (a single part's without a copy).
fn assemble(meshes: &mut [PolyMesh]) -> Result<Assembled> {
    let mut raw = RawMesh::default();
    let mut by_id: HashMap<u32, u32> = HashMap::new();
    let mut by_position: HashMap<[u64; 3], u32> = HashMap::new();
    let mut point_at = Vec::with_capacity(meshes.len());
    let mut total = 0usize;
    let parts = meshes.len();
    for m in meshes.iter_mut() {
        let points = std::mem::take(&mut m.points);
        total += points.len();
        if parts == 1 {
            point_at.push(PointNumbers(Vec::new()));
            raw.points = points;
            continue;
        }
        let mut at = Vec::with_capacity(points.len());
        for (i, p) in points.iter().enumerate() {
            let next = point_index(raw.points.len() as u64);
            let slot = match &m.global_ids {
                Some(ids) => *by_id.entry(ids[i]).or_insert(next),
                None => *by_position.entry(p.map(f64::to_bits)).or_insert(next),
            };
            if slot == next {
                raw.points.push(*p);
            }
            at.push(slot);
        }
        point_at.push(PointNumbers(at));
    }
    raw.welded_points = total - raw.points.len();
    // Room for every cell up front (a hexahedron's 8 corners each; polyhedra grow it): grown by
    // doubling, each array leaves its smaller predecessors freed in the heap.
    let cells: usize = meshes.iter().map(|m| m.cells).sum();
    raw.cell_types.reserve_exact(cells);
    raw.cell_offsets.reserve_exact(cells + 1);
    raw.connectivity.reserve(cells * 8);
    for (m, at) in meshes.iter_mut().zip(&point_at) {
        let (offsets, faces) = m.cell_faces();
        m.drop_interior_owners();
        assemble_cells(m, at, &offsets, &faces, &mut raw);
        m.keep_patch_faces();
    }
    Ok(Assembled { raw, point_at })
}

/// One part's cells into the soup.
fn assemble_cells(m: &PolyMesh, at: &PointNumbers, offsets: &[u32], faces: &[u32], raw: &mut RawMesh) {
    use rayon::prelude::*;
    // Cells are recognised in parallel, a block at a time (bounded extra memory), and appended in order.
    const BLOCK: usize = 1 << 16;
    let flat = flat_quads(m, at, &raw.points);
    let is_flat = |face: u32| flat[face as usize / 64] >> (face % 64) & 1 != 0;
    for start in (0..m.cells).step_by(BLOCK) {
        let cells: Vec<Cell> = (start..(start + BLOCK).min(m.cells))
            .into_par_iter()
            .map_init(Vec::new, |stream, c| {
                stream.clear();
                stream.push(offsets[c + 1] - offsets[c]);
                let cell_faces = &faces[offsets[c] as usize..offsets[c + 1] as usize];
                for &entry in cell_faces {
                    let (face, owned) = (m.face((entry & !OWNED) as usize), entry & OWNED != 0);
                    stream.push(face.len() as u32);
                    let global = |v: &u32| at.of(*v);
                    if owned {
                        stream.extend(face.iter().map(global));
                    } else {
                        stream.extend(face.iter().rev().map(global));
                    }
                }
                match polyhedron::recognise_stream(&raw.points, stream, |k| is_flat(cell_faces[k] & !OWNED)) {
                    Some(c) => Cell::Standard(polyhedron::oriented(c, &raw.points)),
                    None => Cell::Polyhedron(stream.to_vec()),
                }
            })
            .collect();
        for c in cells {
            match c {
                Cell::Standard(s) => raw.push_cell(vtk_code(s.shape), s.corners().iter().copied()),
                Cell::Polyhedron(stream) => raw.push_cell(POLYHEDRON, stream),
            }
        }
    }
}

/// One cell from its outward faces: the standard cell they make, else a polyhedron (its face stream;
/// a malformed one, of fewer than four faces say, is reported by `build`, naming the cell).
enum Cell {
    Standard(polyhedron::Standard),
    Polyhedron(Vec<u32>),
}

/// One bit a face: whether it is a quad whose fan is flat (`polyhedron::fan_is_flat`, in the global
/// numbering both its cells see), worked out once a face rather than once for each of its cells.
fn flat_quads(m: &PolyMesh, at: &PointNumbers, points: &[[f64; 3]]) -> Vec<u64> {
    use rayon::prelude::*;
    let faces = m.face_offsets.len() - 1;
    (0..faces.div_ceil(64))
        .into_par_iter()
        .map(|word| {
            let mut bits = 0u64;
            for f in word * 64..(word * 64 + 64).min(faces) {
                let face = m.face(f);
                if face.len() == 4 && polyhedron::fan_is_flat(points, &[0, 1, 2, 3].map(|k| at.of(face[k]))) {
                    bits |= 1 << (f % 64);
                }
            }
            bits
        })
        .collect()
}

/// The field files of a time step: (name, components) and each part's file.
#[derive(Default)]
struct FieldFiles {
    fields: Vec<(String, usize)>,
    dirs: Vec<PathBuf>,
}

impl FieldFiles {
    fn list(dirs: &[PathBuf]) -> Result<FieldFiles> {
        let mut fields = Vec::new();
        let mut names: Vec<PathBuf> = std::fs::read_dir(&dirs[0]).map_err(|e| Error::io(&dirs[0], e))?.flatten().map(|e| e.path()).filter(|p| p.is_file()).collect();
        names.sort();
        for file in names {
            let name = file.file_name().and_then(|n| n.to_str()).unwrap_or("").trim_end_matches(".gz").to_string();
            let Ok(data) = read_head(&dirs[0].join(&name)) else { continue };
            let Ok(p) = Parser::new(&file, &data) else { continue };
            let components = match p.header.class.as_str() {
                "volScalarField" => 1,
                "volVectorField" => 3,
                _ => continue,
            };
            fields.push((name, components));
        }
        Ok(FieldFiles { fields, dirs: dirs.to_vec() })
    }
}

/// A field's values on one part: its cells' and its patches' (patch name -> one tuple per face).
struct PartValues {
    cells: Vec<f64>,
    patches: Vec<(String, Vec<f64>)>,
}

fn field_values(path: &Path, data: &[u8], mesh: &PolyMesh, width: usize) -> Result<PartValues> {
    let (cells, patches) = (mesh.cells, &mesh.patches);
    let mut p = Parser::new(path, data)?;
    let mut entries = p.entries()?;
    // Each value is taken out of its entry (not copied: the internal field is a load's third
    // largest array); a patch is looked up once.
    let tuples = |v: &mut foam_file::Value, n: usize, what: &str| -> Result<Vec<f64>> {
        let uniform = v.word(0) == Some("uniform");
        let given: Vec<f64> = match v.list.take() {
            Some(l) => l.values,
            None => std::mem::take(&mut v.numbers),
        };
        if uniform {
            if given.len() != width {
                return Err(Error::format(path, None, format!("{what}: a uniform value of {} numbers; this field has {width} components", given.len())));
            }
            return Ok(given.iter().copied().cycle().take(n * width).collect());
        }
        if given.len() != n * width {
            return Err(Error::format(path, None, format!("{what}: {} numbers for {n} values of {width} components", given.len())));
        }
        Ok(given)
    };
    let internal = find_mut(&mut entries, "internalField").ok_or_else(|| Error::format(path, None, "no internalField"))?;
    let cells = tuples(internal, cells, "internalField")?;
    let mut out = Vec::new();
    if let Some(bf) = find_mut(&mut entries, "boundaryField").and_then(|v| v.dict.as_mut()) {
        for patch in patches.iter().filter(|p| !p.valueless) {
            let value = find_mut(bf, &patch.name).and_then(|v| v.dict.as_mut()).and_then(|d| find_mut(d, "value"));
            let faces = match value {
                Some(v) => tuples(v, patch.count, &format!("patch '{}'", patch.name))?,
                // No value (zeroGradient and the like): each face takes its cell's.
                None => (patch.start..patch.start + patch.count).flat_map(|f| cells[mesh.owner_of(f) as usize * width..][..width].to_vec()).collect(),
            };
            out.push((patch.name.clone(), faces));
        }
    }
    Ok(PartValues { cells, patches: out })
}

fn find_mut<'a>(entries: &'a mut [(String, foam_file::Value)], key: &str) -> Option<&'a mut foam_file::Value> {
    entries.iter_mut().find(|(k, _)| k == key).map(|(_, v)| v)
}

impl Assembled {
    fn fields_from(&mut self, meshes: &[PolyMesh], files: &FieldFiles, selection: &FieldSelection, cell_data: bool) -> Result<()> {
        for (name, width) in &files.fields {
            let association = if cell_data { Association::Cell } else { Association::Point };
            let wants = selection.wants(name);
            self.raw.available_fields.push((name.clone(), association));
            if !wants {
                continue;
            }
            let mut parts = Vec::with_capacity(meshes.len());
            for (m, dir) in meshes.iter().zip(&files.dirs) {
                let path = dir.join(name);
                parts.push(field_values(&path, &read_file(&path)?, m, *width)?);
            }
            let values = if cell_data { parts.iter().flat_map(|p| p.cells.iter().copied()).collect() } else { self.to_points(meshes, &parts, *width) };
            let scalar = crate::mesh::raw_mesh::tuples_to_scalar(values.into_iter(), *width);
            self.raw.fields.push(crate::mesh::raw_mesh::RawField { name: name.clone(), association, components: *width, values: scalar });
        }
        Ok(())
    }

    /// Cell values to points (see the module's comment): inverse-distance weights from the cell
    /// centres, then the boundary patches' face values where given.
    fn to_points(&self, meshes: &[PolyMesh], parts: &[PartValues], width: usize) -> Vec<f64> {
        let n = self.raw.points.len();
        let (mut sum, mut weight) = (vec![0.0; n * width], vec![0.0; n]);
        let point = |i: u32| glam::DVec3::from_array(self.raw.points[i as usize]);
        let (mut cell, mut buffer) = (0, Vec::new());
        for values in parts {
            for v in values.cells.chunks_exact(width) {
                let corners = self.corners(cell, &mut buffer);
                let centre = corners.iter().map(|&c| point(c)).sum::<glam::DVec3>() / corners.len() as f64;
                for &c in corners {
                    let w = 1.0 / (point(c) - centre).length().max(f64::MIN_POSITIVE);
                    weight[c as usize] += w;
                    for k in 0..width {
                        sum[c as usize * width + k] += w * v[k];
                    }
                }
                cell += 1;
            }
        }
        let (mut bsum, mut bcount) = (vec![0.0; n * width], vec![0u32; n]);
        for ((m, values), at) in meshes.iter().zip(parts).zip(&self.point_at) {
            for (name, face_values) in &values.patches {
                let patch = m.patches.iter().find(|p| &p.name == name).expect("read from this part's patches");
                for (f, v) in (patch.start..patch.start + patch.count).zip(face_values.chunks_exact(width)) {
                    for &p in m.face(f) {
                        let g = at.of(p) as usize;
                        bcount[g] += 1;
                        for k in 0..width {
                            bsum[g * width + k] += v[k];
                        }
                    }
                }
            }
        }
        for (i, s) in sum.iter_mut().enumerate() {
            let p = i / width;
            *s = if bcount[p] > 0 {
                bsum[i] / bcount[p] as f64
            } else if weight[p] > 0.0 {
                *s / weight[p]
            } else {
                0.0
            };
        }
        sum
    }

    /// A cell's corners: its nodes, or a polyhedron's distinct corners (put in `buffer`).
    fn corners<'a>(&'a self, cell: usize, buffer: &'a mut Vec<u32>) -> &'a [u32] {
        let nodes = self.raw.cell(cell);
        if self.raw.cell_types[cell] != POLYHEDRON {
            return nodes;
        }
        *buffer = polyhedron::faces(nodes).map(|f| polyhedron::corners(&f)).unwrap_or_default();
        buffer
    }
}

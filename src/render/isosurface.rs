//! Isosurface extraction as `tetvr iso` runs it: Marching Tetrahedra over every tet, or over an
//! interval tree's candidates, on the CPU or the GPU (the same surface), with its statistics.

use super::backend::Backend;
use crate::iso::interval_tree::tet_intervals;
use crate::iso::{extract, IntervalTree, IsoSurface};
use crate::{Association, Error, Result, TetMesh};
use serde::Serialize;
use web_time::Instant;

/// Isovalues from which building the interval tree pays for itself: the build costs about 1.5, 3.6
/// and 6.4 full scans at 98k, 976k and 5M tets, and each indexed query saves 10-90% of a scan, more
/// the fewer cells the isovalue crosses.
pub const INDEX_PAYS_FROM: usize = 8;

/// How an extraction runs.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct IsoOptions {
    /// Extract from an interval tree's candidates (CPU only) [default: only from `INDEX_PAYS_FROM` isovalues].
    pub index: bool,
    /// Extract this many times and keep the fastest (for timing) [default: once].
    pub repeat: u32,
    /// A second point field carried per vertex (for colouring).
    pub colour_by: Option<String>,
}

impl IsoOptions {
    /// What in these options runs on the CPU only for `isovalues` values, if anything.
    pub fn cpu_only(&self, isovalues: usize) -> Option<&'static str> {
        if self.index {
            Some("--index (the interval tree)")
        } else if isovalues > crate::layout::MAX_GPU_ISOVALUES {
            Some("extracting more than 256 isovalues at once")
        } else {
            None
        }
    }
}

/// What an extraction did.
#[derive(Debug, Clone, Serialize)]
pub struct IsoStats {
    pub backend: &'static str,
    pub triangles: usize,
    pub vertices: usize,
    pub ms: f64,
    /// Extracted from interval-tree candidates (else by a scan of every tet).
    pub indexed: bool,
    /// Interval-tree build (not part of ms: built once per mesh and field); 0 without the tree.
    pub index_ms: f64,
    /// Tets visited, summed over the isovalues: the candidates, or every tet per isovalue.
    pub candidate_tets: usize,
    pub closed: bool,
    pub area: f64,
    pub isovalues: Vec<f32>,
    /// The GPU's own statistics, on the GPU.
    #[serde(flatten)]
    pub gpu: Option<serde_json::Value>,
}

impl IsoOptions {
    /// The values of point field `field` and of the `colour_by` field: a missing field or a cell
    /// field is refused by name.
    pub fn fields<'m>(&self, mesh: &'m TetMesh, field: &str) -> Result<(&'m [f32], Option<&'m [f32]>)> {
        let values = mesh.field(field)?;
        if values.association == Association::Cell {
            return Err(Error::Usage(format!("field '{field}' is a cell field: isosurfaces need a point field (one value per vertex)")));
        }
        let colour = match &self.colour_by {
            Some(name) => {
                let f = mesh.field(name)?;
                if f.association == Association::Cell {
                    return Err(Error::Usage(format!("--colour-by field '{name}' is a cell field: give a point field")));
                }
                Some(f.values.as_slice())
            }
            None => None,
        };
        Ok((&values.values, colour))
    }
}

/// The isosurfaces of point field `field` at `isovalues` (each vertex keyed by its values: inside
/// is f >= isovalue), on `backend`.
///
/// ```
/// use tetvr::mesh::generate::{structured_grid, GridSplit};
/// use tetvr::render::{isosurface, Backend, IsoOptions};
/// let mesh = structured_grid([8, 8, 8], GridSplit::Five, |p| p.length() as f32);
/// let (sphere, stats) = isosurface(&mesh, "f", &[0.5], &IsoOptions::default(), &Backend::Cpu)?;
/// assert!(stats.closed && sphere.triangles.len() > 100);
/// # Ok::<(), tetvr::Error>(())
/// ```
pub fn isosurface(mesh: &TetMesh, field: &str, isovalues: &[f32], options: &IsoOptions, backend: &Backend) -> Result<(IsoSurface, IsoStats)> {
    if isovalues.is_empty() {
        return Err(Error::Usage("no isovalues: give at least one".into()));
    }
    if let Some(v) = isovalues.iter().find(|v| !v.is_finite()) {
        return Err(Error::Usage(format!("isovalue {v}: give finite values")));
    }
    let (values, colour) = options.fields(mesh, field)?;
    if let Some(why) = options.cpu_only(isovalues.len()).filter(|_| backend.is_gpu()) {
        return Err(Error::Usage(format!("--backend gpu: {why} runs on the CPU only; use --backend cpu or auto")));
    }
    let repeat = options.repeat.max(1) as usize;
    if let Some((surface, ms, gpu)) = backend.iso(mesh, values, isovalues, colour, repeat)? {
        let visited = mesh.tet_count() * isovalues.len();
        let stats = IsoStats::of(&surface, backend.name(), ms, (false, 0.0), visited, isovalues, Some(gpu));
        return Ok((surface, stats));
    }
    let indexed = options.index || isovalues.len() >= INDEX_PAYS_FROM;
    let start = Instant::now();
    let tree = indexed.then(|| IntervalTree::build(&tet_intervals(mesh, values)));
    let index_ms = if indexed { start.elapsed().as_secs_f64() * 1e3 } else { 0.0 };
    let candidates: Option<Vec<Vec<u32>>> = tree.map(|tree| {
        isovalues
            .iter()
            .map(|&v| {
                let mut c = Vec::new();
                tree.query(v, &mut c);
                c
            })
            .collect()
    });
    let mut best = None;
    for _ in 0..repeat {
        let start = Instant::now();
        let surface = extract(mesh, values, isovalues, candidates.as_deref(), colour);
        let ms = start.elapsed().as_secs_f64() * 1e3;
        if best.as_ref().is_none_or(|b: &(IsoSurface, f64)| ms < b.1) {
            best = Some((surface, ms));
        }
    }
    let (surface, ms) = best.expect("at least one extraction");
    let visited = candidates.as_ref().map_or(mesh.tet_count() * isovalues.len(), |c| c.iter().map(Vec::len).sum());
    let stats = IsoStats::of(&surface, backend.name(), ms, (indexed, index_ms), visited, isovalues, None);
    Ok((surface, stats))
}

impl IsoStats {
    /// The statistics of `surface`, extracted in `ms` on `backend`.
    #[allow(clippy::too_many_arguments)]
    pub fn of(surface: &IsoSurface, backend: &'static str, ms: f64, (indexed, index_ms): (bool, f64), candidate_tets: usize, isovalues: &[f32], gpu: Option<serde_json::Value>) -> IsoStats {
        IsoStats {
            backend,
            triangles: surface.triangles.len(),
            vertices: surface.positions.len(),
            ms,
            indexed,
            index_ms,
            candidate_tets,
            closed: surface.is_closed(),
            area: surface.area(),
            isovalues: isovalues.to_vec(),
            gpu,
        }
    }
}

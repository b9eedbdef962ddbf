//! Cell projection (Shirley–Tuchman) on the CPU: every tet is projected, split into 3 or 4 triangles
//! around its thick vertex (`classify`), put in visibility order (`order`), and rasterized with exact
//! coverage into screen tiles (`raster`), each covered pixel taking one pre-integrated segment, composited
//! front to back. The segments are the ones the ray caster integrates, so with an exact order the two
//! methods agree to rounding.
//!
//! Parallel with rayon: tets are binned into 64 x 64 pixel tiles in visibility order (chunks of the
//! order bin in parallel, each tile then reads the chunks in order), and tiles are drawn in parallel.
//! Builds only what the sort needs: the face adjacency for MPVO, nothing for the centroid sort.

pub mod classify;
pub mod context;
pub mod order;
pub mod raster;
pub mod screen;

use crate::camera::Camera;
use crate::image::Image;
use crate::mesh::feature_edges::FEATURE_ANGLE_DEG;
use crate::mesh::{Association, FaceAdjacency, FeatureEdges, TetMesh};
use crate::optics::context::{ContextKind, ContextLayer, PixelFootprint};
use crate::optics::iso_normals::IsoNormals;
use crate::optics::{Integrator, IsoLayer};
use crate::Result;
use crate::optics::PreintegrationTable;
use crate::raycast::{EmptySpaceMode, EmptySpaceStats, HiddenTets};
use classify::{classify, Class};
use context::{FaceContext, Facing};
use glam::Vec3;
pub use order::{OrderStats, VisibilityGraph, VisibilitySort};
pub use raster::Interpolation;
use raster::{ClippedTet, Shading, TetSurface, Tile};
use rayon::prelude::*;
use screen::{ScreenTransform, ScreenVertex};
use std::sync::Arc;
use web_time::Instant;

#[derive(Debug, Clone)]
pub struct ProjectSettings {
    pub interpolation: Interpolation,
    /// Stop compositing into a pixel once its opacity reaches this (1.0 = never).
    pub early_termination: f64,
    /// Gradient shading (`optics::shading`) for this view, or unlit.
    pub shading: Option<crate::optics::shading::Shading>,
    /// With shading: the light's transmittance at each vertex, or full light (`LightSource`;
    /// projection takes no traced light: the reference ray casts).
    pub light: crate::raycast::LightSource,
}

impl Default for ProjectSettings {
    fn default() -> Self {
        ProjectSettings { interpolation: Interpolation::Perspective, early_termination: crate::optics::tolerance::DEFAULT_EARLY_TERMINATION, shading: None, light: crate::raycast::LightSource::Full }
    }
}

#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct ProjectStats {
    /// The frame: projection, sort and drawing (not `setup_ms`).
    pub ms: f64,
    /// Building the face adjacency (MPVO only), once per mesh.
    pub setup_ms: f64,
    /// Vertices to the screen.
    pub project_ms: f64,
    #[serde(flatten)]
    pub order: OrderStats,
    /// Binning, classification, rasterization and compositing.
    pub draw_ms: f64,
    pub tets: u64,
    /// Tets behind the eye.
    pub culled_tets: u64,
    /// Tets that cover no pixel centre.
    pub empty_tets: u64,
    /// Tets crossing the near plane or far off screen, drawn by exact per-pixel ray clipping.
    pub clipped_tets: u64,
    pub three_triangle_tets: u64,
    pub four_triangle_tets: u64,
    /// Tets seen as a line or a point (all four faces edge-on): no area, nothing to draw.
    pub flat_tets: u64,
    /// Tets with a face seen edge-on or an edge seen end-on (some triangle of zero area).
    pub degenerate_tets: u64,
    pub fragments: u64,
    pub million_tets_per_s: f64,
    /// Mesh, adjacency, visibility graph, screen vertices, order and bins, plus the table, per tet.
    pub bytes_per_tet: f64,
    /// Where the tets the transfer function hides were left out (`Projector::with_empty_space`;
    /// they count as `empty_tets`).
    pub empty_space: Option<EmptySpaceStats>,
}

pub struct Projector<'a> {
    mesh: &'a TetMesh,
    field: &'a crate::Field,
    isos: Vec<IsoLayer>,
    /// How the isosurfaces are shaded: one normal per tet, or the vertex gradients.
    iso_normals: IsoNormals,
    context: ContextKind,
    /// Built for `ContextKind::Outline` only.
    feature_edges: Option<FeatureEdges>,
    sort: VisibilitySort,
    /// With the adjacency: whether the mesh is convex (then no gap constraints are needed).
    adjacency: Option<(Arc<FaceAdjacency>, bool)>,
    /// The tets the transfer function hides, left out of the bins.
    empty_space: Option<(HiddenTets, EmptySpaceStats)>,
    setup_ms: f64,
}

const TILE: u32 = 64;
/// Marks a binned tet with a vertex off screen (drawn by the exact per-pixel path).
pub(crate) const CLIPPED: u32 = 1 << 31;
/// Marks a binned tet of a visibility cycle (its fragments are sorted per pixel with the cycle's).
const CYCLE: u32 = 1 << 30;
/// A binned entry's tet.
const TET: u32 = CYCLE - 1;

/// The tets of the order's visibility cycles, sorted.
struct CycleCells(Vec<u32>);

impl CycleCells {
    fn new(order: &[u32], blocks: &[std::ops::Range<usize>]) -> CycleCells {
        let mut cells: Vec<u32> = blocks.iter().flat_map(|b| order[b.clone()].iter().copied()).collect();
        cells.sort_unstable();
        CycleCells(cells)
    }

    fn contains(&self, t: u32) -> bool {
        !self.0.is_empty() && self.0.binary_search(&t).is_ok()
    }
}

/// Per-chunk binning counts: culled, empty, clipped.
type BinCounts = [u64; 3];

/// The order binned into tiles (`Projector::bin_order`): per chunk of the order, each tile's tets, and
/// the culled, empty and clipped counts over all chunks.
pub(crate) struct Binned {
    pub chunks: Vec<Vec<Vec<u32>>>,
    pub counts: BinCounts,
}

impl Binned {
    /// Tet entries over all tiles (a tet in several tiles counts in each).
    pub fn entries(&self) -> usize {
        self.chunks.iter().map(|bins| bins.iter().map(Vec::len).sum::<usize>()).sum()
    }
}

/// A frame's screen vertices and visibility order (`Projector::prepare`).
pub(crate) struct Prepared {
    pub view: ScreenTransform,
    pub screen: Vec<ScreenVertex>,
    pub ordered: Ordered,
    pub project_ms: f64,
}

/// A visibility order (`Projector::order`): the tets front to back; the visibility cycles in it,
/// each a block of the order drawn with its fragments sorted per pixel; the statistics; the
/// visibility graph's bytes; and, for the GPU projector, the relations inside each block that its
/// own order violates (what a drawing without the per-pixel sort gets wrong).
pub(crate) struct Ordered {
    pub order: Vec<u32>,
    pub blocks: Vec<std::ops::Range<usize>>,
    pub stats: OrderStats,
    pub graph_bytes: usize,
    #[cfg(feature = "gpu")]
    pub block_conflicts: Vec<u64>,
}

fn adjacency_and_convexity(mesh: &TetMesh) -> Result<(Arc<FaceAdjacency>, bool)> {
    let adjacency = Arc::new(FaceAdjacency::build(mesh)?);
    let convex = crate::mesh::convexity::is_convex(mesh, &adjacency);
    Ok((adjacency, convex))
}

impl<'a> Projector<'a> {
    /// A projector for one field; MPVO builds the face adjacency, the centroid sort builds nothing.
    pub fn new(mesh: &'a TetMesh, field_name: &str, sort: VisibilitySort) -> Result<Projector<'a>> {
        Projector::with_adjacency(mesh, field_name, sort, None)
    }

    /// The same, taking the mesh's face adjacency where the caller has already built it (kept for a
    /// centroid sort too, which then counts its order conflicts).
    pub fn with_adjacency(mesh: &'a TetMesh, field_name: &str, sort: VisibilitySort, adjacency: Option<Arc<FaceAdjacency>>) -> Result<Projector<'a>> {
        if mesh.tet_count() > TET as usize {
            return Err(crate::Error::Usage(format!("{} tets: projection handles at most 2^30 - 1", mesh.tet_count())));
        }
        let field = mesh.field(field_name)?;
        let start = Instant::now();
        let adjacency = match (sort, adjacency) {
            (_, Some(a)) => {
                let convex = crate::mesh::convexity::is_convex(mesh, &a);
                Some((a, convex))
            }
            (VisibilitySort::Mpvo, None) => Some(adjacency_and_convexity(mesh)?),
            (VisibilitySort::Centroid, None) => None,
        };
        Ok(Projector { mesh, field, isos: Vec::new(), iso_normals: IsoNormals::Flat, context: ContextKind::None, feature_edges: None, sort, adjacency, empty_space: None, setup_ms: start.elapsed().as_secs_f64() * 1e3 })
    }

    /// Draw these isosurfaces of the (point) field inside the volume, as the ray caster does.
    pub fn with_isosurfaces(mut self, isos: Vec<IsoLayer>) -> Result<Self> {
        crate::optics::iso_layer::check_isosurfaces(&isos, self.field)?;
        self.isos = isos;
        Ok(self)
    }

    /// Shade the isosurfaces by these normals (`optics::iso_normals`) [default: flat, one per tet].
    pub fn with_iso_normals(mut self, normals: IsoNormals) -> Result<Self> {
        crate::optics::iso_normals::check(&normals, self.mesh)?;
        self.iso_normals = normals;
        Ok(self)
    }

    pub fn iso_normals(&self) -> &IsoNormals {
        &self.iso_normals
    }

    /// Also build the adjacency for a centroid sort, to count the visibility relations it violates.
    pub fn with_conflict_count(self) -> Result<Self> {
        self.ensure_adjacency()
    }

    fn ensure_adjacency(mut self) -> Result<Self> {
        if self.adjacency.is_none() {
            let start = Instant::now();
            self.adjacency = Some(adjacency_and_convexity(self.mesh)?);
            self.setup_ms += start.elapsed().as_secs_f64() * 1e3;
        }
        Ok(self)
    }

    /// Draw the mesh's boundary as context (`--context`, `optics::context`) as the ray caster does: it
    /// needs the adjacency (built here for a centroid sort) and, for an outline, the feature edges.
    pub fn with_context(mut self, kind: ContextKind) -> Result<Self> {
        if kind == ContextKind::None {
            return Ok(self);
        }
        self = self.ensure_adjacency()?;
        if kind == ContextKind::Outline {
            let start = Instant::now();
            let adjacency = &self.adjacency.as_ref().expect("built above").0;
            self.feature_edges = Some(FeatureEdges::build(self.mesh, adjacency, FEATURE_ANGLE_DEG));
            self.setup_ms += start.elapsed().as_secs_f64() * 1e3;
        }
        self.context = kind;
        Ok(self)
    }

    /// Leave out the tets `table` makes transparent and no isosurface crosses, as `mode` says
    /// (`raycast::empty_space`); after the isosurfaces and the context. Not with a context layer,
    /// which is drawn on hidden tets' boundary faces too.
    pub fn with_empty_space(mut self, table: &PreintegrationTable, mode: EmptySpaceMode) -> Self {
        if self.context == ContextKind::None {
            self.empty_space = HiddenTets::build(self.mesh, self.field, table, &self.isos, mode);
        }
        self
    }

    pub fn empty_space(&self) -> Option<&EmptySpaceStats> {
        self.empty_space.as_ref().map(|(_, s)| s)
    }

    /// The hidden tets' bits (`HiddenTets::words`), where some are left out.
    pub fn hidden_words(&self) -> Option<&[u32]> {
        self.empty_space.as_ref().map(|(h, _)| h.words())
    }

    fn face_context<'v>(&'v self, camera: &Camera, view: &'v ScreenTransform, max_alpha: f64) -> Option<FaceContext<'v>> {
        let layer = match (self.context, &self.feature_edges) {
            (ContextKind::Surface, _) => ContextLayer::Surface,
            (ContextKind::Outline, Some(edges)) => ContextLayer::Outline { edges, footprint: PixelFootprint::of(camera) },
            _ => return None,
        };
        let adjacency = &self.adjacency.as_ref()?.0;
        Some(FaceContext { layer, mesh: self.mesh, adjacency, view, max_alpha })
    }

    fn scalars(&self, t: usize, ids: [u32; 4]) -> [f32; 4] {
        match self.field.association {
            Association::Point => ids.map(|v| self.field.values[v as usize]),
            Association::Cell => [self.field.values[t]; 4],
        }
    }

    /// Render; `progress` is told how many pixels each finished tile holds. Tiles started after
    /// `progress` cancels stay empty (the caller then discards the picture).
    pub fn render(&self, camera: &Camera, integrator: Integrator, settings: ProjectSettings, progress: &dyn crate::progress::Progress) -> (Image, ProjectStats) {
        let start = Instant::now();
        let Prepared { view, screen, ordered, project_ms } = self.prepare(camera);
        let Ordered { order, blocks, stats: mut order_stats, graph_bytes, .. } = ordered;

        let draw_start = Instant::now();
        let (tiles_x, tiles_y) = (camera.width.div_ceil(TILE), camera.height.div_ceil(TILE));
        let cycles = CycleCells::new(&order, &blocks);
        let binned = self.bin_order(&order, &cycles, &screen, &view, TILE, tiles_x, tiles_y);
        let (columns, rows) = view.length_factors();
        let shading = Shading { integrator, isos: &self.isos, interpolation: settings.interpolation, perspective: view.perspective, max_alpha: settings.early_termination as f32, light: settings.shading, vertex_light: settings.light.per_vertex(), vertex_gradients: self.iso_normals.vertex_gradients() };
        let context = self.face_context(camera, &view, settings.early_termination);
        let tiles: Vec<(u32, Vec<[f32; 4]>, [u64; 5])> = (0..tiles_x * tiles_y)
            .into_par_iter()
            .map(|index| {
                let (x0, y0) = ((index % tiles_x) * TILE, (index / tiles_x) * TILE);
                let (width, height) = (TILE.min(camera.width - x0), TILE.min(camera.height - y0));
                let mut pixels = vec![[0f32; 4]; (width * height) as usize];
                let mut tile = Tile { x0, y0, width, height, pixels: &mut pixels, columns: &columns, rows: &rows, pending: Vec::new(), gradient: glam::DVec3::ZERO, light_field: None, surface: None, deferred: Vec::new() };
                let mut counts = [0u64; 5];
                if progress.cancelled() {
                    return (index, pixels, counts);
                }
                // Whether a run of cycle tets is being deferred: its fragments composite sorted per
                // pixel once the run ends in this tile's list. A per-pixel depth sort of any run of
                // the list is exact, so adjacent cycles may share one.
                let mut deferring = false;
                for bins in &binned.chunks {
                    for &entry in &bins[index as usize] {
                        let in_cycle = entry & CYCLE != 0;
                        if deferring && !in_cycle {
                            counts[3] += tile.flush_sorted(&shading, &view);
                        }
                        deferring = in_cycle;
                        self.draw(entry, &screen, &view, &mut tile, &shading, context.as_ref(), index, tiles_x, &mut counts);
                    }
                }
                if deferring {
                    counts[3] += tile.flush_sorted(&shading, &view);
                }
                progress.advance((width * height) as u64);
                (index, pixels, counts)
            })
            .collect();
        let mut image = Image::new(camera.width, camera.height);
        let mut counts = [0u64; 5];
        for (index, pixels, c) in tiles {
            let (x0, y0) = ((index % tiles_x) * TILE, (index / tiles_x) * TILE);
            image.put_tile(x0, y0, TILE.min(camera.width - x0), &pixels);
            for k in 0..5 {
                counts[k] += c[k];
            }
        }
        let draw_ms = draw_start.elapsed().as_secs_f64() * 1e3;
        let ms = start.elapsed().as_secs_f64() * 1e3;
        order_stats.order_conflicts = order_stats.order_conflicts.or_else(|| self.centroid_conflicts(&view, &screen, &order));
        let table_bytes = match integrator {
            Integrator::Table(t) => t.memory_bytes(),
            _ => 0,
        };
        let bytes = self.mesh.memory_bytes()
            + self.adjacency.as_ref().map_or(0, |a| a.0.memory_bytes())
            + self.feature_edges.as_ref().map_or(0, FeatureEdges::memory_bytes)
            + graph_bytes
            + std::mem::size_of_val(screen.as_slice())
            + order.len() * 4
            + binned.entries() * 4
            + self.empty_space.as_ref().map_or(0, |(h, _)| h.memory_bytes())
            + table_bytes;
        let tets = self.mesh.tet_count() as u64;
        let stats = ProjectStats {
            ms,
            setup_ms: self.setup_ms,
            project_ms,
            order: order_stats,
            draw_ms,
            tets,
            culled_tets: binned.counts[0],
            empty_tets: binned.counts[1],
            clipped_tets: binned.counts[2],
            three_triangle_tets: counts[0],
            four_triangle_tets: counts[1],
            flat_tets: counts[4],
            degenerate_tets: counts[2],
            fragments: counts[3],
            million_tets_per_s: tets as f64 / (ms * 1e3),
            bytes_per_tet: bytes as f64 / tets.max(1) as f64,
            empty_space: self.empty_space.as_ref().map(|(_, s)| s.clone()),
        };
        (image, stats)
    }

    /// The first half of every CPU frame: the screen vertices and the visibility order, timed.
    pub(crate) fn prepare(&self, camera: &Camera) -> Prepared {
        let (view, screen, project_ms) = self.screen_vertices(camera);
        let ordered = self.order(&view, &screen);
        Prepared { view, screen, ordered, project_ms }
    }

    /// Every vertex on the screen (the CPU's and the GPU's frames), and the milliseconds it took.
    pub(crate) fn screen_vertices(&self, camera: &Camera) -> (ScreenTransform, Vec<ScreenVertex>, f64) {
        let start = Instant::now();
        let view = ScreenTransform::new(camera, self.mesh.origin());
        let screen: Vec<ScreenVertex> = self.mesh.positions().par_iter().map(|p| view.vertex(Vec3::from_array(*p).as_dvec3())).collect();
        (view, screen, start.elapsed().as_secs_f64() * 1e3)
    }

    /// The visibility order (MPVO, its cycles as blocks, or centroid) on the CPU.
    pub(crate) fn order(&self, view: &ScreenTransform, screen: &[ScreenVertex]) -> Ordered {
        let sort_start = Instant::now();
        let mut stats = OrderStats::default();
        let mut graph_bytes = 0;
        #[cfg(feature = "gpu")]
        let mut block_conflicts = Vec::new();
        let (order, blocks) = match (self.sort, &self.adjacency) {
            (VisibilitySort::Mpvo, Some((adjacency, convex))) => {
                let graph = VisibilityGraph::build(self.mesh, adjacency, *convex, view, screen);
                graph_bytes = graph.memory_bytes();
                let (order, blocks) = graph.order(self.mesh, adjacency, view, &mut stats);
                #[cfg(feature = "gpu")]
                {
                    block_conflicts = graph.block_conflicts(adjacency, &order, &blocks);
                }
                (order, blocks)
            }
            _ => (order::centroid_order(self.mesh, view), Vec::new()),
        };
        stats.sort_ms = sort_start.elapsed().as_secs_f64() * 1e3;
        Ordered {
            order,
            blocks,
            stats,
            graph_bytes,
            #[cfg(feature = "gpu")]
            block_conflicts,
        }
    }

    /// The order this projector sorts by.
    pub fn sort(&self) -> VisibilitySort {
        self.sort
    }

    /// Whether it counts the order conflicts of a centroid sort (it has the adjacency).
    #[cfg(feature = "gpu")]
    pub(crate) fn counts_conflicts(&self) -> bool {
        self.sort == VisibilitySort::Centroid && self.adjacency.is_some()
    }

    /// For a centroid sort with the adjacency built: the visibility relations its order violates.
    pub(crate) fn centroid_conflicts(&self, view: &ScreenTransform, screen: &[ScreenVertex], order: &[u32]) -> Option<u64> {
        if self.sort != VisibilitySort::Centroid {
            return None;
        }
        self.adjacency.as_ref().map(|(adjacency, convex)| VisibilityGraph::build(self.mesh, adjacency, *convex, view, screen).conflicts(adjacency, order))
    }

    /// The mesh and the field it draws.
    pub fn mesh(&self) -> &'a TetMesh {
        self.mesh
    }

    pub fn field(&self) -> &'a crate::Field {
        self.field
    }

    /// With `--context`, what it draws and the boundary it is drawn on: the adjacency and, for an
    /// outline, the feature edges.
    pub fn context_boundary(&self) -> Option<(ContextKind, &FaceAdjacency, Option<&FeatureEdges>)> {
        let adjacency = &self.adjacency.as_ref()?.0;
        (self.context != ContextKind::None).then_some((self.context, adjacency.as_ref(), self.feature_edges.as_ref()))
    }

    /// The isosurfaces drawn inside the volume.
    pub fn isosurfaces(&self) -> &[IsoLayer] {
        &self.isos
    }

    pub fn setup_ms(&self) -> f64 {
        self.setup_ms
    }

    /// The host memory the projector holds (mesh, adjacency, feature edges), without a frame's.
    pub fn memory_bytes(&self) -> usize {
        self.mesh.memory_bytes() + self.adjacency.as_ref().map_or(0, |a| a.0.memory_bytes()) + self.feature_edges.as_ref().map_or(0, FeatureEdges::memory_bytes) + self.iso_normals.memory_bytes()
    }

    /// Bin the visibility order into `tile`-pixel square tiles, in parallel over chunks of the order (a
    /// tile draws chunk after chunk, so its tets stay in order), the cycles' tets marked.
    #[allow(clippy::too_many_arguments)]
    fn bin_order(&self, order: &[u32], cycles: &CycleCells, screen: &[ScreenVertex], view: &ScreenTransform, tile: u32, tiles_x: u32, tiles_y: u32) -> Binned {
        let chunk_len = order.len().div_ceil(4 * rayon::current_num_threads()).max(1);
        let binned: Vec<(Vec<Vec<u32>>, BinCounts)> = order.par_chunks(chunk_len).map(|chunk| self.bin(chunk, cycles, screen, view, tile, tiles_x, tiles_y)).collect();
        let counts = binned.iter().fold([0; 3], |acc, (_, c)| [acc[0] + c[0], acc[1] + c[1], acc[2] + c[2]]);
        Binned { chunks: binned.into_iter().map(|(bins, _)| bins).collect(), counts }
    }

    /// Bin one chunk of the order into `tile`-pixel square tiles (keeping the order within each tile);
    /// counts culled, empty and clipped tets.
    #[allow(clippy::too_many_arguments)]
    fn bin(&self, chunk: &[u32], cycles: &CycleCells, screen: &[ScreenVertex], view: &ScreenTransform, tile: u32, tiles_x: u32, tiles_y: u32) -> (Vec<Vec<u32>>, BinCounts) {
        let mut bins = vec![Vec::new(); (tiles_x * tiles_y) as usize];
        let mut counts = [0u64; 3];
        for &t in chunk {
            let placement = self.place(t, screen, view);
            counts[2] += placement.clipped as u64;
            let (x0, y0, x1, y1) = match placement.bounds {
                Bounds::Culled => {
                    counts[0] += 1;
                    continue;
                }
                Bounds::Empty => {
                    counts[1] += 1;
                    continue;
                }
                Bounds::Pixels(x0, y0, x1, y1) => (x0, y0, x1, y1),
            };
            let entry = t | if placement.clipped { CLIPPED } else { 0 } | if cycles.contains(t) { CYCLE } else { 0 };
            for ty in y0 / tile..=y1 / tile {
                for tx in x0 / tile..=x1 / tile {
                    bins[(ty * tiles_x + tx) as usize].push(entry);
                }
            }
        }
        (bins, counts)
    }

    /// Where tet `t` goes on the screen: behind the eye (culled), on no pixel centre or hidden (empty), or the
    /// inclusive pixel bounds of the centres it may cover; `clipped`: drawn by the exact per-pixel path
    /// (a vertex behind the near plane or outside the guard band; not counted when culled).
    pub(crate) fn place(&self, t: u32, screen: &[ScreenVertex], view: &ScreenTransform) -> Placement {
        if self.empty_space.as_ref().is_some_and(|(h, _)| h.contains(t as usize)) {
            return Placement { bounds: Bounds::Empty, clipped: false };
        }
        let ids = self.mesh.tets()[t as usize];
        let v = ids.map(|i| screen[i as usize]);
        if v.iter().any(|q| q.clipped != 0) {
            if v.iter().all(|q| (q.z as f64) < view.z_near) {
                return Placement { bounds: Bounds::Culled, clipped: false };
            }
            return Placement { bounds: Bounds::of(raster::clipped_bounds(&self.mesh.corners(t as usize), view)), clipped: true };
        }
        Placement { bounds: Bounds::of(pixel_bounds(&v, view)), clipped: false }
    }

    /// The tets with a clipped vertex and where they go, sorted by tet (the GPU binning reads these
    /// instead of bounding them in f32); empty when no screen vertex is clipped.
    #[cfg(feature = "gpu")]
    pub(crate) fn clipped_placements(&self, screen: &[ScreenVertex], view: &ScreenTransform) -> Vec<(u32, Placement)> {
        if !screen.par_iter().any(|q| q.clipped != 0) {
            return Vec::new();
        }
        let tets = self.mesh.tets();
        (0..tets.len() as u32).into_par_iter().filter(|&t| tets[t as usize].iter().any(|&i| screen[i as usize].clipped != 0)).map(|t| (t, self.place(t, screen, view))).collect()
    }

    /// Draw one binned tet into the tile, between its context faces when it has boundary faces; counts
    /// once per tet (in its first tile) its class (three, four, degenerate, flat: `counts` 0, 1, 2, 4),
    /// and every fragment (`counts[3]`).
    #[allow(clippy::too_many_arguments)]
    fn draw(&self, entry: u32, screen: &[ScreenVertex], view: &ScreenTransform, tile: &mut Tile, shading: &Shading, context: Option<&FaceContext>, index: u32, tiles_x: u32, counts: &mut [u64; 5]) {
        let t = (entry & TET) as usize;
        let ids = self.mesh.tets()[t];
        let s = self.scalars(t, ids);
        let context = context.filter(|c| c.on_boundary(t));
        if entry & CLIPPED != 0 {
            let clipped = ClippedTet::new(self.mesh.corners(t), s, view);
            if let Some(c) = context {
                c.draw_clipped_faces(t, &clipped, tile, Facing::Front);
            }
            tile.gradient = clipped.gradient;
            tile.light_field = self.light_field(t, shading, view);
            tile.surface = self.surface(t, s, shading);
            clipped.draw(tile, view, shading);
            counts[3] += self.flush_or_defer(entry, Some(&clipped), s, tile, shading, view);
            if let Some(c) = context {
                c.draw_clipped_faces(t, &clipped, tile, Facing::Back);
            }
            return;
        }
        if let Some(c) = context {
            c.draw_faces(t, screen, tile, Facing::Front);
        }
        if !shading.isos.is_empty() || shading.light.is_some() {
            tile.gradient = crate::iso::marching_tets::tet_gradient(self.mesh.corners(t), s);
        }
        tile.light_field = self.light_field(t, shading, view);
        tile.surface = self.surface(t, s, shading);
        let v = ids.map(|i| screen[i as usize]);
        let splat = classify(&v, ids, s, view.perspective);
        let first_tile = pixel_bounds(&v, view).is_some_and(|(x0, y0, _, _)| (y0 / TILE) * tiles_x + x0 / TILE == index);
        if first_tile {
            match splat.class {
                Class::Three => counts[0] += 1,
                Class::Four => counts[1] += 1,
                Class::Flat => counts[4] += 1,
            }
            counts[2] += splat.degenerate as u64;
        }
        for tri in &splat.triangles[..splat.count] {
            raster::draw_triangle(tile, tri, shading);
        }
        counts[3] += self.flush_or_defer(entry, None, s, tile, shading, view);
        if let Some(c) = context {
            c.draw_faces(t, screen, tile, Facing::Back);
        }
    }
}

impl Projector<'_> {
    /// With a vertex light, tet `t`'s light and ambient light (its vertices', linear in it).
    fn light_field(&self, t: usize, shading: &Shading, view: &ScreenTransform) -> Option<[ClippedTet; 2]> {
        let light = shading.vertex_light?;
        let (ids, corners) = (self.mesh.tets()[t], self.mesh.corners(t));
        Some([0, 1].map(|k| ClippedTet::new(corners, ids.map(|v| light[v as usize][k]), view)))
    }

    /// With smooth isosurfaces, tet `t`'s corners and vertex gradients (its scalars `s`).
    fn surface(&self, t: usize, s: [f32; 4], shading: &Shading) -> Option<TetSurface> {
        let gradients = shading.vertex_gradients.filter(|_| !shading.isos.is_empty())?;
        let ids = self.mesh.tets()[t];
        Some(TetSurface { corners: self.mesh.corners(t), gradients: ids.map(|v| crate::optics::iso_normals::at(gradients, v)), value0: s[0] as f64 })
    }

    /// Composite a tet's pending fragments, or, for a cycle's tet, hold them with the cycle's
    /// (its `clipped` form where it was drawn by the exact path; its scalars `s`). Returns the
    /// fragments composited.
    fn flush_or_defer(&self, entry: u32, clipped: Option<&ClippedTet>, s: [f32; 4], tile: &mut Tile, shading: &Shading, view: &ScreenTransform) -> u64 {
        if entry & CYCLE == 0 {
            return tile.flush(shading, view);
        }
        let corners = self.mesh.corners((entry & TET) as usize);
        let tet = clipped.copied().unwrap_or_else(|| ClippedTet::new(corners, s, view));
        tile.defer(tet, corners.iter().sum::<glam::DVec3>() * 0.25);
        0
    }
}

/// Where a tet goes (`Projector::place`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Placement {
    pub bounds: Bounds,
    pub clipped: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Bounds {
    Culled,
    Empty,
    /// Inclusive pixel bounds x0, y0, x1, y1.
    Pixels(u32, u32, u32, u32),
}

impl Bounds {
    fn of(pixels: Option<(u32, u32, u32, u32)>) -> Bounds {
        pixels.map_or(Bounds::Empty, |(x0, y0, x1, y1)| Bounds::Pixels(x0, y0, x1, y1))
    }
}

/// Inclusive pixel bounds of the pixel centres a tet's screen bounding box holds, or None.
fn pixel_bounds(v: &[ScreenVertex; 4], view: &ScreenTransform) -> Option<(u32, u32, u32, u32)> {
    let (lo_x, hi_x) = v.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), q| (a.min(q.x), b.max(q.x)));
    let (lo_y, hi_y) = v.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), q| (a.min(q.y), b.max(q.y)));
    let (x0, x1) = raster::centre_span(lo_x as f64, hi_x as f64, 0, view.width)?;
    let (y0, y1) = raster::centre_span(lo_y as f64, hi_y as f64, 0, view.height)?;
    Some((x0, y0, x1, y1))
}

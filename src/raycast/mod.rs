//! Cell-to-cell ray casting (CPU, rayon over 16 x 16 pixel tiles).
//!
//! Builds only what it needs: the face adjacency, a BVH over the boundary faces, and (when the eye is
//! inside the mesh bounds) a point locator to find the tet the eye is in. A convex mesh (decided
//! exactly, once) lets every ray end where it leaves the mesh, without searching for a re-entry.

pub mod bvh;
pub mod empty_space;
pub mod occlusion;
pub mod plucker;
pub mod traverse;
pub mod vertex_light;

use crate::camera::{Camera, Projection};
use crate::image::Image;
use crate::mesh::convexity::ConvexBoundary;
use crate::mesh::locate::PointLocator;
use crate::mesh::feature_edges::FEATURE_ANGLE_DEG;
use crate::mesh::piece_boundary::PieceBoundary;
use crate::mesh::{FaceAdjacency, FeatureEdges, TetMesh};
use crate::optics::context::{ContextKind, ContextLayer, PixelFootprint};
use crate::optics::iso_normals::IsoNormals;
use crate::optics::shading::Shading;
use crate::Result;
use crate::optics::PreintegrationTable;
use bvh::BoundaryBvh;
use empty_space::EmptySpace;
pub use empty_space::{EmptySpaceMode, EmptySpaceStats, HiddenTets};
use plucker::RayFrame;
use rayon::prelude::*;
use std::sync::Arc;
use web_time::Instant;
pub use traverse::{Integrator, IsoLayer};
pub use traverse::{Run, Start};
use traverse::{Walker, NO_HINT};
use vertex_light::VertexLight;

/// The reference's light at a point in a tet where the field has a value (`traverse::Light::Traced`).
type Tracer<'s> = dyn Fn(glam::DVec3, usize, f64) -> glam::DVec2 + Sync + 's;

#[derive(Debug, Clone)]
pub struct RaycastSettings {
    /// Stop a ray once its opacity reaches this (1.0 = never; the reference uses no early stop).
    pub early_termination: f64,
    /// Tets one ray may visit before it is counted stuck.
    pub max_steps: u32,
    /// Gradient shading (`optics::shading`) for this view, or unlit.
    pub shading: Option<Shading>,
    /// With shading: the light at each vertex (`vertex_light`, `occlusion`), or traced at every
    /// point (the reference), or full light.
    pub light: LightSource,
}

/// Where a frame's light comes from (`RaycastSettings::light`, `ProjectSettings::light`).
#[derive(Clone, Default)]
pub enum LightSource {
    /// No shadows and no occlusion.
    #[default]
    Full,
    /// The light at each vertex (`Raycaster::vertex_light`, `Raycaster::vertex_occlusion`).
    PerVertex(Arc<Vec<VertexLight>>),
    /// Traced from every quadrature node: the brute-force reference, with exact integration.
    Traced(Arc<TracedLight>),
}

/// What the reference traces from every point it integrates.
#[derive(Debug, Clone, PartialEq)]
pub struct TracedLight {
    /// Toward the light (unit), the transmittance averaged over them; none: no shadows.
    pub directions: Vec<glam::DVec3>,
    /// Ambient occlusion within this radius (`occlusion`), the point's outward side from the tet's
    /// exact gradient and the extinction's slope taken this far apart in the field.
    pub occlusion: Option<(f64, f64)>,
}

impl std::fmt::Debug for LightSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LightSource::Full => write!(f, "Full"),
            LightSource::PerVertex(v) => write!(f, "PerVertex({} vertices)", v.len()),
            LightSource::Traced(t) => write!(f, "Traced({} directions, occlusion {:?})", t.directions.len(), t.occlusion),
        }
    }
}

impl LightSource {
    /// The vertex light, where there is one.
    pub fn per_vertex(&self) -> Option<&[VertexLight]> {
        match self {
            LightSource::PerVertex(v) => Some(v),
            _ => None,
        }
    }

    /// As the walk reads it, with `trace` the traced light's function.
    fn walk<'s>(&'s self, trace: Option<&'s Tracer<'s>>) -> traverse::Light<'s> {
        match (self, trace) {
            (LightSource::PerVertex(v), _) => traverse::Light::PerVertex(v),
            (LightSource::Traced(_), Some(trace)) => traverse::Light::Traced(trace),
            _ => traverse::Light::Full,
        }
    }
}

impl Default for RaycastSettings {
    fn default() -> Self {
        RaycastSettings { early_termination: crate::optics::tolerance::DEFAULT_EARLY_TERMINATION, max_steps: 1 << 20, shading: None, light: LightSource::Full }
    }
}

#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct RenderStats {
    pub ms: f64,
    pub rays: u64,
    pub tet_steps: u64,
    pub lost_rays: u64,
    pub stuck_rays: u64,
    pub million_steps_per_s: f64,
    /// Mesh, adjacency, boundary BVH and (when given) table, per tet.
    pub bytes_per_tet: f64,
    /// Time to build the adjacency and the BVH and test convexity (not part of `ms`).
    pub setup_ms: f64,
    /// The mesh is convex: rays were not searched for re-entries.
    pub convex: bool,
    /// Where rays skipped the tets the transfer function hides (`empty_space`).
    pub empty_space: Option<EmptySpaceStats>,
}

pub struct Raycaster<'a> {
    mesh: &'a TetMesh,
    field: &'a crate::Field,
    adjacency: Arc<FaceAdjacency>,
    bvh: BoundaryBvh,
    convex: Option<ConvexBoundary>,
    isos: Vec<IsoLayer>,
    /// How the isosurfaces are shaded: one normal per tet, or the vertex gradients.
    iso_normals: IsoNormals,
    context: ContextKind,
    /// Built for `ContextKind::Outline` only.
    feature_edges: Option<FeatureEdges>,
    /// Where the mesh is one rank's piece of a larger one: which of its boundary faces are interfaces.
    piece: Option<Arc<PieceBoundary>>,
    /// The visible part the walk is confined to, where the transfer function hides enough tets.
    empty_space: Option<EmptySpace>,
    setup_ms: f64,
}

const TILE: u32 = 16;

/// One tile of a deep render: its index, its pixels' run counts, their runs, the walk's totals.
type DeepTile = (u32, Vec<u32>, Vec<Run>, [u64; 4]);

/// Where every ray of `camera` starts: a perspective eye inside the mesh starts its rays in the tet that
/// contains it (both backends); otherwise rays start outside and enter through the boundary.
pub fn eye_start(mesh: &TetMesh, camera: &Camera) -> Start {
    let (lo, hi) = mesh.bounds();
    match camera.projection {
        Projection::Perspective { .. } if camera.eye.cmpge(lo).all() && camera.eye.cmple(hi).all() => {
            let found = PointLocator::new(mesh).locate(camera.eye);
            if found.inside { Start::Inside { tet: found.tet, weights: found.weights } } else { Start::Outside }
        }
        _ => Start::Outside,
    }
}

impl<'a> Raycaster<'a> {
    pub fn new(mesh: &'a TetMesh, field_name: &str) -> Result<Raycaster<'a>> {
        Raycaster::with_adjacency(mesh, field_name, None)
    }

    /// The same, taking the mesh's face adjacency where the caller has already built it (`render`
    /// builds it for the default opacity unit).
    pub fn with_adjacency(mesh: &'a TetMesh, field_name: &str, adjacency: Option<Arc<FaceAdjacency>>) -> Result<Raycaster<'a>> {
        let start = Instant::now();
        let field = mesh.field(field_name)?;
        let adjacency = match adjacency {
            Some(a) => a,
            None => Arc::new(FaceAdjacency::build(mesh)?),
        };
        let bvh = BoundaryBvh::build(mesh, &adjacency);
        let convex = ConvexBoundary::build(mesh, &adjacency);
        Ok(Raycaster { mesh, field, adjacency, bvh, convex, isos: Vec::new(), iso_normals: IsoNormals::Flat, context: ContextKind::None, feature_edges: None, piece: None, empty_space: None, setup_ms: start.elapsed().as_secs_f64() * 1e3 })
    }

    /// Draw these isosurfaces of the (point) field inside the volume, composited in depth order.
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

    /// The mesh is one piece of a distributed mesh with this boundary: context layers are drawn on
    /// the whole mesh's boundary only, an outline draws the whole mesh's feature edges. Before
    /// `with_context`.
    pub fn with_piece(mut self, piece: Option<Arc<PieceBoundary>>) -> Self {
        self.piece = piece;
        self
    }

    /// Draw the mesh's boundary as context where rays cross it (`--context`, `optics::context`); an
    /// outline builds the feature edges (a piece's come with it).
    pub fn with_context(mut self, kind: ContextKind) -> Self {
        let start = Instant::now();
        let given = self.piece.as_ref().is_some_and(|p| p.feature_edges.is_some());
        self.feature_edges = (kind == ContextKind::Outline && !given).then(|| FeatureEdges::build(self.mesh, &self.adjacency, FEATURE_ANGLE_DEG));
        self.context = kind;
        self.setup_ms += start.elapsed().as_secs_f64() * 1e3;
        self
    }

    /// Skip the tets `table` makes transparent (`empty_space`), as `mode` says; after the
    /// isosurfaces. Not with a context layer, which is drawn on every boundary crossing, hidden tets'
    /// too, nor on a distributed piece, whose runs must end at its own boundary.
    pub fn with_empty_space(mut self, table: &PreintegrationTable, mode: EmptySpaceMode) -> Self {
        if self.context != ContextKind::None || self.piece.is_some() {
            return self;
        }
        self.empty_space = EmptySpace::build(self.mesh, self.field, &self.adjacency, table, &self.isos, mode);
        self
    }

    pub fn empty_space(&self) -> Option<&EmptySpaceStats> {
        self.empty_space.as_ref().map(|e| &e.stats)
    }

    /// What the walk follows: where empty space is skipped, the visible part's boundary BVH, its
    /// hidden tets and no convex shortcut (the visible part is rarely convex); else the whole mesh's.
    fn topology(&self) -> (&BoundaryBvh, Option<&HiddenTets>, Option<&ConvexBoundary>) {
        match &self.empty_space {
            Some(e) => (&e.bvh, Some(&e.hidden), None),
            None => (&self.bvh, None, self.convex.as_ref()),
        }
    }

    /// The links the GPU's cells hold: the visible part's (`EmptySpace::visible_links`) where empty
    /// space is skipped, else the mesh's.
    pub fn walk_links(&self) -> std::borrow::Cow<'_, [u32]> {
        match &self.empty_space {
            Some(e) => std::borrow::Cow::Owned(e.visible_links(&self.adjacency)),
            None => std::borrow::Cow::Borrowed(self.adjacency.neighbors()),
        }
    }

    pub fn context(&self) -> ContextKind {
        self.context
    }

    /// The feature edges an outline draws (present with `ContextKind::Outline`).
    /// Where the mesh is one rank's piece of a larger one: its interfaces with the other pieces.
    pub fn piece(&self) -> Option<&PieceBoundary> {
        self.piece.as_deref()
    }

    pub fn feature_edges(&self) -> Option<&FeatureEdges> {
        let piece = || self.piece.as_ref()?.feature_edges.as_ref();
        (self.context == ContextKind::Outline).then(|| self.feature_edges.as_ref().or_else(piece)).flatten()
    }

    fn context_layer(&self, camera: &Camera) -> ContextLayer<'_> {
        match (self.context, self.feature_edges()) {
            (ContextKind::Surface, _) => ContextLayer::Surface,
            (ContextKind::Outline, Some(edges)) => ContextLayer::Outline { edges, footprint: PixelFootprint::of(camera) },
            _ => ContextLayer::None,
        }
    }

    /// What the GPU walk is built from: the mesh, the field, the boundary BVH, whether the mesh is
    /// convex (both the visible part's where empty space is skipped: `walk_links` gives its links),
    /// and the isosurfaces.
    pub fn parts(&self) -> (&'a TetMesh, &'a crate::Field, &BoundaryBvh, bool, &[IsoLayer]) {
        let (bvh, _, convex) = self.topology();
        (self.mesh, self.field, bvh, convex.is_some(), &self.isos)
    }

    pub fn setup_ms(&self) -> f64 {
        self.setup_ms
    }

    pub fn memory_bytes(&self) -> usize {
        self.mesh.memory_bytes()
            + self.adjacency.memory_bytes()
            + self.bvh.memory_bytes()
            + self.convex.as_ref().map_or(0, ConvexBoundary::memory_bytes)
            + self.feature_edges.as_ref().map_or(0, FeatureEdges::memory_bytes)
            + self.piece.as_ref().map_or(0, |p| p.memory_bytes())
            + self.iso_normals.memory_bytes()
            + self.empty_space().map_or(0, |e| e.bytes as usize)
    }

    /// What the walk of one frame reads, lit by `shading`.
    fn walker<'s>(&'s self, camera: &Camera, settings: &'s RaycastSettings, trace: Option<&'s Tracer<'s>>) -> Walker<'s> {
        Walker {
            isos: &self.isos,
            vertex_gradients: self.iso_normals.vertex_gradients(),
            context: self.context_layer(camera),
            piece: self.piece.as_deref(),
            shading: settings.shading,
            light: settings.light.walk(trace),
            ..self.light_walker()
        }
    }

    /// The traced light's function (the reference's shadow and occlusion rays, exact), where
    /// `light` traces.
    fn tracer<'s>(&'s self, light: &'s LightSource, integrator: Integrator<'s>) -> Option<Box<Tracer<'s>>> {
        let (LightSource::Traced(traced), Integrator::Exact(tf)) = (light, integrator) else {
            return None;
        };
        let (walker, bounds, hemisphere) = (self.light_walker(), self.relative_bounds(), occlusion::hemisphere());
        Some(Box::new(move |p, tet, s| {
            let mut hint = NO_HINT;
            let sum: f64 = traced.directions.iter().map(|&l| vertex_light::transmittance_to(&walker, bounds, p, l, integrator, 1.0, &mut hint).0).sum();
            let direct = if traced.directions.is_empty() { 1.0 } else { sum / traced.directions.len() as f64 };
            let ambient = traced.occlusion.map_or(1.0, |(radius, step)| {
                let corners = self.mesh.corners(tet);
                let g = crate::optics::shading::gradient(corners, self.mesh.tets()[tet].map(|v| self.field.values[v as usize] as f64));
                let normal = occlusion::outward(g, tf.extinction(s + step) - tf.extinction(s - step));
                let start = occlusion::OcclusionStart { point: p, tet: tet as u32, weights: occlusion::barycentric(p, corners), normal };
                occlusion::occluded_from(&walker, &start, &hemisphere, occlusion::Occlusion { radius, max_alpha: 1.0 }, integrator).0
            });
            glam::DVec2::new(direct, ambient)
        }))
    }

    /// A frame's statistics from its wall time and its totals (rays, tet steps, lost, stuck).
    fn stats(&self, ms: f64, totals: [u64; 4], integrator: Integrator) -> RenderStats {
        let table_bytes = match integrator {
            Integrator::Table(t) => t.memory_bytes(),
            _ => 0,
        };
        RenderStats {
            ms,
            rays: totals[0],
            tet_steps: totals[1],
            lost_rays: totals[2],
            stuck_rays: totals[3],
            million_steps_per_s: totals[1] as f64 / (ms * 1e3),
            bytes_per_tet: (self.memory_bytes() + table_bytes) as f64 / self.mesh.tet_count() as f64,
            setup_ms: self.setup_ms,
            convex: self.topology().2.is_some(),
            empty_space: self.empty_space().cloned(),
        }
    }

    /// Render; `progress` is told how many rays each finished tile cast. Tiles started after
    /// `progress` cancels stay empty (the caller then discards the picture).
    pub fn render(&self, camera: &Camera, integrator: Integrator, settings: RaycastSettings, progress: &dyn crate::progress::Progress) -> (Image, RenderStats) {
        let start = Instant::now();
        let origin = self.mesh.origin();
        let trace = self.tracer(&settings.light, integrator);
        let walker = self.walker(camera, &settings, trace.as_deref());
        let eye_start = eye_start(self.mesh, camera);
        let (tx, ty) = (camera.width.div_ceil(TILE), camera.height.div_ceil(TILE));
        let tiles: Vec<(u32, Vec<[f32; 4]>, [u64; 4])> = (0..tx * ty)
            .into_par_iter()
            .map(|tile| {
                let (x0, y0) = ((tile % tx) * TILE, (tile / tx) * TILE);
                let (x1, y1) = ((x0 + TILE).min(camera.width), (y0 + TILE).min(camera.height));
                let mut pixels = Vec::with_capacity((TILE * TILE) as usize);
                let mut counts = [0u64; 4];
                if progress.cancelled() {
                    pixels.resize(((x1 - x0) * (y1 - y0)) as usize, [0.0; 4]);
                    return (tile, pixels, counts);
                }
                let mut hint = NO_HINT;
                for y in y0..y1 {
                    for x in x0..x1 {
                        let ray = camera.ray(x, y, origin);
                        let frame = RayFrame::new(ray.origin, ray.direction);
                        let r = walker.cast(&frame, eye_start, integrator, settings.early_termination, settings.max_steps, &mut hint);
                        pixels.push(r.rgba.map(|v| v as f32));
                        counts[0] += 1;
                        counts[1] += r.steps as u64;
                        counts[2] += r.lost as u64;
                        counts[3] += r.stuck as u64;
                    }
                }
                progress.advance(counts[0]);
                (tile, pixels, counts)
            })
            .collect();
        let mut image = Image::new(camera.width, camera.height);
        let mut totals = [0u64; 4];
        for (tile, pixels, counts) in tiles {
            let (x0, y0) = ((tile % tx) * TILE, (tile / tx) * TILE);
            image.put_tile(x0, y0, (x0 + TILE).min(camera.width) - x0, &pixels);
            for k in 0..4 {
                totals[k] += counts[k];
            }
        }
        let stats = self.stats(start.elapsed().as_secs_f64() * 1e3, totals, integrator);
        (image, stats)
    }

    /// Ray cast `camera` without early termination, keeping each pixel's stretches inside the mesh
    /// apart as runs (`render::deep`): what one piece of a partitioned mesh contributes, to be
    /// composited with the other pieces' runs in depth order. Also the walk's statistics.
    pub fn render_runs(&self, camera: &Camera, integrator: Integrator, settings: RaycastSettings, progress: &dyn crate::progress::Progress) -> (crate::render::deep::DeepImage, RenderStats) {
        let start = Instant::now();
        let origin = self.mesh.origin();
        let trace = self.tracer(&settings.light, integrator);
        let walker = self.walker(camera, &settings, trace.as_deref());
        let eye_start = eye_start(self.mesh, camera);
        let (tx, ty) = (camera.width.div_ceil(TILE), camera.height.div_ceil(TILE));
        // Per tile: its pixels' run counts (row-major in the tile), their runs, and the walk's counts.
        let tiles: Vec<DeepTile> = (0..tx * ty)
            .into_par_iter()
            .map(|tile| {
                let (x0, y0) = ((tile % tx) * TILE, (tile / tx) * TILE);
                let (x1, y1) = ((x0 + TILE).min(camera.width), (y0 + TILE).min(camera.height));
                let (mut counts, mut runs, mut totals) = (Vec::with_capacity((TILE * TILE) as usize), Vec::new(), [0u64; 4]);
                if progress.cancelled() {
                    counts.resize(((x1 - x0) * (y1 - y0)) as usize, 0);
                    return (tile, counts, runs, totals);
                }
                let mut hint = NO_HINT;
                for y in y0..y1 {
                    for x in x0..x1 {
                        let ray = camera.ray(x, y, origin);
                        let frame = RayFrame::new(ray.origin, ray.direction);
                        let before = runs.len();
                        let r = walker.cast_runs(&frame, eye_start, integrator, settings.max_steps, &mut hint, &mut runs);
                        counts.push((runs.len() - before) as u32);
                        totals[0] += 1;
                        totals[1] += r.steps as u64;
                        totals[2] += r.lost as u64;
                        totals[3] += r.stuck as u64;
                    }
                }
                progress.advance(totals[0]);
                (tile, counts, runs, totals)
            })
            .collect();
        let deep = crate::render::deep::DeepImage::from_tiles(camera.width, camera.height, TILE, tiles.iter().map(|(tile, counts, runs, _)| ((tile % tx) * TILE, (tile / tx) * TILE, counts.as_slice(), runs.as_slice())));
        let mut totals = [0u64; 4];
        for (_, _, _, t) in &tiles {
            for k in 0..4 {
                totals[k] += t[k];
            }
        }
        let stats = self.stats(start.elapsed().as_secs_f64() * 1e3, totals, integrator);
        (deep, stats)
    }
}

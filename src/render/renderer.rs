//! A renderer: what one scene and one set of options render with (the ray caster or the projector
//! with its layers, the mesh on the GPU, the table), built once and asked for any number of cameras.
//! Each frame comes with its statistics, the keys `tetvr render --stats` writes.

use super::backend::{Backend, MethodStats, Projection, Walk};
use super::deep::DeepImage;
use super::options::{Integration, Method, RenderOptions};
use super::scene::Scene;
use crate::camera::{Camera, Projection as CameraProjection};
use crate::image::Image;
use crate::legend::Legend;
use crate::mesh::order::Ordering;
use crate::optics::context::ContextKind;
use crate::optics::transfer_function::linear_to_srgb;
use crate::optics::preintegration::{MAX_FITTED_BYTES, MAX_FITTED_NODES};
use crate::optics::shading::Shading;
use crate::optics::tolerance::ErrorBudget;
use crate::optics::{PreintegrationTable, TransferFunction};
use crate::progress::Progress;
use crate::project::{ProjectSettings, ProjectStats, Projector, VisibilitySort};
use crate::raycast::occlusion::Occlusion;
use crate::raycast::vertex_light::{combine, light_directions, LightStats, VertexLight};
use crate::raycast::{Integrator, LightSource, RaycastSettings, Raycaster, RenderStats, TracedLight};
use crate::{Error, Result};
use serde::Serialize;
use std::path::Path;
use std::sync::Arc;

/// The view in VTK's terms, to reproduce it there.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CameraStats {
    pub position: [f64; 3],
    pub focal_point: [f64; 3],
    pub view_up: [f64; 3],
    /// Vertical view angle in degrees (perspective).
    pub view_angle: Option<f64>,
    /// Half the view's height in world units (orthographic).
    pub parallel_scale: Option<f64>,
}

impl CameraStats {
    pub fn of(c: &Camera) -> CameraStats {
        let (view_angle, parallel_scale) = match c.projection {
            CameraProjection::Perspective { fov_y_deg } => (Some(fov_y_deg), None),
            CameraProjection::Orthographic { half_height } => (None, Some(half_height)),
        };
        CameraStats { position: c.eye.to_array(), focal_point: c.target.to_array(), view_up: c.basis().2.to_array(), view_angle, parallel_scale }
    }
}

/// A frame's statistics: what was rendered, how, and what the method measured (`render`: time, rays
/// or fragments, lost rays, bytes per tet, and on the GPU its own timings).
#[derive(Debug, Clone, Serialize)]
pub struct FrameStats {
    pub file: String,
    pub field: String,
    pub method: &'static str,
    pub backend: &'static str,
    pub integrator: String,
    /// The field range the transfer function spans (log10 of the field on a log scale).
    pub range: (f64, f64),
    pub scale: &'static str,
    pub compositing: &'static str,
    pub opacity_model: &'static str,
    /// What the context drew: none, surface or outline.
    pub context: ContextKind,
    pub opacity_unit: f64,
    pub camera: CameraStats,
    /// The legend drawn into a PNG: the title and the tick labels, bottom to top (set by `Frame::save`).
    pub legend: Option<Legend>,
    pub width: u32,
    pub height: u32,
    pub tets: usize,
    /// The method's own statistics (`RenderStats`, `ProjectStats`, or their GPU versions).
    #[serde(flatten)]
    pub render: MethodStats,
    /// With several frames timed (`RenderOptions::frames`): their median (`render`'s are the fastest's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub median_ms: Option<f64>,
    /// How many frames were timed, where more than one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frames: Option<u32>,
    pub table_ms: f64,
    /// The pre-integration table used, where one was.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub table: Option<TableStats>,
    /// The error the frame is built to keep against the f64 reference, and whether it is kept.
    pub accuracy: AccuracyStats,
    /// The light of `--shade` (coefficients, and the light's azimuth and elevation from the view).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shade: Option<crate::optics::shading::Lighting>,
    /// With shadows: the vertex light pass this frame used (`light_ms` once per light).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub light: Option<LightStats>,
    /// With ambient occlusion: the occlusion pass this frame used (once per renderer).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub occlusion: Option<LightStats>,
    pub load_ms: f64,
    /// How the scene numbered its mesh to render it (`mesh::order`), once per scene.
    pub mesh_order: OrderStats,
    /// A distributed frame's ranks: what each read, walked, sent and composited.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ranks: Option<Vec<crate::distributed::RankStats>>,
}

/// The numbering a scene renders its mesh in: its name (morton, or file), the milliseconds the
/// renumbering took and the bytes of the permutation kept to give users the file's indices.
#[derive(Debug, Clone, Serialize)]
pub struct OrderStats {
    pub order: &'static str,
    pub ms: f64,
    pub bytes: usize,
}

/// The pre-integration table's shape and what it costs: its scalar nodes are fitted to the transfer
/// function (`optics::scalar_axis`), so the shape may have more scalar nodes than asked for (one
/// on every control point).
#[derive(Debug, Clone, Serialize)]
pub struct TableStats {
    /// Scalar nodes (both scalar axes), length steps.
    pub shape: [u32; 3],
    pub bytes: usize,
    /// The scalar axes' worst midpoint miss left by the fit: the estimated largest error of one
    /// segment's RGBA from the scalar interpolation.
    pub estimated_miss: f64,
    /// The length axis's, where its steps were chosen for the tolerance.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub length_miss: Option<f64>,
}

impl TableStats {
    fn of(table: &PreintegrationTable) -> TableStats {
        let h = &table.header;
        TableStats { shape: [h.n_scalar, h.n_scalar, h.n_length], bytes: table.memory_bytes(), estimated_miss: table.axis.estimated_miss, length_miss: table.length_miss }
    }
}

/// What a frame promises against the f64 reference (`optics::tolerance`).
#[derive(Debug, Clone, Serialize)]
pub struct AccuracyStats {
    /// The largest per-channel error asked for (`RenderOptions::tolerance`).
    pub tolerance: f64,
    /// The opacity rays stopped at.
    pub early_termination: f64,
    /// The colour left behind that threshold plus the table's estimated misses per segment (0 for
    /// the exact reference); None where no estimate exists (post-classification sampling).
    pub estimated_bound: Option<f64>,
    /// Whether the frame was built to keep the tolerance; where not, `not_guaranteed` says why.
    pub guaranteed: bool,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub not_guaranteed: Vec<String>,
}

impl AccuracyStats {
    /// The accuracy of a frame rendered with `options`, `table` and early termination at
    /// `early_termination`, whose method measured `render`.
    fn of(options: &RenderOptions, table: Option<&PreintegrationTable>, early_termination: f64, render: &MethodStats) -> AccuracyStats {
        let mut why = Vec::new();
        let estimated_bound = match (options.integration, table) {
            (Integration::Reference, _) => Some(0.0),
            (Integration::Samples(_), _) => {
                why.push("post-classification sampling (--samples) has no error estimate".to_string());
                None
            }
            (_, Some(t)) => Some(ErrorBudget::estimate(early_termination, t.axis.estimated_miss, t.length_miss.unwrap_or(0.0))),
            (_, None) => None,
        };
        if matches!(options.integration, Integration::Table(Some(_))) {
            why.push("--preint fixes the table's size instead of fitting it to the tolerance".into());
        }
        if options.early_termination.is_some() && options.integration != Integration::Reference {
            why.push(format!("--early-termination {early_termination} replaces the tolerance's threshold"));
        }
        if let Some(bound) = estimated_bound.filter(|&b| b > options.tolerance && why.is_empty()) {
            why.push(format!("the table is at its cap ({MAX_FITTED_NODES} scalar nodes, {} MiB) and estimates {bound:.2e}", MAX_FITTED_BYTES >> 20));
        }
        if options.method == Method::Project {
            why.extend(projection_approximations(options, render));
        }
        AccuracyStats { tolerance: options.tolerance, early_termination, estimated_bound, guaranteed: why.is_empty(), not_guaranteed: why }
    }
}

/// What in a projected frame is approximate whatever the table: a centroid order, screen-linear
/// interpolation, cells whose visibility cycles were broken.
fn projection_approximations(options: &RenderOptions, render: &MethodStats) -> Vec<String> {
    let mut why = Vec::new();
    if options.sort == VisibilitySort::Centroid {
        why.push("the centroid sort (--sort centroid) is an approximate order".into());
    }
    if options.interpolation == crate::project::Interpolation::Linear {
        why.push("screen-linear interpolation (--interpolation linear) is approximate".into());
    }
    let cycles = match render {
        MethodStats::Project(p) => p.order.cycle_breaks,
        #[cfg(feature = "gpu")]
        MethodStats::GpuProject(p) => p.project.order.cycle_breaks,
        _ => 0,
    };
    if cycles > 0 {
        why.push(format!("{cycles} visibility cycles were broken by drawing a cell early"));
    }
    why
}

/// How a frame is written: over which background, in which space, with which legend.
#[derive(Debug, Clone)]
struct Output {
    /// As the compositing space has it.
    background: [f32; 3],
    srgb: bool,
    /// The legend, with what it draws the colour bar from; None without one.
    legend: Option<(Legend, TransferFunction, f64)>,
    /// The legend's text size (None: by the image's height).
    font_size: Option<f32>,
    /// What a PNG records of itself (`render::command`): the command that remakes it, the version.
    text: Vec<(String, String)>,
}

/// One rendered frame.
#[derive(Debug, Clone)]
pub struct Frame {
    /// Linear premultiplied RGBA (display values with display compositing), without the legend.
    pub image: Image,
    /// One line on what the render did: time, speed, lost rays or the order's anomalies.
    pub summary: String,
    pub stats: FrameStats,
    /// Milliseconds the frame took (the fastest of several frames).
    pub ms: f64,
    /// Rays whose walk lost its way (ray casting; 0 unless something is wrong).
    pub lost_rays: Option<u64>,
    output: Output,
}

impl Frame {
    /// Write the frame as `tetvr render` does: a `.png` in 8-bit sRGB over the background, with the
    /// legend (unless the options said none, or the image is too small for one); an `.exr` as
    /// linear float RGBA. A PNG's legend is recorded in `stats.legend`.
    pub fn save(&mut self, path: &Path) -> Result<()> {
        let png = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"));
        let mut image = self.image.clone();
        self.stats.legend = if png { self.draw_legend(&mut image) } else { None };
        image.save_with_text(path, self.output.background, self.output.srgb, &self.output.text)
    }

    /// Title the legend `title` (an animation's series says its range holds over all steps).
    pub fn retitle_legend(&mut self, title: String) {
        if let Some(legend) = &mut self.output.legend {
            legend.0.title = title;
        }
    }

    /// What the frame's PNG records of itself: (keyword, text) pairs, the command that remakes it
    /// (`render::command`) and the version.
    pub fn text(&self) -> &[(String, String)] {
        &self.output.text
    }

    /// Draw this frame's legend into `image` (the frame's picture, or an enlarged copy of it); the
    /// legend drawn, or None without one or where the image is too small.
    pub fn draw_legend(&self, image: &mut Image) -> Option<Legend> {
        let (legend, tf, unit) = self.output.legend.as_ref()?;
        legend.draw(image, tf, *unit, self.output.background, self.output.font_size).then(|| legend.clone())
    }

    /// The picture as 8-bit RGBA over the background (sRGB-encoded unless display compositing),
    /// with the legend where `legend`: what a PNG holds.
    pub fn rgba8(&self, legend: bool) -> Vec<u8> {
        let mut image = self.image.clone();
        if legend {
            self.draw_legend(&mut image);
        }
        image.to_rgb8(self.output.background, self.output.srgb).into_iter().flat_map(|[r, g, b]| [r, g, b, 255]).collect()
    }

    /// The PNG `save` writes, as bytes (for a notebook's inline picture).
    pub fn png(&self) -> Result<Vec<u8>> {
        let mut image = self.image.clone();
        self.draw_legend(&mut image);
        image.png_bytes(self.output.background, self.output.srgb, &self.output.text)
    }

    /// The legend's and captions' text size the options gave (None: by the image's height).
    pub fn font_size(&self) -> Option<f32> {
        self.output.font_size
    }

    /// The background the frame composites over in 8-bit output, and whether that output is
    /// sRGB-encoded.
    pub fn output_style(&self) -> ([f32; 3], bool) {
        (self.output.background, self.output.srgb)
    }
}

/// What draws the frames: a ray caster or a projector, on the CPU or with its mesh on the GPU.
enum Engine<'a> {
    Raycast { caster: Raycaster<'a>, walk: Walk<'a>, settings: RaycastSettings },
    Project { projector: Projector<'a>, projection: Projection<'a>, settings: ProjectSettings },
}

/// A vertex light: the light's directions it was made for, the light at each vertex, and what its
/// shadow pass cost (none without shadows).
type LightPass = (Vec<glam::DVec3>, Arc<Vec<VertexLight>>, Option<LightStats>);

/// A scene ready to render with one set of options on one backend.
///
/// ```
/// use tetvr::mesh::generate::{structured_grid, GridSplit};
/// use tetvr::render::{Backend, Input, RenderOptions, Renderer, Scene, SceneOptions};
/// let mesh = structured_grid([6, 6, 6], GridSplit::Five, |p| (p.x * p.y + p.z) as f32);
/// let scene = Scene::new(Input::from_mesh(mesh, "grid"), &SceneOptions::default())?;
/// let mut options = RenderOptions::default();
/// options.camera.size = (32, 32);
/// let backend = Backend::Cpu;
/// let renderer = Renderer::new(&scene, &options, &backend)?;
/// let frame = renderer.render(&renderer.camera()?, &tetvr::progress::Quiet)?;
/// assert_eq!((frame.image.width, frame.image.height), (32, 32));
/// assert_eq!(frame.lost_rays, Some(0));
/// # Ok::<(), tetvr::Error>(())
/// ```
pub struct Renderer<'a> {
    scene: &'a Scene,
    options: RenderOptions,
    backend: &'a Backend,
    engine: Engine<'a>,
    table: Option<(Arc<PreintegrationTable>, f64)>,
    /// With a vertex light under projection: the walk the light passes take, on the renderer's
    /// backend (ray casting has its own).
    light_caster: Option<(Raycaster<'a>, Walk<'a>)>,
    /// The last vertex light (`vertex_light`, with the occlusion's).
    light_pass: std::sync::Mutex<Option<LightPass>>,
}

impl<'a> Renderer<'a> {
    /// Build what `options` render `scene` with on `backend`: refused by name where the backend
    /// cannot run them (`RenderOptions::cpu_only`) or a value is out of range.
    pub fn new(scene: &'a Scene, options: &RenderOptions, backend: &'a Backend) -> Result<Renderer<'a>> {
        options.check()?;
        if let Some(why) = options.cpu_only().filter(|_| backend.is_gpu()) {
            return Err(Error::Usage(format!("--backend gpu: {why} runs on the CPU only; use --backend cpu or auto")));
        }
        if scene.piece.is_some() && options.method == Method::Project {
            return Err(Error::Usage("--method project: a distributed render ray casts (projection does not keep its fragments as runs yet); use --method raycast".into()));
        }
        let (mesh, field) = (scene.mesh(), scene.field.as_str());
        if options.shade.is_some() && mesh.field(field)?.association == crate::Association::Cell {
            return Err(Error::Usage(format!("--shade: field '{field}' is a cell field, constant in each tet, so it has no gradient to shade by; add --cell-to-point")));
        }
        let vertex_lit = options.shade.is_some_and(|l| l.per_vertex());
        if vertex_lit && options.integration == Integration::Reference && options.method == Method::Project {
            return Err(Error::Usage("--reference with --shadows or --ambient-occlusion traces the light at every point along each ray: use --method raycast".into()));
        }
        let table = match options.integration {
            Integration::Table(size) => Some(scene.table_lit(size, options.tolerance, vertex_lit)?),
            _ => None,
        };
        let early_termination = options.early_termination()?;
        let mut isos = scene.isosurfaces.clone();
        // In display space the colours stay as given, the background too (both were decoded from sRGB).
        if scene.display_space() {
            for iso in &mut isos {
                iso.color = iso.color.map(linear_to_srgb);
            }
        }
        let engine = match options.method {
            Method::Project => {
                let mut projector = Projector::with_adjacency(mesh, field, options.sort, scene.adjacency.clone())?.with_isosurfaces(isos)?.with_iso_normals(scene.iso_normals()?)?.with_context(scene.context)?;
                if let Some((table, _)) = &table {
                    projector = projector.with_empty_space(table, options.empty_space);
                }
                let projection = if table.is_some() { backend.projection(&projector)? } else { Projection::Cpu };
                Engine::Project { projector, projection, settings: ProjectSettings { interpolation: options.interpolation, early_termination, shading: None, light: Default::default() } }
            }
            Method::Raycast => {
                let mut caster = Raycaster::with_adjacency(mesh, field, scene.adjacency.clone())?.with_isosurfaces(isos)?.with_iso_normals(scene.iso_normals()?)?.with_piece(scene.piece.clone()).with_context(scene.context);
                if let Some((table, _)) = &table {
                    caster = caster.with_empty_space(table, options.empty_space);
                }
                let walk = if table.is_some() { backend.walk(&caster)? } else { Walk::Cpu };
                Engine::Raycast { caster, walk, settings: RaycastSettings { early_termination, ..Default::default() } }
            }
        };
        let light_caster = match (&engine, vertex_lit) {
            (Engine::Project { .. }, true) => {
                let caster = Raycaster::with_adjacency(mesh, field, scene.adjacency.clone())?;
                let walk = if table.is_some() { backend.walk(&caster)? } else { Walk::Cpu };
                Some((caster, walk))
            }
            _ => None,
        };
        Ok(Renderer { scene, options: options.clone(), backend, engine, table, light_caster, light_pass: Default::default() })
    }

    /// The camera the options describe for this scene's mesh.
    pub fn camera(&self) -> Result<Camera> {
        self.options.camera.camera(self.scene.mesh().bounds())
    }

    pub fn options(&self) -> &RenderOptions {
        &self.options
    }

    /// Render one frame for `camera`, or with `options.frames` above 1, that many after a warm-up,
    /// keeping the fastest (its statistics add `median_ms` and `frames`). `Error::Cancelled` once
    /// `progress` cancels.
    pub fn render(&self, camera: &Camera, progress: &dyn Progress) -> Result<Frame> {
        let frames = self.options.frames;
        if frames == 1 {
            return self.frame(camera, progress);
        }
        self.frame(camera, &Silent(progress))?;
        let mut runs = Vec::new();
        for _ in 0..frames {
            runs.push(self.frame(camera, &Silent(progress))?);
        }
        let mut ms: Vec<f64> = runs.iter().map(|r| r.ms).collect();
        ms.sort_by(f64::total_cmp);
        let median = ms[ms.len() / 2];
        let mut fastest = runs.into_iter().min_by(|a, b| a.ms.total_cmp(&b.ms)).expect("at least one frame");
        (fastest.stats.median_ms, fastest.stats.frames) = (Some(median), Some(frames));
        Ok(fastest)
    }

    /// `render` of one frame where nothing may wait for the device (the browser's WebGPU): a GPU walk
    /// is read back through the event loop. What reads back more than once (the shadow and occlusion
    /// passes) and projection render as `render` does, which in the browser is on the CPU backend.
    #[cfg(target_arch = "wasm32")]
    pub async fn render_async(&self, camera: &Camera) -> Result<Frame> {
        let (Engine::Raycast { caster, walk, settings }, Integrator::Table(table)) = (&self.engine, self.integrator()) else {
            return self.frame(camera, &crate::progress::Quiet);
        };
        if self.options.shade.is_some_and(|l| l.per_vertex()) {
            return self.frame(camera, &crate::progress::Quiet);
        }
        let settings = RaycastSettings { shading: self.shading(camera), ..settings.clone() };
        let (image, stats, all) = walk.render_async(caster, camera, table, &self.options.gpu_table, settings).await?;
        let summary = raycast_summary(&stats, &self.backend.name().to_uppercase());
        Ok(self.assemble(camera, image, summary, all, stats.ms, Some(stats.lost_rays), (None, None)))
    }

    /// One frame.
    fn frame(&self, camera: &Camera, progress: &dyn Progress) -> Result<Frame> {
        if progress.cancelled() {
            return Err(Error::Cancelled);
        }
        let on = self.backend.name().to_uppercase();
        let integrator = self.integrator();
        let shading = self.shading(camera);
        let (light, light_stats, occlusion_stats) = self.light(shading.as_ref(), integrator)?;
        let (image, summary, render, ms, lost_rays) = match &self.engine {
            Engine::Raycast { caster, walk, settings } => {
                let settings = RaycastSettings { shading, light, ..settings.clone() };
                let (image, stats, all) = match integrator {
                    Integrator::Table(table) => walk.render(caster, camera, table, &self.options.gpu_table, settings, progress)?,
                    _ => {
                        let (image, stats) = caster.render(camera, integrator, settings, progress);
                        (image, stats.clone(), MethodStats::Raycast(stats))
                    }
                };
                (image, raycast_summary(&stats, &on), all, stats.ms, Some(stats.lost_rays))
            }
            Engine::Project { projector, projection, settings } => {
                let settings = ProjectSettings { shading, light, ..settings.clone() };
                let (image, stats, all) = match integrator {
                    Integrator::Table(table) => projection.render(projector, camera, table, &self.options.gpu_table, settings, progress)?,
                    _ => {
                        let (image, stats) = projector.render(camera, integrator, settings, progress);
                        (image, stats.clone(), MethodStats::Project(stats))
                    }
                };
                (image, format!("{} on the {on}", project_summary(&stats, self.options.sort)), all, stats.ms, None)
            }
        };
        if progress.cancelled() {
            return Err(Error::Cancelled);
        }
        Ok(self.assemble(camera, image, summary, render, ms, lost_rays, (light_stats, occlusion_stats)))
    }

    /// A frame from what its method drew, with the statistics of its light passes.
    #[allow(clippy::too_many_arguments)]
    fn assemble(&self, camera: &Camera, image: Image, summary: String, render: MethodStats, ms: f64, lost_rays: Option<u64>, light: (Option<LightStats>, Option<LightStats>)) -> Frame {
        let mut stats = self.stats(camera, render);
        (stats.light, stats.occlusion) = light;
        Frame { image, summary, stats, ms, lost_rays, output: self.output() }
    }

    /// Where the frame's light comes from: with shadows or ambient occlusion, the vertex light for
    /// this view's light directions (kept while they do not change: another camera with a light
    /// fixed to it needs a new shadow pass; the occlusion is the same for every view), or for the
    /// reference what to trace from every point. With the stats of the shadow and occlusion passes.
    fn light(&self, shading: Option<&Shading>, integrator: Integrator) -> Result<(LightSource, Option<LightStats>, Option<LightStats>)> {
        let (Some(shading), Some(lighting)) = (shading, self.options.shade.filter(|l| l.per_vertex())) else {
            return Ok((LightSource::Full, None, None));
        };
        let directions = if lighting.shadows { light_directions(shading.light, lighting.light_size) } else { Vec::new() };
        if self.options.integration == Integration::Reference {
            let occlusion = (lighting.ambient_occlusion > 0.0).then(|| (lighting.ambient_occlusion, self.slope_step()));
            return Ok((LightSource::Traced(Arc::new(TracedLight { directions, occlusion })), None, None));
        }
        let (caster, walk) = match (&self.engine, &self.light_caster) {
            (Engine::Raycast { caster, walk, .. }, _) => (caster, walk),
            (_, Some((caster, walk))) => (caster, walk),
            _ => unreachable!("Renderer::new builds the light's caster for projection"),
        };
        // A shadow or occlusion ray stops where the light left is below a sixteenth of the
        // tolerance: what it leaves out reaches the picture times the light's share, at most 1.
        let stop = 1.0 - self.options.tolerance / 16.0;
        let occlusion = self.occlusion(caster, walk, integrator, lighting.ambient_occlusion, stop)?;
        let mut pass = self.light_pass.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some((_, light, stats)) = pass.as_ref().filter(|p| p.0 == directions) {
            return Ok((LightSource::PerVertex(light.clone()), stats.clone(), occlusion.map(|o| o.1)));
        }
        let direct = match (directions.is_empty(), integrator) {
            (true, _) => None,
            (false, Integrator::Table(table)) => Some(walk.vertex_light(caster, &directions, table, stop)?),
            (false, _) => Some(caster.vertex_light(&directions, integrator, stop)),
        };
        let vertices = self.scene.mesh().positions().len();
        let light = Arc::new(combine(vertices, direct.as_ref().map(|d| &d.0[..]), occlusion.as_ref().map(|o| &o.0[..])));
        let stats = direct.map(|d| d.1);
        *pass = Some((directions, light.clone(), stats.clone()));
        Ok((LightSource::PerVertex(light), stats, occlusion.map(|o| o.1)))
    }

    /// The ambient occlusion within `radius` at each vertex (none for 0), made once per scene and
    /// backend (`Scene::occlusion`).
    fn occlusion(&self, caster: &Raycaster, walk: &Walk, integrator: Integrator, radius: f64, stop: f64) -> Result<Option<(Arc<Vec<f32>>, LightStats)>> {
        if radius <= 0.0 {
            return Ok(None);
        }
        let made_by = format!("{} {}", self.backend.name(), self.options.integration.name());
        let made = self.scene.occlusion(radius, stop, made_by, || {
            let tf = &self.scene.tf;
            let starts = caster.occlusion_starts(&|s| tf.extinction(s), self.slope_step());
            let occlusion = Occlusion { radius, max_alpha: stop };
            match integrator {
                Integrator::Table(table) => walk.vertex_occlusion(caster, &starts, occlusion, table),
                _ => Ok(caster.vertex_occlusion(&starts, occlusion, integrator)),
            }
        })?;
        Ok(Some(made))
    }

    /// How far apart in the field the extinction's slope is taken (`occlusion::outward`).
    fn slope_step(&self) -> f64 {
        crate::raycast::occlusion::slope_step(self.scene.range)
    }

    /// The light of `camera`'s view, where the options shade.
    fn shading(&self, camera: &Camera) -> Option<Shading> {
        let full = crate::optics::shading::full_gradient(self.scene.range, self.scene.diagonal);
        self.options.shade.map(|lighting| lighting.for_camera(camera, full))
    }

    fn integrator(&self) -> Integrator<'_> {
        let tf = &self.scene.tf;
        match (self.options.integration, &self.table) {
            (Integration::Reference, _) => Integrator::Exact(tf),
            (Integration::Samples(n), _) => Integrator::Samples { n, tf },
            (Integration::Table(_), Some((table, _))) => Integrator::Table(table),
            (Integration::Table(_), None) => unreachable!("Renderer::new builds the table"),
        }
    }

    /// One frame as runs per pixel, each stretch of a ray inside the mesh kept apart (`render::deep`):
    /// a distributed render's share. Ray casting without early termination, on this renderer's
    /// backend; also how many pixels overflowed the GPU's first pass (walked again; 0 on the CPU).
    pub fn render_runs(&self, camera: &Camera, progress: &dyn Progress) -> Result<(DeepImage, RenderStats, usize)> {
        let Engine::Raycast { caster, walk, settings } = &self.engine else {
            return Err(Error::Usage("runs per pixel come from ray casting: use --method raycast".into()));
        };
        let shading = self.shading(camera);
        let integrator = self.integrator();
        let (light, _, _) = self.light(shading.as_ref(), integrator)?;
        let settings = RaycastSettings { shading, light, ..settings.clone() };
        let walked = match integrator {
            Integrator::Table(table) => walk.render_runs(caster, camera, table, &self.options.gpu_table, settings, progress)?,
            _ => {
                let (deep, stats) = caster.render_runs(camera, integrator, settings, progress);
                (deep, stats, 0)
            }
        };
        if progress.cancelled() {
            return Err(Error::Cancelled);
        }
        Ok(walked)
    }

    /// The frame of a picture of this scene made elsewhere (a distributed render's composited
    /// tiles), with the walk's statistics `stats` over `tets` tets, in `ms` milliseconds.
    pub fn frame_of(&self, camera: &Camera, image: Image, stats: RenderStats, tets: usize, ms: f64) -> Frame {
        let summary = raycast_summary(&RenderStats { ms, ..stats.clone() }, &self.backend.name().to_uppercase());
        let lost_rays = Some(stats.lost_rays);
        let mut frame_stats = self.stats(camera, MethodStats::Raycast(RenderStats { ms, ..stats }));
        frame_stats.tets = tets;
        Frame { image, summary, stats: frame_stats, ms, lost_rays, output: self.output() }
    }

    fn stats(&self, camera: &Camera, render: MethodStats) -> FrameStats {
        let (scene, options) = (self.scene, &self.options);
        let early_termination = match &self.engine {
            Engine::Raycast { settings, .. } => settings.early_termination,
            Engine::Project { settings, .. } => settings.early_termination,
        };
        let accuracy = AccuracyStats::of(options, self.table.as_ref().map(|t| &*t.0), early_termination, &render);
        FrameStats {
            file: scene.input.label.clone(),
            field: scene.field.clone(),
            method: options.method.name(),
            backend: self.backend.name(),
            integrator: options.integration.name(),
            range: scene.range,
            scale: scene.options.scale.name(),
            compositing: scene.options.compositing.name(),
            opacity_model: scene.options.opacity_model.name(),
            context: scene.context,
            opacity_unit: scene.opacity_unit,
            camera: CameraStats::of(camera),
            legend: None,
            width: camera.width,
            height: camera.height,
            tets: scene.mesh().tet_count(),
            render,
            median_ms: None,
            frames: None,
            table_ms: self.table.as_ref().map_or(0.0, |t| t.1),
            table: self.table.as_ref().map(|t| TableStats::of(&t.0)),
            accuracy,
            shade: options.shade,
            light: None,
            occlusion: None,
            load_ms: scene.input.load_ms,
            mesh_order: OrderStats { order: if scene.order.is_some() { Ordering::Morton } else { Ordering::File }.name(), ms: scene.order_ms, bytes: scene.order.as_ref().map_or(0, |o| o.memory_bytes()) },
            ranks: None,
        }
    }

    fn output(&self) -> Output {
        let scene = self.scene;
        let legend = self.options.legend.then(|| (scene.legend(), scene.tf.clone(), scene.opacity_unit));
        let mut text = vec![(super::command::SOFTWARE_KEYWORD.to_string(), super::command::software())];
        if let Some(words) = super::command::render_command(&scene.input, &scene.options, &self.options) {
            text.push((super::command::COMMAND_KEYWORD.to_string(), super::command::shell_line(&words)));
        }
        Output { background: scene.background(self.options.background), srgb: !scene.display_space(), legend, font_size: self.options.font_size, text }
    }
}

/// `progress`'s cancellation without its reports (timed frames after the first report nothing).
struct Silent<'p>(&'p dyn Progress);

impl Progress for Silent<'_> {
    fn advance(&self, _: u64) {}
    fn cancelled(&self) -> bool {
        self.0.cancelled()
    }
}

fn raycast_summary(stats: &RenderStats, on: &str) -> String {
    format!("{:.1} ms on the {on} ({:.1} M tet steps/s), {} lost, {} stuck rays", stats.ms, stats.million_steps_per_s, stats.lost_rays, stats.stuck_rays)
}

/// One line on what a projection did: time, order, anomalies.
pub fn project_summary(stats: &ProjectStats, sort: VisibilitySort) -> String {
    let o = &stats.order;
    let sort = if sort == VisibilitySort::Centroid { "centroid" } else { "mpvo" };
    let mut line = format!("{:.1} ms ({:.2} M tets/s; {sort} sort {:.1} ms), {} fragments", stats.ms, stats.million_tets_per_s, o.sort_ms, stats.fragments);
    if o.gap_constraints > 0 {
        line += &format!(", {} gap constraints (non-convex)", o.gap_constraints);
    }
    if o.cycle_breaks > 0 {
        line += &format!(", {} cells in visibility cycles, {} cycle breaks", o.cycle_cells, o.cycle_breaks);
    } else if o.cycle_blocks > 0 {
        line += &format!(", {} cells in {} visibility cycles (their fragments sorted per pixel)", o.cycle_cells, o.cycle_blocks);
    }
    if let Some(c) = o.order_conflicts.filter(|&c| c > 0) {
        line += &format!(", {c} order conflicts");
    }
    if stats.clipped_tets > 0 {
        line += &format!(", {} tets clipped at the near plane", stats.clipped_tets);
    }
    line
}

//! The stability suite (`tetvr stability`): every known case where a cell-to-cell walk, a projection or
//! a marching-tets extraction can fail, run by each method and backend, measured against its truth (an
//! analytic answer where one exists, else the f64 reference walk), and judged against the bound its row
//! states. `tests/stability.rs` runs every case, so a regression fails CI.
//!
//! Methods run at `tetvr render`'s defaults: the table and the early termination the default tolerance
//! (1/255) asks for (`optics::tolerance`), so a row's bound is that tolerance. The reference never
//! stops early.

pub mod cases;
pub mod report;

use crate::camera::Camera;
use crate::image::Image;
use crate::iso::IsoSurface;
use crate::optics::preintegration::TableSize;
use crate::optics::tolerance::ErrorBudget;
use crate::optics::{Integrator, PreintegrationTable, TransferFunction};
use crate::project::{Interpolation, ProjectSettings, Projector, VisibilitySort};
use crate::raycast::vertex_light::LightStats;
use crate::raycast::{LightSource, RaycastSettings, Raycaster};
use crate::TetMesh;
use std::path::PathBuf;
use web_time::Instant;

/// One way of drawing a case.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The f64 reference walk: exact segment integrals.
    Reference,
    /// The CPU walk with the pre-integration table.
    Raycast,
    /// The GPU walk (wgpu) with the same table.
    RaycastGpu,
    /// Cell projection, MPVO visibility order.
    Project,
    /// Cell projection in centroid order.
    ProjectCentroid,
    /// GPU cell projection, MPVO visibility order.
    ProjectGpu,
    /// The CPU walk with post-classification sampling, N samples per segment.
    Samples(u32),
    /// The CPU walk with a uniform (not fitted) N x N x 64 table, to compare the fitted one against.
    RaycastTable(usize),
    /// Marching tetrahedra on the CPU.
    Iso,
    /// GPU marching tetrahedra (shaders/iso_*.wgsl).
    IsoGpu,
    /// Building the mesh and its field (for input that must be refused).
    Load,
}

impl Method {
    pub fn name(&self) -> String {
        match self {
            Method::Reference => "reference".into(),
            Method::Raycast => "raycast".into(),
            Method::RaycastGpu => "raycast-gpu".into(),
            Method::Project => "project".into(),
            Method::ProjectCentroid => "project-centroid".into(),
            Method::ProjectGpu => "project-gpu".into(),
            Method::Samples(n) => format!("samples-{n}"),
            Method::RaycastTable(n) => format!("raycast-uniform{n}"),
            Method::Iso => "iso".into(),
            Method::IsoGpu => "iso-gpu".into(),
            Method::Load => "load".into(),
        }
    }
}

/// What a row must meet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    /// Error against the truth within these (RMSE and max over all channels of the premultiplied
    /// RGBA), and no lost or stuck ray, no NaN pixel, no order conflict.
    Within { rmse: f64, max: f64 },
    /// Measured, not held to an error bound, because the method is known to fail here (the text says
    /// why). Still never a NaN pixel or a stuck ray.
    KnownLimit(&'static str),
    /// The input must be refused with a message containing this text.
    Refused(&'static str),
    /// Every isosurface closed: each edge shared by exactly two triangles, once in each direction.
    Closed,
    /// The row is the case's truth (the f64 reference): no error to measure, but no lost or stuck ray
    /// and no NaN pixel either.
    Truth,
}

impl Bound {
    pub fn describe(&self) -> String {
        match self {
            Bound::Within { rmse, max } => format!("RMSE <= {}, max <= {}", short(*rmse), short(*max)),
            Bound::KnownLimit(_) => "known limit".into(),
            Bound::Refused(text) => format!("refused, naming \"{text}\""),
            Bound::Closed => "closed surface".into(),
            Bound::Truth => "the truth: no lost, stuck or NaN".into(),
        }
    }
}

/// A bound as few digits as say it: 1e-3, 3.92e-3.
fn short(v: f64) -> String {
    let one = format!("{v:.0e}");
    if one.parse::<f64>().is_ok_and(|w| (w - v).abs() <= 1e-9 * v) { one } else { format!("{v:.2e}") }
}

/// The outcome of a row.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "verdict", content = "why", rename_all = "kebab-case")]
pub enum Verdict {
    Pass,
    Fail(String),
    KnownLimit(String),
    /// Could not run here (no GPU, a file that is not present, a method not built yet).
    Skipped(String),
}

/// One case x method: what was measured and the verdict.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Row {
    pub case: &'static str,
    pub method: String,
    pub bound: String,
    pub lost_rays: Option<u64>,
    pub stuck_rays: Option<u64>,
    pub nan_pixels: Option<u64>,
    pub rmse: Option<f64>,
    pub max_abs: Option<f64>,
    /// Projection: visibility relations drawn out of order.
    pub order_conflicts: Option<u64>,
    /// Projection: cycles broken to find an order.
    pub cycle_breaks: Option<u64>,
    pub iso_closed: Option<bool>,
    pub ms: Option<f64>,
    /// The refusal's message, for input that must be refused.
    pub message: Option<String>,
    #[serde(flatten)]
    pub verdict: Verdict,
}

impl Row {
    fn new(case: &'static str, method: Method, bound: Bound, verdict: Verdict) -> Row {
        Row {
            case,
            method: method.name(),
            bound: bound.describe(),
            lost_rays: None,
            stuck_rays: None,
            nan_pixels: None,
            rmse: None,
            max_abs: None,
            order_conflicts: None,
            cycle_breaks: None,
            iso_closed: None,
            ms: None,
            message: None,
            verdict,
        }
    }
}

/// Where the truth of a rendered case comes from.
pub enum Truth {
    /// The f64 reference walk of the same scene.
    Reference,
    /// `brute_force`: every ray against every tet, independent of the walk and of projection.
    BruteForce,
    /// A picture known by other means: an analytic integral, or the same scene untransformed.
    Image(Image),
}

/// A scene to render by several methods.
pub struct Scene {
    pub mesh: TetMesh,
    pub field: String,
    pub tf: TransferFunction,
    pub camera: Camera,
    pub truth: Truth,
    /// The table's longest length (default: the mesh's longest edge).
    pub table_length: Option<f64>,
    /// What the methods are rendered to keep (`optics::tolerance`).
    pub tolerance: f64,
}

/// What a case sets up.
pub enum Setup {
    Render(Scene),
    /// The scene lit (`--shade`, with `--shadows`): the methods take the vertex light pass on their
    /// own backend, the reference traces a shadow ray from every quadrature node.
    Lit(Scene, crate::optics::shading::Lighting),
    /// Isosurfaces of a point field.
    Iso { mesh: TetMesh, field: String, isovalues: Vec<f32> },
    /// Building input that must be refused: the result of the attempt.
    Refusal(crate::Result<TetMesh>),
    /// The case cannot run here (the text says why).
    Skip(String),
}

/// One stability case: a name, what it exercises, its rows, and how to build it.
pub struct Case {
    pub name: &'static str,
    pub what: &'static str,
    pub rows: Vec<(Method, Bound)>,
    pub setup: fn(&Env) -> Setup,
}

/// Where the GPU rows run.
pub enum Gpu<'a> {
    /// No GPU rows: why (no adapter, `--backend cpu`, built without the feature).
    Off(String),
    #[cfg(feature = "gpu")]
    On(&'a crate::gpu::GpuContext),
    #[cfg(not(feature = "gpu"))]
    #[doc(hidden)]
    _Unused(std::marker::PhantomData<&'a ()>),
}

/// What the cases read from outside: the fixtures, the real meshes and the GPU.
pub struct Env<'a> {
    pub fixtures: PathBuf,
    /// `../shared/data` where present.
    pub shared_data: Option<PathBuf>,
    pub gpu: Gpu<'a>,
}

impl Env<'_> {
    /// The fixtures and real meshes next to this source tree.
    pub fn from_source_tree(gpu: Gpu<'_>) -> Env<'_> {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
        let shared = root.join("../shared/data");
        Env { fixtures: root.join("fixtures"), shared_data: shared.is_dir().then_some(shared), gpu }
    }
}

/// Run one case: a row per method.
pub fn run_case(case: &Case, env: &Env) -> Vec<Row> {
    match (case.setup)(env) {
        Setup::Skip(why) => case.rows.iter().map(|&(m, b)| Row::new(case.name, m, b, Verdict::Skipped(why.clone()))).collect(),
        Setup::Refusal(result) => case.rows.iter().map(|&(m, b)| refusal_row(case.name, m, b, &result)).collect(),
        Setup::Iso { mesh, field, isovalues } => case.rows.iter().map(|&(m, b)| iso_row(case.name, m, b, &mesh, &field, &isovalues, env)).collect(),
        Setup::Render(scene) => render_rows(case, &scene, None, env),
        Setup::Lit(scene, lighting) => render_rows(case, &scene, Some(lighting), env),
    }
}

fn refusal_row(case: &'static str, method: Method, bound: Bound, result: &crate::Result<TetMesh>) -> Row {
    let verdict = match (result, bound) {
        (Err(e), Bound::Refused(text)) if e.to_string().contains(text) => Verdict::Pass,
        (Err(e), _) => Verdict::Fail(format!("refused, but the message does not name what it should: {e}")),
        (Ok(_), _) => Verdict::Fail("accepted input that must be refused".into()),
    };
    let mut row = Row::new(case, method, bound, verdict);
    row.message = result.as_ref().err().map(|e| e.to_string());
    row
}

fn iso_row(case: &'static str, method: Method, bound: Bound, mesh: &TetMesh, field: &str, isovalues: &[f32], env: &Env) -> Row {
    let values = &mesh.field(field).expect("the case's own field").values;
    let start = Instant::now();
    let cpu: Vec<IsoSurface> = isovalues.iter().map(|&v| crate::iso::marching_tets::extract(mesh, values, &[v], None, None)).collect();
    let cpu_ms = start.elapsed().as_secs_f64() * 1e3;
    let (surfaces, ms) = if method == Method::IsoGpu {
        match gpu_iso(env, mesh, values, isovalues) {
            None => return Row::new(case, method, bound, Verdict::Skipped(gpu_off(env))),
            Some(Err(e)) => return Row::new(case, method, bound, Verdict::Fail(e.to_string())),
            Some(Ok(found)) => found,
        }
    } else {
        (cpu.clone(), cpu_ms)
    };
    let closed = surfaces.iter().all(IsoSurface::is_closed);
    let counts = |s: &[IsoSurface]| s.iter().map(|s| (s.triangles.len(), s.positions.len())).collect::<Vec<_>>();
    let verdict = if !closed {
        Verdict::Fail("an isosurface has an open or doubled edge".into())
    } else if counts(&surfaces) != counts(&cpu) {
        Verdict::Fail(format!("(triangles, vertices) per isovalue {:?}, the CPU's {:?}", counts(&surfaces), counts(&cpu)))
    } else {
        Verdict::Pass
    };
    let mut row = Row::new(case, method, bound, verdict);
    row.ms = Some(ms);
    row.iso_closed = Some(closed);
    row
}

/// Each isovalue's surface from the GPU extractor and its device milliseconds, where a GPU is on.
#[cfg(feature = "gpu")]
fn gpu_iso(env: &Env, mesh: &TetMesh, values: &[f32], isovalues: &[f32]) -> Option<crate::Result<(Vec<IsoSurface>, f64)>> {
    let Gpu::On(gpu) = env.gpu else { return None };
    let run = || {
        let extractor = crate::gpu::GpuIsoExtractor::new(gpu, mesh, values, None)?;
        let mut ms = 0.0;
        let mut surfaces = Vec::new();
        for &v in isovalues {
            let start = Instant::now();
            let (s, stats) = extractor.extract(&[v])?;
            ms += stats.gpu_ms.unwrap_or(start.elapsed().as_secs_f64() * 1e3);
            surfaces.push(s);
        }
        Ok((surfaces, ms))
    };
    Some(run())
}

#[cfg(not(feature = "gpu"))]
fn gpu_iso(_: &Env, _: &TetMesh, _: &[f32], _: &[f32]) -> Option<crate::Result<(Vec<IsoSurface>, f64)>> {
    None
}

/// A rendered picture and the counts that come with it.
struct Drawn {
    image: Image,
    ms: f64,
    lost: Option<u64>,
    stuck: Option<u64>,
    conflicts: Option<u64>,
    cycle_breaks: Option<u64>,
}

/// A lit scene's light for its camera: the shading, and with shadows or occlusion what its vertex
/// light is made of.
struct SceneLight {
    shading: crate::optics::shading::Shading,
    shadows: Option<LightPlan>,
}

/// A vertex light's making (`Renderer`'s rules): the shadow rays' directions (none without
/// shadows), the occlusion's radius and slope step, and where a ray stops (a sixteenth of the
/// tolerance left).
struct LightPlan {
    directions: Vec<glam::DVec3>,
    occlusion: Option<(f64, f64)>,
    stop: f64,
}

impl SceneLight {
    fn of(scene: &Scene, lighting: crate::optics::shading::Lighting, range: (f64, f64)) -> SceneLight {
        let (a, b) = scene.mesh.bounds();
        let shading = lighting.for_camera(&scene.camera, crate::optics::shading::full_gradient(range, (b - a).length()));
        let shadows = lighting.per_vertex().then(|| LightPlan {
            directions: if lighting.shadows { crate::raycast::vertex_light::light_directions(shading.light, lighting.light_size) } else { Vec::new() },
            occlusion: (lighting.ambient_occlusion > 0.0).then(|| (lighting.ambient_occlusion, crate::raycast::occlusion::slope_step(range))),
            stop: 1.0 - scene.tolerance / 16.0,
        });
        SceneLight { shading, shadows }
    }
}

impl LightPlan {
    /// What the reference traces.
    fn traced(&self) -> LightSource {
        LightSource::Traced(std::sync::Arc::new(crate::raycast::TracedLight { directions: self.directions.clone(), occlusion: self.occlusion }))
    }

    /// The occlusion's starts and how its rays end, with occlusion.
    fn occlusion(&self, caster: &Raycaster, tf: &TransferFunction) -> Option<(Vec<crate::raycast::occlusion::OcclusionStart>, crate::raycast::occlusion::Occlusion)> {
        let (radius, step) = self.occlusion?;
        Some((caster.occlusion_starts(&|s| tf.extinction(s), step), crate::raycast::occlusion::Occlusion { radius, max_alpha: self.stop }))
    }

    /// The CPU's vertex light and its lost rays.
    fn cpu(&self, caster: &Raycaster, table: &PreintegrationTable, tf: &TransferFunction) -> (LightSource, u64) {
        let direct = (!self.directions.is_empty()).then(|| caster.vertex_light(&self.directions, Integrator::Table(table), self.stop));
        let ambient = self.occlusion(caster, tf).map(|(starts, o)| caster.vertex_occlusion(&starts, o, Integrator::Table(table)));
        self.combine(caster, direct, ambient)
    }

    /// The vertex light of both passes' results, and their lost rays.
    fn combine(&self, caster: &Raycaster, direct: Option<(Vec<f32>, LightStats)>, ambient: Option<(Vec<f32>, LightStats)>) -> (LightSource, u64) {
        let lost = [&direct, &ambient].iter().filter_map(|p| p.as_ref()).map(|p| p.1.light_lost_rays).sum();
        let light = crate::raycast::vertex_light::combine(caster.light_points().len(), direct.as_ref().map(|d| &d.0[..]), ambient.as_ref().map(|a| &a.0[..]));
        (LightSource::PerVertex(std::sync::Arc::new(light)), lost)
    }
}

fn render_rows(case: &Case, scene: &Scene, lighting: Option<crate::optics::shading::Lighting>, env: &Env) -> Vec<Row> {
    let field = scene.mesh.field(&scene.field).expect("the case's own field");
    let (lo, hi) = field.range();
    let length = scene.table_length.unwrap_or_else(|| scene.mesh.longest_edge());
    let budget = match ErrorBudget::of(scene.tolerance) {
        Ok(b) => b,
        Err(e) => return case.rows.iter().map(|&(m, b)| Row::new(case.name, m, b, Verdict::Fail(e.to_string()))).collect(),
    };
    let light = lighting.map(|l| SceneLight::of(scene, l, (lo as f64, hi as f64)));
    let shadows = light.as_ref().and_then(|l| l.shadows.as_ref());
    let table = match PreintegrationTable::build_within(&scene.tf, (lo as f64, hi as f64), length, budget.scalar_miss, budget.length_miss) {
        Ok(t) if shadows.is_some() => t.with_light_weights(&scene.tf),
        Ok(t) => t,
        Err(e) => return case.rows.iter().map(|&(m, b)| Row::new(case.name, m, b, Verdict::Fail(format!("the table does not build: {e}")))).collect(),
    };
    let caster = match Raycaster::new(&scene.mesh, &scene.field) {
        Ok(c) => c,
        Err(e) => return case.rows.iter().map(|&(m, b)| Row::new(case.name, m, b, Verdict::Fail(format!("the ray caster does not build: {e}")))).collect(),
    };
    // The CPU's vertex light (its lost shadow and occlusion rays count with each CPU row's own).
    let (vertex_light, light_lost) = match shadows {
        Some(plan) => plan.cpu(&caster, &table, &scene.tf),
        None => (LightSource::Full, 0),
    };
    let shading = light.as_ref().map(|l| l.shading);
    // The methods at `tetvr render`'s defaults; the reference never stops early.
    let settings = RaycastSettings { early_termination: budget.early_termination, shading, light: vertex_light.clone(), ..Default::default() };
    let quiet = |_: u64| {};
    let raycast_with = |integrator: Integrator, settings: RaycastSettings, light_lost: u64| {
        let (image, s) = caster.render(&scene.camera, integrator, settings, &quiet);
        Drawn { image, ms: s.ms, lost: Some(s.lost_rays + light_lost), stuck: Some(s.stuck_rays), conflicts: None, cycle_breaks: None }
    };
    let raycast = |integrator: Integrator| raycast_with(integrator, settings.clone(), light_lost);
    let traced = shadows.map_or(LightSource::Full, LightPlan::traced);
    let reference = raycast_with(Integrator::Exact(&scene.tf), RaycastSettings { early_termination: 1.0, shading, light: traced, ..Default::default() }, 0);
    let project_settings = ProjectSettings { interpolation: Interpolation::Perspective, early_termination: budget.early_termination, shading, light: vertex_light };
    let brute;
    let truth = match &scene.truth {
        Truth::Reference => &reference.image,
        Truth::Image(image) => image,
        Truth::BruteForce => {
            brute = brute_force(&scene.mesh, &scene.field, &scene.tf, &scene.camera);
            &brute
        }
    };
    let mut rows = Vec::new();
    for &(method, bound) in &case.rows {
        let drawn = match method {
            Method::Reference => Ok(Drawn { image: reference.image.clone(), ..reference }),
            Method::Raycast => Ok(raycast(Integrator::Table(&table))),
            Method::Samples(n) => Ok(raycast(Integrator::Samples { n, tf: &scene.tf })),
            Method::RaycastTable(n) => PreintegrationTable::build_uniform(&scene.tf, (lo as f64, hi as f64), length, TableSize { scalar: n, length: 64 }).map(|t| raycast(Integrator::Table(&t))),
            Method::Project | Method::ProjectCentroid => {
                let sort = if method == Method::Project { VisibilitySort::Mpvo } else { VisibilitySort::Centroid };
                Projector::new(&scene.mesh, &scene.field, sort).and_then(|p| p.with_conflict_count()).map(|p| {
                    let (image, s) = p.render(&scene.camera, Integrator::Table(&table), project_settings.clone(), &quiet);
                    Drawn { image, ms: s.ms, lost: shadows.map(|_| light_lost), stuck: None, conflicts: s.order.order_conflicts, cycle_breaks: Some(s.order.cycle_breaks) }
                })
            }
            Method::RaycastGpu => match gpu_raycast(env, scene, &caster, &table, settings.clone(), shadows) {
                Some(drawn) => drawn,
                None => {
                    rows.push(Row::new(case.name, method, bound, Verdict::Skipped(gpu_off(env))));
                    continue;
                }
            },
            Method::ProjectGpu => match gpu_project(env, scene, &caster, &table, project_settings.clone(), shadows) {
                Some(drawn) => drawn,
                None => {
                    rows.push(Row::new(case.name, method, bound, Verdict::Skipped(gpu_off(env))));
                    continue;
                }
            },
            Method::Iso | Method::IsoGpu | Method::Load => {
                rows.push(Row::new(case.name, method, bound, Verdict::Fail("not a rendering method".into())));
                continue;
            }
        };
        rows.push(match drawn {
            Ok(d) => judge(case.name, method, bound, &d, truth),
            Err(e) => Row::new(case.name, method, bound, Verdict::Fail(e.to_string())),
        });
    }
    rows
}

fn gpu_off(env: &Env) -> String {
    match &env.gpu {
        Gpu::Off(why) => why.clone(),
        #[allow(unreachable_patterns)]
        _ => "no GPU".into(),
    }
}

/// The vertex light's making, with shadows or occlusion.
type Shadows<'a> = Option<&'a LightPlan>;

/// With a vertex light, the GPU's own passes (`shaders/raycast.wgsl`'s `vertex_light_pass` and
/// `vertex_occlusion_pass`): the light and its lost rays.
#[cfg(feature = "gpu")]
fn gpu_light(walk: &crate::gpu::GpuRaycaster, caster: &Raycaster, table: &crate::gpu::GpuTable, shadows: Shadows, tf: &TransferFunction) -> crate::Result<(LightSource, u64)> {
    let Some(plan) = shadows else { return Ok((LightSource::Full, 0)) };
    let direct = match plan.directions.is_empty() {
        true => None,
        false => Some(walk.vertex_light(&caster.light_points(), &plan.directions, table, plan.stop)?),
    };
    let ambient = match plan.occlusion(caster, tf) {
        Some((starts, o)) => Some(walk.vertex_occlusion(&starts, o, table)?),
        None => None,
    };
    Ok(plan.combine(caster, direct, ambient))
}

#[cfg(feature = "gpu")]
fn gpu_raycast(env: &Env, scene: &Scene, caster: &Raycaster, table: &PreintegrationTable, settings: RaycastSettings, shadows: Shadows) -> Option<crate::Result<Drawn>> {
    let Gpu::On(gpu) = env.gpu else { return None };
    let run = || {
        let walk = crate::gpu::GpuRaycaster::new(gpu, caster)?;
        let table = crate::gpu::GpuTable::upload(gpu, table, crate::gpu::TableKind::Buffer)?;
        let (light, light_lost) = gpu_light(&walk, caster, &table, shadows, &scene.tf)?;
        let (image, s) = walk.render(&scene.camera, &table, RaycastSettings { light, ..settings })?;
        Ok(Drawn { image, ms: s.gpu_ms.unwrap_or(s.render.ms), lost: Some(s.render.lost_rays + light_lost), stuck: Some(s.render.stuck_rays), conflicts: None, cycle_breaks: None })
    };
    Some(run())
}

/// The GPU projector (MPVO order) with the same table, where a GPU is on.
#[cfg(feature = "gpu")]
fn gpu_project(env: &Env, scene: &Scene, caster: &Raycaster, table: &PreintegrationTable, settings: ProjectSettings, shadows: Shadows) -> Option<crate::Result<Drawn>> {
    let Gpu::On(gpu) = env.gpu else { return None };
    let run = || {
        let projector = Projector::new(&scene.mesh, &scene.field, VisibilitySort::Mpvo)?;
        let table = crate::gpu::GpuTable::upload(gpu, table, crate::gpu::TableKind::Buffer)?;
        let (light, light_lost) = match shadows {
            Some(_) => gpu_light(&crate::gpu::GpuRaycaster::new(gpu, caster)?, caster, &table, shadows, &scene.tf)?,
            None => (LightSource::Full, 0),
        };
        let (image, s) = crate::gpu::GpuProjector::new(gpu, &projector)?.render(&projector, &scene.camera, &table, ProjectSettings { light, ..settings })?;
        Ok(Drawn { image, ms: s.gpu_ms.unwrap_or(s.project.ms), lost: shadows.map(|_| light_lost), stuck: None, conflicts: s.project.order.order_conflicts, cycle_breaks: Some(s.project.order.cycle_breaks) })
    };
    Some(run())
}

#[cfg(not(feature = "gpu"))]
fn gpu_project(_: &Env, _: &Scene, _: &Raycaster, _: &PreintegrationTable, _: ProjectSettings, _: Shadows) -> Option<crate::Result<Drawn>> {
    None
}

#[cfg(not(feature = "gpu"))]
fn gpu_raycast(_: &Env, _: &Scene, _: &Raycaster, _: &PreintegrationTable, _: RaycastSettings, _: Shadows) -> Option<crate::Result<Drawn>> {
    None
}

/// Measure a picture against the truth and hold it to the bound (a `Bound::Truth` row reports its
/// counts, not an error against itself).
fn judge(case: &'static str, method: Method, bound: Bound, d: &Drawn, truth: &Image) -> Row {
    let nan = d.image.pixels.iter().filter(|p| p.iter().any(|c| !c.is_finite())).count() as u64;
    let diff = (bound != Bound::Truth).then(|| d.image.diff(truth)).transpose();
    let mut row = Row::new(case, method, bound, Verdict::Pass);
    (row.lost_rays, row.stuck_rays, row.nan_pixels, row.ms) = (d.lost, d.stuck, Some(nan), Some(d.ms));
    (row.order_conflicts, row.cycle_breaks) = (d.conflicts, d.cycle_breaks);
    let diff = match diff {
        Ok(diff) => diff,
        Err(e) => {
            row.verdict = Verdict::Fail(e.to_string());
            return row;
        }
    };
    if let Some(diff) = &diff {
        (row.rmse, row.max_abs) = (Some(diff.rmse), Some(diff.max_abs));
    }
    let mut failures = Vec::new();
    if nan > 0 {
        failures.push(format!("{nan} NaN pixels"));
    }
    if d.stuck.unwrap_or(0) > 0 {
        failures.push(format!("{} stuck rays", d.stuck.unwrap_or(0)));
    }
    match bound {
        Bound::Truth => {
            if d.lost.unwrap_or(0) > 0 {
                failures.push(format!("{} lost rays", d.lost.unwrap_or(0)));
            }
        }
        Bound::Within { rmse, max } => {
            if d.lost.unwrap_or(0) > 0 {
                failures.push(format!("{} lost rays", d.lost.unwrap_or(0)));
            }
            if d.conflicts.unwrap_or(0) > 0 {
                failures.push(format!("{} order conflicts", d.conflicts.unwrap_or(0)));
            }
            if let Some(diff) = &diff {
                // NaN errors fail too: only a number within the bound passes.
                let within = |v: f64, bound: f64| v.partial_cmp(&bound).is_some_and(|o| o.is_le());
                if !within(diff.rmse, rmse) || !within(diff.max_abs, max) {
                    failures.push(format!("error RMSE {:.2e}, max {:.2e} past the bound", diff.rmse, diff.max_abs));
                }
            }
        }
        Bound::KnownLimit(why) if failures.is_empty() => row.verdict = Verdict::KnownLimit(why.into()),
        Bound::KnownLimit(_) => {}
        Bound::Refused(_) | Bound::Closed => failures.push("drawn, but the row expects a refusal or a surface".into()),
    }
    if !failures.is_empty() {
        row.verdict = Verdict::Fail(failures.join("; "));
    }
    row
}

/// The exact picture by brute force, independent of the walk and of projection: every pixel's ray
/// against every tet's four face planes in f64, the pieces sorted by depth, each integrated exactly
/// (a point field's linear values at the piece's ends, a cell field's constant) and composited front to
/// back. O(pixels x tets): for meshes of thousands of tets.
pub fn brute_force(mesh: &TetMesh, field: &str, tf: &TransferFunction, camera: &Camera) -> Image {
    use rayon::prelude::*;
    let field = mesh.field(field).expect("the case's own field");
    // Per tet: the outward face planes (normal, offset) and the field as gradient . p + constant.
    type Planes = [(glam::DVec3, f64); 4];
    let tets: Vec<(Planes, glam::DVec3, f64)> = (0..mesh.tet_count())
        .map(|t| {
            let p = mesh.corners(t);
            let planes = crate::mesh::split::TET_FACES.map(|[a, b, c]| {
                let n = (p[b] - p[a]).cross(p[c] - p[a]);
                (n, n.dot(p[a]))
            });
            let ids = mesh.tets()[t];
            match field.association {
                crate::Association::Cell => (planes, glam::DVec3::ZERO, field.values[t] as f64),
                crate::Association::Point => {
                    let s = ids.map(|v| field.values[v as usize]);
                    let g = crate::iso::marching_tets::tet_gradient(p, s);
                    (planes, g, s[0] as f64 - g.dot(p[0]))
                }
            }
        })
        .collect();
    let mut image = Image::new(camera.width, camera.height);
    image.pixels.par_iter_mut().enumerate().for_each(|(i, px)| {
        let ray = camera.ray(i as u32 % camera.width, i as u32 / camera.width, mesh.origin());
        let (o, d) = (ray.origin, ray.direction);
        let mut pieces: Vec<(f64, f64, f64, f64)> = Vec::new();
        for (planes, g, c) in &tets {
            let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
            let mut inside = true;
            for &(n, offset) in planes {
                let (start, slope) = (n.dot(o) - offset, n.dot(d));
                if slope > 0.0 {
                    t1 = t1.min(-start / slope);
                } else if slope < 0.0 {
                    t0 = t0.max(-start / slope);
                } else if start > 0.0 {
                    inside = false;
                }
            }
            if inside && t0 < t1 {
                pieces.push((t0, t1, g.dot(o + d * t0) + c, g.dot(o + d * t1) + c));
            }
        }
        pieces.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut acc = [0.0f64; 4];
        for (t0, t1, s0, s1) in pieces {
            crate::optics::segment::composite(&mut acc, crate::optics::segment::integrate_segment(tf, s0, s1, t1 - t0));
        }
        *px = acc.map(|v| v as f32);
    });
    image
}

/// Every case, or those whose name contains `filter`.
pub fn run(env: &Env, filter: Option<&str>, mut progress: impl FnMut(&Case)) -> Vec<Row> {
    let mut rows = Vec::new();
    for case in cases::all().iter().filter(|c| filter.is_none_or(|f| c.name.contains(f))) {
        progress(case);
        rows.extend(run_case(case, env));
    }
    rows
}

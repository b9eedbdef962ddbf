use super::backend::{self, Backend};
use super::scene::{parse_rgb, parse_table, Scene, SceneArgs};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;
use tetvr::image::Image;
use tetvr::legend::Legend;
use tetvr::optics::context::ContextKind;
use tetvr::optics::preintegration::TableSize;
use tetvr::optics::PreintegrationTable;
use tetvr::camera::Camera;
use tetvr::optics::transfer_function::{linear_to_srgb, srgb_to_linear};
use tetvr::project::{Interpolation, ProjectSettings, ProjectStats, Projector, VisibilitySort};
use tetvr::raycast::{Integrator, IsoLayer, RaycastSettings, Raycaster, RenderStats};

#[derive(clap::Args, Clone, Debug, PartialEq)]
#[command(after_help = "Optical model: emission-absorption; a transfer-function opacity a means a slab --opacity-unit thick \
                        has opacity a. Colours are linear RGB (preset colours are decoded from sRGB); PNG output is \
                        sRGB over --background, EXR output is linear premultiplied RGBA.\n\n\
                        Examples:\n  tetvr render                                   the built-in default scene, with two isosurfaces -> tetvr.png\n  \
                        tetvr render mesh.vtu --field p --tf cool-warm --size 1024x768 -o p.png --stats p.json\n  \
                        tetvr render mesh.vtu --field p --reference -o ref.exr      f64 ground truth\n  \
                        tetvr render mesh.vtu --field p --samples 4 -o s4.exr        post-classification baseline\n  \
                        tetvr diff s4.exr ref.exr --heatmap err.png")]
pub struct Args {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// raycast: cell-to-cell ray casting; project: Shirley-Tuchman cell projection.
    #[arg(long, default_value = "raycast", value_parser = ["raycast", "project"])]
    pub method: String,
    /// Visibility order for --method project: mpvo (exact, with gap constraints for non-convex meshes
    /// and cycle detection) or centroid (by cell-centre depth, approximate, needs no adjacency).
    #[arg(long, default_value = "mpvo", value_parser = ["mpvo", "centroid"])]
    pub sort: String,
    /// Interpolation across projected triangles for --method project: perspective (exact) or linear
    /// (the classic screen-space approximation, for comparison).
    #[arg(long, default_value = "perspective", value_parser = ["perspective", "linear"])]
    pub interpolation: String,
    #[arg(long, default_value = "cpu", value_parser = backend::CHOICES, help = backend::HELP)]
    pub backend: String,
    #[arg(long, default_value = "buffer", value_parser = backend::GPU_TABLES, help = backend::GPU_TABLE_HELP)]
    pub gpu_table: String,
    /// For timing: render this many frames after one warm-up frame; the stats report the fastest
    /// (`ms`, `gpu_ms`) and the median (`median_ms`).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub frames: u32,
    /// Pre-integration table size SCALARxSCALARxLENGTH (lengths spaced uniformly up to the longest edge).
    #[arg(long, default_value = "128x128x64", value_parser = parse_table, conflicts_with_all = ["samples", "reference"])]
    pub preint: TableSize,
    /// Post-classification sampling with N samples per tet segment instead of pre-integration.
    #[arg(long, value_name = "N", conflicts_with = "reference", value_parser = clap::value_parser!(u32).range(1..))]
    pub samples: Option<u32>,
    /// The f64 ground truth: exact segment integrals, no early ray termination.
    #[arg(long)]
    pub reference: bool,
    /// Stop a ray at this opacity (costs at most 1 - value of each pixel's colour).
    #[arg(long, default_value_t = 0.99)]
    pub early_termination: f64,
    /// Background behind the volume in PNG output, as R,G,B in 0..1 (sRGB).
    #[arg(long, default_value = "1,1,1", value_parser = parse_rgb)]
    pub background: [f32; 3],
    /// Draw an isosurface inside the volume: VALUE[:COLOUR[:OPACITY]], colour as #rrggbb or a name
    /// (white, gray, red, green, blue, orange, yellow), opacity 0..1 (default 1). Repeatable.
    #[arg(long = "iso", value_name = "V[:COLOUR[:OPACITY]]", value_parser = parse_iso, allow_hyphen_values = true)]
    pub isos: Vec<IsoLayer>,
    /// The mesh's boundary drawn as context, in depth order with the volume, so the part's shape shows
    /// where the field is transparent: surface, a faint grey shaded surface where rays enter and leave
    /// the mesh; outline, its feature edges (where boundary faces turn by more than 30 degrees, as
    /// ParaView's Feature Edges) as dark lines; none, the volume alone. Every method and backend.
    /// [default: outline for the built-in scene, none for a file]
    #[arg(long, value_parser = parse_context)]
    pub context: Option<ContextKind>,
    /// No colour legend in PNG output (EXR output, for measuring, never has one).
    #[arg(long)]
    pub no_legend: bool,
    /// Output image: .png (8-bit sRGB, with a colour legend) or .exr (linear float).
    #[arg(short, long, default_value = "tetvr.png")]
    pub output: PathBuf,
    /// Write render statistics as JSON here.
    #[arg(long, value_name = "OUT.json")]
    pub stats: Option<PathBuf>,
}

/// `--context`'s values by name.
const CONTEXTS: [(&str, ContextKind); 3] = [("none", ContextKind::None), ("surface", ContextKind::Surface), ("outline", ContextKind::Outline)];

pub fn parse_context(s: &str) -> Result<ContextKind, String> {
    CONTEXTS.iter().find(|c| c.0 == s).map(|c| c.1).ok_or_else(|| format!("'{s}': use none, surface or outline"))
}

/// The `--context` value that `parse_context` reads back as `kind` (the window prints its view with it).
#[cfg_attr(not(feature = "view"), allow(dead_code))]
pub fn context_flag(kind: ContextKind) -> &'static str {
    CONTEXTS.iter().find(|c| c.1 == kind).map(|c| c.0).expect("every kind has a name")
}

/// The colours `--iso` knows by name (sRGB).
const ISO_COLOURS: [(&str, [f64; 3]); 7] = [
    ("white", [1.0, 1.0, 1.0]),
    ("gray", [0.6, 0.6, 0.6]),
    ("red", [0.85, 0.15, 0.1]),
    ("green", [0.2, 0.7, 0.25]),
    ("blue", [0.15, 0.35, 0.9]),
    ("orange", [1.0, 0.55, 0.1]),
    ("yellow", [0.95, 0.85, 0.2]),
];

pub fn parse_iso(s: &str) -> Result<IsoLayer, String> {
    let mut parts = s.splitn(3, ':');
    let value: f64 = parts.next().unwrap_or("").trim().parse().map_err(|_| format!("'{s}': the isovalue must be a number"))?;
    let srgb = match parts.next().map(str::trim) {
        None | Some("") => [0.9, 0.9, 0.9],
        Some(hex) if hex.starts_with('#') && hex.len() == 7 => {
            let byte = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).map(|b| b as f64 / 255.0).map_err(|_| format!("bad colour '{hex}'"));
            [byte(1)?, byte(3)?, byte(5)?]
        }
        Some(name) => match ISO_COLOURS.iter().find(|c| c.0 == name || (name == "grey" && c.0 == "gray")) {
            Some(c) => c.1,
            None => return Err(format!("unknown colour '{name}': use #rrggbb or white, gray, red, green, blue, orange, yellow")),
        },
    };
    let opacity: f64 = match parts.next() {
        None => 1.0,
        Some(o) => o.trim().parse().ok().filter(|a| (0.0..=1.0).contains(a)).ok_or_else(|| format!("'{o}': opacity must be in 0..1"))?,
    };
    Ok(IsoLayer { value, color: srgb.map(srgb_to_linear), opacity })
}

/// The `--iso` value that `parse_iso` reads back as `iso`: a named colour by its name (its sRGB values
/// are not all multiples of 1/255), else #rrggbb. The window prints its view with it.
#[cfg_attr(not(feature = "view"), allow(dead_code))]
pub fn iso_flag(iso: &IsoLayer) -> String {
    let named = ISO_COLOURS.iter().find(|c| c.1.map(srgb_to_linear) == iso.color).map(|c| c.0.to_string());
    let colour = named.unwrap_or_else(|| iso.color.iter().fold("#".to_string(), |hex, &c| hex + &format!("{:02x}", (linear_to_srgb(c).clamp(0.0, 1.0) * 255.0).round() as u8)));
    format!("{}:{colour}:{}", iso.value, iso.opacity)
}

#[derive(Serialize)]
struct Stats<'a, R: Serialize> {
    file: &'a str,
    field: &'a str,
    method: &'a str,
    backend: &'a str,
    integrator: String,
    /// The field range the transfer function spans (log10 of the field with --scale log).
    range: (f64, f64),
    scale: &'a str,
    compositing: &'a str,
    /// slab or vtk (`--opacity-model`).
    opacity_model: &'a str,
    /// What `--context` drew: none, surface or outline.
    context: ContextKind,
    opacity_unit: f64,
    /// The view in VTK's terms, to reproduce it there: position, focal point, view up, view angle.
    camera: CameraStats,
    /// The legend drawn into a PNG: the title and the tick labels, bottom to top.
    legend: Option<Legend>,
    width: u32,
    height: u32,
    tets: usize,
    #[serde(flatten)]
    render: R,
    table_ms: f64,
    load_ms: f64,
}

#[derive(Serialize)]
struct CameraStats {
    position: [f64; 3],
    focal_point: [f64; 3],
    view_up: [f64; 3],
    /// Vertical view angle in degrees (perspective).
    view_angle: Option<f64>,
    /// Half the view's height in world units (orthographic).
    parallel_scale: Option<f64>,
}

impl CameraStats {
    fn of(c: &tetvr::camera::Camera) -> CameraStats {
        use tetvr::camera::Projection;
        let (view_angle, parallel_scale) = match c.projection {
            Projection::Perspective { fov_y_deg } => (Some(fov_y_deg), None),
            Projection::Orthographic { half_height } => (None, Some(half_height)),
        };
        CameraStats { position: c.eye.to_array(), focal_point: c.target.to_array(), view_up: c.basis().2.to_array(), view_angle, parallel_scale }
    }
}

/// One rendered frame: the picture (linear, premultiplied, no legend yet), a one-line summary and
/// the statistics as JSON.
pub struct Frame {
    pub image: Image,
    pub summary: String,
    pub stats: serde_json::Value,
    /// Milliseconds the frame took (the fastest of `--frames`).
    pub ms: f64,
    /// Rays that left the mesh's walk without an exit (ray casting only): 0 unless something is wrong.
    /// The window shows it; `render` has it in the summary line.
    #[cfg_attr(not(feature = "view"), allow(dead_code))]
    pub lost_rays: Option<u64>,
}

/// What runs on the CPU only in `args`, if anything: a backend of `gpu` is then refused, `auto` falls back.
pub fn cpu_only(args: &Args) -> Option<&'static str> {
    if args.method == "project" && args.layers() {
        Some("cell projection with isosurfaces or --context layers (the default scene has both)")
    } else if args.reference {
        Some("the f64 reference (--reference)")
    } else if args.samples.is_some() {
        Some("post-classification sampling (--samples)")
    } else {
        None
    }
}

impl Args {
    fn builtin(&self) -> bool {
        self.scene.file.is_none()
    }

    /// What `--context` draws (outline for the built-in scene unless told).
    pub fn context(&self) -> ContextKind {
        self.context.unwrap_or(if self.builtin() { ContextKind::Outline } else { ContextKind::None })
    }

    /// The isosurfaces drawn in the volume: `--iso`, or the default scene's two.
    pub fn isosurfaces(&self, range: (f64, f64)) -> Vec<IsoLayer> {
        if self.builtin() && self.isos.is_empty() { default_scene_isosurfaces(range) } else { self.isos.clone() }
    }

    fn layers(&self) -> bool {
        !self.isos.is_empty() || self.builtin() || self.context() != ContextKind::None
    }

    /// The background as PNG output composites over (linear, or display values in display space).
    pub fn background(&self) -> [f32; 3] {
        if self.scene.display_space() { self.background.map(|c| linear_to_srgb(c as f64) as f32) } else { self.background }
    }

    /// The integrator's name as the summary and the stats give it.
    fn integrator_name(&self) -> String {
        if self.reference {
            "reference (exact f64 segments, no early termination)".to_string()
        } else if let Some(n) = self.samples {
            format!("post-classification, {n} samples per segment")
        } else {
            let p = self.preint;
            format!("pre-integrated {}x{}x{}", p.scalar, p.scalar, p.length)
        }
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let backend = Backend::open(&args.backend, cpu_only(&args))?;
    let mut scene = args.scene.load()?;
    let adjacency = scene.adjacency.take();
    let camera = scene.camera;
    let rays = camera.width as u64 * camera.height as u64;
    let bar = ProgressBar::with_draw_target(Some(rays), ProgressDrawTarget::hidden());
    bar.set_style(ProgressStyle::with_template("{spinner} rendering [{bar:40}] {percent}% {eta}").expect("static template"));
    let started = Instant::now();
    let progress = |n: u64| {
        // Only renders that take over a second show a bar.
        if bar.is_hidden() && started.elapsed().as_secs_f64() > 1.0 {
            bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        bar.inc(n);
    };
    let (table, table_ms) = table_for(&args, &scene)?;
    let frame = with_renderer(&args, &scene, table.as_ref(), adjacency, &backend, |render| timed(args.frames, &progress, |p| render(&camera, p)))?;
    bar.finish_and_clear();
    save(&args, &scene, &camera, &backend, frame, table_ms)
}

/// Write `frame` as `render` does: to `--output` (a PNG with the legend unless `--no-legend`), the
/// summary line on stdout, the statistics to `--stats`.
pub fn save(args: &Args, scene: &Scene, camera: &Camera, backend: &Backend, mut frame: Frame, table_ms: f64) -> anyhow::Result<()> {
    let (input, field) = (&scene.input, &scene.field);
    let png = args.output.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"));
    let legend = (png && !args.no_legend).then(|| draw_legend(&mut frame.image, args, scene)).flatten();
    frame.image.save_encoded(&args.output, args.background(), !args.scene.display_space())?;
    println!("{}: {}x{} {} {}: {}", args.output.display(), camera.width, camera.height, args.method, args.integrator_name(), frame.summary);
    if let Some(path) = &args.stats {
        let s = Stats {
            file: &input.label,
            field,
            method: &args.method,
            backend: backend.name(),
            integrator: args.integrator_name(),
            range: scene.range,
            scale: &args.scene.scale,
            compositing: &args.scene.compositing,
            opacity_model: &args.scene.opacity_model,
            context: args.context(),
            opacity_unit: scene.opacity_unit,
            camera: CameraStats::of(camera),
            legend,
            width: camera.width,
            height: camera.height,
            tets: input.mesh.tet_count(),
            render: frame.stats,
            table_ms,
            load_ms: input.load_ms,
        };
        std::fs::write(path, serde_json::to_string_pretty(&s)?).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    }
    Ok(())
}

/// Draw the field's legend into `image` as PNG output has it; None where the image is too small.
pub fn draw_legend(image: &mut Image, args: &Args, scene: &Scene) -> Option<Legend> {
    let legend = Legend::new(&scene.field, scene.range, scene.log);
    legend.draw(image, &scene.tf, scene.opacity_unit, args.background()).then_some(legend)
}

/// A function rendering one frame for a camera, reporting progress in rays or tets.
pub type RenderFn<'r> = dyn Fn(&Camera, &(dyn Fn(u64) + Sync)) -> anyhow::Result<Frame> + 'r;

/// The pre-integration table `args` renders `scene` with (none for `--reference` or `--samples`), and
/// the milliseconds its build took. A caller rendering many frames keeps it while only the renderer
/// changes: it depends on the scene and `--preint` alone.
pub fn table_for(args: &Args, scene: &Scene) -> anyhow::Result<(Option<PreintegrationTable>, f64)> {
    let start = Instant::now();
    let table = (!args.reference && args.samples.is_none()).then(|| scene.table(args.preint)).transpose()?;
    Ok((table, start.elapsed().as_secs_f64() * 1e3))
}

/// Build what `args` renders `scene` with on `backend` (the ray caster or projector with its layers,
/// the mesh on the GPU), with `table_for`'s table, and hand `frames` a function rendering one frame
/// per camera. `render` renders one (or `--frames`); `view` renders one per view change and rebuilds
/// only when the scene changes.
pub fn with_renderer<T>(args: &Args, scene: &Scene, table: Option<&PreintegrationTable>, adjacency: Option<tetvr::FaceAdjacency>, backend: &Backend, frames: impl FnOnce(&RenderFn) -> anyhow::Result<T>) -> anyhow::Result<T> {
    let (mesh, field, tf) = (&scene.input.mesh, &scene.field, &scene.tf);
    let (integrator, ert) = match (args.reference, args.samples, table) {
        (true, _, _) => (Integrator::Exact(tf), 1.0),
        (false, Some(n), _) => (Integrator::Samples { n, tf }, args.early_termination),
        (false, None, Some(table)) => (Integrator::Table(table), args.early_termination),
        (false, None, None) => anyhow::bail!("pre-integration without its table: build it with render::table_for"),
    };
    let context = args.context();
    let mut isos = args.isosurfaces(scene.range);
    // In display space the colours stay as given, the background too (both were decoded from sRGB).
    if args.scene.display_space() {
        for iso in &mut isos {
            iso.color = iso.color.map(linear_to_srgb);
        }
    }
    let on = backend.name().to_uppercase();
    if args.method == "project" {
        let sort = if args.sort == "centroid" { VisibilitySort::Centroid } else { VisibilitySort::Mpvo };
        let projector = Projector::with_adjacency(mesh, field, sort, adjacency)?.with_isosurfaces(isos)?.with_context(context)?;
        let interpolation = if args.interpolation == "linear" { Interpolation::Linear } else { Interpolation::Perspective };
        let settings = ProjectSettings { interpolation, early_termination: ert };
        let frame = |image, stats: ProjectStats, json| Frame { image, summary: format!("{} on the {on}", project_summary(&stats, &args.sort)), stats: json, ms: stats.ms, lost_rays: None };
        match integrator {
            Integrator::Table(table) => {
                let projection = backend.projection(&projector)?;
                frames(&|camera, p| projection.render(camera, table, &args.gpu_table, settings, p).map(|(i, s, j)| frame(i, s, j)))
            }
            _ => frames(&|camera, p| {
                let (image, stats) = projector.render(camera, integrator, settings, p);
                let json = serde_json::to_value(&stats)?;
                Ok(frame(image, stats, json))
            }),
        }
    } else {
        let caster = Raycaster::with_adjacency(mesh, field, adjacency)?.with_isosurfaces(isos)?.with_context(context);
        let settings = RaycastSettings { early_termination: ert, ..Default::default() };
        let frame = |image, stats: RenderStats, json| Frame {
            image,
            summary: format!("{:.1} ms on the {on} ({:.1} M tet steps/s), {} lost, {} stuck rays", stats.ms, stats.million_steps_per_s, stats.lost_rays, stats.stuck_rays),
            stats: json,
            ms: stats.ms,
            lost_rays: Some(stats.lost_rays),
        };
        match integrator {
            Integrator::Table(table) => {
                let walk = backend.walk(&caster)?;
                frames(&|camera, p| walk.render(camera, table, &args.gpu_table, settings, p).map(|(i, s, j)| frame(i, s, j)))
            }
            _ => frames(&|camera, p| {
                let (image, stats) = caster.render(camera, integrator, settings, p);
                let json = serde_json::to_value(&stats)?;
                Ok(frame(image, stats, json))
            }),
        }
    }
}

/// The built-in default scene shows what tetvr does at a glance: the volume with two isosurfaces of
/// the wavelet field inside it, an opaque orange core and a translucent blue shell.
fn default_scene_isosurfaces((lo, hi): (f64, f64)) -> Vec<IsoLayer> {
    let at = |f: f64| lo + f * (hi - lo);
    [(at(0.66), "orange", 1.0), (at(0.42), "#3366ff", 0.35)]
        .map(|(value, colour, opacity)| parse_iso(&format!("{value}:{colour}:{opacity}")).expect("valid colours"))
        .to_vec()
}

/// Render `frames` frames after a warm-up when more than one is asked for: the stats keep the fastest
/// frame and add the median (`median_ms`).
fn timed(frames: u32, progress: &(dyn Fn(u64) + Sync), render: impl Fn(&(dyn Fn(u64) + Sync)) -> anyhow::Result<Frame>) -> anyhow::Result<Frame> {
    if frames == 1 {
        return render(progress);
    }
    let quiet = |_: u64| {};
    render(&quiet)?;
    let mut runs = Vec::new();
    for _ in 0..frames {
        runs.push(render(&quiet)?);
    }
    let mut ms: Vec<f64> = runs.iter().map(|r| r.ms).collect();
    ms.sort_by(f64::total_cmp);
    let median = ms[ms.len() / 2];
    let mut fastest = runs.into_iter().min_by(|a, b| a.ms.total_cmp(&b.ms)).expect("at least one frame");
    fastest.stats["median_ms"] = median.into();
    fastest.stats["frames"] = frames.into();
    Ok(fastest)
}

/// One line on what a projection did: time, order, anomalies.
pub fn project_summary(stats: &ProjectStats, sort: &str) -> String {
    let o = &stats.order;
    let mut line = format!(
        "{:.1} ms ({:.2} M tets/s; {sort} sort {:.1} ms), {} fragments",
        stats.ms, stats.million_tets_per_s, o.sort_ms, stats.fragments
    );
    if o.gap_constraints > 0 {
        line += &format!(", {} gap constraints (non-convex)", o.gap_constraints);
    }
    if o.cycle_breaks > 0 {
        line += &format!(", {} cells in visibility cycles, {} cycle breaks", o.cycle_cells, o.cycle_breaks);
    }
    if let Some(c) = o.order_conflicts.filter(|&c| c > 0) {
        line += &format!(", {c} order conflicts");
    }
    if stats.clipped_tets > 0 {
        line += &format!(", {} tets clipped at the near plane", stats.clipped_tets);
    }
    line
}

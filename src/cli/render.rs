use super::backend::{self, Backend};
use super::scene::{parse_rgb, parse_table, SceneArgs};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;
use tetvr::legend::Legend;
use tetvr::optics::context::ContextKind;
use tetvr::optics::preintegration::TableSize;
use tetvr::optics::transfer_function::{linear_to_srgb, srgb_to_linear};
use tetvr::project::{Interpolation, ProjectSettings, ProjectStats, Projector, VisibilitySort};
use tetvr::raycast::{Integrator, IsoLayer, RaycastSettings, Raycaster, RenderStats};

#[derive(clap::Args)]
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
    method: String,
    /// Visibility order for --method project: mpvo (exact, with gap constraints for non-convex meshes
    /// and cycle detection) or centroid (by cell-centre depth, approximate, needs no adjacency).
    #[arg(long, default_value = "mpvo", value_parser = ["mpvo", "centroid"])]
    sort: String,
    /// Interpolation across projected triangles for --method project: perspective (exact) or linear
    /// (the classic screen-space approximation, for comparison).
    #[arg(long, default_value = "perspective", value_parser = ["perspective", "linear"])]
    interpolation: String,
    #[arg(long, default_value = "cpu", value_parser = backend::CHOICES, help = backend::HELP)]
    backend: String,
    #[arg(long, default_value = "buffer", value_parser = backend::GPU_TABLES, help = backend::GPU_TABLE_HELP)]
    gpu_table: String,
    /// For timing: render this many frames after one warm-up frame; the stats report the fastest
    /// (`ms`, `gpu_ms`) and the median (`median_ms`).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1000))]
    frames: u32,
    /// Pre-integration table size SCALARxSCALARxLENGTH (lengths spaced uniformly up to the longest edge).
    #[arg(long, default_value = "128x128x64", value_parser = parse_table, conflicts_with_all = ["samples", "reference"])]
    preint: TableSize,
    /// Post-classification sampling with N samples per tet segment instead of pre-integration.
    #[arg(long, value_name = "N", conflicts_with = "reference", value_parser = clap::value_parser!(u32).range(1..))]
    samples: Option<u32>,
    /// The f64 ground truth: exact segment integrals, no early ray termination.
    #[arg(long)]
    reference: bool,
    /// Stop a ray at this opacity (costs at most 1 - value of each pixel's colour).
    #[arg(long, default_value_t = 0.99)]
    early_termination: f64,
    /// Background behind the volume in PNG output, as R,G,B in 0..1 (sRGB).
    #[arg(long, default_value = "1,1,1", value_parser = parse_rgb)]
    background: [f32; 3],
    /// Draw an isosurface inside the volume: VALUE[:COLOUR[:OPACITY]], colour as #rrggbb or a name
    /// (white, gray, red, green, blue, orange, yellow), opacity 0..1 (default 1). Repeatable.
    #[arg(long = "iso", value_name = "V[:COLOUR[:OPACITY]]", value_parser = parse_iso, allow_hyphen_values = true)]
    isos: Vec<IsoLayer>,
    /// The mesh's boundary drawn as context, in depth order with the volume, so the part's shape shows
    /// where the field is transparent: surface, a faint grey shaded surface where rays enter and leave
    /// the mesh; outline, its feature edges (where boundary faces turn by more than 30 degrees, as
    /// ParaView's Feature Edges) as dark lines; none, the volume alone. Every method and backend.
    /// [default: outline for the built-in scene, none for a file]
    #[arg(long, value_parser = parse_context)]
    context: Option<ContextKind>,
    /// No colour legend in PNG output (EXR output, for measuring, never has one).
    #[arg(long)]
    no_legend: bool,
    /// Output image: .png (8-bit sRGB, with a colour legend) or .exr (linear float).
    #[arg(short, long, default_value = "tetvr.png")]
    output: PathBuf,
    /// Write render statistics as JSON here.
    #[arg(long, value_name = "OUT.json")]
    stats: Option<PathBuf>,
}

fn parse_context(s: &str) -> Result<ContextKind, String> {
    match s {
        "none" => Ok(ContextKind::None),
        "surface" => Ok(ContextKind::Surface),
        "outline" => Ok(ContextKind::Outline),
        other => Err(format!("'{other}': use none, surface or outline")),
    }
}

fn parse_iso(s: &str) -> Result<IsoLayer, String> {
    let mut parts = s.splitn(3, ':');
    let value: f64 = parts.next().unwrap_or("").trim().parse().map_err(|_| format!("'{s}': the isovalue must be a number"))?;
    let srgb = match parts.next().map(str::trim) {
        None | Some("") => [0.9, 0.9, 0.9],
        Some(hex) if hex.starts_with('#') && hex.len() == 7 => {
            let byte = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).map(|b| b as f64 / 255.0).map_err(|_| format!("bad colour '{hex}'"));
            [byte(1)?, byte(3)?, byte(5)?]
        }
        Some(name) => match name {
            "white" => [1.0, 1.0, 1.0],
            "gray" | "grey" => [0.6, 0.6, 0.6],
            "red" => [0.85, 0.15, 0.1],
            "green" => [0.2, 0.7, 0.25],
            "blue" => [0.15, 0.35, 0.9],
            "orange" => [1.0, 0.55, 0.1],
            "yellow" => [0.95, 0.85, 0.2],
            other => return Err(format!("unknown colour '{other}': use #rrggbb or white, gray, red, green, blue, orange, yellow")),
        },
    };
    let opacity: f64 = match parts.next() {
        None => 1.0,
        Some(o) => o.trim().parse().ok().filter(|a| (0.0..=1.0).contains(a)).ok_or_else(|| format!("'{o}': opacity must be in 0..1"))?,
    };
    Ok(IsoLayer { value, color: srgb.map(srgb_to_linear), opacity })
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

pub fn run(args: Args) -> anyhow::Result<()> {
    let builtin = args.scene.file.is_none();
    let context = args.context.unwrap_or(if builtin { ContextKind::Outline } else { ContextKind::None });
    let layers = !args.isos.is_empty() || builtin || context != ContextKind::None;
    let cpu_only = if args.method == "project" && layers {
        Some("cell projection with isosurfaces or --context layers (the default scene has both)")
    } else if args.reference {
        Some("the f64 reference (--reference)")
    } else if args.samples.is_some() {
        Some("post-classification sampling (--samples)")
    } else {
        None
    };
    let backend = Backend::open(&args.backend, cpu_only)?;
    let mut scene = args.scene.load()?;
    let adjacency = scene.adjacency.take();
    let (input, field, tf, camera) = (&scene.input, &scene.field, &scene.tf, &scene.camera);
    let mesh = &input.mesh;
    let table_start = Instant::now();
    let table;
    let (integrator, name, ert) = if args.reference {
        (Integrator::Exact(tf), "reference (exact f64 segments, no early termination)".to_string(), 1.0)
    } else if let Some(n) = args.samples {
        (Integrator::Samples { n, tf }, format!("post-classification, {n} samples per segment"), args.early_termination)
    } else {
        table = scene.table(args.preint)?;
        let p = args.preint;
        (Integrator::Table(&table), format!("pre-integrated {}x{}x{}", p.scalar, p.scalar, p.length), args.early_termination)
    };
    let table_ms = table_start.elapsed().as_secs_f64() * 1e3;
    let mut isos = if builtin && args.isos.is_empty() { default_scene_isosurfaces(scene.range) } else { args.isos.clone() };
    // In display space the colours stay as given, the background too (both were decoded from sRGB).
    let display = args.scene.display_space();
    let background = if display { args.background.map(|c| linear_to_srgb(c as f64) as f32) } else { args.background };
    if display {
        for iso in &mut isos {
            iso.color = iso.color.map(linear_to_srgb);
        }
    }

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
    let (mut image, summary, stats) = if args.method == "project" {
        let sort = if args.sort == "centroid" { VisibilitySort::Centroid } else { VisibilitySort::Mpvo };
        let projector = Projector::with_adjacency(mesh, field, sort, adjacency)?.with_isosurfaces(isos.clone())?.with_context(context)?;
        let interpolation = if args.interpolation == "linear" { Interpolation::Linear } else { Interpolation::Perspective };
        let settings = ProjectSettings { interpolation, early_termination: ert };
        let (image, stats, json) = match integrator {
            Integrator::Table(table) => timed(args.frames, &progress, |s: &ProjectStats| s.ms, |p| backend.project(&projector, camera, table, &args.gpu_table, settings, p))?,
            _ => {
                let (image, stats) = projector.render(camera, integrator, settings, &progress);
                let json = serde_json::to_value(&stats)?;
                (image, stats, json)
            }
        };
        let summary = format!("{} on the {}", project_summary(&stats, &args.sort), backend.name().to_uppercase());
        (image, summary, json)
    } else {
        let caster = Raycaster::with_adjacency(mesh, field, adjacency)?.with_isosurfaces(isos.clone())?.with_context(context);
        let settings = RaycastSettings { early_termination: ert, ..Default::default() };
        let (image, stats, json) = match integrator {
            Integrator::Table(table) => {
                let walk = backend.walk(&caster)?;
                timed(args.frames, &progress, |s: &RenderStats| s.ms, |p| walk.render(camera, table, &args.gpu_table, settings, p))?
            }
            _ => {
                let (image, stats) = caster.render(camera, integrator, settings, &progress);
                let json = serde_json::to_value(&stats)?;
                (image, stats, json)
            }
        };
        let summary = format!(
            "{:.1} ms on the {} ({:.1} M tet steps/s), {} lost, {} stuck rays",
            stats.ms,
            backend.name().to_uppercase(),
            stats.million_steps_per_s,
            stats.lost_rays,
            stats.stuck_rays
        );
        (image, summary, json)
    };
    bar.finish_and_clear();
    let png = args.output.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"));
    let legend = (png && !args.no_legend).then(|| Legend::new(field, scene.range, scene.log));
    let legend = legend.filter(|l| l.draw(&mut image, tf, scene.opacity_unit, background));
    image.save_encoded(&args.output, background, !display)?;
    println!("{}: {}x{} {} {}: {summary}", args.output.display(), camera.width, camera.height, args.method, name);
    if let Some(path) = &args.stats {
        let s = Stats {
            file: &input.label,
            field,
            method: &args.method,
            backend: backend.name(),
            integrator: name,
            range: scene.range,
            scale: &args.scene.scale,
            compositing: &args.scene.compositing,
            opacity_model: &args.scene.opacity_model,
            context,
            opacity_unit: scene.opacity_unit,
            camera: CameraStats::of(camera),
            legend,
            width: camera.width,
            height: camera.height,
            tets: mesh.tet_count(),
            render: stats,
            table_ms,
            load_ms: input.load_ms,
        };
        std::fs::write(path, serde_json::to_string_pretty(&s)?).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    }
    Ok(())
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
/// frame (`ms_of` reads a frame's time) and add the median (`median_ms`).
fn timed<T>(frames: u32, progress: &(dyn Fn(u64) + Sync), ms_of: impl Fn(&T) -> f64, render: impl Fn(&(dyn Fn(u64) + Sync)) -> anyhow::Result<(tetvr::image::Image, T, serde_json::Value)>) -> anyhow::Result<(tetvr::image::Image, T, serde_json::Value)> {
    if frames == 1 {
        return render(progress);
    }
    let quiet = |_: u64| {};
    render(&quiet)?;
    let mut runs = Vec::new();
    for _ in 0..frames {
        runs.push(render(&quiet)?);
    }
    let mut ms: Vec<f64> = runs.iter().map(|r| ms_of(&r.1)).collect();
    ms.sort_by(f64::total_cmp);
    let median = ms[ms.len() / 2];
    let (image, stats, mut json) = runs.into_iter().min_by(|a, b| ms_of(&a.1).total_cmp(&ms_of(&b.1))).expect("at least one frame");
    json["median_ms"] = median.into();
    json["frames"] = frames.into();
    Ok((image, stats, json))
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

//! `tetvr bench`: speed against accuracy for every configuration, on one scene or several, against
//! the f64 reference; a table (stdout, JSON, CSV), a chart panel per scene with its Pareto front, and
//! with `--scenes all` a chart of time against mesh size.

use tetvr::render::Backend;
use super::provenance::Provenance;
use super::scene::SceneArgs;
use tetvr::camera::Camera;
use tetvr::render::Scene;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;
use tetvr::image::Image;
use tetvr::optics::preintegration::TableSize;
use tetvr::optics::tolerance::ErrorBudget;
use tetvr::optics::PreintegrationTable;
use tetvr::project::{Interpolation, ProjectSettings, Projector, VisibilitySort};
use tetvr::raycast::{Integrator, RaycastSettings, Raycaster};

/// The scene options are `render`'s (the view included), at a smaller default size: every
/// configuration is compared against an f64 reference render.
#[derive(clap::Args)]
#[command(mut_arg("size", |a| a.default_value("256x256")))]
#[command(after_help = "Examples:
  tetvr bench                              the default scene -> bench.svg
  tetvr bench --scenes all -o bench.svg    also a high-frequency transfer function on it, post.vtk and
                                           kiefer (from ../shared/data), and bench-sizes.svg: time
                                           against mesh size at 98k, 976k and 5M tets
  tetvr bench mesh.vtu --field p --csv p.csv   one file's scene")]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
    /// default: the scene the other options describe; all: that one, the same mesh under a transfer
    /// function of narrow opacity spikes, post.vtk and kiefer where ../shared/data has them, and time
    /// against mesh size.
    #[arg(long, default_value = "default", value_parser = ["default", "all"])]
    scenes: String,
    /// Grid sizes (cubes per axis, 5 tets each) of the size chart: 27, 58, 100 give 98k, 976k, 5M tets.
    #[arg(long, value_delimiter = ',', default_value = "27,58,100")]
    sizes: Vec<u32>,
    /// Early ray termination for the measured runs; 1.0 (off) isolates the integration error. Two
    /// rows always show the defaults with their early termination: the render's default (the table and
    /// threshold --tolerance asks for) and the fixed 128x128x64 table at 0.99 it replaced.
    #[arg(long, default_value_t = 1.0)]
    early_termination: f64,
    /// The tolerance of the default row (see `tetvr render --help`).
    #[arg(long, value_name = "E", default_value = "1/255", value_parser = super::scene::parse_tolerance)]
    tolerance: f64,
    #[arg(long, default_value = "cpu", value_parser = super::choices(tetvr::render::BackendChoice::NAMES), help = "Also measure the pre-integrated ray caster on the GPU: gpu, or auto where a hardware adapter opens (cpu: CPU rows only)")]
    backend: String,
    /// Timed runs per configuration (the fastest counts).
    #[arg(long, default_value_t = 3)]
    runs: u32,
    /// Speed-against-accuracy chart (SVG); with --scenes all, the size chart goes next to it as
    /// NAME-sizes.svg.
    #[arg(short, long, default_value = "bench.svg")]
    output: PathBuf,
    /// Also write the table as JSON.
    #[arg(long, value_name = "OUT.json")]
    json: Option<PathBuf>,
    /// Also write the table as CSV.
    #[arg(long, value_name = "OUT.csv")]
    csv: Option<PathBuf>,
}

/// One measured frame: the picture, its milliseconds, and (ray casting) lost and stuck rays.
type Frame = (Image, f64, Option<(u64, u64)>);

#[derive(Serialize, Clone)]
struct Row {
    scene: String,
    tets: usize,
    method: String,
    family: &'static str,
    ms: f64,
    setup_ms: f64,
    rmse: f64,
    max_abs: f64,
    /// Ray casting only (projection loses no rays; it has no rays).
    lost_rays: Option<u64>,
    stuck_rays: Option<u64>,
    /// Where and when (`Provenance`): flat, so the CSV has a column each.
    date: String,
    machine: String,
    commit: &'static str,
    adapter: String,
}

const TABLES: [(usize, usize); 5] = [(16, 8), (32, 16), (64, 32), (128, 64), (256, 128)];
const SAMPLES: [u32; 5] = [1, 2, 4, 8, 16];
const GPU_TABLES: [(&str, &str); 3] = [("buffer", "GPU, table in a buffer"), ("texture-f16", "GPU, table in an f16 texture"), ("texture-f32", "GPU, table in an f32 texture")];

/// Everything a measurement reports besides its numbers.
struct Context<'a> {
    backend: &'a Backend,
    adapter: String,
    provenance: Provenance,
    runs: u32,
    early_termination: f64,
    tolerance: f64,
    bar: ProgressBar,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let backend = super::open_backend(&args.backend, None)?;
    let adapter = match &backend {
        Backend::Cpu => "none (CPU)".to_string(),
        #[cfg(feature = "gpu")]
        Backend::Gpu(g) => g.describe(),
    };
    let scenes = scenes(&args)?;
    let gpu_configs = if matches!(backend, Backend::Cpu) { 0 } else { TABLES.len() * GPU_TABLES.len() + 1 };
    let per_scene = (SAMPLES.len() + TABLES.len() + 2 + 3 + gpu_configs) as u64 * args.runs.max(1) as u64;
    let sizes = if args.scenes == "all" { args.sizes.len() as u64 * 3 } else { 0 };
    let bar = ProgressBar::with_draw_target(Some(per_scene * scenes.len() as u64 + sizes), ProgressDrawTarget::stderr());
    bar.set_style(ProgressStyle::with_template("{spinner} bench [{bar:40}] {pos}/{len} {msg} {eta}").expect("static template"));
    let cx = Context { backend: &backend, adapter, provenance: Provenance::now(), runs: args.runs.max(1), early_termination: args.early_termination, tolerance: args.tolerance, bar };
    let mut rows = Vec::new();
    let mut titles = Vec::new();
    for (name, scene) in &scenes {
        let camera = args.scene.camera(scene.mesh().bounds())?;
        titles.push((name.clone(), format!("{name}: {} tets, {}x{}", scene.mesh().tet_count(), camera.width, camera.height)));
        rows.extend(measure_scene(name, scene, &camera, &cx)?);
    }
    let size_rows = if args.scenes == "all" { measure_sizes(&args, &cx)? } else { Vec::new() };
    cx.bar.finish_and_clear();
    println!("{}; adapter {}; RMSE and max error against the f64 reference, early termination {}", cx.provenance.line(), cx.adapter, args.early_termination);
    for (name, title) in &titles {
        println!("\n{title}\n\n| method | ms | table ms | RMSE | max abs | lost | stuck |\n|---|---|---|---|---|---|---|");
        for r in rows.iter().filter(|r| &r.scene == name) {
            let opt = |v: Option<u64>| v.map_or("-".to_string(), |v| v.to_string());
            println!("| {} | {:.1} | {:.1} | {:.2e} | {:.2e} | {} | {} |", r.method, r.ms, r.setup_ms, r.rmse, r.max_abs, opt(r.lost_rays), opt(r.stuck_rays));
        }
    }
    if !size_rows.is_empty() {
        println!("\ntime against mesh size ({}x{})\n\n| tets | method | ms | RMSE |\n|---|---|---|---|", args.scene.view.size.0, args.scene.view.size.1);
        for r in &size_rows {
            println!("| {} | {} | {:.1} | {:.2e} |", r.tets, r.method, r.ms, r.rmse);
        }
    }
    chart(&rows, &titles, &args.output, &format!("speed against accuracy ({}, commit {})", cx.provenance.date, cx.provenance.commit))?;
    if !size_rows.is_empty() {
        size_chart(&size_rows, &sizes_path(&args.output), &format!("time against mesh size, {}x{} ({}, commit {})", args.scene.view.size.0, args.scene.view.size.1, cx.provenance.date, cx.provenance.commit))?;
    }
    let all: Vec<&Row> = rows.iter().chain(&size_rows).collect();
    if let Some(path) = &args.json {
        std::fs::write(path, serde_json::to_string_pretty(&all)?).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    }
    if let Some(path) = &args.csv {
        let mut w = csv::Writer::from_path(path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        for r in &all {
            w.serialize(r)?;
        }
        w.flush()?;
    }
    Ok(())
}

/// The scenes `--scenes` names, each loaded.
fn scenes(args: &Args) -> anyhow::Result<Vec<(String, Scene)>> {
    let base = args.scene.load()?;
    let name = args.scene.file.as_ref().map_or("default scene".to_string(), |f| f.file_name().map_or("file".into(), |n| n.to_string_lossy().into_owned()));
    if args.scenes != "all" {
        return Ok(vec![(name, base)]);
    }
    // The same mesh and view under a transfer function of narrow spikes (loaded once, not again).
    let spiked = base.with_transfer_function(tetvr::stability::cases::spikes(base.range, base.opacity_unit * 8.0, 0.02));
    let mut out = vec![(name.clone(), base), (format!("{name}, opacity spikes 2% wide"), spiked)];
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    for (file, field, label) in [("post.vtk", "Pressure", "post.vtk"), ("kiefer/dataset.vtu", "Equivalent (von-Mises) Stress (psi)", "kiefer")] {
        let path = shared.join(file);
        if !path.exists() {
            eprintln!("tetvr bench: {} is not here: that scene is left out", path.display());
            continue;
        }
        let mut scene_args = args.scene.clone();
        (scene_args.file, scene_args.field, scene_args.opacity_unit) = (Some(path), Some(field.into()), None);
        out.push((label.to_string(), scene_args.load()?));
    }
    Ok(out)
}

fn sizes_path(chart: &Path) -> PathBuf {
    let stem = chart.file_stem().map_or("bench".into(), |s| s.to_string_lossy().into_owned());
    chart.with_file_name(format!("{stem}-sizes.svg"))
}

/// Render `render` `runs` times: the fastest time, the last picture's error against `reference`.
#[allow(clippy::too_many_arguments)]
fn measured(cx: &Context, runs: u32, scene: (&str, usize), method: String, family: &'static str, setup_ms: f64, reference: &Image, render: &dyn Fn() -> anyhow::Result<Frame>) -> anyhow::Result<Row> {
    cx.bar.set_message(format!("{}: {method}", scene.0));
    let mut best = f64::INFINITY;
    let mut last = None;
    for _ in 0..runs {
        let (img, ms, rays) = render()?;
        best = best.min(ms);
        last = Some((img, rays));
        cx.bar.inc(1);
    }
    let (img, rays) = last.expect("at least one run");
    let d = img.diff(reference)?;
    let (lost_rays, stuck_rays) = (rays.map(|r| r.0), rays.map(|r| r.1));
    Ok(Row {
        scene: scene.0.to_string(),
        tets: scene.1,
        method,
        family,
        ms: best,
        setup_ms,
        rmse: d.rmse,
        max_abs: d.max_abs,
        lost_rays,
        stuck_rays,
        date: cx.provenance.date.clone(),
        machine: cx.provenance.machine.clone(),
        commit: cx.provenance.commit,
        adapter: cx.adapter.clone(),
    })
}

/// Every configuration on one scene: sampling rates, table sizes (CPU, and the GPU's table kinds where
/// one is asked for), the default table with early termination, and the projection variants.
fn measure_scene(name: &str, scene: &Scene, camera: &Camera, cx: &Context) -> anyhow::Result<Vec<Row>> {
    let (mesh, field, tf, range) = (scene.mesh(), scene.field.as_str(), &scene.tf, scene.range);
    let id = (name, mesh.tet_count());
    let caster = Raycaster::new(mesh, field)?;
    let longest = mesh.longest_edge();
    let quiet = |_: u64| {};
    let (reference, _) = caster.render(camera, Integrator::Exact(tf), RaycastSettings { early_termination: 1.0, ..Default::default() }, &quiet);
    let ert = cx.early_termination;
    let cast = |integrator: Integrator, ert: f64| {
        let (img, s) = caster.render(camera, integrator, RaycastSettings { early_termination: ert, ..Default::default() }, &quiet);
        Ok((img, s.ms, Some((s.lost_rays, s.stuck_rays))))
    };
    let mut rows = Vec::new();
    for n in SAMPLES {
        rows.push(measured(cx, cx.runs, id, format!("sampling, {n} per segment"), "post-classification sampling", 0.0, &reference, &|| cast(Integrator::Samples { n, tf }, ert))?);
    }
    let build = |(s, l): (usize, usize)| -> anyhow::Result<(PreintegrationTable, f64)> {
        let start = Instant::now();
        let table = PreintegrationTable::build(tf, range, longest, TableSize { scalar: s, length: l })?;
        Ok((table, start.elapsed().as_secs_f64() * 1e3))
    };
    for (s, l) in TABLES {
        let (table, setup) = build((s, l))?;
        rows.push(measured(cx, cx.runs, id, format!("pre-integrated {s}x{s}x{l}"), "pre-integration table", setup, &reference, &|| cast(Integrator::Table(&table), ert))?);
    }
    // The GPU twin with the same tables, where one was asked for (a warm-up frame first: drivers
    // may finish compiling a pipeline at its first dispatch).
    if !matches!(cx.backend, Backend::Cpu) {
        let walk = cx.backend.walk(&caster)?;
        let gpu_cast = |table: &PreintegrationTable, kind: &str| -> anyhow::Result<Frame> {
            let (img, s, _) = walk.render(&caster, camera, table, kind, RaycastSettings { early_termination: ert, ..Default::default() }, &quiet)?;
            Ok((img, s.ms, Some((s.lost_rays, s.stuck_rays))))
        };
        for (s, l) in TABLES {
            let (table, _) = build((s, l))?;
            for (kind, family) in GPU_TABLES {
                match gpu_cast(&table, kind) {
                    Ok(_) => rows.push(measured(cx, cx.runs, id, format!("GPU {kind} {s}x{s}x{l}"), family, 0.0, &reference, &|| gpu_cast(&table, kind))?),
                    Err(e) => {
                        cx.bar.inc(cx.runs as u64);
                        cx.bar.println(format!("GPU {kind} {s}x{s}x{l}: skipped: {e}"));
                    }
                }
            }
        }
    }
    // The default: the table and threshold the tolerance asks for; then the fixed table it replaced.
    let budget = ErrorBudget::of(cx.tolerance)?;
    let start = Instant::now();
    let table = PreintegrationTable::build_within(tf, range, longest, budget.scalar_miss, budget.length_miss)?;
    let setup = start.elapsed().as_secs_f64() * 1e3;
    let h = &table.header;
    let label = format!("default: tolerance {:.2e} ({}x{}x{} table, early termination {:.4})", cx.tolerance, h.n_scalar, h.n_scalar, h.n_length, budget.early_termination);
    rows.push(measured(cx, cx.runs, id, label, "default", setup, &reference, &|| cast(Integrator::Table(&table), budget.early_termination))?);
    let (fixed, fixed_setup) = build((128, 64))?;
    rows.push(measured(cx, cx.runs, id, "before: 128x128x64, early termination 0.99".into(), "default before the tolerance", fixed_setup, &reference, &|| cast(Integrator::Table(&fixed), 0.99))?);
    // GPU projection (MPVO, the table in a buffer) where a GPU was asked for, after a warm-up frame.
    if !matches!(cx.backend, Backend::Cpu) {
        let projector = Projector::new(mesh, field, VisibilitySort::Mpvo)?;
        let settings = ProjectSettings { interpolation: Interpolation::Perspective, early_termination: ert, shading: None, light: Default::default() };
        let project = || {
            let (img, s, _) = cx.backend.project(&projector, camera, &table, "buffer", settings.clone(), &quiet)?;
            Ok((img, s.ms, None))
        };
        project()?;
        rows.push(measured(cx, cx.runs, id, "GPU projection, MPVO".into(), "GPU cell projection (the default table)", setup, &reference, &project)?);
    }
    // Cell projection with the same table: exact (MPVO) and the two classic approximations.
    for (method, sort, interpolation) in [
        ("projection, MPVO", VisibilitySort::Mpvo, Interpolation::Perspective),
        ("projection, centroid sort", VisibilitySort::Centroid, Interpolation::Perspective),
        ("projection, linear interpolation", VisibilitySort::Mpvo, Interpolation::Linear),
    ] {
        let projector = Projector::new(mesh, field, sort)?;
        let settings = ProjectSettings { interpolation, early_termination: ert, shading: None, light: Default::default() };
        let project = || {
            let (img, s) = projector.render(camera, Integrator::Table(&table), settings.clone(), &quiet);
            Ok((img, s.ms, None))
        };
        rows.push(measured(cx, cx.runs, id, method.into(), "cell projection (the default table)", setup, &reference, &project)?);
    }
    Ok(rows)
}

/// Time against mesh size: the wavelet on grids of `--sizes` cubes per axis, the default table on the
/// CPU walk (and the GPU's where asked), MPVO projection, and 2 samples per segment.
fn measure_sizes(args: &Args, cx: &Context) -> anyhow::Result<Vec<Row>> {
    let mut rows = Vec::new();
    for &cells in &args.sizes {
        cx.bar.set_message(format!("generating {cells}^3 x 5 tets"));
        let mesh = tetvr::mesh::generate::structured_grid([cells; 3], tetvr::mesh::generate::GridSplit::Five, tetvr::mesh::generate::structured::wavelet);
        let (lo, hi) = mesh.field("f")?.range();
        let (a, b) = mesh.bounds();
        // The same box at every size, so one unit (the diagonal / 20) holds for all.
        let unit = args.scene.opacity_unit.unwrap_or((b - a).length() / 20.0);
        let tf = tetvr::render::scene::transfer_function(&args.scene.tf, (lo as f64, hi as f64), args.scene.max_opacity, unit)?;
        let camera = tetvr::camera::Camera::framing(mesh.bounds(), args.scene.view.azimuth, args.scene.view.elevation, tetvr::camera::Projection::Perspective { fov_y_deg: args.scene.view.fov }, args.scene.view.size.0, args.scene.view.size.1);
        let caster = Raycaster::new(&mesh, "f")?;
        let quiet = |_: u64| {};
        let (reference, _) = caster.render(&camera, Integrator::Exact(&tf), RaycastSettings { early_termination: 1.0, ..Default::default() }, &quiet);
        let budget = ErrorBudget::of(cx.tolerance)?;
        let table = PreintegrationTable::build_within(&tf, (lo as f64, hi as f64), mesh.longest_edge(), budget.scalar_miss, budget.length_miss)?;
        let id = ("sizes", mesh.tet_count());
        let cast = |integrator: Integrator| {
            let (img, s) = caster.render(&camera, integrator, RaycastSettings { early_termination: cx.early_termination, ..Default::default() }, &quiet);
            Ok((img, s.ms, Some((s.lost_rays, s.stuck_rays))))
        };
        rows.push(measured(cx, 1, id, "ray casting, table (CPU)".into(), "pre-integration table", 0.0, &reference, &|| cast(Integrator::Table(&table)))?);
        rows.push(measured(cx, 1, id, "ray casting, 2 samples (CPU)".into(), "post-classification sampling", 0.0, &reference, &|| cast(Integrator::Samples { n: 2, tf: &tf }))?);
        let projector = Projector::new(&mesh, "f", VisibilitySort::Mpvo)?;
        let project = || {
            let (img, s) = projector.render(&camera, Integrator::Table(&table), ProjectSettings { interpolation: Interpolation::Perspective, early_termination: cx.early_termination, shading: None, light: Default::default() }, &quiet);
            Ok((img, s.ms, None))
        };
        rows.push(measured(cx, 1, id, "projection, MPVO (CPU)".into(), "cell projection (the default table)", 0.0, &reference, &project)?);
        if !matches!(cx.backend, Backend::Cpu) {
            let walk = cx.backend.walk(&caster)?;
            let gpu = || {
                let (img, s, _) = walk.render(&caster, &camera, &table, "buffer", RaycastSettings { early_termination: cx.early_termination, ..Default::default() }, &quiet)?;
                Ok((img, s.ms, Some((s.lost_rays, s.stuck_rays))))
            };
            gpu()?;
            rows.push(measured(cx, 1, id, "ray casting, table (GPU)".into(), "GPU, table in a buffer", 0.0, &reference, &gpu)?);
        }
    }
    Ok(rows)
}

/// The series of the charts: family, colour.
const FAMILIES: [(&str, plotters::style::RGBColor); 9] = [
    ("post-classification sampling", plotters::style::RGBColor(214, 39, 40)),
    ("pre-integration table", plotters::style::RGBColor(31, 119, 180)),
    ("GPU, table in a buffer", plotters::style::RGBColor(148, 103, 189)),
    ("GPU, table in an f16 texture", plotters::style::RGBColor(23, 190, 207)),
    ("GPU, table in an f32 texture", plotters::style::RGBColor(188, 189, 34)),
    ("default", plotters::style::RGBColor(0, 0, 0)),
    ("default before the tolerance", plotters::style::RGBColor(127, 127, 127)),
    ("cell projection (the default table)", plotters::style::RGBColor(44, 160, 44)),
    ("GPU cell projection (the default table)", plotters::style::RGBColor(140, 86, 75)),
];

/// Tick labels a reader can read: milliseconds as plain numbers, errors as powers of ten.
fn ms_label(v: &f64) -> String {
    if *v >= 10.0 {
        format!("{v:.0}")
    } else if *v >= 1.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

fn error_label(v: &f64) -> String {
    format!("{v:.0e}")
}

/// The configurations no other beats in both time and error, fastest first.
fn pareto(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut sorted = points.to_vec();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut front: Vec<(f64, f64)> = Vec::new();
    for p in sorted {
        if front.last().is_none_or(|q| p.1 < q.1) {
            front.push(p);
        }
    }
    front
}

fn short_label(method: &str) -> String {
    method
        .replace("sampling, ", "")
        .replace(" per segment", " spl")
        .replace("GPU buffer ", "GPU ")
        .replace("GPU texture-", "tex ")
        .replace("pre-integrated ", "")
        .replace(", early termination 0.99", " ert")
        .replace("GPU projection, ", "GPU proj ")
        .replace("projection, ", "proj ")
        .replace("linear interpolation", "linear")
        .replace("centroid sort", "centroid")
}

fn chart(rows: &[Row], scenes: &[(String, String)], path: &Path, title: &str) -> anyhow::Result<()> {
    use plotters::prelude::*;
    let err = |e: &dyn std::fmt::Display| anyhow::anyhow!("{}: {e}", path.display());
    let cols = if scenes.len() > 1 { 2 } else { 1 };
    let rows_n = scenes.len().div_ceil(cols) as u32;
    let root = SVGBackend::new(path, (900 * cols as u32, 620 * rows_n + 40)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root.titled(title, ("sans-serif", 20)).map_err(|e| err(&e))?;
    let panels = root.split_evenly((rows_n as usize, cols));
    for ((name, caption), area) in scenes.iter().zip(panels.iter()) {
        let of: Vec<&Row> = rows.iter().filter(|r| &r.scene == name).collect();
        let (x0, x1) = of.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| (a.min(r.ms), b.max(r.ms)));
        let (y0, y1) = of.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| (a.min(r.rmse.max(1e-9)), b.max(r.rmse.max(1e-9))));
        let mut c = ChartBuilder::on(area)
            .caption(caption, ("sans-serif", 16))
            .margin(14)
            .x_label_area_size(42)
            .y_label_area_size(64)
            .build_cartesian_2d((x0 * 0.7..x1 * 1.6).log_scale(), (y0 * 0.4..y1 * 2.5).log_scale())
            .map_err(|e| err(&e))?;
        c.configure_mesh()
            .x_desc("ms per frame")
            .y_desc("RMSE against the f64 reference")
            .x_label_formatter(&ms_label)
            .y_label_formatter(&error_label)
            .draw()
            .map_err(|e| err(&e))?;
        let front = pareto(&of.iter().map(|r| (r.ms, r.rmse.max(1e-9))).collect::<Vec<_>>());
        c.draw_series(LineSeries::new(front, ShapeStyle::from(&BLACK.mix(0.35)).stroke_width(6)))
            .map_err(|e| err(&e))?
            .label("Pareto front (no configuration is both faster and more accurate)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.35).stroke_width(6)));
        for (family, colour) in FAMILIES {
            let pts: Vec<(f64, f64)> = of.iter().filter(|r| r.family == family).map(|r| (r.ms, r.rmse.max(1e-9))).collect();
            if pts.is_empty() {
                continue;
            }
            c.draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
                .map_err(|e| err(&e))?
                .label(family)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
            c.draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour.filled()))).map_err(|e| err(&e))?;
        }
        // Labels right of their point, moved down or up where they would cover one already placed.
        let mut placed: Vec<(i32, i32, i32, i32)> = Vec::new();
        for r in &of {
            let text = short_label(&r.method);
            let (px, py) = c.backend_coord(&(r.ms, r.rmse.max(1e-9)));
            let (w, h) = (text.len() as i32 * 6 + 4, 13);
            let spot = [0, 13, -13, 26, -26, 39, -39].iter().map(|dy| (px + 7, py - 6 + dy)).find(|&(x, y)| placed.iter().all(|&(a, b, c2, d)| x + w <= a || x >= c2 || y + h <= b || y >= d)).unwrap_or((px + 7, py - 6));
            placed.push((spot.0, spot.1, spot.0 + w, spot.1 + h));
            area.draw(&Text::new(text, (spot.0 - area.get_base_pixel().0, spot.1 - area.get_base_pixel().1), ("sans-serif", 11))).map_err(|e| err(&e))?;
        }
        // Lower left: fast and accurate at once is where no configuration is.
        c.configure_series_labels().position(SeriesLabelPosition::LowerLeft).border_style(BLACK).background_style(WHITE.mix(0.85)).label_font(("sans-serif", 11)).draw().map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

fn size_chart(rows: &[Row], path: &Path, title: &str) -> anyhow::Result<()> {
    use plotters::prelude::*;
    let err = |e: &dyn std::fmt::Display| anyhow::anyhow!("{}: {e}", path.display());
    let root = SVGBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (x0, x1) = rows.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| (a.min(r.tets as f64), b.max(r.tets as f64)));
    let (y0, y1) = rows.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| (a.min(r.ms), b.max(r.ms)));
    let mut c = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(16)
        .x_label_area_size(42)
        .y_label_area_size(64)
        .build_cartesian_2d((x0 * 0.7..x1 * 1.4).log_scale(), (y0 * 0.6..y1 * 1.7).log_scale())
        .map_err(|e| err(&e))?;
    c.configure_mesh()
        .x_desc("tets")
        .y_desc("ms per frame")
        .x_label_formatter(&|v| if *v >= 1e6 { format!("{:.1}M", v / 1e6) } else { format!("{:.0}k", v / 1e3) })
        .y_label_formatter(&ms_label)
        .draw()
        .map_err(|e| err(&e))?;
    let mut methods: Vec<&str> = rows.iter().map(|r| r.method.as_str()).collect();
    methods.dedup();
    methods.sort_unstable();
    methods.dedup();
    for method in methods {
        let colour = FAMILIES.iter().find(|f| rows.iter().any(|r| r.method == method && r.family == f.0)).map_or(BLACK, |f| f.1);
        let pts: Vec<(f64, f64)> = rows.iter().filter(|r| r.method == method).map(|r| (r.tets as f64, r.ms)).collect();
        c.draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
            .map_err(|e| err(&e))?
            .label(method)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
        c.draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour.filled()))).map_err(|e| err(&e))?;
    }
    c.configure_series_labels().position(SeriesLabelPosition::UpperLeft).border_style(BLACK).background_style(WHITE.mix(0.85)).draw().map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_pareto_front_keeps_only_configurations_nothing_beats() {
        let points = [(1.0, 5.0), (2.0, 3.0), (3.0, 4.0), (4.0, 1.0), (0.5, 9.0)];
        assert_eq!(super::pareto(&points), vec![(0.5, 9.0), (1.0, 5.0), (2.0, 3.0), (4.0, 1.0)]);
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!((super::ms_label(&250.0), super::ms_label(&2.5), super::error_label(&1e-5)), ("250".into(), "2.5".into(), "1e-5".into()));
    }
}

use super::backend::Backend;
use super::scene::SceneArgs;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;
use tetvr::optics::preintegration::TableSize;
use tetvr::image::Image;
use tetvr::optics::PreintegrationTable;
use tetvr::project::{Interpolation, ProjectSettings, Projector, VisibilitySort};
use tetvr::raycast::{Integrator, RaycastSettings, Raycaster};

/// The scene options are `render`'s (the view included), at a smaller default size: every
/// configuration is compared against an f64 reference render.
#[derive(clap::Args)]
#[command(mut_arg("size", |a| a.default_value("256x256")))]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
    /// Early ray termination for the measured runs; 1.0 (off) isolates the integration error. A final
    /// row always shows the default table with termination at 0.99, to show what that costs.
    #[arg(long, default_value_t = 1.0)]
    early_termination: f64,
    #[arg(long, default_value = "cpu", value_parser = super::backend::CHOICES, help = "Also measure the pre-integrated ray caster on the GPU: gpu, or auto where a hardware adapter opens (cpu: CPU rows only)")]
    backend: String,
    /// Timed runs per configuration (the fastest counts).
    #[arg(long, default_value_t = 3)]
    runs: u32,
    /// Speed-against-accuracy chart (SVG).
    #[arg(short, long, default_value = "bench.svg")]
    output: PathBuf,
    /// Also write the table as JSON.
    #[arg(long, value_name = "OUT.json")]
    json: Option<PathBuf>,
}

/// One measured frame: the picture, its milliseconds, and (ray casting) lost and stuck rays.
type Frame = (Image, f64, Option<(u64, u64)>);

#[derive(Serialize, Clone)]
struct Row {
    method: String,
    family: &'static str,
    ms: f64,
    setup_ms: f64,
    rmse: f64,
    max_abs: f64,
    /// Ray casting only (projection loses no rays; it has no rays).
    lost_rays: Option<u64>,
    stuck_rays: Option<u64>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let backend = Backend::open(&args.backend, None)?;
    let scene = args.scene.load()?;
    let (input, field, range, tf, camera) = (&scene.input, &scene.field, scene.range, &scene.tf, &scene.camera);
    let mesh = &input.mesh;
    let caster = Raycaster::new(mesh, field)?;
    let longest = mesh.longest_edge();
    let quiet = |_: u64| {};
    let (reference, _) = caster.render(camera, Integrator::Exact(tf), RaycastSettings { early_termination: 1.0, ..Default::default() }, &quiet);
    let mut rows = Vec::new();
    // Each configuration: the fastest of `runs` renders, the error of the last against the reference.
    let mut measure = |method: String, family: &'static str, setup_ms: f64, render: &dyn Fn() -> anyhow::Result<Frame>| -> anyhow::Result<()> {
        let mut best = f64::INFINITY;
        let mut last = None;
        for _ in 0..args.runs.max(1) {
            let (img, ms, rays) = render()?;
            best = best.min(ms);
            last = Some((img, rays));
        }
        let (img, rays) = last.expect("at least one run");
        let d = img.diff(&reference)?;
        eprintln!("{method}: {best:.1} ms, RMSE {:.2e}", d.rmse);
        let (lost_rays, stuck_rays) = (rays.map(|r| r.0), rays.map(|r| r.1));
        rows.push(Row { method, family, ms: best, setup_ms, rmse: d.rmse, max_abs: d.max_abs, lost_rays, stuck_rays });
        Ok(())
    };
    let cast = |integrator: Integrator, ert: f64| {
        let (img, s) = caster.render(camera, integrator, RaycastSettings { early_termination: ert, ..Default::default() }, &quiet);
        Ok((img, s.ms, Some((s.lost_rays, s.stuck_rays))))
    };
    for n in [1u32, 2, 4, 8, 16] {
        measure(format!("sampling, {n} per segment"), "post-classification sampling", 0.0, &|| cast(Integrator::Samples { n, tf }, args.early_termination))?;
    }
    for (s, l) in [(16, 8), (32, 16), (64, 32), (128, 64), (256, 128)] {
        let start = Instant::now();
        let table = PreintegrationTable::build(tf, range, longest, TableSize { scalar: s, length: l })?;
        let setup = start.elapsed().as_secs_f64() * 1e3;
        measure(format!("pre-integrated {s}x{s}x{l}"), "pre-integration table", setup, &|| cast(Integrator::Table(&table), args.early_termination))?;
    }
    // The GPU twin with the same tables, where one was asked for (a warm-up frame first: drivers
    // may finish compiling a pipeline at its first dispatch).
    if !matches!(backend, Backend::Cpu) {
        let walk = backend.walk(&caster)?;
        let gpu_cast = |table: &PreintegrationTable, kind: &str| -> anyhow::Result<Frame> {
            let (img, s, _) = walk.render(camera, table, kind, RaycastSettings { early_termination: args.early_termination, ..Default::default() }, &quiet)?;
            Ok((img, s.ms, Some((s.lost_rays, s.stuck_rays))))
        };
        for (s, l) in [(16, 8), (32, 16), (64, 32), (128, 64), (256, 128)] {
            let table = PreintegrationTable::build(tf, range, longest, TableSize { scalar: s, length: l })?;
            for (kind, family) in [("buffer", "GPU, table in a buffer"), ("texture-f16", "GPU, table in an f16 texture"), ("texture-f32", "GPU, table in an f32 texture")] {
                match gpu_cast(&table, kind) {
                    Ok(_) => measure(format!("GPU {kind} {s}x{s}x{l}"), family, 0.0, &|| gpu_cast(&table, kind))?,
                    Err(e) => eprintln!("GPU {kind} {s}x{s}x{l}: skipped: {e}"),
                }
            }
        }
    }
    let start = Instant::now();
    let table = PreintegrationTable::build(tf, range, longest, TableSize::default())?;
    let setup = start.elapsed().as_secs_f64() * 1e3;
    measure("pre-integrated 128x128x64, early termination 0.99".into(), "default", setup, &|| cast(Integrator::Table(&table), 0.99))?;
    // Cell projection with the same table: exact (MPVO) and the two classic approximations.
    for (method, sort, interpolation) in [
        ("projection, MPVO", VisibilitySort::Mpvo, Interpolation::Perspective),
        ("projection, centroid sort", VisibilitySort::Centroid, Interpolation::Perspective),
        ("projection, linear interpolation", VisibilitySort::Mpvo, Interpolation::Linear),
    ] {
        let projector = Projector::new(mesh, field, sort)?;
        let settings = ProjectSettings { interpolation, early_termination: args.early_termination };
        let project = || {
            let (img, s) = projector.render(camera, Integrator::Table(&table), settings, &quiet);
            Ok((img, s.ms, None))
        };
        measure(method.into(), "cell projection (128x128x64 table)", setup, &project)?;
    }
    println!("{} ({} tets), {}x{}, field '{field}', RMSE and max error against the f64 reference, early termination {}", input.label, mesh.tet_count(), camera.width, camera.height, args.early_termination);
    println!("| method | ms | table ms | RMSE | max abs | lost | stuck |\n|---|---|---|---|---|---|---|");
    for r in &rows {
        let opt = |v: Option<u64>| v.map_or("-".to_string(), |v| v.to_string());
        println!("| {} | {:.1} | {:.1} | {:.2e} | {:.2e} | {} | {} |", r.method, r.ms, r.setup_ms, r.rmse, r.max_abs, opt(r.lost_rays), opt(r.stuck_rays));
    }
    chart(&rows, &args.output, &format!("{}: {} tets, {}x{}", input.label, mesh.tet_count(), camera.width, camera.height))?;
    if let Some(path) = &args.json {
        std::fs::write(path, serde_json::to_string_pretty(&rows)?)?;
    }
    Ok(())
}

fn chart(rows: &[Row], path: &std::path::Path, title: &str) -> anyhow::Result<()> {
    use plotters::prelude::*;
    let root = SVGBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e}"))?;
    let (x0, x1) = rows.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| (a.min(r.ms), b.max(r.ms)));
    let (y0, y1) = rows.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| (a.min(r.rmse.max(1e-9)), b.max(r.rmse)));
    let mut c = ChartBuilder::on(&root)
        .caption(format!("speed against accuracy: {title}"), ("sans-serif", 18))
        .margin(16)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d((x0 * 0.8..x1 * 1.25).log_scale(), (y0 * 0.5..y1 * 2.0).log_scale())
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    c.configure_mesh().x_desc("ms per frame").y_desc("RMSE against the f64 reference").draw().map_err(|e| anyhow::anyhow!("{e}"))?;
    let families = [
        ("post-classification sampling", RED),
        ("pre-integration table", BLUE),
        ("GPU, table in a buffer", MAGENTA),
        ("GPU, table in an f16 texture", CYAN),
        ("GPU, table in an f32 texture", YELLOW),
        ("default", BLACK),
        ("cell projection (128x128x64 table)", GREEN),
    ];
    for (family, color) in families {
        let pts: Vec<(f64, f64)> = rows.iter().filter(|r| r.family == family).map(|r| (r.ms, r.rmse.max(1e-9))).collect();
        if pts.is_empty() {
            continue;
        }
        c.draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
            .map_err(|e| anyhow::anyhow!("{e}"))?
            .label(family)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
        c.draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled()))).map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    for r in rows {
        let label = r.method.replace("sampling, ", "").replace("GPU buffer ", "GPU ").replace("GPU texture-", "tex ").replace("pre-integrated ", "").replace("projection, ", "");
        c.draw_series(std::iter::once(Text::new(label, (r.ms, r.rmse.max(1e-9)), ("sans-serif", 12)))).map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    c.configure_series_labels().border_style(BLACK).background_style(WHITE.mix(0.8)).draw().map_err(|e| anyhow::anyhow!("{e}"))?;
    root.present().map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    Ok(())
}

use tetvr::render::Backend;
use super::scene::{parse_rgb, parse_table, SceneArgs};
use serde::Serialize;
use std::path::PathBuf;
use tetvr::image::Image;
use tetvr::text;
use tetvr::optics::preintegration::TableSize;
use tetvr::optics::tolerance::ErrorBudget;
use tetvr::optics::Integrator;
use tetvr::project::{Interpolation, ProjectSettings, Projector, VisibilitySort};
use tetvr::raycast::{RaycastSettings, Raycaster};

const METHODS: [&str; 8] = ["raycast", "raycast-gpu", "project", "project-centroid", "project-linear", "project-gpu", "project-centroid-gpu", "reference"];

#[derive(clap::Args)]
#[command(after_help = "Methods:\n  raycast           cell-to-cell ray casting, pre-integrated (on --backend)\n  \
                        raycast-gpu       the same on the GPU (shaders/raycast.wgsl)\n  \
                        project           Shirley-Tuchman projection, MPVO order (exact, gap constraints)\n  \
                        project-centroid  projection sorted by cell-centre depth (VTK's order)\n  \
                        project-linear    projection with linear screen-space interpolation (VTK's)\n  \
                        reference         the f64 ground truth (always computed; shown when listed)\n\n\
                        The sheet has one column per method: the picture on top, below it the per-pixel error \
                        against the reference (black 0, white at --error-scale); the reference's column shows the \
                        colour scale.\n\nExamples:\n  tetvr compare                                 the default scene: raycast, project, project-centroid, reference\n  \
                        tetvr compare mesh.vtu --field p --methods raycast,project --json")]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
    /// Comma-separated methods to render, in sheet order.
    #[arg(long, value_delimiter = ',', default_value = "raycast,project,project-centroid,reference", value_parser = METHODS)]
    methods: Vec<String>,
    #[arg(long, default_value = "cpu", value_parser = super::choices(tetvr::render::BackendChoice::NAMES), help = "Where `raycast` runs: cpu, gpu or auto (see `tetvr render --help`); `raycast-gpu` always runs on the GPU")]
    backend: String,
    #[arg(long, default_value = "buffer", value_parser = tetvr::render::options::GPU_TABLES, help = super::render::GPU_TABLE_HELP)]
    gpu_table: String,
    /// The error per channel the fast methods are built to keep (see `tetvr render --help`).
    #[arg(long, value_name = "E", default_value = "1/255", value_parser = super::scene::parse_tolerance)]
    tolerance: f64,
    /// A fixed pre-integration table size for the fast methods instead of the tolerance's.
    #[arg(long, value_parser = parse_table)]
    preint: Option<TableSize>,
    /// Early termination for the fast methods instead of the tolerance's (the reference never
    /// stops early).
    #[arg(long, value_name = "OPACITY")]
    early_termination: Option<f64>,
    /// The error shown as white in the heat maps [default: the largest error of any method].
    #[arg(long, value_name = "ERROR")]
    error_scale: Option<f64>,
    /// Background behind the pictures, as R,G,B in 0..1 (sRGB).
    #[arg(long, default_value = "1,1,1", value_parser = parse_rgb)]
    background: [f32; 3],
    /// The comparison sheet (PNG).
    #[arg(short, long, default_value = "compare.png")]
    output: PathBuf,
    /// The captions' text size in pixels [default: a fortieth of a panel's height, 11 to 32].
    #[arg(long, value_name = "PX", value_parser = super::render::parse_font_size)]
    font_size: Option<f32>,
    /// Print the table as JSON instead of Markdown.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Row {
    method: String,
    ms: f64,
    million_tets_per_s: f64,
    rmse: f64,
    max_abs: f64,
    max_at: (u32, u32),
    /// Ray casting: rays whose walk left the true path (0 expected).
    lost_rays: Option<u64>,
    /// Projection: visibility relations drawn out of order.
    order_conflicts: Option<u64>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let scene = args.scene.load()?;
    let camera = &args.scene.camera(scene.mesh().bounds())?;
    let (mesh, field) = (scene.mesh(), scene.field.as_str());
    let (table, _) = scene.table(args.preint, args.tolerance)?;
    let early_termination = args.early_termination.unwrap_or(ErrorBudget::of(args.tolerance)?.early_termination);
    let quiet = |_: u64| {};
    let caster = Raycaster::new(mesh, field)?;
    let reference_settings = RaycastSettings { early_termination: 1.0, ..Default::default() };
    let (reference, reference_stats) = caster.render(camera, Integrator::Exact(&scene.tf), reference_settings, &quiet);
    let backend = super::open_backend(&args.backend, None)?;
    let gpu = if args.methods.iter().any(|m| m.ends_with("-gpu")) { Some(super::open_backend("gpu", None)?) } else { None };
    let fast_settings = RaycastSettings { early_termination, ..Default::default() };
    let mut panels: Vec<(String, Image)> = Vec::new();
    let mut rows = Vec::new();
    for method in &args.methods {
        let (image, ms, lost, conflicts) = match method.as_str() {
            "reference" => (reference.clone(), reference_stats.ms, Some(reference_stats.lost_rays), None),
            "raycast" | "raycast-gpu" => {
                let on = if method == "raycast" { &backend } else { gpu.as_ref().expect("opened above") };
                let (image, s, _) = on.walk(&caster)?.render(&caster, camera, &table, &args.gpu_table, fast_settings.clone(), &quiet)?;
                (image, s.ms, Some(s.lost_rays), None)
            }
            projection => {
                let sort = if projection.starts_with("project-centroid") { VisibilitySort::Centroid } else { VisibilitySort::Mpvo };
                let interpolation = if projection == "project-linear" { Interpolation::Linear } else { Interpolation::Perspective };
                let projector = Projector::new(mesh, field, sort)?.with_conflict_count()?;
                let on = if projection.ends_with("-gpu") { gpu.as_ref().expect("opened above") } else { &Backend::Cpu };
                let (image, s, _) = on.project(&projector, camera, &table, &args.gpu_table, ProjectSettings { interpolation, early_termination, shading: None, light: Default::default() }, &quiet)?;
                (image, s.ms, None, s.order.order_conflicts)
            }
        };
        let d = image.diff(&reference)?;
        rows.push(Row {
            method: method.clone(),
            ms,
            million_tets_per_s: mesh.tet_count() as f64 / (ms * 1e3),
            rmse: d.rmse,
            max_abs: d.max_abs,
            max_at: d.max_at,
            lost_rays: lost,
            order_conflicts: conflicts,
        });
        panels.push((method.clone(), image));
    }
    let scale = args.error_scale.unwrap_or_else(|| rows.iter().map(|r| r.max_abs).fold(0.0, f64::max)).max(1e-12);
    sheet(&panels, &reference, scale, args.background, args.font_size).save(&args.output, [0.0; 3])?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        println!("{} ({} tets), {}x{}, field '{field}'; errors against the f64 reference; sheet {} (heat-map white = {scale:.2e})", scene.input.label, mesh.tet_count(), camera.width, camera.height, args.output.display());
        println!("| method | ms | M tets/s | RMSE | max abs | lost rays | order conflicts |\n|---|---|---|---|---|---|---|");
        let opt = |v: Option<u64>| v.map_or("-".to_string(), |v| v.to_string());
        for r in &rows {
            println!("| {} | {:.1} | {:.2} | {:.2e} | {:.2e} | {} | {} |", r.method, r.ms, r.million_tets_per_s, r.rmse, r.max_abs, opt(r.lost_rays), opt(r.order_conflicts));
        }
    }
    Ok(())
}

/// Pictures over the background on top, error heat maps below, a label on each panel.
fn sheet(panels: &[(String, Image)], reference: &Image, scale: f64, background: [f32; 3], font_size: Option<f32>) -> Image {
    let (w, h) = (reference.width, reference.height);
    let mut out = Image::new(w * panels.len() as u32, 2 * h);
    let size = font_size.unwrap_or_else(|| text::size_for(h));
    for (i, (name, image)) in panels.iter().enumerate() {
        let x0 = i as u32 * w;
        let below = if name == "reference" { colour_bar(w, h) } else { image.heatmap(reference, scale) };
        for y in 0..h {
            for x in 0..w {
                let p = image.pixels[(y * w + x) as usize];
                let over = [0, 1, 2].map(|k| p[k] + (1.0 - p[3]) * background[k]);
                out.pixels[(y * out.width + x0 + x) as usize] = [over[0], over[1], over[2], 1.0];
                out.pixels[((y + h) * out.width + x0 + x) as usize] = below.pixels[(y * w + x) as usize];
            }
        }
        let caption = if name == "reference" { format!("0 .. {scale:.1e}") } else { "error vs reference".to_string() };
        let margin = 0.3 * size;
        for (label, y, ink) in [(name.as_str(), 0, [0.0; 3]), (caption.as_str(), h, [1.0; 3])] {
            let (label, size) = text::fit(label, size, w as f32 - 2.0 * margin);
            text::draw(&mut out, (x0 as f32 + margin, y as f32 + margin), &label, size, ink, [0.0; 3]);
        }
    }
    out
}

/// The heat map's colour scale, left (0) to right (the scale), over the panel's lower half.
fn colour_bar(w: u32, h: u32) -> Image {
    let mut ramp = Image::new(w, 1);
    for (x, p) in ramp.pixels.iter_mut().enumerate() {
        p[0] = x as f32 / (w.max(2) - 1) as f32;
        p[3] = 1.0;
    }
    let zero = Image { pixels: vec![[0.0, 0.0, 0.0, 1.0]; w as usize], ..ramp.clone() };
    let line = ramp.heatmap(&zero, 1.0);
    let mut out = Image::new(w, h);
    for y in h / 3..h {
        out.pixels[(y * w) as usize..((y + 1) * w) as usize].copy_from_slice(&line.pixels);
    }
    for p in &mut out.pixels[..(h / 3 * w) as usize] {
        *p = [0.0, 0.0, 0.0, 1.0];
    }
    out
}

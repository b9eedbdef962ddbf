use super::{load_input, print_warnings};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;
use tetvr::camera::{Camera, Projection};
use tetvr::optics::preintegration::TableSize;
use tetvr::optics::{PreintegrationTable, TransferFunction};
use tetvr::optics::transfer_function::srgb_to_linear;
use tetvr::project::{Interpolation, ProjectSettings, ProjectStats, Projector, VisibilitySort};
use tetvr::raycast::{Integrator, IsoLayer, RaycastSettings, Raycaster};
use tetvr::FieldSelection;

#[derive(clap::Args)]
#[command(after_help = "Optical model: emission-absorption; a transfer-function opacity a means a slab --opacity-unit thick \
                        has opacity a. Colours are linear RGB (preset colours are decoded from sRGB); PNG output is \
                        sRGB over --background, EXR output is linear premultiplied RGBA.\n\n\
                        Examples:\n  tetvr render                                   the built-in default scene -> tetvr.png\n  \
                        tetvr render mesh.vtu --field p --tf cool-warm --size 1024x768 -o p.png --stats p.json\n  \
                        tetvr render mesh.vtu --field p --reference -o ref.exr      f64 ground truth\n  \
                        tetvr render mesh.vtu --field p --samples 4 -o s4.exr        post-classification baseline\n  \
                        tetvr diff s4.exr ref.exr --heatmap err.png")]
pub struct Args {
    /// Mesh file. Without one, the built-in default scene (wavelet field on a 5-tets-per-cube grid).
    file: Option<PathBuf>,
    /// Field to render (default: the first field in the file).
    #[arg(long)]
    field: Option<String>,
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
    #[arg(long, default_value = "cpu", value_parser = ["cpu"])]
    backend: String,
    /// Transfer function: a preset (viridis, cool-warm, grayscale) or a ParaView colormap .json.
    #[arg(long, default_value = "viridis")]
    tf: String,
    /// Opacity at the top of the field range for presets (and JSON maps without opacity points).
    #[arg(long, default_value_t = 0.6)]
    max_opacity: f64,
    /// The length a transfer-function opacity refers to, in world units [default: bounding-box diagonal / 20].
    #[arg(long)]
    opacity_unit: Option<f64>,
    /// Image size WIDTHxHEIGHT.
    #[arg(long, default_value = "512x512", value_parser = parse_size)]
    size: (u32, u32),
    /// Degrees around +z; 0 looks along +y.
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    azimuth: f64,
    /// Degrees above the xy plane.
    #[arg(long, default_value_t = 20.0, allow_hyphen_values = true)]
    elevation: f64,
    /// Vertical field of view in degrees (perspective).
    #[arg(long, default_value_t = 30.0)]
    fov: f64,
    /// Orthographic instead of perspective projection.
    #[arg(long)]
    ortho: bool,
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
    /// Output image: .png (8-bit sRGB) or .exr (linear float).
    #[arg(short, long, default_value = "tetvr.png")]
    output: PathBuf,
    /// Write render statistics as JSON here.
    #[arg(long, value_name = "OUT.json")]
    stats: Option<PathBuf>,
}

pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once('x').ok_or("expected WIDTHxHEIGHT, e.g. 512x512")?;
    let (w, h): (u32, u32) = (w.parse().map_err(|_| "bad width")?, h.parse().map_err(|_| "bad height")?);
    if w == 0 || h == 0 || w > 16384 || h > 16384 {
        return Err("width and height must be 1..16384".into());
    }
    Ok((w, h))
}

fn parse_table(s: &str) -> Result<TableSize, String> {
    let n: Vec<usize> = s.split('x').map(|v| v.parse().map_err(|_| format!("bad number '{v}'"))).collect::<Result<_, _>>()?;
    match n[..] {
        [a, b, l] if a == b && a >= 2 && l >= 2 => Ok(TableSize { scalar: a, length: l }),
        [a, b, _] if a != b => Err("the two scalar axes must have the same size".into()),
        _ => Err("expected SxSxL with each at least 2, e.g. 128x128x64".into()),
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

fn parse_rgb(s: &str) -> Result<[f32; 3], String> {
    let v: Vec<f32> = s.split(',').map(|x| x.trim().parse::<f32>().map_err(|_| format!("bad number '{x}'"))).collect::<Result<_, _>>()?;
    match v[..] {
        [r, g, b] if [r, g, b].iter().all(|c| (0.0..=1.0).contains(c)) => {
            Ok([r, g, b].map(|c| tetvr::optics::transfer_function::srgb_to_linear(c as f64) as f32))
        }
        _ => Err("expected R,G,B with each in 0..1".into()),
    }
}

#[derive(Serialize)]
struct Stats<'a, R: Serialize> {
    file: &'a str,
    field: &'a str,
    method: &'a str,
    backend: &'a str,
    integrator: String,
    width: u32,
    height: u32,
    tets: usize,
    #[serde(flatten)]
    render: R,
    table_ms: f64,
    load_ms: f64,
}

/// `--tf`: a ParaView colormap file when it ends in .json, else a preset name.
pub fn transfer_function(spec: &str, range: (f64, f64), max_opacity: f64, unit: f64) -> tetvr::Result<TransferFunction> {
    if spec.ends_with(".json") {
        TransferFunction::from_paraview_json(std::path::Path::new(spec), range, max_opacity, unit)
    } else {
        TransferFunction::preset(spec, range, max_opacity, unit)
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let selection = match &args.field {
        Some(f) => FieldSelection::Names(vec![f.clone()]),
        None => FieldSelection::All,
    };
    let input = load_input(args.file.as_deref(), &selection)?;
    let mesh = &input.mesh;
    print_warnings(mesh);
    let field = match &args.field {
        Some(f) => f.clone(),
        None => mesh.fields().first().map(|f| f.name.clone()).ok_or_else(|| anyhow::anyhow!("{}: the mesh has no fields to render", input.label))?,
    };
    let (lo, hi) = mesh.field(&field)?.range();
    let range = (lo as f64, hi as f64);
    let bounds = mesh.bounds();
    let unit = args.opacity_unit.unwrap_or((bounds.1 - bounds.0).length() / 20.0);
    let tf = transfer_function(&args.tf, range, args.max_opacity, unit)?;
    let projection = if args.ortho { Projection::Orthographic { half_height: 1.0 } } else { Projection::Perspective { fov_y_deg: args.fov } };
    let camera = Camera::framing(bounds, args.azimuth, args.elevation, projection, args.size.0, args.size.1);

    let table_start = Instant::now();
    let table;
    let (integrator, name, ert) = if args.reference {
        (Integrator::Exact(&tf), "reference (exact f64 segments, no early termination)".to_string(), 1.0)
    } else if let Some(n) = args.samples {
        (Integrator::Samples { n, tf: &tf }, format!("post-classification, {n} samples per segment"), args.early_termination)
    } else {
        table = PreintegrationTable::build(&tf, range, mesh.longest_edge(), args.preint)?;
        let p = args.preint;
        (Integrator::Table(&table), format!("pre-integrated {}x{}x{}", p.scalar, p.scalar, p.length), args.early_termination)
    };
    let table_ms = table_start.elapsed().as_secs_f64() * 1e3;

    let rays = args.size.0 as u64 * args.size.1 as u64;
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
    let (image, summary, stats) = if args.method == "project" {
        if !args.isos.is_empty() {
            anyhow::bail!("--iso is drawn by --method raycast; extract isosurfaces as meshes with `tetvr iso`");
        }
        let sort = if args.sort == "centroid" { VisibilitySort::Centroid } else { VisibilitySort::Mpvo };
        let projector = Projector::new(mesh, &field, sort)?;
        let interpolation = if args.interpolation == "linear" { Interpolation::Linear } else { Interpolation::Perspective };
        let settings = ProjectSettings { interpolation, early_termination: ert };
        let (image, stats) = projector.render(&camera, integrator, settings, &progress);
        let summary = project_summary(&stats, &args.sort);
        (image, summary, serde_json::to_value(stats)?)
    } else {
        let caster = Raycaster::new(mesh, &field)?.with_isosurfaces(args.isos.clone())?;
        let settings = RaycastSettings { early_termination: ert, ..Default::default() };
        let (image, stats) = caster.render(&camera, integrator, settings, &progress);
        let summary = format!(
            "{:.1} ms ({:.1} M tet steps/s), {} lost, {} stuck rays",
            stats.ms, stats.million_steps_per_s, stats.lost_rays, stats.stuck_rays
        );
        (image, summary, serde_json::to_value(stats)?)
    };
    bar.finish_and_clear();
    image.save(&args.output, args.background)?;
    println!("{}: {}x{} {} {}: {summary}", args.output.display(), args.size.0, args.size.1, args.method, name);
    if let Some(path) = &args.stats {
        let s = Stats {
            file: &input.label,
            field: &field,
            method: &args.method,
            backend: &args.backend,
            integrator: name,
            width: args.size.0,
            height: args.size.1,
            tets: mesh.tet_count(),
            render: stats,
            table_ms,
            load_ms: input.load_ms,
        };
        std::fs::write(path, serde_json::to_string_pretty(&s)?).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    }
    Ok(())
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

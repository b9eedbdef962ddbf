use super::scene::CameraArgs;
use super::{load_input, print_warnings};
use std::path::{Path, PathBuf};
use tetvr::camera::Camera;
use tetvr::legend::Legend;
use tetvr::mesh::quality::{metric, MeshQuality, METRICS};
use tetvr::optics::transfer_function::linear_to_srgb;
use tetvr::optics::{Integrator, TransferFunction};
use tetvr::raycast::{RaycastSettings, Raycaster};
use tetvr::{Association, Field, FieldSelection, TetMesh};

#[derive(clap::Args)]
pub struct Args {
    /// Mesh file: .vtu .pvtu .pvtk .pvd .vtk .msh .node/.ele, Exodus (.e .exo .ex2 ...), an OpenFOAM
    /// case (its directory or .foam file), .cgns or an EnSight .case. Without one, the built-in
    /// default scene.
    file: Option<std::path::PathBuf>,
    #[command(flatten)]
    steps: super::StepArgs,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Write histograms of radius ratio, dihedral angles and edge ratio to this SVG file.
    #[arg(long, value_name = "OUT.svg")]
    histogram: Option<PathBuf>,
    /// Write the mesh with cell fields quality:volume, quality:radius_ratio, quality:min_dihedral,
    /// quality:max_dihedral and quality:edge_ratio (zlib-compressed appended .vtu, opens in ParaView).
    #[arg(long, value_name = "OUT.vtu")]
    write_vtu: Option<PathBuf>,
    /// Show where the cells failing a test are: 'METRIC<VALUE' (or <=, >, >=; metrics volume,
    /// radius_ratio, min_dihedral, max_dihedral, edge_ratio), drawn opaque and coloured by the metric
    /// inside a faint rest of the mesh, to --output. --json lists them; --write-vtu adds quality:shown.
    #[arg(long, value_name = "'METRIC<VALUE'", value_parser = parse_predicate)]
    show: Option<Predicate>,
    /// The --show picture (.png with a legend, or .exr).
    #[arg(short, long, default_value = "quality.png")]
    output: PathBuf,
    /// The --show picture's camera and size (as `render`'s).
    #[command(flatten)]
    view: CameraArgs,
}

/// A test a cell fails: metric, comparison, value.
#[derive(Debug, Clone, PartialEq)]
pub struct Predicate {
    pub metric: &'static str,
    pub op: &'static str,
    pub value: f64,
}

impl Predicate {
    fn holds(&self, v: f64) -> bool {
        match self.op {
            "<" => v < self.value,
            "<=" => v <= self.value,
            ">" => v > self.value,
            _ => v >= self.value,
        }
    }

    /// The worst cells come first: the smallest values under < and <=, the largest under > and >=.
    fn worse(&self, a: f64, b: f64) -> std::cmp::Ordering {
        if self.op.starts_with('<') { a.total_cmp(&b) } else { b.total_cmp(&a) }
    }
}

impl std::fmt::Display for Predicate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {} {}", self.metric, self.op, self.value)
    }
}

pub fn parse_predicate(s: &str) -> Result<Predicate, String> {
    let at = s.find(['<', '>']).ok_or("expected METRIC<VALUE, e.g. 'min_dihedral<5' (also <=, >, >=)")?;
    let (name, rest) = (s[..at].trim(), &s[at..]);
    let op = ["<=", ">=", "<", ">"].into_iter().find(|op| rest.starts_with(op)).expect("found above");
    let metric = METRICS.iter().find(|m| m.0 == name).map(|m| m.0).ok_or_else(|| {
        format!("unknown metric '{name}'; the metrics are {}", METRICS.iter().map(|m| m.0).collect::<Vec<_>>().join(", "))
    })?;
    let value: f64 = rest[op.len()..].trim().parse().ok().filter(|v: &f64| v.is_finite()).ok_or_else(|| format!("'{}' is not a number", rest[op.len()..].trim()))?;
    Ok(Predicate { metric, op, value })
}

/// What --show found: the cells failing the test, the worst first.
#[derive(serde::Serialize)]
struct Shown {
    predicate: String,
    cells: usize,
    /// Every failing cell's index, ascending.
    indices: Vec<u32>,
    /// Up to 20 worst: index, centroid (world coordinates) and the metric's value.
    worst: Vec<WorstCell>,
    picture: String,
}

#[derive(serde::Serialize)]
struct WorstCell {
    index: u32,
    centroid: [f64; 3],
    value: f64,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    // Quality needs geometry only; fields are decoded only if the mesh is written back out.
    let fields = if args.write_vtu.is_some() { FieldSelection::All } else { FieldSelection::None };
    let input = load_input(args.file.as_deref(), &fields, &args.steps)?;
    print_warnings(&input.mesh);
    let quality = MeshQuality::compute(&input.mesh);
    let report = quality.report(&input.mesh);
    if let Some(path) = &args.histogram {
        quality.write_histogram(path, &format!("tet quality: {} ({} tets)", input.label, report.tets))?;
    }
    let shown = args.show.as_ref().map(|p| show(&input.mesh, &quality, p, &args.view, &args.output)).transpose()?;
    if let Some(path) = &args.write_vtu {
        let mut fields = quality.fields();
        if let Some(s) = &shown {
            let mut marks = vec![0.0f32; input.mesh.tet_count()];
            for &i in &s.indices {
                marks[i as usize] = 1.0;
            }
            fields.push(Field { name: "quality:shown".into(), association: Association::Cell, components: 1, values: marks });
        }
        tetvr::write_vtu(path, &input.mesh, &fields, Default::default())?;
    }
    if args.json {
        #[derive(serde::Serialize)]
        struct Out<'a> {
            #[serde(flatten)]
            report: &'a tetvr::mesh::quality::QualityReport,
            #[serde(skip_serializing_if = "Option::is_none")]
            show: Option<&'a Shown>,
        }
        println!("{}", serde_json::to_string_pretty(&Out { report: &report, show: shown.as_ref() })?);
        return Ok(());
    }
    println!("file                {}", input.label);
    println!("tets                {}", report.tets);
    println!("                    min          median       max");
    let row = |name: &str, s: &tetvr::mesh::quality::Summary| {
        println!("{name:<20}{:<13.6}{:<13.6}{:.6}", s.min, s.median, s.max)
    };
    let v = &report.volume;
    println!("{:<20}{:<13.4e}{:<13.4e}{:.4e}", "volume", v.min, v.median, v.max);
    row("radius ratio", &report.radius_ratio);
    row("min dihedral (deg)", &report.min_dihedral_deg);
    row("max dihedral (deg)", &report.max_dihedral_deg);
    row("edge ratio", &report.edge_ratio);
    println!("slivers             {} (min dihedral < {} deg)", report.slivers, report.sliver_threshold_deg);
    println!("inverted            {} (reoriented on load)", report.inverted);
    println!("degenerate          {} (|volume| <= 1e-12 x bounding-box volume)", report.degenerate);
    if let Some(s) = &shown {
        println!("shown               {} of {} cells have {} ({}: opaque, coloured by {}; the rest faint)", s.cells, report.tets, s.predicate, s.picture, args.show.as_ref().map_or("", |p| p.metric));
        for w in s.worst.iter().take(5) {
            println!("                    cell {} at ({:.6}, {:.6}, {:.6}): {}", w.index, w.centroid[0], w.centroid[1], w.centroid[2], w.value);
        }
    }
    Ok(())
}

/// The background of `--show`'s picture.
pub const SHOWN_BACKGROUND: [f32; 3] = [1.0; 3];

/// The cells failing a test, as a scene: the mesh with a `quality:shown` cell field (the metric on
/// the failing cells, a value below the colour range elsewhere) and the transfer function that draws
/// them opaque, coloured by the metric, inside a faint grey rest of the mesh.
pub struct ShownCells {
    pub mesh: TetMesh,
    pub tf: TransferFunction,
    /// The opacity unit of `tf` (world units).
    pub unit: f64,
    /// The metric's range over the failing cells (the colour range).
    pub range: (f64, f64),
    /// Every failing cell's index, ascending.
    pub indices: Vec<u32>,
    /// The metric of every cell.
    pub values: Vec<f64>,
    pub predicate: Predicate,
}

impl ShownCells {
    pub fn new(mesh: &TetMesh, quality: &MeshQuality, predicate: &Predicate, adjacency: &tetvr::FaceAdjacency) -> anyhow::Result<ShownCells> {
        let of = metric(predicate.metric).expect("parsed from METRICS");
        let values: Vec<f64> = quality.per_tet.iter().map(of).collect();
        let indices: Vec<u32> = (0..values.len() as u32).filter(|&i| predicate.holds(values[i as usize])).collect();
        let (lo, hi) = indices.iter().map(|&i| values[i as usize]).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        let (lo, hi) = if indices.is_empty() { (0.0, 1.0) } else if hi > lo { (lo, hi.min(f32::MAX as f64)) } else { (lo, lo + lo.abs().max(1.0) * 1e-3) };
        // The rest of the mesh sits below the colour range, where the transfer function is a faint grey.
        let rest = lo - (hi - lo);
        let mut shown = vec![rest as f32; values.len()];
        for &i in &indices {
            shown[i as usize] = values[i as usize].min(hi) as f32;
        }
        let mut shown_mesh = mesh.clone();
        shown_mesh.add_field(Field { name: "quality:shown".into(), association: Association::Cell, components: 1, values: shown })?;
        let chord = tetvr::optics::opacity_unit::mean_chord(&shown_mesh, adjacency);
        let cell_size = (quality.per_tet.iter().map(|q| q.volume.abs()).sum::<f64>() / values.len() as f64).cbrt();
        // A marked cell turns opaque within 1% of the mean cell size (optical depth 10 there), so a sliver
        // shows even through its thin side; the rest reaches 0.15 over a mean chord. (Each cell is drawn
        // with its own constant value, so a marked cell's opacity is its own, not its neighbours'.)
        let unit = cell_size.max(1e-300) / 100.0;
        let marked_opacity = 1.0 - (-10.0f64).exp();
        let rest_opacity = 1.0 - 0.85f64.powf(unit / chord);
        let viridis = TransferFunction::preset("viridis", (lo, hi), 1.0, 1.0)?;
        let mut colors = vec![(rest, [0.72, 0.72, 0.72])];
        colors.extend((0..16).map(|k| lo + (hi - lo) * k as f64 / 15.0).map(|s| (s, viridis.color(s).map(linear_to_srgb))));
        let tf = TransferFunction::new(&colors, &[(rest, rest_opacity), (lo, marked_opacity), (hi, marked_opacity)], unit)?;
        Ok(ShownCells { mesh: shown_mesh, tf, unit, range: (lo, hi), indices, values, predicate: predicate.clone() })
    }

    /// The ray caster that draws them (on the CPU, with exact segment integrals).
    pub fn caster(&self, adjacency: std::sync::Arc<tetvr::FaceAdjacency>) -> anyhow::Result<Raycaster<'_>> {
        Ok(Raycaster::with_adjacency(&self.mesh, "quality:shown", Some(adjacency))?)
    }

    pub fn render(&self, caster: &Raycaster, camera: &Camera) -> tetvr::image::Image {
        caster.render(camera, Integrator::Exact(&self.tf), RaycastSettings::default(), &|_| {}).0
    }

    /// Write `image` (their picture) to `output` as `--show` does: over white, with the legend in a PNG.
    pub fn save(&self, mut image: tetvr::image::Image, output: &Path) -> anyhow::Result<()> {
        if let Some(legend) = self.legend().filter(|_| output.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"))) {
            legend.draw(&mut image, &self.tf, self.unit, SHOWN_BACKGROUND, None);
        }
        Ok(image.save(output, SHOWN_BACKGROUND)?)
    }

    /// The legend naming the test and how many cells fail it (none when no cell does).
    pub fn legend(&self) -> Option<Legend> {
        (!self.indices.is_empty()).then(|| Legend::new(&format!("{} ({} cells)", self.predicate, self.indices.len()), self.range, false))
    }
}

/// Mark the cells failing `predicate` and draw them to `output` (see `ShownCells`) from `view`'s camera.
fn show(mesh: &TetMesh, quality: &MeshQuality, predicate: &Predicate, view: &CameraArgs, output: &Path) -> anyhow::Result<Shown> {
    let adjacency = std::sync::Arc::new(tetvr::FaceAdjacency::build(mesh)?);
    let cells = ShownCells::new(mesh, quality, predicate, &adjacency)?;
    let caster = cells.caster(adjacency)?;
    let camera = view.camera(mesh.bounds())?;
    cells.save(cells.render(&caster, &camera), output)?;
    let values = &cells.values;
    let mut worst = cells.indices.clone();
    worst.sort_by(|&a, &b| predicate.worse(values[a as usize], values[b as usize]));
    let worst = worst
        .iter()
        .take(20)
        .map(|&i| {
            let c = mesh.corners(i as usize);
            let centroid = (c[0] + c[1] + c[2] + c[3]) * 0.25 + mesh.origin();
            WorstCell { index: i, centroid: centroid.to_array(), value: values[i as usize] }
        })
        .collect();
    Ok(Shown { predicate: predicate.to_string(), cells: cells.indices.len(), indices: cells.indices, worst, picture: output.display().to_string() })
}

use super::{load_input, print_warnings};
use serde::Serialize;
use std::time::Instant;
use tetvr::{Association, FaceAdjacency, FieldSelection};

#[derive(clap::Args)]
pub struct Args {
    /// Mesh file (.vtu, .pvtu, .pvtk, .pvd, .vtk, .msh, .node/.ele). Without one, the built-in default scene.
    file: Option<std::path::PathBuf>,
    #[command(flatten)]
    steps: super::StepArgs,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct FieldInfo {
    name: String,
    association: Association,
    components: usize,
    min: f32,
    max: f32,
    /// The 2nd, 25th, 50th, 75th and 98th percentiles of the values, to choose a `--range` from.
    percentiles: Percentiles,
}

#[derive(Serialize)]
struct Percentiles {
    p2: f32,
    p25: f32,
    p50: f32,
    p75: f32,
    p98: f32,
}

#[derive(Serialize)]
struct Info {
    file: String,
    points: usize,
    tets: usize,
    boundary_faces: usize,
    bounds_min: [f64; 3],
    bounds_max: [f64; 3],
    origin: [f64; 3],
    fields: Vec<FieldInfo>,
    inverted_fixed: usize,
    degenerate: usize,
    /// Mesh (positions, tets, fields) plus face adjacency, per tet.
    bytes_per_tet: f64,
    mesh_bytes_per_tet: f64,
    adjacency_bytes_per_tet: f64,
    load: tetvr::mesh::BuildReport,
    load_ms: f64,
    adjacency_ms: f64,
    /// A .pvd series: every step's time and files (the one read is `--time`/`--step`'s, else the first).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    time_steps: Vec<tetvr::io::partitioned::Step>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let input = load_input(args.file.as_deref(), &FieldSelection::All, args.steps)?;
    let mesh = &input.mesh;
    print_warnings(mesh);
    let start = Instant::now();
    let adj = FaceAdjacency::build(mesh).map_err(|e| match &args.file {
        Some(p) => e.in_file(p),
        None => e,
    })?;
    let adjacency_ms = start.elapsed().as_secs_f64() * 1e3;
    let (lo, hi) = mesh.bounds();
    let n = mesh.tet_count() as f64;
    let info = Info {
        file: input.label.clone(),
        points: mesh.point_count(),
        tets: mesh.tet_count(),
        boundary_faces: adj.boundary_faces().len(),
        bounds_min: lo.to_array(),
        bounds_max: hi.to_array(),
        origin: mesh.origin().to_array(),
        fields: mesh
            .fields()
            .iter()
            .map(|f| {
                let (min, max) = f.range();
                let p = f.percentiles(&[2.0, 25.0, 50.0, 75.0, 98.0]).unwrap_or(vec![0.0; 5]);
                let percentiles = Percentiles { p2: p[0], p25: p[1], p50: p[2], p75: p[3], p98: p[4] };
                FieldInfo { name: f.name.clone(), association: f.association, components: f.components, min, max, percentiles }
            })
            .collect(),
        inverted_fixed: mesh.report().inverted_fixed,
        degenerate: mesh.degenerate_tets().len(),
        bytes_per_tet: (mesh.memory_bytes() + adj.memory_bytes()) as f64 / n,
        mesh_bytes_per_tet: mesh.memory_bytes() as f64 / n,
        adjacency_bytes_per_tet: adj.memory_bytes() as f64 / n,
        load: mesh.report().clone(),
        load_ms: input.load_ms,
        adjacency_ms,
        time_steps: match &args.file {
            Some(f) if f.extension().is_some_and(|e| e.eq_ignore_ascii_case("pvd")) => tetvr::io::partitioned::collection_steps(f)?,
            _ => Vec::new(),
        },
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&info)?);
    } else {
        print_table(&info);
    }
    Ok(())
}

fn print_table(i: &Info) {
    let r = &i.load;
    println!("file            {}", i.file);
    println!("points          {} ({} in the file, {} unused dropped)", i.points, r.points_in_file, r.unused_points_dropped);
    println!(
        "tets            {} from {} cells ({} split, {} higher-order reduced to corners, {} surface/line cells skipped)",
        i.tets, r.cells_in_file, r.cells_split, r.higher_order_cells, r.lower_dimensional_skipped
    );
    println!("boundary faces  {}", i.boundary_faces);
    println!(
        "bounds          x [{:.6}, {:.6}]  y [{:.6}, {:.6}]  z [{:.6}, {:.6}]",
        i.bounds_min[0], i.bounds_max[0], i.bounds_min[1], i.bounds_max[1], i.bounds_min[2], i.bounds_max[2]
    );
    println!("inverted        {} reoriented on load", i.inverted_fixed);
    println!("degenerate      {} (|volume| <= 1e-12 x bounding-box volume; kept, flagged)", i.degenerate);
    println!(
        "memory          {:.1} bytes/tet ({:.1} mesh + {:.1} face adjacency)",
        i.bytes_per_tet, i.mesh_bytes_per_tet, i.adjacency_bytes_per_tet
    );
    if i.fields.is_empty() {
        println!("fields          none");
    }
    for (k, f) in i.fields.iter().enumerate() {
        let comps = if f.components > 1 { format!(", magnitude of {} components", f.components) } else { String::new() };
        let q = &f.percentiles;
        println!(
            "{}{} ({}{comps})  [{}, {}]  p2 {} p25 {} p50 {} p75 {} p98 {}",
            if k == 0 { "fields          " } else { "                " },
            f.name,
            f.association,
            f.min,
            f.max,
            q.p2,
            q.p25,
            q.p50,
            q.p75,
            q.p98
        );
    }
    for (k, m) in r.metadata.iter().enumerate() {
        let shown: Vec<String> = m.values.iter().take(8).map(|v| v.to_string()).collect();
        let more = if m.values.len() > 8 { format!(" ... ({} values)", m.values.len()) } else { String::new() };
        println!("{}{} = {}{more}", if k == 0 { "metadata        " } else { "                " }, m.name, shown.join(", "));
    }
    if r.points_welded > 0 {
        println!("pieces          merged: {} interface points welded", r.points_welded);
    }
    for (k, step) in i.time_steps.iter().enumerate() {
        let files: Vec<String> = step.files.iter().map(|f| f.display().to_string()).collect();
        println!("{}{k}: t = {} ({})", if k == 0 { "time steps      " } else { "                " }, step.time, files.join(", "));
    }
    println!("time            load {:.1} ms, adjacency {:.1} ms", i.load_ms, i.adjacency_ms);
}

use super::{load_input, print_warnings};
use serde::Serialize;
use std::time::Instant;
use tetvr::{Association, FaceAdjacency, FieldSelection};

#[derive(clap::Args)]
pub struct Args {
    /// Mesh file: .vtu .pvtu .pvtk .pvd .vtk .msh .node/.ele, Exodus (.e .exo .ex2 ...), an OpenFOAM
    /// case (its directory or .foam file), .cgns or an EnSight .case. Without one, the built-in
    /// default scene. A .png tetvr wrote: the `tetvr render` command that remakes it.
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
    /// The tets' total volume (in f64 from the file's coordinates): a split conserves the cells'.
    volume: f64,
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
    /// A time series (.pvd, Exodus): every step's time (and a .pvd's files) (the one read is `--time`/`--step`'s, else the first).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    time_steps: Vec<tetvr::io::partitioned::Step>,
}

/// A picture tetvr wrote: the command that remakes it and the version that made it (its tEXt).
fn picture(path: &std::path::Path, json: bool) -> anyhow::Result<()> {
    let text = tetvr::image::Image::png_text(path)?;
    let find = |key: &str| text.iter().find(|t| t.0 == key).map(|t| t.1.clone());
    let (command, software) = (find(tetvr::render::command::COMMAND_KEYWORD), find(tetvr::render::command::SOFTWARE_KEYWORD));
    if json {
        println!("{}", serde_json::to_string_pretty(&serde_json::json!({ "file": path.display().to_string(), "command": command, "software": software }))?);
        return Ok(());
    }
    match (command, software) {
        (Some(command), software) => {
            println!("{command}");
            if let Some(s) = software {
                eprintln!("{}: made by {s}", path.display());
            }
            Ok(())
        }
        (None, Some(s)) => anyhow::bail!("{}: made by {s}, but not by `tetvr render` from a file (a compare sheet, a quality picture, a movie frame, a mesh made in code or a distributed render): no render command remakes it", path.display()),
        (None, None) => anyhow::bail!("{}: a PNG that tetvr did not write (it carries no tetvr:command text)", path.display()),
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(png) = args.file.as_deref().filter(|f| f.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"))) {
        return picture(png, args.json);
    }
    #[cfg(feature = "mpi")]
    if let Some(world) = tetvr::distributed::mpi::world() {
        return distributed::run(&args, world);
    }
    let input = load_input(args.file.as_deref(), &FieldSelection::All, &args.steps)?;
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
        volume: mesh.report().volume,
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
            Some(f) => tetvr::io::time_steps(f)?,
            None => Vec::new(),
        },
    };
    show(args.json, &info, print_table)
}

/// `info` as JSON, or as the table `table` prints.
fn show<T: Serialize>(json: bool, info: &T, table: impl Fn(&T)) -> anyhow::Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(info)?);
    } else {
        table(info);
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
    print_bounds(i.bounds_min, i.bounds_max);
    println!("volume          {}", i.volume);
    println!("inverted        {} reoriented on load", i.inverted_fixed);
    println!("degenerate      {} (|volume| <= 1e-12 x bounding-box volume; kept, flagged)", i.degenerate);
    println!(
        "memory          {:.1} bytes/tet ({:.1} mesh + {:.1} face adjacency)",
        i.bytes_per_tet, i.mesh_bytes_per_tet, i.adjacency_bytes_per_tet
    );
    print_fields(&i.fields);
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
        let files = if files.is_empty() { String::new() } else { format!(" ({})", files.join(", ")) };
        println!("{}{k}: t = {}{files}", if k == 0 { "time steps      " } else { "                " }, step.time);
    }
    println!("time            load {:.1} ms, adjacency {:.1} ms", i.load_ms, i.adjacency_ms);
}

fn print_bounds(lo: [f64; 3], hi: [f64; 3]) {
    println!("bounds          x [{:.6}, {:.6}]  y [{:.6}, {:.6}]  z [{:.6}, {:.6}]", lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]);
}

/// Each field with its association, range and percentiles, a line each.
fn print_fields(fields: &[FieldInfo]) {
    if fields.is_empty() {
        println!("fields          none");
    }
    for (k, f) in fields.iter().enumerate() {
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
}

/// `info` over the ranks of an MPI job: the whole mesh's counts and fields (each shared point
/// counted once, interfaces no boundary), and what each rank read and holds.
#[cfg(feature = "mpi")]
mod distributed {
    use super::{Args, FieldInfo, Percentiles};
    use serde::{Deserialize, Serialize};
    use tetvr::distributed::interfaces::{counted_points, piece_boundary};
    use tetvr::distributed::mpi::MpiComm;
    use tetvr::distributed::scene::percentile;
    use tetvr::distributed::{Comm, CommExt, LocalPiece};
    use tetvr::{Association, FaceAdjacency, FieldSelection};

    #[derive(Serialize)]
    struct Info {
        file: String,
        ranks: Vec<RankInfo>,
        points: usize,
        tets: usize,
        boundary_faces: usize,
        interface_faces: usize,
        bounds_min: [f64; 3],
        bounds_max: [f64; 3],
        fields: Vec<FieldInfo>,
        degenerate: usize,
    }

    #[derive(Serialize, Deserialize)]
    struct RankInfo {
        rank: u32,
        read: String,
        tets: usize,
        points: usize,
        interface_faces: usize,
        bytes_per_tet: f64,
        load_ms: f64,
        peak_memory_bytes: Option<u64>,
    }

    pub fn run(args: &Args, comm: MpiComm) -> anyhow::Result<()> {
        super::super::distributed::as_one_job(comm, |comm| {
            let piece = comm.agree(LocalPiece::read_or_default(comm, args.file.as_deref(), &FieldSelection::All, args.steps.read_options()))?;
            let mesh = &piece.mesh;
            let adjacency = comm.agree(FaceAdjacency::build(mesh))?;
            let boundary = piece_boundary(comm, mesh, &piece.keys, &adjacency, false)?;
            let counted = counted_points(comm, mesh, &piece.keys, &adjacency)?;
            let sum = |v: usize| -> tetvr::Result<usize> { Ok(comm.sum(&[v as f64])?[0] as usize) };
            let (lo, hi) = mesh.bounds();
            let mut fields = Vec::new();
            for f in mesh.fields() {
                let (min, max) = f.range();
                let counts = (f.association == Association::Point).then_some(counted.as_slice());
                let p: Vec<f32> = [2.0, 25.0, 50.0, 75.0, 98.0].iter().map(|&p| percentile(comm, f, counts, p).map(|v| v as f32)).collect::<tetvr::Result<_>>()?;
                fields.push(FieldInfo {
                    name: f.name.clone(),
                    association: f.association,
                    components: f.components,
                    min: comm.min(&[min as f64])?[0] as f32,
                    max: comm.max(&[max as f64])?[0] as f32,
                    percentiles: Percentiles { p2: p[0], p25: p[1], p50: p[2], p75: p[3], p98: p[4] },
                });
            }
            let mine = RankInfo {
                rank: comm.rank(),
                read: piece.read.clone(),
                tets: mesh.tet_count(),
                points: mesh.point_count(),
                interface_faces: boundary.interface_count(),
                bytes_per_tet: (mesh.memory_bytes() + adjacency.memory_bytes()) as f64 / mesh.tet_count() as f64,
                load_ms: piece.read_ms,
                peak_memory_bytes: tetvr::distributed::render::peak_memory_bytes(),
            };
            let info = (
                sum(counted.iter().filter(|&&c| c).count())?,
                sum(mesh.tet_count())?,
                sum(boundary.outer_faces.len())?,
                sum(boundary.interface_count())? / 2,
                comm.min(&lo.to_array())?,
                comm.max(&hi.to_array())?,
                sum(mesh.degenerate_tets().len())?,
            );
            let Some(ranks) = comm.gather(&serde_json::to_vec(&mine)?)? else { return Ok(()) };
            let ranks = ranks.iter().map(|r| serde_json::from_slice(r)).collect::<Result<Vec<RankInfo>, _>>()?;
            let (points, tets, boundary_faces, interface_faces, lo, hi, degenerate) = info;
            let info = Info {
                file: piece.label.clone(),
                ranks,
                points,
                tets,
                boundary_faces,
                interface_faces,
                bounds_min: [lo[0], lo[1], lo[2]],
                bounds_max: [hi[0], hi[1], hi[2]],
                fields,
                degenerate,
            };
            super::show(args.json, &info, print_table)
        })
    }

    fn print_table(i: &Info) {
        println!("file            {}", i.file);
        println!("points          {} (each point on several ranks counted once)", i.points);
        println!("tets            {}", i.tets);
        println!("boundary faces  {} ({} interface faces between ranks, not boundary)", i.boundary_faces, i.interface_faces);
        super::print_bounds(i.bounds_min, i.bounds_max);
        println!("degenerate      {} (|volume| <= 1e-12 x each piece's bounding-box volume; kept, flagged)", i.degenerate);
        super::print_fields(&i.fields);
        for r in &i.ranks {
            let peak = r.peak_memory_bytes.map_or(String::new(), |b| format!(", peak {:.1} MB", b as f64 / 1e6));
            println!(
                "{}{}: {}; {} tets, {} points, {} interface faces, {:.1} bytes/tet, load {:.1} ms{peak}",
                if r.rank == 0 { "ranks           " } else { "                " },
                r.rank,
                r.read,
                r.tets,
                r.points,
                r.interface_faces,
                r.bytes_per_tet,
                r.load_ms
            );
        }
    }
}

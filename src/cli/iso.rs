use super::{load_input, print_warnings};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;
use tetvr::iso::export::write_surface;
use tetvr::iso::interval_tree::tet_intervals;
use tetvr::iso::{extract, IntervalTree, IsoSurface};
use tetvr::{Association, FieldSelection};

#[derive(clap::Args)]
#[command(after_help = "Values equal to the isovalue count as inside (f >= iso); surfaces are closed wherever they \
                        do not reach the mesh boundary. Normals come from the field's gradient.\n\n\
                        Examples:\n  tetvr iso mesh.vtu --field p --value 0.5 -o p.ply --json\n  \
                        tetvr iso mesh.vtu --field T --value 300 --value 350 --colour-by p -o T.ply")]
pub struct Args {
    /// Mesh file. Without one, the built-in default scene.
    file: Option<PathBuf>,
    #[command(flatten)]
    steps: super::StepArgs,
    /// Point field to contour.
    #[arg(long)]
    field: String,
    /// Isovalue; repeat for several surfaces in one file.
    #[arg(long = "value", required = true, allow_hyphen_values = true)]
    values: Vec<f32>,
    /// A second point field written per vertex into the PLY (for colouring in a viewer).
    #[arg(long)]
    colour_by: Option<String>,
    /// Output surface: .ply, .obj or .stl.
    #[arg(short, long, default_value = "iso.ply")]
    output: PathBuf,
    /// Extract from an interval tree's candidates instead of scanning every tet. Building the tree
    /// costs more than one scan, so without this flag it is built only for 8 or more isovalues (CPU
    /// only: the GPU scans every tet, all isovalues in one pass).
    #[arg(long)]
    index: bool,
    /// Where extraction runs: cpu (rayon), gpu (the wgpu compute shaders, the CPU's surface: same
    /// vertices in the same order, same triangles), or auto (the GPU when a hardware adapter opens).
    #[arg(long, default_value = "cpu", value_parser = super::backend::CHOICES)]
    backend: String,
    /// Extract this many times and report the fastest (the first run on the GPU also compiles its
    /// shaders).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1000))]
    repeat: u32,
    #[arg(long)]
    json: bool,
}

/// Isovalues from which building the interval tree pays for itself: the build costs about 1.5, 3.6
/// and 6.4 full scans at 98k, 976k and 5M tets, and each indexed query saves 10-90% of a scan, more
/// the fewer cells the isovalue crosses.
const INDEX_PAYS_FROM: usize = 8;

#[derive(Serialize)]
struct Stats {
    backend: &'static str,
    triangles: usize,
    vertices: usize,
    ms: f64,
    /// Extracted from interval-tree candidates (else by a scan of every tet).
    indexed: bool,
    /// Interval-tree build (not part of ms: built once per mesh and field); 0 without the tree.
    index_ms: f64,
    /// Tets visited, summed over the isovalues: the candidates, or every tet per isovalue.
    candidate_tets: usize,
    closed: bool,
    area: f64,
    isovalues: Vec<f32>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let mut wanted = vec![args.field.clone()];
    wanted.extend(args.colour_by.clone());
    let input = load_input(args.file.as_deref(), &FieldSelection::Names(wanted), args.steps)?;
    let mesh = &input.mesh;
    print_warnings(mesh);
    let field = mesh.field(&args.field)?;
    if field.association == Association::Cell {
        anyhow::bail!("field '{}' is a cell field: isosurfaces need a point field (one value per vertex)", field.name);
    }
    let colour = match &args.colour_by {
        Some(name) => {
            let f = mesh.field(name)?;
            if f.association == Association::Cell {
                anyhow::bail!("--colour-by field '{name}' is a cell field: give a point field");
            }
            Some(f.values.as_slice())
        }
        None => None,
    };
    let cpu_only = if args.index {
        Some("--index (the interval tree)")
    } else if args.values.len() > tetvr::layout::MAX_GPU_ISOVALUES {
        Some("extracting more than 256 isovalues at once")
    } else {
        None
    };
    let backend = super::backend::Backend::open(&args.backend, cpu_only)?;
    if let Some((surface, ms, gpu_stats)) = backend.iso(mesh, &field.values, &args.values, colour, args.repeat as usize)? {
        let visited = mesh.tet_count() * args.values.len();
        return report(&args, mesh, &surface, Stats::of(&surface, backend.name(), ms, false, 0.0, visited, &args.values), Some(gpu_stats));
    }
    let indexed = args.index || args.values.len() >= INDEX_PAYS_FROM;
    let start = Instant::now();
    let tree = indexed.then(|| IntervalTree::build(&tet_intervals(mesh, &field.values)));
    let index_ms = if indexed { start.elapsed().as_secs_f64() * 1e3 } else { 0.0 };
    let start = Instant::now();
    let candidates: Option<Vec<Vec<u32>>> = tree.map(|tree| {
        args.values
            .iter()
            .map(|&v| {
                let mut c = Vec::new();
                tree.query(v, &mut c);
                c
            })
            .collect()
    });
    let mut surface = extract(mesh, &field.values, &args.values, candidates.as_deref(), colour);
    let mut ms = start.elapsed().as_secs_f64() * 1e3;
    for _ in 1..args.repeat {
        let start = Instant::now();
        surface = extract(mesh, &field.values, &args.values, candidates.as_deref(), colour);
        ms = ms.min(start.elapsed().as_secs_f64() * 1e3);
    }
    let visited = candidates.as_ref().map_or(mesh.tet_count() * args.values.len(), |c| c.iter().map(Vec::len).sum());
    report(&args, mesh, &surface, Stats::of(&surface, backend.name(), ms, indexed, index_ms, visited, &args.values), None)
}

impl Stats {
    fn of(surface: &IsoSurface, backend: &'static str, ms: f64, indexed: bool, index_ms: f64, candidate_tets: usize, isovalues: &[f32]) -> Stats {
        Stats {
            backend,
            triangles: surface.triangles.len(),
            vertices: surface.positions.len(),
            ms,
            indexed,
            index_ms,
            candidate_tets,
            closed: surface.is_closed(),
            area: surface.area(),
            isovalues: isovalues.to_vec(),
        }
    }
}

/// Write the surface and say what was done (with the GPU's own statistics next to the shared ones).
fn report(args: &Args, mesh: &tetvr::TetMesh, surface: &IsoSurface, stats: Stats, gpu: Option<serde_json::Value>) -> anyhow::Result<()> {
    write_surface(&args.output, surface, mesh.origin(), args.colour_by.as_deref())?;
    if args.json {
        let mut json = serde_json::to_value(&stats)?;
        if let (Some(serde_json::Value::Object(extra)), serde_json::Value::Object(out)) = (gpu, &mut json) {
            out.extend(extra);
        }
        println!("{}", serde_json::to_string_pretty(&json)?);
    } else {
        let how = if stats.indexed {
            format!("interval tree built in {:.1} ms, {} candidate tets", stats.index_ms, stats.candidate_tets)
        } else {
            format!("a scan of {} tets", stats.candidate_tets)
        };
        println!(
            "{}: {} triangles, {} vertices, area {:.6}, {} in {:.1} ms on the {} ({how})",
            args.output.display(),
            stats.triangles,
            stats.vertices,
            stats.area,
            if stats.closed { "closed" } else { "open" },
            stats.ms,
            stats.backend.to_uppercase(),
        );
    }
    Ok(())
}

use super::{load_input, print_warnings};
use std::path::PathBuf;
use tetvr::iso::export::write_surface;
use tetvr::iso::IsoSurface;
use tetvr::render::{isosurface, IsoOptions, IsoStats};
use tetvr::FieldSelection;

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
    #[arg(long, default_value = "cpu", value_parser = super::choices(tetvr::render::BackendChoice::NAMES))]
    backend: String,
    /// Extract this many times and report the fastest (the first run on the GPU also compiles its
    /// shaders).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1000))]
    repeat: u32,
    /// Under mpiexec: each rank writes its own piece of the surface to OUT_<rank>.<ext> (the pieces
    /// together are the surface) instead of rank 0 writing the welded whole.
    #[arg(long)]
    pieces: bool,
    #[arg(long)]
    json: bool,
}

impl Args {
    /// The point fields the extraction reads.
    fn wanted(&self) -> FieldSelection {
        FieldSelection::Names([self.field.clone()].into_iter().chain(self.colour_by.clone()).collect())
    }

    fn options(&self) -> IsoOptions {
        IsoOptions { index: self.index, repeat: self.repeat, colour_by: self.colour_by.clone() }
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    #[cfg(feature = "mpi")]
    if let Some(world) = tetvr::distributed::mpi::world() {
        return distributed(&args, world);
    }
    if args.pieces {
        anyhow::bail!("--pieces writes one file per MPI rank: run under mpiexec (a build with --features mpi)");
    }
    let input = load_input(args.file.as_deref(), &args.wanted(), &args.steps)?;
    let mesh = &input.mesh;
    print_warnings(mesh);
    let options = args.options();
    // A missing or cell field is refused before a GPU is opened for it.
    options.fields(mesh, &args.field)?;
    let backend = super::open_backend(&args.backend, options.cpu_only(args.values.len()))?;
    let (surface, stats) = isosurface(mesh, &args.field, &args.values, &options, &backend)?;
    report(&args, mesh.origin(), &surface, &stats)
}

/// `iso` over the ranks of an MPI job: each rank extracts its piece, rank 0 welds and writes the
/// surface (or, with `--pieces`, each rank writes its own).
#[cfg(feature = "mpi")]
fn distributed(args: &Args, comm: tetvr::distributed::mpi::MpiComm) -> anyhow::Result<()> {
    use tetvr::distributed::{isosurface, Comm, CommExt, LocalPiece};
    super::distributed::as_one_job(comm, |comm| {
        if args.backend == "gpu" {
            anyhow::bail!("--backend gpu: a distributed extraction runs on the CPU; use --backend cpu or auto");
        }
        let piece = comm.agree(LocalPiece::read_or_default(comm, args.file.as_deref(), &args.wanted(), args.steps.read_options()))?;
        let options = IsoOptions { index: false, repeat: 1, ..args.options() };
        let tets = comm.sum(&[piece.mesh.tet_count() as f64])?[0] as usize;
        if args.pieces {
            let surface = comm.agree(isosurface::piece_surface(&piece, &args.field, &args.values, &options))?.surface;
            let stem = args.output.file_stem().and_then(|s| s.to_str()).unwrap_or("iso");
            let ext = args.output.extension().and_then(|s| s.to_str()).unwrap_or("ply");
            let path = args.output.with_file_name(format!("{stem}_{}.{ext}", comm.rank()));
            comm.agree(write_surface(&path, &surface, piece.mesh.origin(), args.colour_by.as_deref()))?;
            let triangles = comm.sum(&[surface.triangles.len() as f64])?[0];
            if comm.rank() == 0 {
                let last = args.output.with_file_name(format!("{stem}_{}.{ext}", comm.size() - 1));
                println!("{} .. {}: {triangles} triangles in {} pieces, one per rank", path.display(), last.display(), comm.size());
            }
            return Ok(());
        }
        let (lo, _) = piece.mesh.bounds();
        let origin = glam::DVec3::from_slice(&comm.min(&lo.to_array())?);
        let start = std::time::Instant::now();
        let Some((surface, _)) = isosurface::isosurface(comm, &piece, &args.field, &args.values, &options, origin)? else { return Ok(()) };
        let ms = start.elapsed().as_secs_f64() * 1e3;
        let stats = IsoStats::of(&surface, "cpu", ms, (false, 0.0), tets * args.values.len(), &args.values, None);
        report(args, origin, &surface, &stats)
    })
}

/// Write the surface and say what was done (with the GPU's own statistics next to the shared ones).
fn report(args: &Args, origin: glam::DVec3, surface: &IsoSurface, stats: &IsoStats) -> anyhow::Result<()> {
    write_surface(&args.output, surface, origin, args.colour_by.as_deref())?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(stats)?);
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

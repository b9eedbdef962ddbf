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
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let mut wanted = vec![args.field.clone()];
    wanted.extend(args.colour_by.clone());
    let input = load_input(args.file.as_deref(), &FieldSelection::Names(wanted), args.steps)?;
    let mesh = &input.mesh;
    print_warnings(mesh);
    let options = IsoOptions { index: args.index, repeat: args.repeat, colour_by: args.colour_by.clone() };
    // A missing or cell field is refused before a GPU is opened for it.
    options.fields(mesh, &args.field)?;
    let backend = super::open_backend(&args.backend, options.cpu_only(args.values.len()))?;
    let (surface, stats) = isosurface(mesh, &args.field, &args.values, &options, &backend)?;
    report(&args, mesh, &surface, &stats)
}

/// Write the surface and say what was done (with the GPU's own statistics next to the shared ones).
fn report(args: &Args, mesh: &tetvr::TetMesh, surface: &IsoSurface, stats: &IsoStats) -> anyhow::Result<()> {
    write_surface(&args.output, surface, mesh.origin(), args.colour_by.as_deref())?;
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

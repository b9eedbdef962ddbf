use super::{load_input, print_warnings};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;
use tetvr::iso::export::write_surface;
use tetvr::iso::interval_tree::tet_intervals;
use tetvr::iso::{extract, IntervalTree};
use tetvr::{Association, FieldSelection};

#[derive(clap::Args)]
#[command(after_help = "Values equal to the isovalue count as inside (f >= iso); surfaces are closed wherever they \
                        do not reach the mesh boundary. Normals come from the field's gradient.\n\n\
                        Examples:\n  tetvr iso mesh.vtu --field p --value 0.5 -o p.ply --json\n  \
                        tetvr iso mesh.vtu --field T --value 300 --value 350 --colour-by p -o T.ply")]
pub struct Args {
    /// Mesh file. Without one, the built-in default scene.
    file: Option<PathBuf>,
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
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Stats {
    triangles: usize,
    vertices: usize,
    ms: f64,
    /// Interval-tree build (not part of ms: built once per mesh and field).
    index_ms: f64,
    candidate_tets: usize,
    closed: bool,
    area: f64,
    isovalues: Vec<f32>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let mut wanted = vec![args.field.clone()];
    wanted.extend(args.colour_by.clone());
    let input = load_input(args.file.as_deref(), &FieldSelection::Names(wanted))?;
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
    let start = Instant::now();
    let tree = IntervalTree::build(&tet_intervals(mesh, &field.values));
    let index_ms = start.elapsed().as_secs_f64() * 1e3;
    let start = Instant::now();
    let candidates: Vec<Vec<u32>> = args
        .values
        .iter()
        .map(|&v| {
            let mut c = Vec::new();
            tree.query(v, &mut c);
            c
        })
        .collect();
    let surface = extract(mesh, &field.values, &args.values, Some(&candidates), colour);
    let ms = start.elapsed().as_secs_f64() * 1e3;
    write_surface(&args.output, &surface, mesh.origin(), args.colour_by.as_deref())?;
    let stats = Stats {
        triangles: surface.triangles.len(),
        vertices: surface.positions.len(),
        ms,
        index_ms,
        candidate_tets: candidates.iter().map(Vec::len).sum(),
        closed: surface.is_closed(),
        area: surface.area(),
        isovalues: args.values.clone(),
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&stats)?);
    } else {
        println!(
            "{}: {} triangles, {} vertices, area {:.6}, {} in {:.1} ms (index {:.1} ms, {} candidate tets)",
            args.output.display(),
            stats.triangles,
            stats.vertices,
            stats.area,
            if stats.closed { "closed" } else { "open" },
            ms,
            index_ms,
            stats.candidate_tets
        );
    }
    Ok(())
}

//! Subcommands, one file each.

mod animate;
mod bench;
mod compare;
mod devices;
mod diff;
#[cfg(feature = "mpi")]
mod distributed;
mod generate;
mod info;
mod iso;
mod mesh;
mod partition;
mod provenance;
mod quality;
mod render;
mod scene;
mod serve;
mod stability;
mod view;

use clap::{Parser, Subcommand};
use std::path::Path;
use tetvr::render::Input;
use tetvr::{FieldSelection, TetMesh};

#[derive(Parser)]
#[command(
    name = "tetvr",
    version,
    about = "Look inside unstructured tetrahedral meshes: cell-to-cell ray casting and cell projection with \
             pre-integration, measured against an f64 reference; isosurfaces; mesh quality; meshing through TetGen",
    long_about = None,
    after_help = "Input formats: .vtu (VTK XML: ascii, base64, appended raw/base64, zlib), .pvtu/.pvtk (pieces, merged), .pvd (time series: --time/--step), .vtk (legacy ASCII/BINARY), \
                  .msh (Gmsh 4.1 ascii/binary), .node/.ele (TetGen).\n\
                  Hexahedra, wedges and pyramids are split into tets without cracks; quadratic cells keep their corners.\n\n\
                  Examples:\n  tetvr render                       render the built-in default scene to tetvr.png\n  \
                  tetvr render mesh.vtu --field p --iso 0.5:orange -o p.png --stats p.json\n  \
                  tetvr info                         describe the built-in default scene\n  \
                  tetvr info mesh.vtu --json         points, tets, boundary faces, fields as JSON\n  \
                  tetvr quality mesh.vtk --histogram q.svg --write-vtu q.vtu\n                                     \
                  quality summary, a histogram chart, and the mesh with quality:* cell fields for ParaView\n  \
                  tetvr generate boundary-layer -o bl.vtu && tetvr quality bl.vtu\n                                     \
                  a CFD-style prism-layer mesh with extreme aspect ratios"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a mesh's field to an image: cell-to-cell ray casting or cell projection, pre-integrated; or the f64 reference.
    Render(render::Args),
    /// Open an interactive window: turn the mesh, edit the colours and isosurfaces, switch method and backend.
    View(view::ViewArgs),
    /// Render a movie with render's options: an orbit around the part, a time series' steps or an isovalue sweep; MP4, animated PNG or PNGs.
    Animate(animate::Args),
    /// Render one scene by several methods side by side with error heat maps; ms, RMSE and max error each.
    Compare(compare::Args),
    /// Measure speed against accuracy: sampling, table sizes and projection against the f64 reference; table and SVG chart.
    Bench(bench::Args),
    /// Run every known failure case by every method and backend against its truth; write stability.md and .json.
    Stability(stability::Args),
    /// Extract isosurfaces (Marching Tetrahedra, interval-tree indexed) to PLY, OBJ or STL.
    Iso(iso::Args),
    /// Compare two images: RMSE, max abs error, PSNR, optional heat map.
    Diff(diff::Args),
    /// Print what a mesh holds: counts, bounds, fields and their ranges, repairs made on load, memory.
    Info(info::Args),
    /// Measure tet quality (radius ratio, dihedral angles, edge ratio), count slivers, inverted and degenerate tets.
    Quality(quality::Args),
    /// Write a generated mesh (structured grid or CFD boundary layer) with an analytic field as .vtu.
    Generate(generate::Args),
    /// Write a mesh as the pieces of a .pvtu (recursive coordinate bisection or random), with global point ids.
    Partition(partition::Args),
    /// Mesh a closed surface (STL, OBJ, PLY, OFF) or scattered points (CSV) into tets with TetGen.
    Mesh(mesh::Args),
    /// List the GPU adapters wgpu sees and the one GPU backends would use, with its limits.
    Devices(devices::Args),
    /// Serve the web page (web/, built by web/build.sh) and a directory of meshes on 127.0.0.1, for a browser.
    Serve(serve::Args),
}

pub fn run() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Render(args) => render::run(args),
        Command::View(args) => view::run(args),
        Command::Animate(args) => animate::run(args),
        Command::Diff(args) => diff::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Stability(args) => stability::run(args),
        Command::Compare(args) => compare::run(args),
        Command::Iso(args) => iso::run(args),
        Command::Info(args) => info::run(args),
        Command::Quality(args) => quality::run(args),
        Command::Generate(args) => generate::run(args),
        Command::Devices(args) => devices::run(args),
        Command::Mesh(args) => mesh::run(args),
        Command::Partition(args) => partition::run(args),
        Command::Serve(args) => serve::run(args),
    }
}

/// `--time` / `--step` (which dataset of a time series a command reads) and the formats' own choices.
#[derive(clap::Args, Clone, Default, Debug, PartialEq)]
pub struct StepArgs {
    /// For a time series (.pvd, Exodus, OpenFOAM, EnSight): the step whose time is nearest T (`tetvr info` lists the steps).
    #[arg(long, value_name = "T", conflicts_with = "step", allow_hyphen_values = true)]
    pub time: Option<f64>,
    /// For a time series (.pvd, Exodus, OpenFOAM, EnSight): the N-th step (0-based) [default: the first].
    #[arg(long, value_name = "N")]
    pub step: Option<usize>,
    /// Exodus: leave the coordinates as they are (by default, as in ParaView, the nodal vector whose name
    /// starts with DIS is added to them).
    #[arg(long, conflicts_with = "displacement_scale")]
    pub no_displacements: bool,
    /// Exodus: scale the displacements by F before adding them to the coordinates [default: 1].
    #[arg(long, value_name = "F", allow_hyphen_values = true)]
    pub displacement_scale: Option<f64>,
    /// OpenFOAM: keep the fields as cell values (by default, as in ParaView, they are interpolated to the
    /// points, boundary points taking their patch's values).
    #[arg(long)]
    pub cell_data: bool,
    /// CGNS: the base to read, by name [default: the first] (`tetvr info` lists them).
    #[arg(long, value_name = "NAME")]
    pub base: Option<String>,
    /// CGNS: read only this flow solution, by name [default: all] (`tetvr info` lists them).
    #[arg(long, value_name = "NAME")]
    pub solution: Option<String>,
}

impl StepArgs {
    pub fn read_options(&self) -> tetvr::io::ReadOptions {
        let step = match (self.time, self.step) {
            (Some(t), _) => tetvr::io::TimeStep::Time(t),
            (None, Some(n)) => tetvr::io::TimeStep::Index(n),
            (None, None) => tetvr::io::TimeStep::First,
        };
        let displacement_scale = if self.no_displacements { 0.0 } else { self.displacement_scale.unwrap_or(1.0) };
        tetvr::io::ReadOptions { step, displacement_scale, foam_cell_data: self.cell_data, base: self.base.clone(), solution: self.solution.clone() }
    }
}

/// The mesh a command works on: a file (only the fields `fields` selects), or the built-in default
/// scene when none is given.
pub fn load_input(file: Option<&Path>, fields: &FieldSelection, step: &StepArgs) -> anyhow::Result<Input> {
    Ok(Input::load_or_default(file, fields, step.read_options())?)
}

/// Open the backend `choice` names (`cpu_only`: why the request cannot run on the GPU, if it
/// cannot), saying on stderr which was chosen where the choice was not plain.
pub fn open_backend(choice: &str, cpu_only: Option<&str>) -> anyhow::Result<tetvr::render::Backend> {
    let chosen = tetvr::render::Backend::choose(tetvr::render::BackendChoice::parse(choice)?, cpu_only)?;
    if let Some(note) = chosen.note {
        eprintln!("tetvr: {note}");
    }
    Ok(chosen.backend)
}

/// A clap parser accepting exactly these names (an option's `NAMES`).
pub fn choices(names: &'static [&'static str]) -> clap::builder::PossibleValuesParser {
    clap::builder::PossibleValuesParser::new(names.iter().copied())
}

/// Print the load report's warnings to stderr, one line each.
pub fn print_warnings(mesh: &TetMesh) {
    for w in &mesh.report().warnings {
        eprintln!("tetvr: warning: {w}");
    }
}

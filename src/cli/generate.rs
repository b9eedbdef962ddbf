use std::path::PathBuf;
use tetvr::mesh::generate::{boundary_layer, structured, structured_grid, BoundaryLayer, GridSplit};

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    kind: Kind,
    /// Output .vtu file (appended binary, zlib).
    #[arg(short, long, global = true, value_name = "OUT.vtu", default_value = "generated.vtu")]
    output: PathBuf,
}

#[derive(clap::Subcommand)]
enum Kind {
    /// A box of cubes, each split into 5 or 6 tets, with point field "f" (the wavelet field).
    Grid {
        /// Cubes per axis: one number for all three, or NX,NY,NZ.
        #[arg(long, default_value = "32", value_delimiter = ',', num_args = 1..=3)]
        cells: Vec<u32>,
        /// Tets per cube: 5 (alternating corner split) or 6 (around the main diagonal).
        #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(5..=6))]
        split: u32,
    },
    /// A CFD-style boundary layer: a 2D Delaunay wall triangulation extruded into thin prism layers
    /// with geometric growth, split into tets; point field "u" (a tanh velocity profile).
    BoundaryLayer {
        /// Wall points per side of the [-1, 1]^2 wall.
        #[arg(long, default_value_t = 24)]
        wall_points: u32,
        #[arg(long, default_value_t = 20)]
        layers: u32,
        /// Height of the first layer.
        #[arg(long, default_value_t = 1e-4)]
        first_height: f64,
        /// Each layer's height over the one below.
        #[arg(long, default_value_t = 1.3)]
        growth: f64,
    },
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let mesh = match args.kind {
        Kind::Grid { cells, split } => {
            let c = match cells[..] {
                [n] => [n; 3],
                [x, y, z] => [x, y, z],
                _ => anyhow::bail!("--cells takes one number or three (NX,NY,NZ)"),
            };
            if c.contains(&0) {
                anyhow::bail!("--cells must be at least 1 along every axis");
            }
            let split = if split == 6 { GridSplit::Six } else { GridSplit::Five };
            structured_grid(c, split, structured::wavelet)
        }
        Kind::BoundaryLayer { wall_points, layers, first_height, growth } => {
            if layers == 0 || first_height <= 0.0 || growth <= 0.0 {
                anyhow::bail!("--layers, --first-height and --growth must be positive");
            }
            boundary_layer(BoundaryLayer { wall_points_per_side: wall_points, layers, first_height, growth })?
        }
    };
    tetvr::write_vtu(&args.output, &mesh, &[], Default::default())?;
    println!("{}: {} points, {} tets", args.output.display(), mesh.point_count(), mesh.tet_count());
    Ok(())
}

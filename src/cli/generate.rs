use std::path::{Path, PathBuf};
use tetvr::mesh::generate::structured::grid_layers;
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
        /// Write a .pvtu of this many pieces (slabs of cube layers along z), made one piece at a
        /// time, so a grid larger than memory can be written; -o names the .pvtu.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
        parts: Option<u32>,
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
        Kind::Grid { cells, split, parts: Some(parts) } => return partitioned_grid(&args.output, grid_cells(&cells)?, grid_split(split), parts),
        Kind::Grid { cells, split, parts: None } => {
            structured_grid(grid_cells(&cells)?, grid_split(split), structured::wavelet)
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

fn grid_cells(cells: &[u32]) -> anyhow::Result<[u32; 3]> {
    let c = match cells[..] {
        [n] => [n; 3],
        [x, y, z] => [x, y, z],
        _ => anyhow::bail!("--cells takes one number or three (NX,NY,NZ)"),
    };
    if c.contains(&0) {
        anyhow::bail!("--cells must be at least 1 along every axis");
    }
    Ok(c)
}

fn grid_split(split: u32) -> GridSplit {
    if split == 6 { GridSplit::Six } else { GridSplit::Five }
}

/// The grid as `parts` slabs of whole cube layers along z, each made and written alone.
fn partitioned_grid(output: &Path, cells: [u32; 3], split: GridSplit, parts: u32) -> anyhow::Result<()> {
    if !output.extension().is_some_and(|e| e.eq_ignore_ascii_case("pvtu")) {
        anyhow::bail!("{}: --parts writes a .pvtu: name the output OUT.pvtu", output.display());
    }
    if parts > cells[2] {
        anyhow::bail!("--parts {parts}: the grid has {} cube layers along z, at most one piece each", cells[2]);
    }
    let mut sources = Vec::new();
    let (mut tets, mut fields) = (0, Vec::new());
    // Each piece is made, written and dropped before the next: memory is one piece's.
    for p in 0..parts {
        let layers = cells[2] * p / parts..cells[2] * (p + 1) / parts;
        let (piece, ids) = grid_layers(cells, split, structured::wavelet, layers);
        sources.push(tetvr::io::vtu_write::write_pvtu_piece(output, p as usize, &piece, &ids, Default::default())?);
        tets += piece.tet_count();
        fields = piece.fields().iter().map(|f| (f.name.clone(), f.association)).collect();
    }
    tetvr::io::vtu_write::write_pvtu_index(output, &fields, &sources)?;
    println!("{}: {parts} pieces, {tets} tets", output.display());
    Ok(())
}

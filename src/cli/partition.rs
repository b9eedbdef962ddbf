//! `tetvr partition`: a mesh written as the pieces of a `.pvtu`, as a partitioned solver run writes it.

use super::{load_input, print_warnings};
use std::path::PathBuf;
use tetvr::mesh::partition::{part_sizes, partition, PartitionMethod};
use tetvr::FieldSelection;

#[derive(clap::Args)]
#[command(after_help = "The pieces go into a folder named after the output, as ParaView lays them out \
                        (out.pvtu: out/out_0.vtu, ...); each holds its tets, the points they use, every field, \
                        and the points' global ids (GlobalPointIds), so readers weld the interfaces exactly.\n\n\
                        Examples:\n  tetvr partition mesh.vtu --parts 8 -o mesh8.pvtu\n  \
                        tetvr partition post.vtk --parts 4 --method random --seed 3 -o scattered.pvtu")]
pub struct Args {
    /// Mesh file. Without one, the built-in default scene.
    file: Option<PathBuf>,
    #[command(flatten)]
    steps: super::StepArgs,
    /// How many pieces.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    parts: u32,
    /// rcb: recursive coordinate bisection of the tet centroids (compact pieces, few interface faces);
    /// random: every tet to a random piece (the harshest partition for compositing).
    #[arg(long, default_value = "rcb", value_parser = ["rcb", "random"])]
    method: String,
    /// The random partition's seed (the same seed gives the same pieces).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output .pvtu.
    #[arg(short, long, default_value = "partitioned.pvtu")]
    output: PathBuf,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if !args.output.extension().is_some_and(|e| e.eq_ignore_ascii_case("pvtu")) {
        anyhow::bail!("{}: the pieces are written as a .pvtu: name the output OUT.pvtu", args.output.display());
    }
    let input = load_input(args.file.as_deref(), &FieldSelection::All, &args.steps)?;
    print_warnings(&input.mesh);
    let method = if args.method == "random" { PartitionMethod::Random { seed: args.seed } } else { PartitionMethod::Rcb };
    let part = partition(&input.mesh, args.parts, method)?;
    let pieces = tetvr::io::write_pvtu(&args.output, &input.mesh, &part, args.parts, Default::default())?;
    let sizes = part_sizes(&part, args.parts);
    let mut pieces_of_point = vec![0u32; input.mesh.point_count()];
    let mut last = vec![u32::MAX; input.mesh.point_count()];
    for (t, tet) in input.mesh.tets().iter().enumerate() {
        for &v in tet {
            if last[v as usize] != part[t] {
                last[v as usize] = part[t];
                pieces_of_point[v as usize] += 1;
            }
        }
    }
    let copies: u64 = pieces_of_point.iter().map(|&n| n.saturating_sub(1) as u64).sum();
    println!(
        "{}: {} pieces ({} .. {}), {} tets in {} .. {} per piece, {} interface point copies",
        args.output.display(),
        pieces.len(),
        pieces.first().map_or(String::new(), |p| p.display().to_string()),
        pieces.last().map_or(String::new(), |p| p.display().to_string()),
        input.mesh.tet_count(),
        sizes.iter().min().unwrap_or(&0),
        sizes.iter().max().unwrap_or(&0),
        copies
    );
    Ok(())
}

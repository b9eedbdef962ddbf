use super::{load_input, print_warnings};
use std::path::PathBuf;
use tetvr::mesh::quality::MeshQuality;
use tetvr::FieldSelection;

#[derive(clap::Args)]
pub struct Args {
    /// Mesh file (.vtu, .vtk, .msh, .node/.ele). Without one, the built-in default scene.
    file: Option<std::path::PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Write histograms of radius ratio, dihedral angles and edge ratio to this SVG file.
    #[arg(long, value_name = "OUT.svg")]
    histogram: Option<PathBuf>,
    /// Write the mesh with cell fields quality:volume, quality:radius_ratio, quality:min_dihedral,
    /// quality:max_dihedral and quality:edge_ratio (zlib-compressed appended .vtu, opens in ParaView).
    #[arg(long, value_name = "OUT.vtu")]
    write_vtu: Option<PathBuf>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    // Quality needs geometry only; fields are decoded only if the mesh is written back out.
    let fields = if args.write_vtu.is_some() { FieldSelection::All } else { FieldSelection::None };
    let input = load_input(args.file.as_deref(), &fields)?;
    print_warnings(&input.mesh);
    let quality = MeshQuality::compute(&input.mesh);
    let report = quality.report(&input.mesh);
    if let Some(path) = &args.histogram {
        quality.write_histogram(path, &format!("tet quality: {} ({} tets)", input.label, report.tets))?;
    }
    if let Some(path) = &args.write_vtu {
        tetvr::write_vtu(path, &input.mesh, &quality.fields(), Default::default())?;
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    println!("file                {}", input.label);
    println!("tets                {}", report.tets);
    println!("                    min          median       max");
    let row = |name: &str, s: &tetvr::mesh::quality::Summary| {
        println!("{name:<20}{:<13.6}{:<13.6}{:.6}", s.min, s.median, s.max)
    };
    let v = &report.volume;
    println!("{:<20}{:<13.4e}{:<13.4e}{:.4e}", "volume", v.min, v.median, v.max);
    row("radius ratio", &report.radius_ratio);
    row("min dihedral (deg)", &report.min_dihedral_deg);
    row("max dihedral (deg)", &report.max_dihedral_deg);
    row("edge ratio", &report.edge_ratio);
    println!("slivers             {} (min dihedral < {} deg)", report.slivers, report.sliver_threshold_deg);
    println!("inverted            {} (reoriented on load)", report.inverted);
    println!("degenerate          {} (|volume| <= 1e-12 x bounding-box volume)", report.degenerate);
    Ok(())
}

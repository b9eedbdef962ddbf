use std::path::PathBuf;
use std::time::Instant;
use tetvr::io::points_csv::read_points_csv;
use tetvr::io::surface::read_surface;
use tetvr::mesh::locate::sample_fields;
use tetvr::mesh::quality::MeshQuality;
use tetvr::mesh::tetgen::{delaunay, mesh_surface, MeshingOptions};
use tetvr::{Association, Field, FieldSelection, TetMesh};

#[derive(clap::Args)]
#[command(after_help = "Examples:\n  tetvr mesh part.stl -o part.vtu --quality 1.414 --max-volume 0.001 --field 'p=sin(3*x)*y'\n  \
                        tetvr mesh --points samples.csv -o samples.vtu     (columns x,y,z,value...)\n  \
                        tetvr mesh refined.obj -o new.vtu --sample-from old_solution.vtu")]
pub struct Args {
    /// A closed triangle surface: .stl, .obj, .ply or .off.
    #[arg(required_unless_present = "points", conflicts_with = "points")]
    surface: Option<PathBuf>,
    /// Scattered samples instead of a surface: CSV with a header naming x, y, z and value columns; the
    /// Delaunay tetrahedralization of the points, each value column becoming a point field.
    #[arg(long, value_name = "FILE.csv")]
    points: Option<PathBuf>,
    /// Output mesh (.vtu, appended binary, zlib).
    #[arg(short, long, value_name = "OUT.vtu")]
    output: PathBuf,
    /// Maximum radius-edge ratio of the tets (TetGen -q); 1.414 is a good strict value.
    #[arg(long, value_name = "RATIO")]
    quality: Option<f64>,
    /// Minimum dihedral angle in degrees (TetGen -q RATIO/DEG).
    #[arg(long, value_name = "DEG")]
    min_dihedral: Option<f64>,
    /// Maximum tet volume (TetGen -a).
    #[arg(long, value_name = "V")]
    max_volume: Option<f64>,
    /// A point field from an expression in x, y, z, as NAME=EXPR or EXPR (named "f"); repeatable.
    /// Functions: sin, cos, tan, exp, ln, sqrt, abs, ...; constants PI, E.
    #[arg(long, value_name = "EXPR")]
    field: Vec<String>,
    /// Sample every field of this mesh at the new points (linear inside its tets).
    #[arg(long, value_name = "MESH")]
    sample_from: Option<PathBuf>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let start = Instant::now();
    let (points, tets, mut fields) = if let Some(csv) = &args.points {
        let samples = read_points_csv(csv)?;
        let columns: Vec<Vec<f64>> = samples.values.iter().map(|(_, v)| v.clone()).collect();
        let m = delaunay(&samples.points, &columns).map_err(|e| e.in_file(csv))?;
        let fields = samples
            .values
            .iter()
            .zip(m.point_attributes)
            .map(|((name, _), values)| Field {
                name: name.clone(),
                association: Association::Point,
                components: 1,
                values: values.iter().map(|&v| v as f32).collect(),
            })
            .collect();
        (m.points, m.tets, fields)
    } else {
        let path = args.surface.as_ref().expect("clap requires a surface or --points");
        let s = read_surface(path)?;
        let opts = MeshingOptions { radius_edge: args.quality, min_dihedral: args.min_dihedral, max_volume: args.max_volume };
        let m = mesh_surface(&s.points, &s.triangles, &opts).map_err(|e| e.in_file(path))?;
        (m.points, m.tets, Vec::new())
    };
    let mesh_ms = start.elapsed().as_secs_f64() * 1e3;
    for spec in &args.field {
        fields.push(expression_field(spec, &points)?);
    }
    if let Some(source) = &args.sample_from {
        let src = tetvr::load(source, &FieldSelection::All)?;
        let (sampled, outside) = sample_fields(&src, &points);
        if outside > 0 {
            eprintln!("tetvr: warning: {outside} of {} points lie outside {}; they take the nearest tet's value", points.len(), source.display());
        }
        fields.extend(sampled);
    }
    let mesh = TetMesh::from_tets(&points, tets, fields)?;
    tetvr::write_vtu(&args.output, &mesh, &[], Default::default())?;
    let q = MeshQuality::compute(&mesh).report(&mesh);
    println!("{}: {} points, {} tets in {:.1} ms", args.output.display(), mesh.point_count(), mesh.tet_count(), mesh_ms);
    println!(
        "quality: radius ratio min {:.3} median {:.3}; dihedral min {:.2} max {:.2} deg; {} slivers",
        q.radius_ratio.min, q.radius_ratio.median, q.min_dihedral_deg.min, q.max_dihedral_deg.max, q.slivers
    );
    Ok(())
}

/// NAME=EXPR (or EXPR, named "f") evaluated at every point.
fn expression_field(spec: &str, points: &[[f64; 3]]) -> anyhow::Result<Field> {
    use exmex::Express;
    let (name, text) = match spec.split_once('=') {
        Some((n, e)) if !n.trim().is_empty() && n.trim().chars().all(|c| c.is_alphanumeric() || c == '_') => (n.trim(), e),
        _ => ("f", spec),
    };
    let expr = exmex::parse::<f64>(text).map_err(|e| anyhow::anyhow!("--field '{spec}': {e}"))?;
    let vars: Vec<String> = expr.var_names().to_vec();
    if let Some(v) = vars.iter().find(|v| !["x", "y", "z"].contains(&v.as_str())) {
        anyhow::bail!("--field '{spec}': unknown variable '{v}' (use x, y and z)");
    }
    let mut values = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        let args: Vec<f64> = vars.iter().map(|v| p[["x", "y", "z"].iter().position(|a| a == v).unwrap()]).collect();
        let v = expr.eval(&args).map_err(|e| anyhow::anyhow!("--field '{spec}' at point {i}: {e}"))?;
        if !v.is_finite() {
            anyhow::bail!("--field '{spec}' is {v} at point {i} ({}, {}, {})", p[0], p[1], p[2]);
        }
        values.push(v as f32);
    }
    Ok(Field { name: name.to_string(), association: Association::Point, components: 1, values })
}

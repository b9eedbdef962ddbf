//! GPU Marching Tetrahedra (shaders/iso_scan.wgsl, iso_surface.wgsl) against the CPU extractor, on
//! lavapipe in CI: the same triangle and vertex counts, the same vertices in the same order (positions
//! within f32 rounding of the CPU's f64 crossings), the same triangles in the same order and
//! orientation (a quad may split the other way only where its diagonals differ by almost exactly
//! marching_tets::DIAGONAL_TIE), closed wherever the CPU's surface is closed; isovalues exactly
//! at vertex values and over flat regions leave no duplicate and no zero-area triangle; a mesh with no
//! crossing gives an empty surface.
#![cfg(feature = "gpu")]

mod common;
use common::{fixture, gpu, shared_data};
use glam::{DVec3, Vec3};
use tetvr::gpu::{GpuContext, GpuIsoExtractor};
use tetvr::iso::{extract, IsoSurface};
use tetvr::mesh::generate::{structured_grid, GridSplit};
use tetvr::{FieldSelection, TetMesh};


/// Triangles as vertex sets, sorted: a quad split on the other diagonal changes two of them.
fn triangle_sets(s: &IsoSurface) -> Vec<[u32; 3]> {
    let mut sets: Vec<[u32; 3]> = s.triangles.iter().map(|t| { let mut t = *t; t.sort(); t }).collect();
    sets.sort();
    sets
}

/// Extract on both backends and assert the same surface; returns the GPU's.
fn assert_same(gpu: &GpuContext, mesh: &TetMesh, field: &str, isovalues: &[f32], colour: Option<&str>, what: &str) -> IsoSurface {
    let values = &mesh.field(field).unwrap().values;
    let colour = colour.map(|c| mesh.field(c).unwrap().values.as_slice());
    let cpu = extract(mesh, values, isovalues, None, colour);
    let (g, stats) = GpuIsoExtractor::new(gpu, mesh, values, colour).unwrap().extract(isovalues).unwrap();
    assert_eq!((g.triangles.len(), g.positions.len()), (cpu.triangles.len(), cpu.positions.len()), "{what}: triangle and vertex counts");
    assert_eq!(g.surface_of, cpu.surface_of, "{what}: surfaces per triangle");
    let extent = mesh.positions().iter().fold(0f32, |m, p| m.max(p[0].abs()).max(p[1].abs()).max(p[2].abs()));
    for (i, (a, b)) in g.positions.iter().zip(&cpu.positions).enumerate() {
        let d = (Vec3::from_array(*a) - Vec3::from_array(*b)).abs().max_element();
        assert!(d <= 4.0 * f32::EPSILON * extent, "{what}: vertex {i} at {a:?}, the CPU's at {b:?}");
    }
    for (i, (a, b)) in g.normals.iter().zip(&cpu.normals).enumerate() {
        let d = (Vec3::from_array(*a) - Vec3::from_array(*b)).length();
        assert!(d <= 1e-3 || Vec3::from_array(*b).length() == 0.0, "{what}: normal {i} {a:?}, the CPU's {b:?}");
    }
    if let (Some(a), Some(b)) = (&g.colour_values, &cpu.colour_values) {
        assert!(a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-5 * (1.0 + y.abs())), "{what}: colour values");
    }
    let (gs, cs) = (triangle_sets(&g), triangle_sets(&cpu));
    let differing = gs.iter().filter(|t| cs.binary_search(t).is_err()).count();
    let same_order = g.triangles.iter().zip(&cpu.triangles).filter(|(a, b)| a == b).count();
    eprintln!("{what}: {} triangles, {} vertices; {same_order} in the CPU's order and orientation, {differing} differ; gpu_ms {:?}", g.triangles.len(), g.positions.len(), stats.gpu_ms);
    // Only a quad whose diagonals differ by almost exactly DIAGONAL_TIE can split the other way.
    assert!(differing <= g.triangles.len() / 1000 && same_order + differing == g.triangles.len(), "{what}: {differing} triangles differ from the CPU's, {same_order} of {} in its order", g.triangles.len());
    assert_eq!(g.is_closed(), cpu.is_closed(), "{what}: closed on the GPU exactly where on the CPU");
    g
}

#[test]
fn closed_spheres_and_grid_surfaces_are_the_cpus() {
    let Some(gpu) = gpu() else { return };
    let sphere = tetvr::load(&fixture("sphere.vtu"), &FieldSelection::Names(vec!["radius".into(), "wave".into()])).unwrap();
    let s = assert_same(gpu, &sphere, "radius", &[0.5], None, "sphere r 0.5");
    assert!(s.is_closed());
    assert_same(gpu, &sphere, "radius", &[0.3, 0.5, 0.7], Some("wave"), "sphere, three radii, coloured by wave");
    for (split, n) in [(GridSplit::Five, 16), (GridSplit::Six, 12)] {
        let grid = structured_grid([n, n, n], split, |p| p.length() as f32);
        let s = assert_same(gpu, &grid, "f", &[0.6], None, &format!("grid {split:?} sphere"));
        assert!(s.is_closed(), "{split:?}");
        let wave = structured_grid([n, n, n], split, |p| ((3.0 * p.x).sin() * (2.0 * p.y).cos() + p.z) as f32);
        assert_same(gpu, &wave, "f", &[-0.5, 0.0, 0.25], None, &format!("grid {split:?} wave"));
    }
}

#[test]
fn isovalues_at_vertex_values_and_flat_regions_give_no_duplicate_or_zero_area_triangle() {
    let Some(gpu) = gpu() else { return };
    type Named = (&'static str, fn(DVec3) -> f32);
    let fields: [Named; 3] = [
        ("plane", |p| (4.0 * p.x).round() as f32),
        ("clamped", |p| (4.0 * p.length()).round().min(2.0) as f32),
        ("manhattan", |p| (4.0 * (p.x.abs() + p.y.abs() + p.z.abs())).round() as f32),
    ];
    for (name, f) in fields {
        let mesh = structured_grid([8, 8, 8], GridSplit::Six, f);
        for iso in [1.0f32, 2.0, 3.0] {
            let s = assert_same(gpu, &mesh, "f", &[iso], None, &format!("{name} iso {iso}"));
            let sets = triangle_sets(&s);
            assert!(sets.windows(2).all(|w| w[0] != w[1]), "{name} iso {iso}: duplicate triangles");
            let mut pos: Vec<[u32; 3]> = s.positions.iter().map(|p| p.map(f32::to_bits)).collect();
            pos.sort();
            assert!(pos.windows(2).all(|w| w[0] != w[1]), "{name} iso {iso}: duplicate vertices");
            assert!(s.triangles.iter().all(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2]), "{name} iso {iso}: collapsed triangle");
        }
    }
}

#[test]
fn no_crossing_gives_an_empty_surface() {
    let Some(gpu) = gpu() else { return };
    let grid = structured_grid([4, 4, 4], GridSplit::Five, |p| p.x as f32);
    let values = &grid.field("f").unwrap().values;
    let (s, _) = GpuIsoExtractor::new(gpu, &grid, values, None).unwrap().extract(&[10.0]).unwrap();
    assert!(s.triangles.is_empty() && s.positions.is_empty());
    let (s, _) = GpuIsoExtractor::new(gpu, &grid, values, None).unwrap().extract(&[]).unwrap();
    assert!(s.triangles.is_empty());
}

#[test]
fn the_real_meshes_give_the_cpus_surface() {
    let Some(gpu) = gpu() else { return };
    // post.vtk at two mid-range values; tetraMesh.vtk (values 0 to 4, mostly 4) also exactly at 4.
    for (file, field, fractions) in [("post.vtk", "Pressure", &[0.3f32, 0.6][..]), ("tetraMesh.vtk", "scalars", &[0.25, 0.5, 1.0][..])] {
        let Some(path) = shared_data(file) else { return };
        let mesh = tetvr::load(&path, &FieldSelection::Names(vec![field.into()])).unwrap();
        let values = &mesh.field(field).unwrap().values;
        let (lo, hi) = values.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        let isovalues: Vec<f32> = fractions.iter().map(|f| lo + f * (hi - lo)).collect();
        assert_same(gpu, &mesh, field, &isovalues, None, file);
    }
}

/// `tetvr iso --backend gpu` writes the CPU's surface and adds the GPU's statistics; --index is the
/// CPU's and refused on the GPU by name.
#[test]
fn tetvr_iso_on_the_gpu_writes_the_cpus_surface() {
    if gpu().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let iso = |backend: &str, extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_tetvr"))
            .args(["iso", fixture("sphere.vtu").to_str().unwrap(), "--field", "radius", "--value", "0.5", "--value", "0.7", "--colour-by", "wave", "--json", "--backend", backend, "-o"])
            .arg(dir.path().join(format!("{backend}.ply")))
            .args(extra)
            .output()
            .unwrap()
    };
    let json = |out: std::process::Output| {
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let (g, c) = (json(iso("gpu", &[])), json(iso("cpu", &[])));
    assert_eq!((g["backend"].as_str(), c["backend"].as_str()), (Some("gpu"), Some("cpu")));
    for key in ["triangles", "vertices", "closed"] {
        assert_eq!(g[key], c[key], "{key}");
    }
    assert!((g["area"].as_f64().unwrap() - c["area"].as_f64().unwrap()).abs() < 1e-5 * c["area"].as_f64().unwrap());
    for key in ["adapter", "upload_ms", "download_ms", "device_bytes_per_tet"] {
        assert!(!g[key].is_null(), "{key}");
    }
    let read = |name: &str| tetvr::io::surface::read_surface(&dir.path().join(name)).unwrap();
    let (gs, cs) = (read("gpu.ply"), read("cpu.ply"));
    assert_eq!(gs.triangles, cs.triangles, "the same triangles in the same order");
    let refused = iso("gpu", &["--index"]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--index"), "{}", String::from_utf8_lossy(&refused.stderr));
}

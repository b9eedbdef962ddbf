//! Isosurfaces on the fixtures: closed spheres of the right size, the interval tree changes nothing but
//! the work, exports read back.

mod common;
use common::fixture;
use tetvr::io::surface::read_surface;
use tetvr::iso::export::write_surface;
use tetvr::iso::interval_tree::tet_intervals;
use tetvr::iso::{extract, IntervalTree};
use tetvr::FieldSelection;

fn sphere() -> tetvr::TetMesh {
    tetvr::load(&fixture("sphere.vtu"), &FieldSelection::Names(vec!["radius".into(), "wave".into()])).unwrap()
}

#[test]
fn the_radius_field_of_the_sphere_fixture_gives_closed_spheres_of_the_right_size() {
    let mesh = sphere();
    let values = &mesh.field("radius").unwrap().values;
    // fTetWild grows its tets towards the centre (about 0.25 across there), and linear interpolation of
    // |p| over a big tet cuts inside the sphere, so small radii come out small: r = 0.3 gives a volume
    // ratio of 0.69. Radii in the finer outer layers are tested here.
    for r in [0.5f64, 0.65, 0.8] {
        let s = extract(&mesh, values, &[r as f32], None, None);
        assert!(s.is_closed(), "r = {r}");
        // Interpolating |p| linearly over tets of size h overestimates it by up to h^2 / (8 r), so the
        // surface sits inside the sphere: with h = 0.25 at r = 0.5 that is 3% of the radius, 9% of the
        // volume. Hence 15% here; the convergence unit test on grids shows the error vanish with h.
        let area = s.area() / (4.0 * std::f64::consts::PI * r * r);
        let volume = s.enclosed_volume() / (4.0 / 3.0 * std::f64::consts::PI * r.powi(3));
        assert!(area < 1.0 && volume < 1.0, "r = {r}: the interpolated surface lies inside the sphere");
        assert!(area > 0.85 && volume > 0.85, "r = {r}: area ratio {area}, volume ratio {volume}");
    }
}

#[test]
fn the_interval_tree_visits_fewer_tets_and_extracts_the_same_surface() {
    let mesh = sphere();
    let values = &mesh.field("wave").unwrap().values;
    let tree = IntervalTree::build(&tet_intervals(&mesh, values));
    let (lo, hi) = mesh.field("wave").unwrap().range();
    for k in 0..25 {
        let v = lo + (hi - lo) * (k as f32 + 0.37) / 25.0;
        let mut c = Vec::new();
        tree.query(v, &mut c);
        assert!(c.len() < mesh.tet_count());
        let indexed = extract(&mesh, values, &[v], Some(&[c]), None);
        let full = extract(&mesh, values, &[v], None, None);
        assert_eq!(indexed.positions, full.positions, "iso {v}");
        let sorted = |s: &tetvr::iso::IsoSurface| { let mut t = s.triangles.clone(); t.sort(); t };
        assert_eq!(sorted(&indexed), sorted(&full), "iso {v}");
    }
}

#[test]
fn exported_surfaces_read_back_closed_in_every_format() {
    let mesh = sphere();
    let s = extract(&mesh, &mesh.field("radius").unwrap().values, &[0.5], None, Some(&mesh.field("wave").unwrap().values));
    let dir = tempfile::tempdir().unwrap();
    for ext in ["ply", "obj", "stl"] {
        let path = dir.path().join(format!("s.{ext}"));
        write_surface(&path, &s, mesh.origin(), Some("wave")).unwrap();
        let back = read_surface(&path).unwrap();
        assert_eq!(back.triangles.len(), s.triangles.len(), "{ext}");
        assert_eq!(back.points.len(), s.positions.len(), "{ext}: shared vertices survive (STL welds them)");
    }
}

#[test]
fn tetvr_iso_json_and_bad_requests() {
    let dir = tempfile::tempdir().unwrap();
    let iso = |extra: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_tetvr"))
            .args(["iso", fixture("sphere.vtu").to_str().unwrap(), "--field", "radius", "--value", "0.5", "--value", "0.7", "-o"])
            .arg(dir.path().join("s.ply"))
            .arg("--json")
            .args(extra)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let v = iso(&[]);
    for key in ["triangles", "vertices", "ms", "closed", "area", "indexed"] {
        assert!(!v[key].is_null(), "{key}");
    }
    assert_eq!(v["closed"], true);
    // Two isovalues: a scan of every tet; with --index, the tree's candidates give the same surface.
    assert_eq!(v["indexed"], false);
    let indexed = iso(&["--index"]);
    assert_eq!(indexed["indexed"], true);
    assert!(indexed["candidate_tets"].as_u64().unwrap() < v["candidate_tets"].as_u64().unwrap());
    for key in ["triangles", "vertices", "closed"] {
        assert_eq!(indexed[key], v[key], "{key}");
    }
    // (The area is a parallel sum: equal up to its summation order.)
    assert!((indexed["area"].as_f64().unwrap() - v["area"].as_f64().unwrap()).abs() < 1e-9);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tetvr"))
        .args(["iso", fixture("sphere.vtu").to_str().unwrap(), "--field", "centroid_x", "--value", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("is a cell field"));
}

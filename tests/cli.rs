//! The commands, end to end: info, quality, generate, render (both methods), compare, diff, bench.

mod common;
use common::{fixture, shared_data};
use serde_json::Value;
use std::process::Command;

fn tetvr(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tetvr")).args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

fn json(args: &[&str]) -> Value {
    let (code, out, err) = tetvr(args);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&out).unwrap()
}

#[test]
fn info_json_has_the_documented_keys() {
    let v = json(&["info", fixture("sphere.vtu").to_str().unwrap(), "--json"]);
    for key in ["points", "tets", "boundary_faces", "fields", "inverted_fixed", "degenerate", "bytes_per_tet"] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    let fields = v["fields"].as_array().unwrap();
    let radius = fields.iter().find(|f| f["name"] == "radius").unwrap();
    assert_eq!(radius["association"], "point");
    assert!(radius["min"].as_f64().unwrap() < 0.2 && (radius["max"].as_f64().unwrap() - 1.0).abs() < 1e-3);
    assert_eq!(fields.iter().find(|f| f["name"] == "centroid_x").unwrap()["association"], "cell");
}

#[test]
fn info_without_a_file_describes_the_default_scene() {
    let v = json(&["info", "--json"]);
    assert_eq!(v["tets"], 32 * 32 * 32 * 5);
    assert_eq!(v["boundary_faces"], 6 * 32 * 32 * 2);
}

#[test]
fn quality_json_histogram_and_vtu_with_quality_fields() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("q.svg");
    let vtu = dir.path().join("q.vtu");
    let v = json(&[
        "quality",
        fixture("slivers.vtu").to_str().unwrap(),
        "--json",
        "--histogram",
        svg.to_str().unwrap(),
        "--write-vtu",
        vtu.to_str().unwrap(),
    ]);
    for key in ["radius_ratio", "min_dihedral_deg"] {
        for s in ["min", "median", "max"] {
            assert!(v[key][s].is_number(), "{key}.{s}");
        }
    }
    assert!(v["slivers"].as_u64().unwrap() > 0, "the lattice Delaunay fixture is sliver-rich");
    assert!(v["inverted"].is_number() && v["degenerate"].is_number());
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    let back = tetvr::load(&vtu, &tetvr::FieldSelection::All).unwrap();
    let min_dihedral = back.field("quality:min_dihedral").unwrap();
    let slivers = min_dihedral.values.iter().filter(|&&d| d < 5.0).count();
    assert_eq!(slivers as u64, v["slivers"].as_u64().unwrap());
    assert!(back.field("radius").is_ok(), "the input's own fields are kept");
}

#[test]
fn quality_of_post_vtk() {
    let Some(path) = shared_data("post.vtk") else { return };
    let v = json(&["quality", path.to_str().unwrap(), "--json"]);
    assert_eq!(v["tets"], 8750);
    assert!(v["radius_ratio"]["min"].as_f64().unwrap() < 0.02);
    assert!(v["slivers"].as_u64().unwrap() > 1000);
}

#[test]
fn help_explains_formats_and_examples() {
    let (code, out, _) = tetvr(&["--help"]);
    assert_eq!(code, 0);
    assert!(out.contains(".msh (Gmsh 4.1") && out.contains("tetvr quality"));
}

#[test]
fn generated_boundary_layer_is_a_valid_sliver_rich_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bl.vtu");
    let (code, _, err) = tetvr(&["generate", "boundary-layer", "--wall-points", "8", "--layers", "6", "-o", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let info = json(&["info", out.to_str().unwrap(), "--json"]);
    assert_eq!(info["inverted_fixed"], 0);
    assert_eq!(info["fields"][0]["name"], "u");
    let q = json(&["quality", out.to_str().unwrap(), "--json"]);
    // First layers 1e-4 thick on a wall spacing of about 0.3: needles and plates everywhere near the wall.
    assert!(q["edge_ratio"]["max"].as_f64().unwrap() > 100.0 && q["slivers"].as_u64().unwrap() > 0);
    let (code, _, err) = tetvr(&["generate", "grid", "--cells", "0"]);
    assert_eq!(code, 2);
    assert!(err.contains("--cells must be at least 1"), "{err}");
}

#[test]
fn render_writes_png_exr_and_stats_and_diff_measures_them() {
    let dir = tempfile::tempdir().unwrap();
    let path = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let mesh = fixture("torus.vtu");
    let m = mesh.to_str().unwrap();
    let (code, out, err) = tetvr(&["render", m, "--field", "wave", "--size", "48x32", "-o", &path("a.png"), "--stats", &path("a.json")]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("0 lost, 0 stuck"), "{out}");
    let stats: Value = serde_json::from_str(&std::fs::read_to_string(path("a.json")).unwrap()).unwrap();
    for key in ["ms", "rays", "tet_steps", "lost_rays", "stuck_rays", "bytes_per_tet"] {
        assert!(stats[key].is_number(), "stats lacks {key}");
    }
    assert_eq!(stats["rays"], 48 * 32);
    // The torus is not convex: its rays were searched for re-entries.
    assert_eq!(stats["convex"], false);
    let (code, _, err) = tetvr(&["render", m, "--field", "wave", "--size", "48x32", "--reference", "-o", &path("ref.exr")]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = tetvr(&["render", m, "--field", "wave", "--size", "48x32", "--samples", "2", "-o", &path("s2.exr")]);
    assert_eq!(code, 0, "{err}");
    let v = json(&["diff", &path("s2.exr"), &path("ref.exr"), "--json", "--heatmap", &path("heat.png")]);
    assert!(v["rmse"].as_f64().unwrap() > 0.0 && v["max_abs"].as_f64().unwrap() < 0.5 && v["psnr_db"].is_number());
    assert!(std::path::Path::new(&path("heat.png")).exists());
    let (code, _, err) = tetvr(&["render", m, "--field", "nope"]);
    assert_eq!(code, 2);
    assert!(err.contains("no field named 'nope'"), "{err}");
    let (code, _, err) = tetvr(&["render", m, "--field", "wave", "--size", "16x16", "-o", &path("small.exr")]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = tetvr(&["diff", &path("small.exr"), &path("ref.exr")]);
    assert_eq!(code, 2);
    assert!(err.contains("images differ in size: 16x16 and 48x32"), "{err}");
}

#[test]
fn render_by_projection_and_compare_the_methods() {
    let dir = tempfile::tempdir().unwrap();
    let path = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let mesh = fixture("torus.vtu");
    let m = mesh.to_str().unwrap();
    let (code, out, err) = tetvr(&["render", m, "--field", "wave", "--method", "project", "--size", "48x32", "-o", &path("p.exr"), "--stats", &path("p.json")]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("gap constraints (non-convex)"), "a torus needs gap constraints: {out}");
    let stats: Value = serde_json::from_str(&std::fs::read_to_string(path("p.json")).unwrap()).unwrap();
    for key in ["ms", "sort_ms", "fragments", "gap_constraints", "cycle_cells", "order_conflicts", "clipped_tets", "bytes_per_tet"] {
        assert!(stats[key].is_number(), "stats lacks {key}");
    }
    let (code, _, err) = tetvr(&["render", m, "--field", "wave", "--size", "48x32", "-o", &path("r.exr")]);
    assert_eq!(code, 0, "{err}");
    let d = json(&["diff", &path("p.exr"), &path("r.exr"), "--json"]);
    assert!(d["rmse"].as_f64().unwrap() < 1e-4, "projection and ray casting agree: {d}");

    let rows = json(&["compare", m, "--field", "wave", "--size", "40x40", "--methods", "raycast,project,project-centroid,reference", "-o", &path("sheet.png"), "--json"]);
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 4);
    let by = |name: &str| rows.iter().find(|r| r["method"] == name).unwrap().clone();
    assert_eq!(by("reference")["rmse"], 0.0);
    assert_eq!(by("raycast")["lost_rays"], 0);
    assert!(by("project")["rmse"].as_f64().unwrap() < 2e-3 && by("project")["order_conflicts"] == 0);
    assert!(by("project-centroid")["order_conflicts"].as_u64().unwrap() > 0);
    let sheet = image::open(path("sheet.png")).unwrap();
    assert_eq!((sheet.width(), sheet.height()), (4 * 40, 2 * 40));
    // Isosurfaces inside the volume: the same picture by both methods.
    for (method, out) in [("project", "pi.exr"), ("raycast", "ri.exr")] {
        let (code, _, err) = tetvr(&["render", m, "--field", "wave", "--method", method, "--iso", "0.3:orange", "--size", "48x32", "-o", &path(out)]);
        assert_eq!(code, 0, "{err}");
    }
    let d = json(&["diff", &path("pi.exr"), &path("ri.exr"), "--json"]);
    assert!(d["rmse"].as_f64().unwrap() < 1e-4, "{d}");
}

#[test]
fn bench_measures_every_configuration_against_the_reference_for_the_view_asked() {
    let dir = tempfile::tempdir().unwrap();
    let (svg, table) = (dir.path().join("chart.svg"), dir.path().join("table.json"));
    let torus = fixture("torus.vtu");
    let (code, out, err) = tetvr(&[
        "bench", torus.to_str().unwrap(), "--ortho", "--azimuth", "60", "--size", "24x20", "--runs", "1",
        "-o", svg.to_str().unwrap(), "--json", table.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("24x20"), "{out}");
    let rows: Vec<Value> = serde_json::from_str(&std::fs::read_to_string(&table).unwrap()).unwrap();
    let rmse = |method: &str| rows.iter().find(|r| r["method"] == method).unwrap_or_else(|| panic!("no row {method}"))["rmse"].as_f64().unwrap();
    // 5 sampling rates, 5 table sizes, the default table with early termination, 3 projection variants.
    assert_eq!(rows.len(), 14);
    assert!(rows.iter().all(|r| r["lost_rays"].as_u64().unwrap_or(0) == 0));
    assert!(rmse("pre-integrated 256x256x128") < rmse("sampling, 1 per segment"));
    assert!(rmse("projection, MPVO") < 1e-3);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
}

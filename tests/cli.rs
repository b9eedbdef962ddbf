//! The commands, end to end: info, quality, generate, render (both methods), compare, diff, bench.

mod common;
use common::{fixture, shared_data, tetvr};
use serde_json::Value;
use std::process::Command;

fn json(args: &[&str]) -> Value {
    let (code, out, err) = tetvr(args);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&out).unwrap()
}

#[test]
fn info_json_has_the_documented_keys() {
    let v = json(&["info", fixture("sphere.vtu").to_str().unwrap(), "--json"]);
    for key in ["points", "tets", "boundary_faces", "volume", "fields", "inverted_fixed", "degenerate", "bytes_per_tet"] {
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
    // 5 sampling rates, 5 table sizes, the default (the tolerance's table and early termination) and
    // the one before it, 3 projection variants.
    assert_eq!(rows.len(), 15);
    assert!(rows.iter().all(|r| r["lost_rays"].as_u64().unwrap_or(0) == 0));
    let default = rows.iter().find(|r| r["family"] == "default").expect("a default row");
    assert!(default["method"].as_str().unwrap().starts_with("default: tolerance 3.92e-3"), "{default}");
    assert!(default["max_abs"].as_f64().unwrap() <= 1.0 / 255.0, "{default}");
    assert!(rmse("pre-integrated 256x256x128") < rmse("sampling, 1 per segment"));
    assert!(rmse("projection, MPVO") < 1e-3);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
}

/// The environment of a machine without a GPU: no Vulkan driver, and wgpu asked for Vulkan only.
const NO_DRIVER: [(&str, &str); 2] = [("WGPU_BACKEND", "vulkan"), ("VK_DRIVER_FILES", "/nonexistent")];

fn tetvr_env(args: &[&str], env: &[(&str, &str)]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tetvr")).args(args).envs(env.iter().copied()).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

#[test]
fn backend_gpu_without_an_adapter_says_what_to_install_and_auto_falls_back_saying_so() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("x.png");
    let (code, _, err) = tetvr_env(&["render", "--size", "16x16", "--backend", "gpu", "-o", png.to_str().unwrap()], &NO_DRIVER);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no GPU adapter") && err.contains("mesa-vulkan-drivers") && err.contains("--backend cpu"), "{err}");
    assert!(!png.exists(), "nothing written on error");
    let stats = dir.path().join("s.json");
    let (code, _, err) = tetvr_env(&["render", "--size", "16x16", "--backend", "auto", "-o", png.to_str().unwrap(), "--stats", stats.to_str().unwrap()], &NO_DRIVER);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("backend cpu (GPU: no GPU adapter"), "{err}");
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(v["backend"], "cpu");
    // What the GPU cannot run is refused by name: the f64 reference.
    let (code, _, err) = tetvr_env(&["render", "--size", "16x16", "--backend", "gpu", "--reference", "-o", png.to_str().unwrap()], &[]);
    assert_eq!(code, 2);
    assert!(err.contains("the f64 reference (--reference)") && err.contains("runs on the CPU only"), "{err}");
}

/// Whether a GPU adapter opens (where none does, and CI did not ask for one, GPU tests skip).
fn gpu_opens() -> bool {
    if tetvr(&["devices"]).0 != 0 {
        assert!(std::env::var_os("TETVR_REQUIRE_GPU").is_none(), "TETVR_REQUIRE_GPU is set but no adapter opens");
        eprintln!("skipped: no GPU adapter");
        return false;
    }
    true
}

#[test]
fn render_on_the_gpu_reports_the_adapter_and_the_cpu_stats_keys() {
    if !gpu_opens() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (gpu_exr, cpu_exr, stats) = (dir.path().join("g.exr"), dir.path().join("c.exr"), dir.path().join("g.json"));
    // The default scene: 163,840 tets, where the boundary is a small part of the mesh.
    let common = ["render", "--size", "32x24"];
    let (code, _, err) = tetvr(&[&common[..], &["--backend", "gpu", "--frames", "2", "-o", gpu_exr.to_str().unwrap(), "--stats", stats.to_str().unwrap()]].concat());
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = tetvr(&[&common[..], &["-o", cpu_exr.to_str().unwrap()]].concat());
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(v["backend"], "gpu");
    for key in ["ms", "rays", "tet_steps", "lost_rays", "stuck_rays", "million_steps_per_s", "bytes_per_tet", "setup_ms", "convex", "adapter", "upload_ms", "device_bytes_per_tet", "median_ms"] {
        assert!(!v[key].is_null(), "missing {key}: {v}");
    }
    assert_eq!((v["rays"].as_u64(), v["lost_rays"].as_u64(), v["stuck_rays"].as_u64()), (Some(32 * 24), Some(0), Some(0)));
    // The mesh data the walk reads: 20 bytes per tet of cells, 16 per vertex (3.5 per tet here), the
    // boundary faces and their BVH (2.4 per tet here), and for the scene's smooth isosurfaces 12 per
    // vertex of gradients (2.6 per tet here).
    let device = v["device_bytes_per_tet"].as_f64().unwrap();
    assert!(device > 28.0 && device < 30.0, "{device}");
    let d: Value = serde_json::from_str(&tetvr(&["diff", gpu_exr.to_str().unwrap(), cpu_exr.to_str().unwrap(), "--json"]).1).unwrap();
    assert!(d["rmse"].as_f64().unwrap() < 1e-4 && d["max_abs"].as_f64().unwrap() < 2.0 / 255.0, "{d}");
}

#[test]
fn range_takes_values_or_percentiles_and_log_scale_refuses_a_field_with_values_at_or_below_zero() {
    let dir = tempfile::tempdir().unwrap();
    let (png, stats) = (dir.path().join("r.png"), dir.path().join("r.json"));
    let sphere = fixture("sphere.vtu");
    let info = json(&["info", sphere.to_str().unwrap(), "--json"]);
    let radius = info["fields"].as_array().unwrap().iter().find(|f| f["name"] == "radius").unwrap().clone();
    let render = |extra: &[&str]| tetvr(&[&["render", sphere.to_str().unwrap(), "--size", "16x16", "-o", png.to_str().unwrap(), "--stats", stats.to_str().unwrap()], extra].concat());
    // Ranges compare as f32, the precision of the field (and of info's percentiles).
    let range = || -> Vec<f32> {
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
        v["range"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap() as f32).collect()
    };
    assert_eq!(render(&["--field", "radius", "--range", "p2:p98"]).0, 0);
    let p = &radius["percentiles"];
    let at = |k: &str| p[k].as_f64().unwrap() as f32;
    assert_eq!(range(), [at("p2"), at("p98")]);
    assert_eq!(render(&["--field", "radius", "--range", "0.25:p50"]).0, 0);
    assert_eq!(range(), [0.25, at("p50")]);
    // Log scale: the range in the field's units, the transfer function over their log10 (the default
    // scene's wavelet field is positive).
    let (code, _, err) = tetvr(&["render", "--size", "16x16", "--scale", "log", "--range", "10:1000", "-o", png.to_str().unwrap(), "--stats", stats.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(range(), [1.0, 3.0]);
    let (code, _, err) = render(&["--field", "wave", "--scale", "log"]);
    assert_eq!(code, 2);
    let min = info["fields"].as_array().unwrap().iter().find(|f| f["name"] == "wave").unwrap()["min"].as_f64().unwrap() as f32;
    assert!(err.contains("values <= 0") && err.contains(&format!("minimum {min}")), "{err}");
    let (code, _, err) = render(&["--field", "radius", "--range", "0.9:0.1"]);
    assert_eq!(code, 2);
    assert!(err.contains("minimum (0.9) is above the maximum (0.1)"), "{err}");
}

#[test]
fn a_vtk_camera_from_the_command_line_is_the_one_rendered() {
    let dir = tempfile::tempdir().unwrap();
    let (exr, stats) = (dir.path().join("c.exr"), dir.path().join("c.json"));
    let sphere = fixture("sphere.vtu");
    let args = ["render", sphere.to_str().unwrap(), "--field", "radius", "--size", "33x33", "--position", "0,0,5", "--focal-point", "0,0,0", "--view-up", "0,1,0", "--view-angle", "20"];
    let (code, _, err) = tetvr(&[&args[..], &["-o", exr.to_str().unwrap(), "--stats", stats.to_str().unwrap()]].concat());
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    let c = &v["camera"];
    assert_eq!((c["position"].clone(), c["focal_point"].clone(), c["view_up"].clone()), (serde_json::json!([0.0, 0.0, 5.0]), serde_json::json!([0.0, 0.0, 0.0]), serde_json::json!([0.0, 1.0, 0.0])));
    assert_eq!(c["view_angle"], 20.0);
    // The centre ray goes through the unit ball; a corner ray passes 5 tan(10 deg) sqrt(2) = 1.25 from
    // the centre, outside it.
    let img = tetvr::image::Image::load(&exr).unwrap();
    assert!(img.pixels[16 * 33 + 16][3] > 0.0 && img.pixels[0][3] == 0.0);
    let (code, _, err) = tetvr(&["render", sphere.to_str().unwrap(), "--position", "0,0,1", "--view-up", "0,0,2", "--focal-point", "0,0,0", "-o", exr.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("parallel to the view direction"), "{err}");
}

#[test]
fn a_png_carries_a_legend_whose_labels_are_the_range_asked_for() {
    let dir = tempfile::tempdir().unwrap();
    let (png, stats) = (dir.path().join("l.png"), dir.path().join("l.json"));
    let sphere = fixture("sphere.vtu");
    let run = |extra: &[&str]| {
        let (code, _, err) = tetvr(&[&["render", sphere.to_str().unwrap(), "--field", "radius", "--size", "200x160", "-o", png.to_str().unwrap(), "--stats", stats.to_str().unwrap()], extra].concat());
        assert_eq!(code, 0, "{err}");
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
        v["legend"].clone()
    };
    let legend = run(&["--range", "0.25:0.75"]);
    assert_eq!(legend["title"], "radius");
    let labels: Vec<&str> = legend["ticks"].as_array().unwrap().iter().map(|t| t[1].as_str().unwrap()).collect();
    assert_eq!((labels[0], labels[labels.len() - 1]), ("0.25", "0.75"), "{labels:?}");
    // --no-legend draws none: the same render gives another picture.
    let with_legend = std::fs::read(&png).unwrap();
    assert!(run(&["--no-legend", "--range", "0.25:0.75"]).is_null());
    assert_ne!(with_legend, std::fs::read(&png).unwrap());
}

#[test]
fn quality_show_marks_exactly_the_cells_that_fail_the_test() {
    let dir = tempfile::tempdir().unwrap();
    let (exr, vtu) = (dir.path().join("bad.exr"), dir.path().join("q.vtu"));
    let slivers = fixture("slivers.vtu");
    let v = json(&["quality", slivers.to_str().unwrap(), "--show", "min_dihedral<5", "--json", "-o", exr.to_str().unwrap(), "--write-vtu", vtu.to_str().unwrap(), "--size", "48x48"]);
    let indices: Vec<u64> = v["show"]["indices"].as_array().unwrap().iter().map(|i| i.as_u64().unwrap()).collect();
    assert_eq!(indices.len() as u64, v["slivers"].as_u64().unwrap(), "the sliver count uses the same 5-degree test");
    assert!(!indices.is_empty());
    // Against the metric written beside the marks: marked exactly where min_dihedral < 5.
    let mesh = tetvr::load(&vtu, &tetvr::FieldSelection::All).unwrap();
    let (angle, shown) = (mesh.field("quality:min_dihedral").unwrap(), mesh.field("quality:shown").unwrap());
    for (i, (&a, &s)) in angle.values.iter().zip(&shown.values).enumerate() {
        let marked = indices.binary_search(&(i as u64)).is_ok();
        assert_eq!(s == 1.0, marked, "cell {i}");
        assert_eq!(marked, a < 5.0, "cell {i}: min dihedral {a}");
    }
    // The worst come first, each with its value and a centroid inside the bounds.
    let worst = v["show"]["worst"].as_array().unwrap();
    let values: Vec<f64> = worst.iter().map(|w| w["value"].as_f64().unwrap()).collect();
    assert!(values.windows(2).all(|p| p[0] <= p[1]) && values[0] == v["min_dihedral_deg"]["min"].as_f64().unwrap());
    // The marked cells show opaque in the picture.
    let img = tetvr::image::Image::load(&exr).unwrap();
    assert!(img.pixels.iter().any(|p| p[3] > 0.9), "marked cells are drawn opaque");
    // Any quality metric renders as a cell field, computed on demand.
    let stats = dir.path().join("s.json");
    let (code, _, err) = tetvr(&["render", slivers.to_str().unwrap(), "--field", "quality:min_dihedral", "--size", "16x16", "-o", exr.to_str().unwrap(), "--stats", stats.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let s: Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!((s["field"].as_str(), s["range"][0].as_f64().map(|x| x as f32)), (Some("quality:min_dihedral"), Some(v["min_dihedral_deg"]["min"].as_f64().unwrap() as f32)));
    let (code, _, err) = tetvr(&["quality", slivers.to_str().unwrap(), "--show", "min_angle<5"]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown metric 'min_angle'") && err.contains("min_dihedral"), "{err}");
}

#[test]
fn display_compositing_interpolates_the_colour_map_as_given_as_vtk_does() {
    // A thick slab at the middle of a black-to-white colour map, opaque: the picture is the map's mid
    // colour. Linear compositing decodes the map to linear light (mid grey 0.5 in light, written as
    // sRGB 188); display compositing keeps the values as given (0.5 written as 128, which reads back as
    // 0.214 in light).
    let dir = tempfile::tempdir().unwrap();
    let slab = dir.path().join("slab.vtu");
    let mesh = tetvr::mesh::generate::structured_grid([4, 4, 4], tetvr::mesh::generate::GridSplit::Five, |p| (0.5 + 0.25 * p.x) as f32);
    tetvr::write_vtu(&slab, &mesh, &[], Default::default()).unwrap();
    let map = dir.path().join("bw.json");
    std::fs::write(&map, r#"{"RGBPoints":[0.25,0,0,0, 0.75,1,1,1],"Points":[0.25,1,0.5,0, 0.75,1,0.5,0]}"#).unwrap();
    let centre = |compositing: &str| {
        let png = dir.path().join(format!("{compositing}.png"));
        let args = ["render", slab.to_str().unwrap(), "--tf", map.to_str().unwrap(), "--opacity-unit", "1", "--size", "33x33", "--position", "0,0,6", "--focal-point", "0,0,0", "--view-up", "0,1,0", "--no-legend"];
        let (code, _, err) = tetvr(&[&args[..], &["--compositing", compositing, "-o", png.to_str().unwrap()]].concat());
        assert_eq!(code, 0, "{err}");
        tetvr::image::Image::load(&png).unwrap().pixels[16 * 33 + 16][0]
    };
    let (linear, display) = (centre("linear"), centre("display"));
    assert!((linear - 0.5).abs() < 0.01, "{linear}");
    assert!((display - tetvr::optics::transfer_function::srgb_to_linear(0.5) as f32).abs() < 0.01, "{display}");
}

#[test]
fn both_methods_draw_the_outline_context_and_a_bad_kind_names_the_choices() {
    let dir = tempfile::tempdir().unwrap();
    let block = fixture("holed_block.vtu");
    let mut images = Vec::new();
    for method in ["raycast", "project"] {
        let (exr, stats) = (dir.path().join(format!("{method}.exr")), dir.path().join(format!("{method}.json")));
        let mut args = vec!["render", block.to_str().unwrap(), "--method", method, "--context", "outline", "--size", "48x48", "-o", exr.to_str().unwrap(), "--stats", stats.to_str().unwrap()];
        if method == "raycast" {
            args.push("--reference");
        }
        let (code, _, err) = tetvr(&args);
        assert_eq!(code, 0, "{method}: {err}");
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
        assert_eq!(v["context"], "outline", "{method}");
        images.push(exr);
    }
    let d = json(&["diff", images[0].to_str().unwrap(), images[1].to_str().unwrap(), "--json"]);
    assert!(d["rmse"].as_f64().unwrap() < 2e-3, "projection (table) against the ray-cast reference, both outlined: {d}");
    let (code, _, err) = tetvr(&["render", block.to_str().unwrap(), "--context", "edges"]);
    assert_ne!(code, 0);
    assert!(err.contains("none, surface or outline"), "{err}");
}

#[test]
fn the_vtk_opacity_model_takes_extinction_as_opacity_per_unit() {
    // A constant opacity 0.5 per unit 4 through a chord of 2 (orthographic, along z through [-1, 1]^3):
    // slab: 1 - 0.5^(2/4) = 0.293; VTK's extinction 0.5 / 4: 1 - exp(-0.25) = 0.221.
    let dir = tempfile::tempdir().unwrap();
    let cube = dir.path().join("cube.vtu");
    let mesh = tetvr::mesh::generate::structured_grid([4, 4, 4], tetvr::mesh::generate::GridSplit::Five, |p| p.x as f32);
    tetvr::write_vtu(&cube, &mesh, &[], Default::default()).unwrap();
    let map = dir.path().join("white.json");
    std::fs::write(&map, r#"{"RGBPoints":[-1,1,1,1, 1,1,1,1],"Points":[-1,0.5,0.5,0, 1,0.5,0.5,0]}"#).unwrap();
    let centre = |model: &str| {
        let (exr, stats) = (dir.path().join(format!("{model}.exr")), dir.path().join(format!("{model}.json")));
        let args = ["render", cube.to_str().unwrap(), "--tf", map.to_str().unwrap(), "--opacity-unit", "4", "--size", "33x33", "--ortho", "--position", "0,0,6", "--focal-point", "0,0,0", "--view-up", "0,1,0", "--reference"];
        let (code, _, err) = tetvr(&[&args[..], &["--opacity-model", model, "-o", exr.to_str().unwrap(), "--stats", stats.to_str().unwrap()]].concat());
        assert_eq!(code, 0, "{err}");
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
        assert_eq!(v["opacity_model"], model);
        tetvr::image::Image::load(&exr).unwrap().pixels[16 * 33 + 16][3] as f64
    };
    let (slab, vtk) = (centre("slab"), centre("vtk"));
    assert!((slab - (1.0 - 0.5f64.powf(0.5))).abs() < 1e-5, "{slab}");
    assert!((vtk - (1.0 - (-0.25f64).exp())).abs() < 1e-5, "{vtk}");
}

#[test]
fn bench_all_scenes_writes_a_row_per_scene_and_configuration_with_provenance_and_a_size_chart() {
    let dir = tempfile::tempdir().unwrap();
    let (svg, csv) = (dir.path().join("b.svg"), dir.path().join("b.csv"));
    let (code, out, err) = tetvr(&["bench", "--scenes", "all", "--sizes", "3,5", "--size", "20x16", "--runs", "1", "-o", svg.to_str().unwrap(), "--csv", csv.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("opacity spikes") && out.contains("time against mesh size"), "{out}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    for column in ["scene", "tets", "method", "ms", "rmse", "date", "machine", "commit", "adapter"] {
        assert!(header.contains(&column), "no column {column} in {header:?}");
    }
    let scene_column = header.iter().position(|c| *c == "scene").unwrap();
    let scenes: std::collections::BTreeSet<&str> = text.lines().skip(1).map(|l| l.split(',').nth(scene_column).unwrap()).collect();
    // The default scene, its spiked transfer function and the size sweep at least (the real meshes
    // join where ../shared/data is present).
    assert!(scenes.len() >= 3, "{scenes:?}");
    for path in [svg.clone(), dir.path().join("b-sizes.svg")] {
        assert!(std::fs::read_to_string(&path).unwrap().contains("<svg"), "{}", path.display());
    }
}

#[test]
fn projection_on_the_gpu_reports_the_adapter_and_the_cpu_projectors_stats_keys() {
    if !gpu_opens() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (gpu_exr, cpu_exr, stats) = (dir.path().join("g.exr"), dir.path().join("c.exr"), dir.path().join("g.json"));
    let torus = fixture("torus.vtu");
    let common = ["render", torus.to_str().unwrap(), "--method", "project", "--size", "32x24"];
    let (code, out, err) = tetvr(&[&common[..], &["--backend", "gpu", "--frames", "2", "-o", gpu_exr.to_str().unwrap(), "--stats", stats.to_str().unwrap()]].concat());
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("on the GPU"), "{out}");
    let (code, _, err) = tetvr(&[&common[..], &["-o", cpu_exr.to_str().unwrap()]].concat());
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(v["backend"], "gpu");
    for key in ["ms", "sort_ms", "gap_constraints", "order_conflicts", "three_triangle_tets", "four_triangle_tets", "fragments", "bytes_per_tet", "adapter", "prepare_ms", "device_bytes_per_tet", "median_ms"] {
        assert!(!v[key].is_null(), "missing {key}: {v}");
    }
    let d: Value = serde_json::from_str(&tetvr(&["diff", gpu_exr.to_str().unwrap(), cpu_exr.to_str().unwrap(), "--json"]).1).unwrap();
    assert!(d["rmse"].as_f64().unwrap() < 1e-4 && d["max_abs"].as_f64().unwrap() < 2.0 / 255.0, "{d}");
}

#[test]
fn the_native_formats_take_the_commands_and_their_options() {
    // info: the steps of an Exodus file and an OpenFOAM case, the volume of the polyhedral split.
    let exo = fixture("exodus/blocks.classic.exo");
    let info = json(&["info", exo.to_str().unwrap(), "--json", "--step", "2", "--no-displacements"]);
    assert_eq!(info["time_steps"].as_array().unwrap().len(), 3);
    assert_eq!(info["bounds_min"][0].as_f64().unwrap(), 0.0, "--no-displacements leaves x at 0");
    let foam = fixture("openfoam/poly/poly.foam");
    let info = json(&["info", foam.to_str().unwrap(), "--json", "--cell-data"]);
    assert!((info["volume"].as_f64().unwrap() - 16.0).abs() < 1e-12);
    assert_eq!(info["fields"][0]["association"], "cell");
    // iso and quality on an EnSight case and a CGNS file.
    let out = std::env::temp_dir().join(format!("tetvr-native-{}.stl", std::process::id()));
    let case = fixture("ensight/ascii/fixture.case");
    let (code, _, err) = tetvr(&["iso", case.to_str().unwrap(), "--field", "temperature", "--value", "6", "-o", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::metadata(&out).unwrap().len() > 84);
    std::fs::remove_file(&out).unwrap();
    let cgns = fixture("cgns/zones.hdf5.cgns");
    let (code, text, err) = tetvr(&["quality", cgns.to_str().unwrap(), "--solution", "Nodes"]);
    assert_eq!(code, if cfg!(cgns_linked) { 0 } else { 2 }, "{err}");
    assert!(!cfg!(cgns_linked) || text.contains("tets"), "{text}");
}

#[test]
fn a_picture_carries_the_command_that_remakes_it_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.png"), dir.path().join("b.png"));
    let torus = fixture("torus.vtu");
    let given = ["render", torus.to_str().unwrap(), "--field", "wave", "--size", "64x48", "--iso", "0.2:orange", "--tf", "cool-warm", "--azimuth", "40", "--frames", "2", "-o", a.to_str().unwrap()];
    let (code, _, err) = tetvr(&given);
    assert_eq!(code, 0, "{err}");
    let (code, command, err) = tetvr(&["info", a.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let command = command.trim();
    assert!(err.contains(&format!("tetvr {}", env!("CARGO_PKG_VERSION"))), "{err}");
    assert_eq!(command, format!("tetvr render {} --field=wave --tf=cool-warm --iso=0.2:orange:1 --size=64x48 --azimuth=40", torus.display()));
    // The command, run, writes the same bytes (timing repeats and the output path are not in it).
    let words: Vec<&str> = command.split(' ').skip(1).chain(["-o", b.to_str().unwrap()]).collect();
    let (code, _, err) = tetvr(&words);
    assert_eq!(code, 0, "{err}");
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let v: Value = serde_json::from_str(&tetvr(&["info", a.to_str().unwrap(), "--json"]).1).unwrap();
    assert_eq!(v["command"], command);
    // A PNG tetvr did not write says so.
    let other = dir.path().join("other.png");
    image::RgbImage::new(4, 4).save(&other).unwrap();
    let (code, _, err) = tetvr(&["info", other.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("did not write"), "{err}");
}

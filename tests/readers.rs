//! Every reader on the committed fixtures: all encodings of the same sphere give the same mesh.

mod common;
use common::fixture;
use tetvr::io::{write_vtu, VtuOptions};
use tetvr::{FaceAdjacency, FieldSelection, TetMesh};

fn load(name: &str) -> TetMesh {
    tetvr::load(&fixture(name), &FieldSelection::All).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn assert_same_mesh(a: &TetMesh, b: &TetMesh, fields: &[&str], what: &str) {
    assert_eq!(a.point_count(), b.point_count(), "{what}: points");
    assert_eq!(a.tets(), b.tets(), "{what}: tets");
    assert!((a.origin() - b.origin()).length() < 1e-12, "{what}: origin");
    for (p, q) in a.positions().iter().zip(b.positions()) {
        for k in 0..3 {
            assert!((p[k] - q[k]).abs() <= 1e-6, "{what}: position {p:?} vs {q:?}");
        }
    }
    for name in fields {
        let (fa, fb) = (a.field(name).unwrap(), b.field(name).unwrap());
        assert_eq!(fa.association, fb.association, "{what}: {name}");
        for (x, y) in fa.values.iter().zip(&fb.values) {
            assert!((x - y).abs() <= 1e-6, "{what}: field {name}: {x} vs {y}");
        }
    }
}

#[test]
fn every_format_and_encoding_reads_the_same_sphere() {
    let reference = load("sphere.vtu");
    assert!(reference.tet_count() > 1000);
    let all = ["radius", "wave", "centroid_x"];
    for name in [
        "formats/sphere_ascii.vtu",
        "formats/sphere_base64.vtu",
        "formats/sphere_zlib_u32.vtu",
        "formats/sphere_zlib_u64.vtu",
        "formats/sphere_ascii_42.vtk",
        "formats/sphere_binary_42.vtk",
        "formats/sphere_ascii_51.vtk",
        "formats/sphere_binary_51.vtk",
        "formats/sphere_ascii.msh",
        "formats/sphere_binary.msh",
    ] {
        assert_same_mesh(&reference, &load(name), &all, name);
    }
    for name in ["formats/sphere.node", "formats/sphere.ele"] {
        assert_same_mesh(&reference, &load(name), &[], name);
    }
}

#[test]
fn analytic_fields_match_their_formula_at_the_points() {
    let mesh = load("sphere.vtu");
    let radius = &mesh.field("radius").unwrap().values;
    let wave = &mesh.field("wave").unwrap().values;
    for (i, p) in mesh.positions().iter().enumerate() {
        let w = glam::Vec3::from_array(*p).as_dvec3() + mesh.origin();
        assert!((w.length() - radius[i] as f64).abs() < 1e-5);
        assert!(((3.0 * w.x).sin() * (2.0 * w.y).cos() + w.z - wave[i] as f64).abs() < 1e-5);
    }
}

#[test]
fn only_requested_fields_are_decoded_and_a_missing_one_lists_the_choices() {
    let one = tetvr::load(&fixture("sphere.vtu"), &FieldSelection::Names(vec!["wave".into()])).unwrap();
    assert_eq!(one.fields().len(), 1);
    let none = tetvr::load(&fixture("formats/sphere_binary_42.vtk"), &FieldSelection::None).unwrap();
    assert!(none.fields().is_empty());
    let e = tetvr::load(&fixture("sphere.vtu"), &FieldSelection::Names(vec!["pressure".into()])).unwrap_err().to_string();
    assert!(e.contains("no field named 'pressure'") && e.contains("'radius' (point)") && e.contains("'centroid_x' (cell)"), "{e}");
}

#[test]
fn fixtures_have_symmetric_adjacency_consistent_with_their_boundary() {
    for name in ["sphere.vtu", "torus.vtu", "holed_block.vtu", "nested_shells.vtu", "slivers.vtu"] {
        let mesh = load(name);
        let adj = FaceAdjacency::build(&mesh).unwrap();
        adj.verify(&mesh).unwrap_or_else(|e| panic!("{name}: {e}"));
        let boundary = adj.boundary_faces().len();
        // A closed surface of triangles has 3F/2 edges: F must be even.
        assert_eq!(boundary % 2, 0, "{name}");
    }
}

#[test]
fn vtu_writer_round_trips_in_every_encoding() {
    let mesh = load("torus.vtu");
    let dir = tempfile::tempdir().unwrap();
    for compress in [false, true] {
        for base64 in [false, true] {
            for header_u64 in [false, true] {
                for int64 in [false, true] {
                    let opts = VtuOptions { compress, base64, header_u64, int64 };
                    let path = dir.path().join("out.vtu");
                    write_vtu(&path, &mesh, &[], opts).unwrap();
                    let back = tetvr::load(&path, &FieldSelection::All).unwrap();
                    assert_same_mesh(&mesh, &back, &["radius", "wave", "centroid_x"], &format!("{opts:?}"));
                }
            }
        }
    }
}

#[test]
fn a_translated_mesh_keeps_its_f32_positions() {
    let mesh = load("torus.vtu");
    let dir = tempfile::tempdir().unwrap();
    let world: Vec<[f64; 3]> = mesh
        .positions()
        .iter()
        .map(|p| (glam::Vec3::from_array(*p).as_dvec3() + mesh.origin() + glam::DVec3::splat(1e6)).to_array())
        .collect();
    let far = TetMesh::from_tets(&world, mesh.tets().to_vec(), vec![]).unwrap();
    let path = dir.path().join("far.vtu");
    write_vtu(&path, &far, &[], VtuOptions::default()).unwrap();
    let back = tetvr::load(&path, &FieldSelection::None).unwrap();
    assert!((back.origin() - mesh.origin() - glam::DVec3::splat(1e6)).length() < 1e-6);
    for (p, q) in mesh.positions().iter().zip(back.positions()) {
        for k in 0..3 {
            assert!((p[k] - q[k]).abs() < 1e-9, "{p:?} vs {q:?}");
        }
    }
}

#[test]
fn grid_level_field_data_is_metadata_not_an_error() {
    let mesh = tetvr::load(&fixture("real_world/field_data.vtu"), &FieldSelection::All).unwrap();
    assert_eq!(mesh.tet_count(), 5);
    let values = &mesh.field("Nodal Stress").unwrap().values;
    assert_eq!(values[7], 6.0, "x + 2y + 3z at (1, 1, 1)");
    let metadata: Vec<(&str, &[f64])> = mesh.report().metadata.iter().map(|m| (m.name.as_str(), m.values.as_slice())).collect();
    // The String array is skipped; the numeric ones are kept by name.
    assert_eq!(metadata, [("TimeValue", &[0.25][..]), ("Step", &[7.0][..])]);
}

#[test]
fn legacy_array_names_decode_vtk_escapes_and_dataset_field_data_is_kept() {
    let mesh = tetvr::load(&fixture("real_world/escaped_names.vtk"), &FieldSelection::Names(vec!["Nodal Stress".into()])).unwrap();
    assert_eq!(mesh.field("Nodal Stress").unwrap().values[7], 6.0);
    let time = &mesh.report().metadata[0];
    assert_eq!((time.name.as_str(), time.values.as_slice()), ("TIME", &[1.5][..]));
}

#[test]
fn a_partitioned_pvtu_merges_into_the_mesh_in_one_piece() {
    use tetvr::camera::{Camera, Projection};
    use tetvr::raycast::{Integrator, RaycastSettings, Raycaster};
    let merged = load("real_world/partitioned.pvtu");
    let whole = load("real_world/whole.vtu");
    assert_eq!((merged.tet_count(), merged.point_count()), (whole.tet_count(), whole.point_count()));
    assert_eq!(merged.report().points_welded, 12, "the 4 x 3 interface points, once each");
    // No internal boundary: the adjacency sees the box's faces only.
    let boundary = |m: &TetMesh| FaceAdjacency::build(m).unwrap().boundary_faces().len();
    assert_eq!(boundary(&merged), boundary(&whole));
    assert_eq!(merged.field("cell").unwrap().values, whole.field("cell").unwrap().values);
    // The legacy pieces of a .pvtk merge the same way.
    let legacy = load("real_world/partitioned.pvtk");
    assert_eq!((legacy.tet_count(), legacy.report().points_welded, boundary(&legacy)), (whole.tet_count(), 12, boundary(&whole)));
    assert_eq!(legacy.field("cell").unwrap().values, whole.field("cell").unwrap().values);
    // Ghost cells dropped and points welded by their global ids (piece 1's copies are moved by 1e-9,
    // so coordinates alone would leave a crack), the merge helpers not shown as fields.
    let ghosted = load("real_world/ghost.pvtu");
    assert_eq!((ghosted.tet_count(), boundary(&ghosted)), (whole.tet_count(), boundary(&whole)));
    assert_eq!(ghosted.field("cell").unwrap().values, whole.field("cell").unwrap().values);
    assert!(ghosted.field("vtkGhostType").is_err() && ghosted.field("GlobalPointIds").is_err());
    // The same picture.
    for field in ["p", "cell"] {
        let render = |m: &TetMesh| {
            let tf = common::field_tf(m, field);
            let camera = Camera::framing(m.bounds(), 30.0, 25.0, Projection::Perspective { fov_y_deg: 30.0 }, 48, 48);
            Raycaster::new(m, field).unwrap().render(&camera, Integrator::Exact(&tf), RaycastSettings::default(), &|_| {}).0
        };
        let d = render(&merged).diff(&render(&whole)).unwrap();
        assert!(d.max_abs < 1e-6, "{field}: {d:?}");
    }
}

#[test]
fn a_pvd_series_reads_the_step_asked_for() {
    use tetvr::io::{load_step, TimeStep};
    let path = fixture("real_world/series.pvd");
    let at = |step: TimeStep| {
        let m = load_step(&path, &FieldSelection::All, step).unwrap();
        let time = m.report().metadata.iter().find(|d| d.name == "TimeValue").unwrap().values[0];
        (time, m.field("p").unwrap().range().1)
    };
    // Steps in time order whatever the file's order; p = (1 + t)(x + 2y + 3z), 16 at the far corner.
    assert_eq!(at(TimeStep::First), (0.0, 16.0));
    assert_eq!(at(TimeStep::Index(2)), (1.0, 32.0));
    assert_eq!(at(TimeStep::Time(0.7)), (0.5, 16.0), "the nearest step: the two-piece .pvtu");
    let steps = tetvr::io::partitioned::collection_steps(&path).unwrap();
    assert_eq!(steps.iter().map(|s| s.time).collect::<Vec<_>>(), [0.0, 0.5, 1.0]);
    let e = load_step(&path, &FieldSelection::All, TimeStep::Index(3)).unwrap_err().to_string();
    assert!(e.contains("--step 3") && e.contains("3 steps"), "{e}");
}

#[test]
fn pentagonal_and_hexagonal_prisms_load_split_around_their_centroids() {
    let mesh = load("real_world/prisms.vtk");
    assert_eq!((mesh.tet_count(), mesh.report().cells_split, mesh.report().prism_centroids_added), (136, 8, 8));
    // The centroids take the mean of their corners' values: z = 0.5 or 1.5, between the layers.
    let z = &mesh.field("z").unwrap().values;
    assert_eq!(z.iter().filter(|&&v| v == 0.5 || v == 1.5).count(), 8);
    assert_eq!(FaceAdjacency::build(&mesh).unwrap().boundary_faces().len(), 86);
}

/// `real_world/ghost.pvtu` with every global point id passed through `f`, in a temporary folder.
fn ghost_pvtu_with_ids(f: impl Fn(u64) -> String) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let source = fixture("real_world");
    std::fs::copy(source.join("ghost.pvtu"), dir.path().join("ghost.pvtu")).unwrap();
    for name in ["ghost_0.vtu", "ghost_1.vtu"] {
        let piece = std::fs::read_to_string(source.join(name)).unwrap();
        let key = r#"Name="GlobalPointIds" format="ascii">"#;
        let start = piece.find(key).expect("the fixture's ids are where the test expects them") + key.len();
        let end = start + piece[start..].find('<').unwrap();
        let ids: Vec<String> = piece[start..end].split_whitespace().map(|v| f(v.parse().unwrap())).collect();
        std::fs::write(dir.path().join(name), format!("{}{}{}", &piece[..start], ids.join(" "), &piece[end..])).unwrap();
    }
    dir
}

#[test]
fn global_point_ids_past_f32s_exact_integers_weld_exactly() {
    // From 2^24 on, f32 holds only every other integer: ids read as f32 would weld neighbours.
    let whole = load("real_world/whole.vtu");
    let boundary = |m: &TetMesh| FaceAdjacency::build(m).unwrap().boundary_faces().len();
    for shift in [1u64 << 24, 1 << 40] {
        let dir = ghost_pvtu_with_ids(|id| (id + shift).to_string());
        let merged = tetvr::load(&dir.path().join("ghost.pvtu"), &FieldSelection::All).unwrap();
        assert_eq!((merged.tet_count(), merged.point_count(), boundary(&merged)), (whole.tet_count(), whole.point_count(), boundary(&whole)), "ids from {shift}");
    }
    let dir = ghost_pvtu_with_ids(|id| if id == 3 { "3.5".into() } else { id.to_string() });
    let e = tetvr::load(&dir.path().join("ghost.pvtu"), &FieldSelection::All).unwrap_err().to_string();
    assert!(e.contains("global point id 3.5 is not a whole number"), "{e}");
}

//! The OpenFOAM reader on the cases `fixtures/openfoam.py` writes (one polyhedral mesh of volume 16 as
//! an ASCII case, a binary one with 64-bit labels and 32-bit scalars, and a decomposed one) and on the
//! public binary case in `../shared/data`, against ParaView 5.11's OpenFOAM reader on the same
//! (`fixtures/paraview_counts.py`: 39 points with the polyhedra decomposed, point `p` [2.5, 11.5] at
//! t = 0 and [3, 12] at t = 0.5, point |U| [0.4714045, 4.7140451] and [0.6871843, 4.7404874]).

mod common;
use common::{fixture, shared_data};
use tetvr::io::{ReadOptions, TimeStep};
use tetvr::mesh::Association;
use tetvr::{FieldSelection, TetMesh};

fn load(name: &str, options: ReadOptions) -> TetMesh {
    tetvr::io::load_step(&fixture(name), &FieldSelection::All, options).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn range(mesh: &TetMesh, name: &str) -> (f32, f32) {
    mesh.field(name).unwrap_or_else(|e| panic!("{e}")).range()
}

const CASES: [&str; 3] = ["openfoam/poly", "openfoam/poly-binary/poly-binary.foam", "openfoam/decomposed/system/controlDict"];

#[test]
fn the_polyhedral_split_conserves_volume_and_is_watertight() {
    for case in CASES {
        let m = load(case, ReadOptions::default());
        let r = m.report();
        assert!((r.volume - 16.0).abs() <= 16.0 * 1e-12, "{case}: volume {}", r.volume);
        assert_eq!(r.cells_in_file, 9, "{case}");
        // The pentagonal cells and the L-shaped one are polyhedra, each split around an added point.
        assert_eq!((r.polyhedra_split, r.polyhedra_overlapping, r.prism_centroids_added), (3, 0, 3), "{case}");
        assert_eq!(m.point_count(), 39, "{case}: ParaView's decomposed mesh has 39 points too");
        assert_eq!(r.inverted_fixed, 0, "{case}");
        // Only the box's outside is boundary: 12 wall quads (24 triangles) and the two caps' fans.
        let adjacency = tetvr::FaceAdjacency::build(&m).unwrap();
        assert_eq!(adjacency.boundary_faces().len(), 68, "{case}");
    }
}

#[test]
fn point_values_match_paraviews_interpolation_at_every_step() {
    for case in CASES {
        for (step, p, u) in [(0, (2.5, 11.5), (0.471_404_5, 4.714_045)), (1, (3.0, 12.0), (0.687_184_3, 4.740_487_4))] {
            let m = load(case, TimeStep::Index(step).into());
            let (lo, hi) = range(&m, "p");
            assert!((lo - p.0).abs() < 1e-5 && (hi - p.1).abs() < 1e-5, "{case} step {step}: p [{lo}, {hi}]");
            let (lo, hi) = range(&m, "U");
            assert!((lo - u.0).abs() < 1e-5 && (hi - u.1).abs() < 1e-5, "{case} step {step}: |U| [{lo}, {hi}]");
            assert_eq!(m.field("U").unwrap().components, 3);
        }
    }
}

#[test]
fn cell_data_is_kept_when_asked_and_the_steps_are_the_time_directories() {
    let options = ReadOptions { foam_cell_data: true, ..TimeStep::Index(1).into() };
    let m = load("openfoam/poly", options);
    let p = m.field("p").unwrap();
    // ParaView's cell p at t = 0.5: [3.5, 11] (each cell's centroid value).
    assert_eq!((p.association, p.range()), (Association::Cell, (3.5, 11.0)));
    let steps = tetvr::io::time_steps(&fixture("openfoam/poly/poly.foam")).unwrap();
    assert_eq!(steps.iter().map(|s| s.time).collect::<Vec<_>>(), vec![0.0, 0.5]);
    let e = tetvr::io::load_step(&fixture("openfoam/poly"), &FieldSelection::All, TimeStep::Index(2)).unwrap_err().to_string();
    assert!(e.contains("--step 2"), "{e}");
}

#[test]
fn the_decomposed_case_welds_into_the_same_mesh() {
    let whole = load("openfoam/poly", ReadOptions::default());
    let pieces = load("openfoam/decomposed", ReadOptions::default());
    assert_eq!(pieces.report().points_welded, 10);
    let sorted = |m: &TetMesh| {
        let mut v: Vec<f32> = m.field("p").unwrap().values.clone();
        v.sort_by(f32::total_cmp);
        v
    };
    // The same point values, interfaces included (an added point's mean may differ in its last bit).
    for (a, b) in sorted(&whole).iter().zip(sorted(&pieces)) {
        assert!((a - b).abs() <= 1e-5, "{a} vs {b}");
    }
}

#[test]
fn a_broken_case_is_one_error_naming_the_file() {
    let dir = std::env::temp_dir().join(format!("tetvr-foam-broken-{}", std::process::id()));
    let mesh = dir.join("constant/polyMesh");
    std::fs::create_dir_all(&mesh).unwrap();
    for f in ["points", "faces", "neighbour", "boundary"] {
        std::fs::copy(fixture(&format!("openfoam/poly/constant/polyMesh/{f}")), mesh.join(f)).unwrap();
    }
    std::fs::write(mesh.join("owner"), "FoamFile { format ascii; class labelList; }\n\n3 (0 1)\n").unwrap();
    let e = tetvr::load(&dir, &FieldSelection::All).unwrap_err().to_string();
    assert!(e.contains("polyMesh/owner:line 3"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_public_binary_case_agrees_with_paraview() {
    let Some(case) = shared_data("openfoam/64BitFloats") else { return };
    // ParaView (with SkipZeroTime off): 12 points, 2 hexahedra, point p and |U| both [1, 2].
    let m = tetvr::load(&case, &FieldSelection::All).unwrap();
    assert_eq!((m.point_count(), m.report().cells_in_file, m.tet_count()), (12, 2, 12));
    assert_eq!(range(&m, "p"), (1.0, 2.0));
    assert_eq!(range(&m, "U"), (1.0, 2.0));
    assert_eq!(m.report().volume, 8.0);
}

#[test]
fn a_polyhedral_mesh_openfoam_made_is_split_watertight_with_its_volume() {
    // fixtures/openfoam_dual.sh: blockMesh's 6^3 unit cube made polyhedral by polyDualMesh.
    let m = load("openfoam/dual", ReadOptions::default());
    let r = m.report();
    assert_eq!((r.cells_in_file, r.polyhedra_overlapping), (343, 0));
    assert!((r.volume - 1.0).abs() <= 1e-12, "volume {}", r.volume);
    assert_eq!(r.inverted_fixed, 0);
    // Faces with hanging points (240 corners in a line) are ear-clipped: no flat tet.
    assert!(m.degenerate_tets().is_empty(), "{} flat tets", m.degenerate_tets().len());
    // No crack: every boundary face of the tets lies on the cube's surface.
    let adjacency = tetvr::FaceAdjacency::build(&m).unwrap();
    let origin = m.origin();
    for &bf in adjacency.boundary_faces() {
        let (t, f) = (bf as usize / 4, bf as usize % 4);
        let tet = m.tets()[t];
        let face = tetvr::mesh::split::TET_FACES[f].map(|k| m.positions()[tet[k] as usize]);
        let on_surface = (0..3).any(|axis| face.iter().all(|p| (p[axis] as f64 + origin[axis]).abs() < 1e-6) || face.iter().all(|p| (p[axis] as f64 + origin[axis] - 1.0).abs() < 1e-6));
        assert!(on_surface, "tet {t} face {f} is a boundary face inside the cube: {face:?}");
    }
}

#[test]
fn gzipped_case_files_read_like_plain_ones() {
    // writeCompression on: every mesh and field file as NAME.gz.
    let dir = std::env::temp_dir().join(format!("tetvr-foam-gz-{}", std::process::id()));
    let source = fixture("openfoam/poly");
    for sub in ["constant/polyMesh", "0", "0.5", "system"] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
        for f in std::fs::read_dir(source.join(sub)).unwrap() {
            let f = f.unwrap().path();
            let data = std::fs::read(&f).unwrap();
            let name = f.file_name().unwrap().to_str().unwrap().to_string();
            if sub == "system" {
                std::fs::write(dir.join(sub).join(name), data).unwrap();
                continue;
            }
            let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
            std::io::Write::write_all(&mut gz, &data).unwrap();
            std::fs::write(dir.join(sub).join(format!("{name}.gz")), gz.finish().unwrap()).unwrap();
        }
    }
    let plain = load("openfoam/poly", TimeStep::Index(1).into());
    let zipped = tetvr::io::load_step(&dir, &FieldSelection::All, ReadOptions::from(TimeStep::Index(1))).unwrap();
    assert_eq!((zipped.tets(), zipped.positions()), (plain.tets(), plain.positions()));
    assert_eq!(zipped.field("p").unwrap().values, plain.field("p").unwrap().values);
    std::fs::remove_dir_all(&dir).unwrap();
}

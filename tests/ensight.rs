//! The EnSight Gold reader on the case `fixtures/ensight.py` writes in ASCII and C binary (two parts,
//! hexa8, penta6, pyramid5, nfaced hexahedron and L-shaped prism, a tria3 skin, two steps), against
//! ParaView 5.11's EnSight reader on the same files (`fixtures/paraview_counts.py`): 33 points after
//! merging the parts, 13 cells, at t = 0.5 temperature [0.5, 12.5], |velocity| 1.8708287, pressure
//! [10.5, 20.5].

mod common;
use common::fixture;
use tetvr::io::{ReadOptions, TimeStep};
use tetvr::mesh::Association;
use tetvr::{FieldSelection, TetMesh};

fn load(form: &str, step: usize) -> TetMesh {
    let path = fixture(&format!("ensight/{form}/fixture.case"));
    tetvr::io::load_step(&path, &FieldSelection::All, ReadOptions::from(TimeStep::Index(step))).unwrap_or_else(|e| panic!("{form}: {e}"))
}

#[test]
fn ascii_and_binary_cases_read_the_same_parts_merged_and_welded() {
    let (ascii, binary) = (load("ascii", 1), load("binary", 1));
    assert_eq!(ascii.tets(), binary.tets());
    for m in [&ascii, &binary] {
        let r = m.report();
        assert_eq!((r.cells_in_file, r.lower_dimensional_skipped, r.points_welded), (13, 2, 4));
        // ParaView's 33 merged points, and one added inside the L-shaped polyhedron.
        assert_eq!((m.point_count(), r.polyhedra_split, r.prism_centroids_added), (34, 1, 1));
        assert!((r.volume - 7.0).abs() < 7e-12, "volume {}", r.volume);
        assert_eq!(r.inverted_fixed, 0);
        assert_eq!(tetvr::FaceAdjacency::build(m).unwrap().boundary_faces().len(), 60, "the parts conform across x = 2");
    }
}

#[test]
fn node_and_element_variables_follow_the_time_steps() {
    for form in ["ascii", "binary"] {
        for (step, t) in [(0, 0.0f32), (1, 0.5)] {
            let m = load(form, step);
            assert_eq!(m.field("temperature").unwrap().range(), (t, 12.0 + t), "{form} {step}");
            let v = m.field("velocity").unwrap();
            assert_eq!((v.association, v.components), (Association::Point, 3));
            assert!((v.range().1 - 14f32.sqrt() * t).abs() < 1e-6);
            let p = m.field("pressure").unwrap();
            assert_eq!((p.association, p.range()), (Association::Cell, (10.0 + t, 20.0 + t)), "{form} {step}");
        }
    }
    let steps = tetvr::io::time_steps(&fixture("ensight/ascii/fixture.case")).unwrap();
    assert_eq!(steps.iter().map(|s| s.time).collect::<Vec<_>>(), vec![0.0, 0.5]);
}

#[test]
fn a_variable_file_past_the_geometry_is_one_error_naming_it() {
    let dir = std::env::temp_dir().join(format!("tetvr-ensight-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for f in std::fs::read_dir(fixture("ensight/ascii")).unwrap() {
        let f = f.unwrap().path();
        std::fs::copy(&f, dir.join(f.file_name().unwrap())).unwrap();
    }
    let text = std::fs::read_to_string(dir.join("temperature.0000")).unwrap();
    std::fs::write(dir.join("temperature.0000"), text.replace("part\n         2", "part\n         7")).unwrap();
    let e = tetvr::load(&dir.join("fixture.case"), &FieldSelection::All).unwrap_err().to_string();
    assert!(e.contains("temperature.0000") && e.contains("part 7 is not in the geometry"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn transient_geometry_follows_the_step() {
    // moving/: the geometry file of each step (model: 1 fixture.geo****), lifted by t in z.
    for (step, lift) in [(0, 0.0), (1, 0.5)] {
        let m = tetvr::io::load_step(&fixture("ensight/moving/fixture.case"), &FieldSelection::All, ReadOptions::from(TimeStep::Index(step))).unwrap();
        let (lo, hi) = m.bounds();
        assert!((lo.z - lift).abs() < 1e-6 && (hi.z - 1.0 - lift).abs() < 1e-6, "step {step}: z [{}, {}]", lo.z, hi.z);
    }
}

//! The CGNS reader on the files `fixtures/cgns/write_fixtures.c` writes with the CGNS library (the same
//! data as ADF and as HDF5), against ParaView 5.11's CGNS reader on them (`fixtures/paraview_counts.py`):
//! base "Unstructured" merges to 23 points and 10 cells (HEXA_8, two PENTA_6 in a MIXED section, six
//! PYRA_5, one NGON_n/NFACE_n polyhedron), Pressure [0, 9], |Velocity| 3.7416574, Density [11, 31].

#![cfg(cgns_linked)]

mod common;
use common::fixture;
use tetvr::io::ReadOptions;
use tetvr::mesh::Association;
use tetvr::{FieldSelection, TetMesh};

fn load(name: &str, options: ReadOptions) -> TetMesh {
    tetvr::io::load_step(&fixture(name), &FieldSelection::All, options).unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn adf_and_hdf5_files_read_the_same_merged_zones() {
    let (adf, hdf5) = (load("cgns/zones.adf.cgns", ReadOptions::default()), load("cgns/zones.hdf5.cgns", ReadOptions::default()));
    assert_eq!(adf.tets(), hdf5.tets());
    for m in [&adf, &hdf5] {
        let r = m.report();
        // 23 points after welding the zones (ParaView's count), one added inside the polyhedron.
        assert_eq!((m.point_count(), r.points_welded, r.polyhedra_split), (24, 8, 1));
        assert_eq!(r.cells_in_file, 10, "the QUAD_4 boundary section is skipped");
        assert!((r.volume - 4.0).abs() < 4e-12, "volume {}", r.volume);
        assert_eq!(r.inverted_fixed, 0);
        assert_eq!(tetvr::FaceAdjacency::build(m).unwrap().boundary_faces().len(), 40, "the zones conform");
        assert_eq!(m.field("Pressure").unwrap().range(), (0.0, 9.0));
        let v = m.field("Velocity").unwrap();
        assert_eq!((v.association, v.components), (Association::Point, 3));
        assert!((v.range().1 - 14f32.sqrt()).abs() < 1e-6);
        assert_eq!(m.field("Density").unwrap().range(), (11.0, 31.0));
    }
}

#[test]
fn solutions_and_bases_are_chosen_by_name() {
    let later = ReadOptions { solution: Some("Later".into()), ..Default::default() };
    let m = load("cgns/zones.hdf5.cgns", later);
    assert_eq!(m.field("Pressure").unwrap().range(), (1.0, 10.0), "solution Later holds Pressure + 1");
    assert!(m.field("Density").is_err(), "only the solution asked for is read");
    let structured = ReadOptions { base: Some("Structured".into()), ..Default::default() };
    let m = load("cgns/zones.adf.cgns", structured);
    // 2 x 2 x 1 cells; the CellCenter solution's rind layers (-999) are stripped: core i + 10 j.
    assert_eq!((m.report().cells_in_file, m.point_count()), (4, 18));
    assert_eq!(m.field("Density").unwrap().range(), (11.0, 22.0));
    for (listed, options) in [("Unstructured, Structured", ReadOptions { base: Some("Nope".into()), ..Default::default() }), ("Nodes, Later, Cells", ReadOptions { solution: Some("Nope".into()), ..Default::default() })] {
        let e = tetvr::io::load_step(&fixture("cgns/zones.hdf5.cgns"), &FieldSelection::All, options).unwrap_err().to_string();
        assert!(e.contains("named 'Nope'") && e.contains(listed), "{e}");
    }
}

#[test]
fn a_file_that_is_not_cgns_is_one_error() {
    let dir = std::env::temp_dir().join(format!("tetvr-cgns-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.cgns");
    std::fs::write(&bad, b"not a CGNS file at all").unwrap();
    let e = tetvr::load(&bad, &FieldSelection::All).unwrap_err().to_string();
    assert!(e.contains("bad.cgns") && e.contains("CGNS"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

//! The Exodus II reader on the fixtures `fixtures/exodus.py` writes with netCDF's own `ncgen` (each
//! netCDF variant of one file) and on the public files in `../shared/data`, against the counts and
//! ranges ParaView 5.11's Exodus reader (IOSS) gives on them (`fixtures/paraview_counts.py`).

mod common;
use common::{fixture, shared_data};
use tetvr::io::{ReadOptions, TimeStep};
use tetvr::mesh::Association;
use tetvr::{FieldSelection, TetMesh};

fn load(name: &str, options: ReadOptions) -> TetMesh {
    tetvr::io::load_step(&fixture(name), &FieldSelection::All, options).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn at_step(n: usize) -> ReadOptions {
    TimeStep::Index(n).into()
}

fn range(mesh: &TetMesh, name: &str) -> (f32, f32) {
    mesh.field(name).unwrap_or_else(|e| panic!("{e}")).range()
}

/// The x extent, to f32 precision (positions are stored in f32 from the origin).
fn bounds_x(mesh: &TetMesh) -> (f64, f64) {
    let (lo, hi) = mesh.bounds();
    let round = |v: f64| (v * 1e6).round() / 1e6;
    (round(lo.x), round(hi.x))
}

#[test]
fn classic_64_bit_offset_cdf5_and_netcdf4_variants_read_the_same_mesh() {
    let variants = ["exodus/blocks.classic.exo", "exodus/blocks.64bit.exo", "exodus/blocks.cdf5.exo"];
    #[cfg(netcdf_linked)]
    let variants = [variants[0], variants[1], variants[2], "exodus/blocks.nc4.exo"];
    let reference = load(variants[0], at_step(1));
    for v in &variants[1..] {
        let m = load(v, at_step(1));
        assert_eq!(m.tets(), reference.tets(), "{v}");
        assert_eq!(m.positions(), reference.positions(), "{v}");
        for f in reference.fields() {
            assert_eq!(m.field(&f.name).unwrap().values, f.values, "{v}: {}", f.name);
        }
    }
}

#[test]
fn blocks_of_every_volume_type_are_read_and_the_shell_block_is_skipped() {
    let m = load("exodus/blocks.classic.exo", ReadOptions::default());
    let r = m.report();
    // ParaView: 22 points, 22 cells (1 hex, 2 wedges, 6 pyramids, 12 tets, 1 quad).
    assert_eq!((r.points_in_file, r.cells_in_file), (22, 22));
    assert_eq!(r.lower_dimensional_skipped, 1);
    assert_eq!(r.inverted_fixed, 0, "the fixture's cells are positively oriented");
    assert!((r.volume - 4.0).abs() < 1e-12, "four unit cubes: volume {}", r.volume);
    let adjacency = tetvr::FaceAdjacency::build(&m).unwrap();
    assert_eq!(adjacency.boundary_faces().len(), 36, "the blocks conform: only the box's 18 quads are boundary");
    assert!(r.warnings.iter().any(|w| w.contains("skin") && w.contains("SHELL4") && w.contains("skipped")), "{:?}", r.warnings);
}

#[test]
fn variables_follow_the_step_and_xyz_components_combine_into_vectors() {
    for (step, t) in [(0, 0.0f32), (1, 0.5), (2, 1.0)] {
        let m = load("exodus/blocks.classic.exo", at_step(step));
        // ParaView at each step: T [t, 9 + t], |V| = |(1, 2, 3)| t, |damage| = t.
        assert_eq!(range(&m, "T"), (t, 9.0 + t), "step {step}");
        let v = m.field("V").unwrap();
        assert_eq!((v.association, v.components), (Association::Point, 3));
        assert!((v.range().1 - 14f32.sqrt() * t).abs() < 1e-6);
        let damage = m.field("damage").unwrap();
        assert_eq!((damage.association, damage.components, damage.range()), (Association::Cell, 3, (t, t)));
        // The stress of each volume block is 10 x its id (10, 20, 30, 40) + t.
        assert_eq!(range(&m, "stress"), (100.0 + t, 400.0 + t));
        let meta = |name: &str| m.report().metadata.iter().find(|d| d.name == name).map(|d| d.values.clone());
        assert_eq!(meta("energy"), Some(vec![100.0 * t as f64]));
        assert_eq!(meta("TimeValue"), Some(vec![t as f64]));
    }
    let m = load("exodus/blocks.classic.exo", ReadOptions::default());
    assert!(m.field("VX").is_err() && m.field("damage_x").is_err(), "components are combined, not also kept");
    assert!(m.field("skin").is_err(), "defined on the shell block only");
    assert!(m.report().warnings.iter().any(|w| w.contains("'skin'") && w.contains("truth table")));
}

#[test]
fn displacements_move_the_coordinates_unless_turned_off_and_scale() {
    // DISPL = (0.1 t, 0, 0): at t = 1 ParaView's bounds are x [0.1, 4.1].
    let last = at_step(2);
    assert_eq!(bounds_x(&load("exodus/blocks.classic.exo", last.clone())), (0.1, 4.1));
    let off = ReadOptions { displacement_scale: 0.0, ..last.clone() };
    assert_eq!(bounds_x(&load("exodus/blocks.classic.exo", off)), (0.0, 4.0));
    let scaled = ReadOptions { displacement_scale: 10.0, ..last };
    assert_eq!(bounds_x(&load("exodus/blocks.classic.exo", scaled)), (1.0, 5.0));
}

#[test]
fn time_steps_are_listed_and_picked_by_time_or_index() {
    let path = fixture("exodus/blocks.classic.exo");
    let times: Vec<f64> = tetvr::io::time_steps(&path).unwrap().iter().map(|s| s.time).collect();
    assert_eq!(times, vec![0.0, 0.5, 1.0]);
    let near = load("exodus/blocks.classic.exo", TimeStep::Time(0.6).into());
    assert_eq!(range(&near, "T"), (0.5, 9.5));
    let e = tetvr::io::load_step(&path, &FieldSelection::All, at_step(3)).unwrap_err().to_string();
    assert!(e.contains("--step 3") && e.contains("3 steps"), "{e}");
}

#[test]
fn the_old_layout_coord_and_vals_nod_var_reads_like_the_new() {
    // ParaView (both readers) at t = 1: 8 points, 5 tets, u in [0, 2].
    let m = load("exodus/old_layout.exo", at_step(1));
    assert_eq!((m.point_count(), m.tet_count()), (8, 5));
    assert_eq!(range(&m, "u"), (0.0, 2.0));
    assert!((m.report().volume - 1.0).abs() < 1e-12);
}

#[test]
fn only_the_fields_asked_for_are_decoded() {
    let raw = tetvr::io::read_step(&fixture("exodus/blocks.classic.exo"), &FieldSelection::Names(vec!["stress".into()]), ReadOptions::default()).unwrap();
    assert_eq!(raw.fields.iter().map(|f| f.name.as_str()).collect::<Vec<_>>(), vec!["stress"]);
    let offered: Vec<&str> = raw.available_fields.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(offered, vec!["T", "V", "DISPL", "stress", "damage"]);
}

#[test]
fn public_files_agree_with_paraview() {
    if let Some(path) = shared_data("box-noglom.ex2") {
        let m = tetvr::load(&path, &FieldSelection::All).unwrap();
        assert_eq!((m.point_count(), m.tet_count()), (27, 40));
        assert_eq!(tetvr::io::time_steps(&path).unwrap().len(), 1);
        // ParaView: First Cell Array [0, 0.08076924085617065], Second [0, 0.03461539000272751].
        assert_eq!(range(&m, "First Cell Array"), (0.0, 0.080_769_24));
        assert_eq!(range(&m, "Second Cell Array"), (0.0, 0.034_615_39));
        assert_eq!(range(&m, "First Point Array").1, 1e-15);
        assert_eq!(m.fields().len(), 9, "3 nodal and 6 element variables, none combined");
    }
    if let Some(path) = shared_data("mesh_fs8.exo") {
        let m = tetvr::load(&path, &FieldSelection::All).unwrap();
        let r = m.report();
        // ParaView: 1,000 points, 1,344 wedges in 3 blocks, no time steps, bounds z up to 7.399.
        assert_eq!((r.points_in_file, r.cells_in_file, r.cells_split), (1000, 1344, 1344));
        assert_eq!(m.tet_count(), 3 * 1344);
        assert!(tetvr::io::time_steps(&path).unwrap().is_empty());
        let (lo, hi) = m.bounds();
        assert_eq!((lo.x, hi.x, hi.y), (0.0, 12.0, 3.5));
        assert!((hi.z - 7.399).abs() < 1e-3);
        let e = tetvr::io::load_step(&path, &FieldSelection::All, at_step(1)).unwrap_err().to_string();
        assert!(e.contains("no time steps"), "{e}");
    }
}

#[cfg(not(netcdf_linked))]
#[test]
fn a_netcdf4_file_without_libnetcdf_is_one_clear_error() {
    let e = tetvr::load(&fixture("exodus/blocks.nc4.exo"), &FieldSelection::All).unwrap_err().to_string();
    assert!(e.contains("netCDF-4") && e.contains("libnetcdf-dev"), "{e}");
}

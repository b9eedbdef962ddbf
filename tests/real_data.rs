//! The real meshes in ../shared/data (VTK example data). Skipped, with a message, where absent.

mod common;
use common::shared_data;
use tetvr::mesh::quality::MeshQuality;
use tetvr::{Association, FaceAdjacency, FieldSelection};

#[test]
fn post_vtk_binary_with_field_blocks() {
    let Some(path) = shared_data("post.vtk") else { return };
    let mesh = tetvr::load(&path, &FieldSelection::All).unwrap();
    assert_eq!(mesh.tet_count(), 8750);
    assert_eq!(mesh.point_count(), 2288);
    let p = mesh.field("Pressure").unwrap();
    assert_eq!(p.association, Association::Point);
    let adj = FaceAdjacency::build(&mesh).unwrap();
    assert!(!adj.boundary_faces().is_empty());
    let q = MeshQuality::compute(&mesh).report(&mesh);
    // The liquid-oxygen post is sliver-rich: radius ratio down to about 0.016, dihedrals below 1 degree,
    // and over a thousand tets with a dihedral under 5 degrees.
    assert!(q.radius_ratio.min < 0.02 && q.min_dihedral_deg.min < 1.0 && q.slivers > 1000, "{q:?}");
}

#[test]
fn tetra_mesh_has_80_of_160_tets_reoriented() {
    let Some(path) = shared_data("tetraMesh.vtk") else { return };
    let mesh = tetvr::load(&path, &FieldSelection::All).unwrap();
    assert_eq!(mesh.tet_count(), 160);
    assert_eq!(mesh.report().inverted_fixed, 80);
    FaceAdjacency::build(&mesh).unwrap();
}

#[test]
fn kiefer_quadratic_tets_with_a_compressed_cell_field() {
    let Some(path) = shared_data("kiefer/dataset.vtu") else { return };
    let name = "Equivalent (von-Mises) Stress (psi)";
    let mesh = tetvr::load(&path, &FieldSelection::Names(vec![name.into()])).unwrap();
    assert_eq!(mesh.tet_count(), 56_786);
    assert_eq!(mesh.report().points_in_file, 102_578);
    assert_eq!(mesh.report().higher_order_cells, 56_786);
    let f = mesh.field(name).unwrap();
    assert_eq!(f.association, Association::Cell);
    let (lo, hi) = f.range();
    assert!((lo - 0.014035).abs() < 1e-5 && (hi - 23.269).abs() < 1e-3, "{lo} {hi}");
    let adj = FaceAdjacency::build(&mesh).unwrap();
    assert_eq!((4 * mesh.tet_count() - adj.boundary_faces().len()) % 2, 0);
}

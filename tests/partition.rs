//! Partitioned meshes as a distributed run reads them: `tetvr partition` and `generate grid --parts`
//! write `.pvtu` pieces that merge back into the same mesh, with no internal boundary and the same
//! picture.

mod common;

use common::{shared_data, tetvr};
use std::path::Path;
use tetvr::mesh::generate::{structured, structured_grid, GridSplit};
use tetvr::mesh::partition::{partition, PartitionMethod};
use tetvr::progress::Quiet;
use tetvr::render::{Backend, CameraSpec, Input, Integration, RenderOptions, Renderer, Scene, SceneOptions};
use tetvr::{FaceAdjacency, FieldSelection, TetMesh};

fn boundary_faces(mesh: &TetMesh) -> usize {
    FaceAdjacency::build(mesh).unwrap().boundary_faces().len()
}

/// The f64 reference of `mesh`'s first field (no early termination: every tet counts) and the
/// lost rays, through the library's pipeline.
fn reference(mesh: TetMesh) -> (tetvr::image::Image, u64) {
    let scene = Scene::new(Input::from_mesh(mesh, "mesh"), &SceneOptions { opacity_unit: Some(0.2), ..Default::default() }).unwrap();
    let options = RenderOptions { integration: Integration::Reference, camera: CameraSpec { size: (64, 56), azimuth: 35.0, elevation: 25.0, ..Default::default() }, ..Default::default() };
    let renderer = Renderer::new(&scene, &options, &Backend::Cpu).unwrap();
    let frame = renderer.render(&renderer.camera().unwrap(), &Quiet).unwrap();
    (frame.image, frame.lost_rays.unwrap())
}

/// `pieces` merged is `whole`: the same tets, no internal boundary, the same picture.
fn assert_same_mesh(whole: &TetMesh, pieces: &Path, what: &str) {
    let merged = tetvr::load(pieces, &FieldSelection::All).unwrap();
    assert_eq!(merged.tet_count(), whole.tet_count(), "{what}");
    assert_eq!(boundary_faces(&merged), boundary_faces(whole), "{what}: an interface left as boundary");
    assert!(merged.field("GlobalPointIds").is_err(), "{what}: the ids are the merge's, not a field");
    let (a, lost_a) = reference(merged);
    let (b, lost_b) = reference(whole.clone());
    let d = a.diff(&b).unwrap();
    assert!(d.rmse <= 1e-6 && lost_a == 0 && lost_b == 0, "{what}: {d:?}, lost {lost_a} / {lost_b}");
}

#[test]
fn a_partitioned_mesh_merges_back_into_itself_by_any_partition() {
    let whole = structured_grid([6, 5, 4], GridSplit::Five, structured::wavelet);
    let dir = tempfile::tempdir().unwrap();
    for (method, parts) in [(PartitionMethod::Rcb, 3), (PartitionMethod::Rcb, 8), (PartitionMethod::Random { seed: 5 }, 4)] {
        let part = partition(&whole, parts, method).unwrap();
        let path = dir.path().join(format!("grid{parts}.pvtu"));
        let pieces = tetvr::io::write_pvtu(&path, &whole, &part, parts, Default::default()).unwrap();
        assert_eq!(pieces.len(), parts as usize);
        assert!(pieces.iter().all(|p| p.starts_with(dir.path().join(format!("grid{parts}")))), "{pieces:?}");
        assert_same_mesh(&whole, &path, &format!("{method:?} into {parts}"));
    }
}

#[test]
fn post_vtk_partitioned_by_the_cli_is_post_vtk() {
    let Some(post) = shared_data("post.vtk") else { return };
    let whole = tetvr::load(&post, &FieldSelection::All).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for flags in [["--method", "rcb", "--seed", "1"], ["--method", "random", "--seed", "9"]] {
        let out = dir.path().join(format!("post-{}.pvtu", flags[1]));
        let (code, stdout, stderr) = tetvr(&[&["partition", post.to_str().unwrap(), "--parts", "3", "-o", out.to_str().unwrap()][..], &flags[..]].concat());
        assert_eq!(code, 0, "{stderr}");
        assert!(stdout.contains("3 pieces") && stdout.contains("8750 tets"), "{stdout}");
        assert_same_mesh(&whole, &out, &format!("post.vtk, {}", flags[1]));
    }
}

#[test]
fn a_grid_generated_piece_by_piece_is_the_whole_grid() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("slabs.pvtu");
    let (code, stdout, stderr) = tetvr(&["generate", "grid", "--cells", "6,5,7", "--parts", "3", "-o", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("3 pieces, 1050 tets"), "{stdout}");
    assert_same_mesh(&structured_grid([6, 5, 7], GridSplit::Five, structured::wavelet), &out, "slabs");
}

#[test]
fn bad_partition_requests_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let out = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    for (args, message) in [
        (vec!["partition", "--parts", "2", "-o", &out("x.vtu")], "name the output OUT.pvtu"),
        (vec!["partition", "--parts", "200000", "-o", &out("x.pvtu")], "give 1 to 163840 parts"),
        (vec!["generate", "grid", "--cells", "4", "--parts", "5", "-o", &out("g.pvtu")], "4 cube layers"),
        (vec!["generate", "grid", "--cells", "4", "--parts", "2", "-o", &out("g.vtu")], "OUT.pvtu"),
    ] {
        let (code, _, stderr) = tetvr(&args);
        assert_eq!(code, 2, "{args:?}");
        assert!(stderr.contains(message) && stderr.lines().count() == 1, "{args:?}: {stderr}");
    }
}

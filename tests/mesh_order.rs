//! Meshes renumbered along a Morton curve (`mesh::order`, `SceneOptions::mesh_order`): a scene in
//! Morton order renders the picture of the same scene in the file's order, by every method and
//! backend, walking the same number of tet steps; its order takes every tet and point back to the
//! file's, and the CLI says which order it rendered in.

mod common;

use common::{fixture, render_scene, tetvr};
use tetvr::mesh::order::Ordering;
use tetvr::optics::context::ContextKind;
use tetvr::optics::IsoLayer;
use tetvr::render::{Backend, CameraSpec, Input, Method, RenderOptions, Renderer, Scene, SceneOptions};
use tetvr::TetMesh;

fn scene(mesh: &TetMesh, field: &str, order: Ordering, isosurfaces: bool) -> Scene {
    let (lo, hi) = mesh.field(field).unwrap().range();
    let iso = IsoLayer { value: (0.4 * lo + 0.6 * hi) as f64, color: [0.9, 0.8, 0.7], opacity: 0.7 };
    let options = SceneOptions { field: Some(field.into()), isosurfaces: Some(if isosurfaces { vec![iso] } else { vec![] }), context: Some(ContextKind::Outline), mesh_order: order, ..Default::default() };
    Scene::new(Input::from_mesh(mesh.clone(), "mesh"), &options).unwrap()
}

fn options(method: Method) -> RenderOptions {
    RenderOptions { method, camera: CameraSpec { size: (48, 40), azimuth: 35.0, elevation: 25.0, ..Default::default() }, ..Default::default() }
}

fn tet_steps(scene: &Scene, options: &RenderOptions) -> u64 {
    let renderer = Renderer::new(scene, options, &Backend::Cpu).unwrap();
    let frame = renderer.render(&renderer.camera().unwrap(), &tetvr::progress::Quiet).unwrap();
    serde_json::to_value(&frame.stats).unwrap()["tet_steps"].as_u64().unwrap()
}

/// The meshes the order is checked on: a convex grid, a non-convex block with holes (re-entries), a
/// mesh of slivers.
fn meshes() -> Vec<(TetMesh, &'static str, &'static str)> {
    let grid = tetvr::mesh::generate::default_scene();
    let load = |name: &str| tetvr::load(&fixture(name), &tetvr::FieldSelection::All).unwrap();
    vec![(grid, "f", "default scene"), (load("holed_block.vtu"), "wave", "holed block"), (load("slivers.vtu"), "wave", "slivers")]
}

#[test]
fn morton_order_renders_the_files_picture_on_the_cpu() {
    for (mesh, field, name) in meshes() {
        let (file, morton) = (scene(&mesh, field, Ordering::File, true), scene(&mesh, field, Ordering::Morton, true));
        assert!(file.order.is_none() && morton.order.is_some(), "{name}");
        for method in [Method::Raycast, Method::Project] {
            let o = options(method);
            let diff = render_scene(&morton, &o, &Backend::Cpu).diff(&render_scene(&file, &o, &Backend::Cpu)).unwrap();
            assert!(diff.rmse <= 1e-7 && diff.max_abs <= 2e-6, "{name}, {method:?}: Morton against file order RMSE {:.1e}, max {:.1e}", diff.rmse, diff.max_abs);
        }
        let o = options(Method::Raycast);
        assert_eq!(tet_steps(&morton, &o), tet_steps(&file, &o), "{name}: the same tet steps in either order");
    }
}

#[cfg(feature = "gpu")]
#[test]
fn morton_order_renders_the_files_picture_on_the_gpu() {
    let Some(gpu) = common::gpu_backend() else { return };
    let (mesh, field, name) = meshes().swap_remove(1);
    let (file, morton) = (scene(&mesh, field, Ordering::File, true), scene(&mesh, field, Ordering::Morton, true));
    for method in [Method::Raycast, Method::Project] {
        let o = options(method);
        let diff = render_scene(&morton, &o, &gpu).diff(&render_scene(&file, &o, &Backend::Cpu)).unwrap();
        assert!(diff.rmse <= 2e-6, "{name}, {method:?}: the GPU in Morton order against the CPU in file order RMSE {:.1e}", diff.rmse);
    }
}

#[test]
fn the_order_takes_every_tet_and_point_back_to_the_files() {
    let (mesh, field, _) = meshes().swap_remove(1);
    let morton = scene(&mesh, field, Ordering::Morton, false);
    let order = morton.order.as_ref().unwrap();
    let renumbered = morton.mesh();
    for (t, tet) in renumbered.tets().iter().enumerate() {
        let file = mesh.tets()[order.file_tet(t) as usize];
        assert_eq!(tet.map(|v| order.file_point(v as usize)), file, "tet {t} is the file's tet {}", order.file_tet(t));
    }
    let values = order.field_in_file_order(renumbered.field(field).unwrap()).values;
    assert_eq!(values, mesh.field(field).unwrap().values);
    assert_eq!(renumbered.degenerate_tets().iter().map(|&t| order.file_tet(t as usize)).collect::<std::collections::BTreeSet<_>>(), mesh.degenerate_tets().iter().copied().collect());
}

#[test]
fn the_cli_says_the_order_it_rendered_in() {
    let dir = tempfile::tempdir().unwrap();
    let (png, json) = (dir.path().join("r.png"), dir.path().join("s.json"));
    let holed = fixture("holed_block.vtu");
    let args = ["render", holed.to_str().unwrap(), "--size", "24x24", "--mesh-order", "file", "-o", png.to_str().unwrap(), "--stats", json.to_str().unwrap()];
    let (code, _, err) = tetvr(&args);
    assert_eq!(code, 0, "{err}");
    let stats: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(stats["mesh_order"]["order"], "file");
    let (_, info, _) = tetvr(&["info", png.to_str().unwrap()]);
    assert!(info.contains("--mesh-order=file"), "the PNG's command keeps the order: {info}");
    let (code, _, err) = tetvr(&["render", holed.to_str().unwrap(), "--size", "24x24", "--mesh-order", "morton", "-o", png.to_str().unwrap(), "--stats", json.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let stats: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(stats["mesh_order"]["order"], "morton");
    assert_eq!(stats["mesh_order"]["bytes"].as_u64().unwrap(), 4 * (stats["tets"].as_u64().unwrap() + tetvr::load(&holed, &tetvr::FieldSelection::None).unwrap().point_count() as u64));
}

#[test]
fn a_scene_given_the_files_adjacency_renders_as_one_that_builds_its_own() {
    // The window and Python build the adjacency once, on the file's mesh, and hand it to each scene.
    for (mesh, field, name) in meshes() {
        let scene_options = SceneOptions { field: Some(field.into()), context: Some(ContextKind::Outline), mesh_order: Ordering::Morton, ..Default::default() };
        let adjacency = std::sync::Arc::new(tetvr::FaceAdjacency::build(&mesh).unwrap());
        let given = Scene::with_adjacency(Input::from_mesh(mesh.clone(), "mesh"), &scene_options, Some(adjacency)).unwrap();
        let built = Scene::new(Input::from_mesh(mesh.clone(), "mesh"), &scene_options).unwrap();
        assert_eq!(given.adjacency.as_ref().unwrap().neighbors(), built.adjacency.as_ref().unwrap().neighbors(), "{name}");
        let o = options(Method::Raycast);
        let diff = render_scene(&given, &o, &Backend::Cpu).diff(&render_scene(&built, &o, &Backend::Cpu)).unwrap();
        assert_eq!(diff.max_abs, 0.0, "{name}");
        // The renumbered scene's adjacency with the file's mesh would send rays astray: refused.
        let wrong = Scene::with_adjacency(Input::from_mesh(mesh.clone(), "mesh"), &scene_options, built.adjacency.clone()).expect_err("refused");
        assert!(wrong.to_string().contains("not this mesh's"), "{name}: {wrong}");
    }
}

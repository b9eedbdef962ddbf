//! Empty-space skipping (`raycast::empty_space`, `--empty-space`): where the transfer function hides
//! tets, rays jump over them and render the picture of the walk through every tet, with fewer tet
//! steps, no lost and no stuck rays, on convex and non-convex meshes, with isosurfaces, shading and
//! cell fields, from outside the mesh and from inside it, on both backends; projection leaves the
//! hidden tets out and draws the same picture with fewer fragments.

mod common;

use common::fixture;
use tetvr::optics::context::ContextKind;
use tetvr::optics::IsoLayer;
use tetvr::raycast::EmptySpaceMode;
use tetvr::render::scene::RangeEnd;
use tetvr::render::{Backend, CameraSpec, Frame, Input, Method, RenderOptions, Renderer, Scene, SceneOptions};
use tetvr::TetMesh;

/// `mesh`'s `field` with a transfer function that is transparent below `hidden` of its range (a
/// narrower `--range`: the values below it take the range's first, transparent, colour).
fn scene(mesh: &TetMesh, field: &str, hidden: f64, iso: Option<f64>, context: ContextKind) -> Scene {
    let (lo, hi) = mesh.field(field).unwrap().range();
    let (lo, hi) = (lo as f64, hi as f64);
    let isosurfaces = iso.map(|u| vec![IsoLayer { value: lo + u * (hi - lo), color: [0.9, 0.8, 0.7], opacity: 0.6 }]).unwrap_or_default();
    let options = SceneOptions { field: Some(field.into()), range: Some((RangeEnd::Value(lo + hidden * (hi - lo)), RangeEnd::Value(hi))), isosurfaces: Some(isosurfaces), context: Some(context), ..Default::default() };
    Scene::new(Input::from_mesh(mesh.clone(), "mesh"), &options).unwrap()
}

fn options(mode: EmptySpaceMode) -> RenderOptions {
    RenderOptions { empty_space: mode, camera: CameraSpec { size: (48, 40), azimuth: 35.0, elevation: 25.0, ..Default::default() }, ..Default::default() }
}

fn frame(scene: &Scene, options: &RenderOptions, backend: &Backend) -> (Frame, serde_json::Value) {
    let renderer = Renderer::new(scene, options, backend).unwrap();
    let frame = renderer.render(&renderer.camera().unwrap(), &tetvr::progress::Quiet).unwrap();
    let stats = serde_json::to_value(&frame.stats).unwrap();
    (frame, stats)
}

/// The meshes skipping is checked on: a convex grid, a non-convex block with holes (re-entries), a
/// mesh of slivers.
fn meshes() -> Vec<(TetMesh, &'static str, &'static str)> {
    let grid = tetvr::mesh::generate::default_scene();
    let load = |name: &str| tetvr::load(&fixture(name), &tetvr::FieldSelection::All).unwrap();
    vec![(grid, "f", "default scene"), (load("holed_block.vtu"), "wave", "holed block"), (load("slivers.vtu"), "wave", "slivers")]
}

/// Skipping against walking (or drawing) every tet on `backend`: the same picture (within `bound`
/// RMSE), fewer steps (or fragments), nothing lost or stuck, and the stats saying what was hidden.
fn check(scene: &Scene, options: &RenderOptions, backend: &Backend, bound: f64, what: &str) {
    let (skipped, s) = frame(scene, &RenderOptions { empty_space: EmptySpaceMode::On, ..options.clone() }, backend);
    let (walked, w) = frame(scene, &RenderOptions { empty_space: EmptySpaceMode::Off, ..options.clone() }, backend);
    let diff = skipped.image.diff(&walked.image).unwrap();
    assert!(diff.rmse <= bound && diff.max_abs <= 50.0 * bound, "{what}: skipping against walking RMSE {:.1e}, max {:.1e}", diff.rmse, diff.max_abs);
    assert!(s["empty_space"]["hidden_tets"].as_u64().unwrap() > 0 && w["empty_space"].is_null(), "{what}: {s} / {w}");
    if options.method == Method::Project {
        assert!(s["fragments"].as_u64() < w["fragments"].as_u64(), "{what}: {} fragments skipping, {} drawing all", s["fragments"], w["fragments"]);
        return;
    }
    assert!(s["tet_steps"].as_u64() < w["tet_steps"].as_u64(), "{what}: {} steps skipping, {} walking", s["tet_steps"], w["tet_steps"]);
    assert_eq!((s["lost_rays"].as_u64(), s["stuck_rays"].as_u64()), (Some(0), Some(0)), "{what}");
    assert!(walked.image.pixels.iter().any(|p| p[3] > 0.05), "{what}: something is visible");
}

#[test]
fn skipping_renders_the_walks_picture_with_fewer_steps_on_the_cpu() {
    for (mesh, field, name) in meshes() {
        for (iso, with) in [(None, "volume"), (Some(0.3), "an isosurface in the hidden part")] {
            check(&scene(&mesh, field, 0.6, iso, ContextKind::None), &options(EmptySpaceMode::On), &Backend::Cpu, 1e-7, &format!("{name}, {with}"));
        }
    }
}

#[test]
fn projection_leaves_the_hidden_tets_out_and_draws_the_same_picture() {
    let project = RenderOptions { method: Method::Project, ..options(EmptySpaceMode::On) };
    for (mesh, field, name) in meshes() {
        check(&scene(&mesh, field, 0.6, Some(0.3), ContextKind::None), &project, &Backend::Cpu, 1e-7, name);
    }
}

#[test]
fn skipping_keeps_the_picture_shaded_from_inside_and_on_a_cell_field() {
    let (mesh, field, _) = meshes().swap_remove(0);
    let shaded = RenderOptions { shade: Some(Default::default()), ..options(EmptySpaceMode::On) };
    check(&scene(&mesh, field, 0.6, None, ContextKind::None), &shaded, &Backend::Cpu, 1e-7, "shaded");
    // An eye inside the mesh starts its rays in the tet around it, hidden or not.
    let (lo, hi) = mesh.bounds();
    let inside = RenderOptions { camera: CameraSpec { size: (48, 40), position: Some(lo + (hi - lo) * 0.3), focal_point: Some(hi), view_angle: 70.0, ..Default::default() }, ..options(EmptySpaceMode::On) };
    check(&scene(&mesh, field, 0.5, None, ContextKind::None), &inside, &Backend::Cpu, 1e-7, "eye inside");
    let (block, _, _) = meshes().swap_remove(1);
    check(&scene(&block, "centroid_x", 0.5, None, ContextKind::None), &options(EmptySpaceMode::On), &Backend::Cpu, 1e-7, "cell field");
}

#[test]
fn auto_skips_where_enough_is_hidden_deep_enough_and_never_with_a_context_layer() {
    let (mesh, field, _) = meshes().swap_remove(0);
    let skipped = |scene: &Scene, mode| frame(scene, &options(mode), &Backend::Cpu).1["empty_space"].clone();
    let hidden = |scene: &Scene, mode| skipped(scene, mode)["hidden_tets"].as_u64();
    // A ramp along x hidden below 60%: one deep hidden slab behind a plane of faces.
    let ramp = tetvr::mesh::generate::structured_grid([32, 8, 8], tetvr::mesh::generate::GridSplit::Five, |p| p.x as f32);
    let slab = scene(&ramp, "f", 0.6, None, ContextKind::None);
    let on = skipped(&slab, EmptySpaceMode::On);
    assert!(on["hidden_tets"].as_f64().unwrap() >= 16.0 * on["interface_faces"].as_f64().unwrap(), "{on}");
    let auto = skipped(&slab, EmptySpaceMode::Auto);
    assert_eq!((&auto["hidden_tets"], &auto["faces"]), (&on["hidden_tets"], &on["faces"]));
    // The wavelet's hidden part is many thin shells: walked under auto, skipped when asked.
    let shells = scene(&mesh, field, 0.6, None, ContextKind::None);
    let on = skipped(&shells, EmptySpaceMode::On);
    assert!(on["hidden_tets"].as_f64().unwrap() < 16.0 * on["interface_faces"].as_f64().unwrap(), "{on}");
    assert_eq!(hidden(&shells, EmptySpaceMode::Auto), None);
    // Projection needs no jumps: a tenth hidden is enough.
    let project = |mode| frame(&shells, &RenderOptions { method: Method::Project, ..options(mode) }, &Backend::Cpu).1["empty_space"]["hidden_tets"].as_u64();
    assert_eq!(project(EmptySpaceMode::Auto), on["hidden_tets"].as_u64());
    // The default transfer function is transparent only at the range's first value.
    let full = Scene::new(Input::from_mesh(mesh.clone(), "mesh"), &SceneOptions::default()).unwrap();
    assert_eq!(hidden(&full, EmptySpaceMode::Auto), None);
    assert_eq!(hidden(&scene(&mesh, field, 0.6, None, ContextKind::Surface), EmptySpaceMode::On), None);
    assert_eq!(hidden(&scene(&mesh, field, 0.6, None, ContextKind::None), EmptySpaceMode::Off), None);
}

#[test]
fn a_transfer_function_that_hides_everything_renders_nothing() {
    let (mesh, field, _) = meshes().swap_remove(0);
    let (lo, hi) = mesh.field(field).unwrap().range();
    let options = SceneOptions { field: Some(field.into()), range: Some((RangeEnd::Value(hi as f64 + 1.0), RangeEnd::Value(hi as f64 + 2.0 + (hi - lo) as f64))), ..Default::default() };
    let scene = Scene::new(Input::from_mesh(mesh, "mesh"), &options).unwrap();
    let (f, stats) = frame(&scene, &self::options(EmptySpaceMode::On), &Backend::Cpu);
    assert_eq!(stats["tet_steps"].as_u64(), Some(0));
    assert!(f.image.pixels.iter().all(|p| *p == [0.0; 4]));
}

#[cfg(feature = "gpu")]
#[test]
fn skipping_renders_the_walks_picture_on_the_gpu() {
    let Some(gpu) = common::gpu_backend() else { return };
    let (mesh, field, name) = meshes().swap_remove(1);
    let scene = scene(&mesh, field, 0.6, Some(0.3), ContextKind::None);
    // The GPU's f32 entry point at a jump rounds apart from the exit point it carries otherwise.
    check(&scene, &options(EmptySpaceMode::On), &gpu, 1e-6, name);
    let (on_gpu, _) = frame(&scene, &options(EmptySpaceMode::On), &gpu);
    let (on_cpu, _) = frame(&scene, &options(EmptySpaceMode::On), &Backend::Cpu);
    let diff = on_gpu.image.diff(&on_cpu.image).unwrap();
    assert!(diff.rmse <= 2e-6, "{name}: GPU against CPU, both skipping, RMSE {:.1e}", diff.rmse);
    let project = RenderOptions { method: Method::Project, ..options(EmptySpaceMode::On) };
    check(&scene, &project, &gpu, 1e-7, &format!("{name}, projected"));
    let diff = frame(&scene, &project, &gpu).0.image.diff(&frame(&scene, &project, &Backend::Cpu).0.image).unwrap();
    assert!(diff.rmse <= 2e-6, "{name}: GPU projection against CPU, both skipping, RMSE {:.1e}", diff.rmse);
}

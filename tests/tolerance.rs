//! The tolerance kept (`optics::tolerance`): every fixture, post.vtk, kiefer and the default scene
//! rendered at `tetvr render`'s defaults, by ray casting and by projection, on the CPU and on the GPU
//! (lavapipe in CI), within 1/255 of the f64 reference in every channel, and the frame's statistics
//! say so; a tolerance of 1e-4 held too; an override says the tolerance is no longer guaranteed.

mod common;

use common::{fixture, shared_data};
use tetvr::image::Image;
use tetvr::optics::tolerance::DEFAULT_TOLERANCE;
use tetvr::progress::Quiet;
#[cfg(feature = "gpu")]
use tetvr::stability::cases::GPU_ROUNDING;
use tetvr::render::{Backend, CameraSpec, Input, Integration, Method, RenderOptions, Renderer, Scene, SceneOptions};
use tetvr::FieldSelection;


fn scene(input: Input, field: Option<&str>) -> Scene {
    Scene::new(input, &SceneOptions { field: field.map(String::from), ..Default::default() }).unwrap()
}

fn file_scene(path: &std::path::Path, field: &str) -> Scene {
    let input = Input::load(path, &FieldSelection::Names(vec![field.into()]), tetvr::io::ReadOptions::default()).unwrap();
    scene(input, Some(field))
}

/// The fixtures, the real meshes where ../shared/data has them, and the default scene.
fn scenes() -> Vec<(String, Scene)> {
    let mut out: Vec<(String, Scene)> = [("sphere.vtu", "wave"), ("torus.vtu", "wave"), ("slivers.vtu", "wave"), ("holed_block.vtu", "wave"), ("nested_shells.vtu", "radius")]
        .into_iter()
        .map(|(name, field)| (name.to_string(), file_scene(&fixture(name), field)))
        .collect();
    for (name, field) in [("post.vtk", "Pressure"), ("kiefer/dataset.vtu", "Equivalent (von-Mises) Stress (psi)")] {
        if let Some(path) = shared_data(name) {
            out.push((name.to_string(), file_scene(&path, field)));
        }
    }
    out.push(("the default scene".into(), scene(Input::default_scene(), None)));
    out
}

fn options(method: Method, tolerance: f64) -> RenderOptions {
    RenderOptions { method, tolerance, camera: CameraSpec { size: (96, 96), ..Default::default() }, ..Default::default() }
}

fn reference(scene: &Scene) -> Image {
    let options = RenderOptions { integration: Integration::Reference, ..options(Method::Raycast, DEFAULT_TOLERANCE) };
    let renderer = Renderer::new(scene, &options, &Backend::Cpu).unwrap();
    renderer.render(&renderer.camera().unwrap(), &Quiet).unwrap().image
}

/// Render `scene` with `options` on `backend` and hold it to `bound` against `truth`; the frame must
/// say it was built to keep the tolerance.
fn assert_within(scene: &Scene, options: &RenderOptions, backend: &Backend, truth: &Image, bound: f64, what: &str) {
    let renderer = Renderer::new(scene, options, backend).unwrap();
    let frame = renderer.render(&renderer.camera().unwrap(), &Quiet).unwrap();
    let d = frame.image.diff(truth).unwrap();
    let accuracy = &frame.stats.accuracy;
    eprintln!("{what}: max {:.2e} at {:?}, RMSE {:.2e}; estimated {:?}, table {:?}", d.max_abs, d.max_at, d.rmse, accuracy.estimated_bound, frame.stats.table.as_ref().map(|t| t.shape));
    assert!(d.max_abs <= bound, "{what}: max error {:.2e} past {bound:.2e} at {:?}", d.max_abs, d.max_at);
    assert!(accuracy.guaranteed, "{what}: {:?}", accuracy.not_guaranteed);
    assert!(accuracy.estimated_bound.is_some_and(|b| b <= options.tolerance), "{what}: {accuracy:?}");
    assert_eq!(frame.lost_rays.unwrap_or(0), 0, "{what}");
}

#[test]
fn every_default_render_keeps_one_display_level_on_the_cpu() {
    for (name, scene) in scenes() {
        let truth = reference(&scene);
        for method in [Method::Raycast, Method::Project] {
            assert_within(&scene, &options(method, DEFAULT_TOLERANCE), &Backend::Cpu, &truth, DEFAULT_TOLERANCE, &format!("{name}, {method:?}, CPU"));
        }
    }
}

#[cfg(feature = "gpu")]
#[test]
fn every_default_render_keeps_one_display_level_on_the_gpu() {
    let Some(backend) = common::gpu_backend() else { return };
    for (name, scene) in scenes() {
        let truth = reference(&scene);
        for method in [Method::Raycast, Method::Project] {
            let options = options(method, DEFAULT_TOLERANCE);
            assert_within(&scene, &options, &backend, &truth, DEFAULT_TOLERANCE + GPU_ROUNDING, &format!("{name}, {method:?}, GPU"));
        }
    }
}

#[test]
fn a_tolerance_of_1e_4_is_kept_by_a_finer_table_and_a_later_stop() {
    let scene = file_scene(&fixture("torus.vtu"), "wave");
    let truth = reference(&scene);
    for method in [Method::Raycast, Method::Project] {
        assert_within(&scene, &options(method, 1e-4), &Backend::Cpu, &truth, 1e-4, &format!("torus, {method:?}, 1e-4"));
    }
    let coarse = Renderer::new(&scene, &options(Method::Raycast, DEFAULT_TOLERANCE), &Backend::Cpu).unwrap();
    let fine = Renderer::new(&scene, &options(Method::Raycast, 1e-4), &Backend::Cpu).unwrap();
    let shape = |r: &Renderer| r.render(&r.camera().unwrap(), &Quiet).unwrap().stats.table.unwrap().shape;
    let (c, f) = (shape(&coarse), shape(&fine));
    assert!(f[0] > c[0], "1e-4 asks for more scalar nodes: {f:?} against {c:?}");
}

#[test]
fn an_override_says_the_tolerance_is_not_guaranteed() {
    let scene = file_scene(&fixture("sphere.vtu"), "wave");
    let cases = [
        (RenderOptions { early_termination: Some(0.9), ..options(Method::Raycast, DEFAULT_TOLERANCE) }, "--early-termination"),
        (RenderOptions { integration: Integration::Table(Some(Default::default())), ..options(Method::Raycast, DEFAULT_TOLERANCE) }, "--preint"),
        (RenderOptions { integration: Integration::Samples(2), ..options(Method::Raycast, DEFAULT_TOLERANCE) }, "--samples"),
        (RenderOptions { sort: tetvr::project::VisibilitySort::Centroid, ..options(Method::Project, DEFAULT_TOLERANCE) }, "--sort centroid"),
    ];
    for (options, flag) in cases {
        let renderer = Renderer::new(&scene, &options, &Backend::Cpu).unwrap();
        let accuracy = renderer.render(&renderer.camera().unwrap(), &Quiet).unwrap().stats.accuracy;
        assert!(!accuracy.guaranteed, "{flag}: {accuracy:?}");
        assert!(accuracy.not_guaranteed.iter().any(|why| why.contains(flag)), "{flag}: {:?}", accuracy.not_guaranteed);
    }
    let renderer = Renderer::new(&scene, &options(Method::Raycast, DEFAULT_TOLERANCE), &Backend::Cpu).unwrap();
    let accuracy = renderer.render(&renderer.camera().unwrap(), &Quiet).unwrap().stats.accuracy;
    assert!((accuracy.early_termination - (1.0 - 0.75 * DEFAULT_TOLERANCE)).abs() < 1e-12, "{accuracy:?}");
    for bad in [0.0, 0.7, f64::NAN] {
        let e = Renderer::new(&scene, &options(Method::Raycast, bad), &Backend::Cpu).err().expect("refused").to_string();
        assert!(e.contains("tolerance"), "{bad}: {e}");
    }
}

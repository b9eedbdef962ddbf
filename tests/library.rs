//! The library's render API (`tetvr::render`), which the CLI, the window and Python all take: a
//! renderer renders many cameras, a scene's tables are built once, renders cancel, bad options and
//! backends are refused by name.

mod common;

use common::fixture;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use tetvr::optics::tolerance::DEFAULT_TOLERANCE;
use tetvr::progress::{Progress, Quiet};
use tetvr::render::{Backend, CameraSpec, Input, Integration, Method, RenderOptions, Renderer, Scene, SceneOptions};
use tetvr::{Error, FieldSelection};

fn sphere() -> Scene {
    let input = Input::load(&fixture("sphere.vtu"), &FieldSelection::Names(vec!["wave".into()]), tetvr::io::ReadOptions::default()).unwrap();
    Scene::new(input, &SceneOptions { field: Some("wave".into()), ..Default::default() }).unwrap()
}

fn small(method: Method) -> RenderOptions {
    RenderOptions { method, camera: CameraSpec { size: (48, 40), ..Default::default() }, ..Default::default() }
}

#[test]
fn one_renderer_renders_any_camera_as_a_fresh_one_does() {
    let scene = sphere();
    for method in [Method::Raycast, Method::Project] {
        let options = small(method);
        let renderer = Renderer::new(&scene, &options, &Backend::Cpu).unwrap();
        for azimuth in [0.0, 120.0] {
            let camera = CameraSpec { azimuth, ..options.camera.clone() }.camera(scene.mesh().bounds()).unwrap();
            let kept = renderer.render(&camera, &Quiet).unwrap();
            let fresh = Renderer::new(&scene, &options, &Backend::Cpu).unwrap().render(&camera, &Quiet).unwrap();
            assert_eq!(kept.image, fresh.image, "{method:?} azimuth {azimuth}");
            assert_eq!(kept.stats.method, method.name());
            assert!(kept.image.pixels.iter().any(|p| p[3] > 0.05), "{method:?}: the sphere is in the picture");
        }
    }
}

#[test]
fn a_scene_builds_each_table_once_and_its_layered_copies_share_it() {
    let scene = sphere();
    let (a, _) = scene.table(None, DEFAULT_TOLERANCE).unwrap();
    let (b, _) = scene.table(None, DEFAULT_TOLERANCE).unwrap();
    assert!(Arc::ptr_eq(&a, &b));
    let layered = scene.with_layers(Some(vec![tetvr::render::scene::parse_iso("0.1:red").unwrap()]), None);
    assert_eq!(layered.isosurfaces.len(), 1);
    assert!(Arc::ptr_eq(&a, &layered.table(None, DEFAULT_TOLERANCE).unwrap().0));
    let retinted = scene.with_transfer_function(tetvr::optics::TransferFunction::preset("grayscale", scene.range, 0.5, scene.opacity_unit).unwrap());
    assert!(!Arc::ptr_eq(&a, &retinted.table(None, DEFAULT_TOLERANCE).unwrap().0), "another transfer function, another table");
}

/// Cancels after `after` units of progress.
struct CancelAfter {
    done: AtomicU64,
    after: u64,
}

impl Progress for CancelAfter {
    fn advance(&self, n: u64) {
        self.done.fetch_add(n, Ordering::Relaxed);
    }
    fn cancelled(&self) -> bool {
        self.done.load(Ordering::Relaxed) >= self.after
    }
}

#[test]
fn a_cancelled_render_stops_early_and_says_so() {
    let scene = sphere();
    for method in [Method::Raycast, Method::Project] {
        let options = RenderOptions { camera: CameraSpec { size: (256, 256), ..Default::default() }, ..small(method) };
        let renderer = Renderer::new(&scene, &options, &Backend::Cpu).unwrap();
        let progress = CancelAfter { done: AtomicU64::new(0), after: 1 };
        let camera = renderer.camera().unwrap();
        assert!(matches!(renderer.render(&camera, &progress), Err(Error::Cancelled)), "{method:?}");
        // at most the tiles already running on each thread finished after the first one
        let done = progress.done.load(Ordering::Relaxed);
        assert!(done < 256 * 256 / 2, "{method:?}: {done} of {} units done after cancelling", 256 * 256);
        assert!(renderer.render(&camera, &Quiet).is_ok(), "{method:?}: the renderer renders again");
    }
}

#[test]
fn absurd_options_are_refused_by_name() {
    let scene = sphere();
    let cases: [(RenderOptions, &str); 5] = [
        (RenderOptions { early_termination: Some(2.0), ..small(Method::Raycast) }, "early termination"),
        (RenderOptions { frames: 0, ..small(Method::Raycast) }, "frames"),
        (RenderOptions { gpu_table: "texture-f64".into(), ..small(Method::Raycast) }, "--gpu-table"),
        (RenderOptions { integration: Integration::Samples(0), ..small(Method::Raycast) }, "samples"),
        (RenderOptions { background: [1.5, 0.0, 0.0], ..small(Method::Raycast) }, "background"),
    ];
    for (options, name) in cases {
        let e = Renderer::new(&scene, &options, &Backend::Cpu).err().expect("refused").to_string();
        assert!(e.contains(name), "{e}");
    }
    let e = CameraSpec { size: (0, 5), ..Default::default() }.camera(scene.mesh().bounds()).unwrap_err().to_string();
    assert!(e.contains("0x5"), "{e}");
    let e = Scene::new(scene.input.clone(), &SceneOptions { opacity_unit: Some(f64::NAN), ..Default::default() }).unwrap_err().to_string();
    assert!(e.contains("opacity unit"), "{e}");
}

#[test]
fn what_runs_on_the_cpu_only_is_refused_on_a_gpu_and_falls_back_under_auto() {
    let reference = RenderOptions { integration: Integration::Reference, backend: tetvr::render::BackendChoice::Gpu, ..small(Method::Raycast) };
    let why = reference.cpu_only();
    assert!(why.is_some_and(|w| w.contains("reference")));
    let e = Backend::choose(reference.backend, why).err().expect("refused").to_string();
    assert!(e.contains("--backend cpu or auto"), "{e}");
    let auto = Backend::choose(tetvr::render::BackendChoice::Auto, why).unwrap();
    assert!(matches!(auto.backend, Backend::Cpu) && auto.note.is_some_and(|n| n.contains("CPU only")));
}

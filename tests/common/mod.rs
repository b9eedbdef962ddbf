#![allow(dead_code)]
use glam::DVec3;
use std::path::{Path, PathBuf};
use tetvr::camera::{Camera, Projection};
use tetvr::optics::preintegration::TableSize;
use tetvr::optics::{PreintegrationTable, TransferFunction};
use tetvr::TetMesh;

/// One device for all the tests of a file, so each shader compiles once (seconds on lavapipe); None
/// where no adapter opens (`GpuContext::for_tests`).
#[cfg(feature = "gpu")]
pub fn gpu() -> Option<&'static tetvr::gpu::GpuContext> {
    static GPU: std::sync::OnceLock<Option<tetvr::gpu::GpuContext>> = std::sync::OnceLock::new();
    GPU.get_or_init(tetvr::gpu::GpuContext::for_tests).as_ref()
}

/// The library's GPU backend, or None where no adapter opens (the test then returns, saying it
/// skipped); with TETVR_REQUIRE_GPU set, a missing adapter fails the test instead.
#[cfg(feature = "gpu")]
pub fn gpu_backend() -> Option<tetvr::render::Backend> {
    match tetvr::render::Backend::open(tetvr::render::BackendChoice::Gpu, None) {
        Ok(b) => Some(b),
        Err(e) => {
            assert!(std::env::var_os("TETVR_REQUIRE_GPU").is_none(), "TETVR_REQUIRE_GPU is set and no GPU opens: {e}");
            eprintln!("skipped: no GPU adapter opens ({e})");
            None
        }
    }
}

/// One frame of `scene` by the library's pipeline with `options` on `backend`, from the options'
/// camera; no ray may be lost.
pub fn render_scene(scene: &tetvr::render::Scene, options: &tetvr::render::RenderOptions, backend: &tetvr::render::Backend) -> tetvr::image::Image {
    let renderer = tetvr::render::Renderer::new(scene, options, backend).unwrap();
    let frame = renderer.render(&renderer.camera().unwrap(), &tetvr::progress::Quiet).unwrap();
    assert_eq!(frame.lost_rays.unwrap_or(0), 0);
    frame.image
}

/// Run the `tetvr` binary: (exit code, stdout, stderr).
pub fn tetvr(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tetvr")).args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

pub fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures").join(name)
}

/// `../shared/data/<name>`, or None (with a message) where the shared data folder is absent.
pub fn shared_data(name: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data").join(name);
    if p.exists() {
        Some(p)
    } else {
        eprintln!("skipped: {} is absent (the real meshes live in ../shared/data beside the project)", p.display());
        None
    }
}

/// A transfer function with structure over the field's range (two colour ramps, an opacity bump and
/// dip), its unit an eighth of the bounding-box diagonal: what the renderer tests compare methods on.
pub fn field_tf(mesh: &TetMesh, field: &str) -> TransferFunction {
    let (lo, hi) = mesh.field(field).unwrap().range();
    let (lo, hi) = (lo as f64, hi as f64);
    let (b, h) = mesh.bounds();
    let span = hi - lo;
    TransferFunction::new(
        &[(lo, [0.1, 0.2, 0.9]), (lo + 0.5 * span, [0.9, 0.9, 0.2]), (hi, [0.9, 0.1, 0.1])],
        &[(lo, 0.05), (lo + 0.4 * span, 0.6), (lo + 0.6 * span, 0.1), (hi, 0.8)],
        (h - b).length() / 8.0,
    )
    .unwrap()
}

/// The default-size table over the field's range.
pub fn table(mesh: &TetMesh, field: &str, tf: &TransferFunction) -> PreintegrationTable {
    let (lo, hi) = mesh.field(field).unwrap().range();
    PreintegrationTable::build(tf, (lo as f64, hi as f64), mesh.longest_edge(), TableSize::default()).unwrap()
}

/// An orthographic camera looking straight down -z whose pixel centres sit at x, y = odd / width.
pub fn top_down(width: u32) -> Camera {
    Camera { eye: DVec3::new(0.0, 0.0, 5.0), target: DVec3::ZERO, up: DVec3::Y, projection: Projection::Orthographic { half_height: 1.0 }, width, height: width }
}

/// `stability::cases::flat_tets` with a transfer function of opacity 0.5 per unit and a constant colour.
pub fn flat_tets_scene() -> (TetMesh, TransferFunction, Camera) {
    let (mesh, camera) = tetvr::stability::cases::flat_tets();
    let tf = TransferFunction::new(&[(0.0, [1.0, 1.0, 1.0])], &[(0.0, 0.5)], 1.0).unwrap();
    (mesh, tf, camera)
}

//! A mesh made in code (two tets sharing a face, a field on the points), rendered from several
//! cameras by one renderer and measured against the f64 reference.
//!
//!     cargo run --release --example mesh_in_code

use glam::DVec3;
use tetvr::mesh::{Association, Field};
use tetvr::progress::Quiet;
use tetvr::render::{Backend, CameraSpec, Input, Integration, RenderOptions, Renderer, Scene, SceneOptions};
use tetvr::TetMesh;

fn main() -> tetvr::Result<()> {
    let points = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]];
    let temperature = Field { name: "T".into(), association: Association::Point, components: 1, values: vec![0.0, 1.0, 2.0, 3.0, 4.0] };
    let mesh = TetMesh::from_tets(&points, vec![[0, 1, 2, 3], [1, 2, 3, 4]], vec![temperature])?;
    let scene = Scene::new(Input::from_mesh(mesh, "two tets"), &SceneOptions { max_opacity: 0.9, ..Default::default() })?;
    let options = RenderOptions { camera: CameraSpec { size: (128, 128), ..Default::default() }, ..Default::default() };
    let reference = RenderOptions { integration: Integration::Reference, ..options.clone() };
    let backend = Backend::Cpu;
    // Built once, asked for any number of cameras.
    let (fast, exact) = (Renderer::new(&scene, &options, &backend)?, Renderer::new(&scene, &reference, &backend)?);
    for azimuth in [0.0, 90.0, 180.0] {
        let spec = CameraSpec { azimuth, ..options.camera.clone() };
        let camera = spec.camera(scene.mesh().bounds())?;
        let (frame, truth) = (fast.render(&camera, &Quiet)?, exact.render(&camera, &Quiet)?);
        let error = frame.image.diff(&truth.image)?;
        let eye = DVec3::from_array(frame.stats.camera.position);
        println!("azimuth {azimuth:>5}: eye {eye:.2}, RMSE {:.2e}, max {:.2e}, {} lost rays", error.rmse, error.max_abs, frame.lost_rays.unwrap_or(0));
    }
    Ok(())
}

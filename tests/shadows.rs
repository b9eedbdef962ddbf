//! Volumetric shadows (`--shadows`, `raycast::vertex_light`): the light pass against the analytic
//! transmittance of a slab, pictures against the brute-force truth (a shadow ray from every
//! quadrature node), projection against ray casting, and the per-vertex approximation's error where
//! a shadow edge crosses big tets, reported and shrinking as the mesh is refined.

mod common;

use glam::DVec3;
use tetvr::image::Image;
use tetvr::mesh::generate::{structured_grid, GridSplit};
use tetvr::optics::shading::Lighting;
use tetvr::optics::IsoLayer;
use tetvr::optics::tolerance::DEFAULT_TOLERANCE;
use tetvr::progress::Quiet;
use tetvr::raycast::{Integrator, Raycaster};
use tetvr::render::{Backend, CameraSpec, Frame, Input, Integration, Method, RangeEnd, RenderOptions, Renderer, Scene, SceneOptions};
use tetvr::TetMesh;

fn scene(mesh: TetMesh, tf: &str, opacity_unit: f64) -> Scene {
    Scene::new(Input::from_mesh(mesh, "lit"), &SceneOptions { tf: tf.into(), max_opacity: 0.9, opacity_unit: Some(opacity_unit), ..Default::default() }).unwrap()
}

/// Looking along +y (the camera's right is +x, its up +z), 32 x 32, orthographic.
fn options(lighting: Lighting) -> RenderOptions {
    RenderOptions { shade: Some(lighting), camera: CameraSpec { size: (32, 32), ortho: true, azimuth: 0.0, elevation: 0.0, ..Default::default() }, ..Default::default() }
}

fn frame(scene: &Scene, options: &RenderOptions) -> Frame {
    let r = Renderer::new(scene, options, &Backend::Cpu).unwrap();
    let frame = r.render(&r.camera().unwrap(), &Quiet).unwrap();
    assert_eq!(frame.lost_rays.unwrap_or(0), 0);
    frame
}

fn truth(scene: &Scene, options: &RenderOptions) -> Image {
    frame(scene, &RenderOptions { integration: Integration::Reference, ..options.clone() }).image
}

/// A light from the camera's right (+x), shadowing what lies to its left.
fn from_the_right() -> Lighting {
    Lighting { shadows: true, light: (90.0, 0.0), ..Lighting::default() }
}

#[test]
fn the_light_pass_gives_a_slab_its_analytic_transmittance() {
    // A constant field: extinction tau everywhere, so a vertex at x sees exp(-tau (1 - x)). The
    // range is given (a constant field's own is a point, where the transfer function steps).
    let mesh = structured_grid([6, 6, 6], GridSplit::Five, |_| 0.5);
    let options = SceneOptions { tf: "grayscale".into(), range: Some((RangeEnd::Value(0.0), RangeEnd::Value(1.0))), opacity_unit: Some(0.5), ..Default::default() };
    let scene = Scene::new(Input::from_mesh(mesh, "slab"), &options).unwrap();
    let tau = scene.tf.extinction(0.5);
    assert!(tau > 0.5, "an optically deep slab: {tau}");
    let (table, _) = scene.table(None, DEFAULT_TOLERANCE).unwrap();
    let caster = Raycaster::new(scene.mesh(), &scene.field).unwrap();
    let (light, stats) = caster.vertex_light(&[DVec3::X], Integrator::Table(&table), 1.0);
    assert_eq!((stats.light_rays, stats.light_lost_rays), (scene.mesh().point_count() as u64, 0));
    let origin = scene.mesh().origin();
    let worst = scene.mesh().positions().iter().zip(&light).map(|(p, &t)| {
        let x = p[0] as f64 + origin.x;
        (t as f64 - (-tau * (1.0 - x)).exp()).abs()
    });
    let worst = worst.fold(0.0, f64::max);
    assert!(worst < 1e-5, "transmittance off the analytic one by {worst:e}");
    // The exact integral's walk gives the same exponential.
    let (exact, _) = caster.vertex_light(&[DVec3::X], Integrator::Exact(&scene.tf), 1.0);
    let off = light.iter().zip(&exact).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
    assert!(off < 1e-5, "table against exact: {off:e}");
}

#[test]
fn a_side_lit_slab_approaches_the_traced_truth_on_both_methods_as_the_mesh_is_refined() {
    // The field rises toward the light, so its gradient faces it (full diffuse light) and the light
    // falls through a varying extinction: exponentially inside each tet, where the vertex light is
    // linear, so the error is the interpolation's, (tau h)^2 / 8 of the light.
    let mut errors = Vec::new();
    for n in [8, 16] {
        let mesh = structured_grid([n, n, n], GridSplit::Five, |p| (0.5 + 0.3 * p.x) as f32);
        let scene = scene(mesh, "grayscale", 1.0);
        let options = options(from_the_right());
        let truth = truth(&scene, &options);
        let unshadowed = frame(&scene, &RenderOptions { shade: Some(Lighting { shadows: false, ..from_the_right() }), ..options.clone() }).image;
        assert!(unshadowed.diff(&truth).unwrap().max_abs > 0.1, "the shadow darkens the far side");
        let lit = frame(&scene, &options);
        let projected = frame(&scene, &RenderOptions { method: Method::Project, ..options.clone() }).image;
        let p = projected.diff(&lit.image).unwrap();
        assert!(p.max_abs < 1e-4, "projection is ray casting's picture: {p:?}");
        let d = lit.image.diff(&truth).unwrap();
        eprintln!("side-lit slab, {n}^3 cells: per-vertex shadows against the traced truth {d:?}");
        errors.push(d.max_abs);
        let light = lit.stats.light.expect("the light pass is said");
        assert!(light.light_ms > 0.0 && light.light_rays == scene.mesh().point_count() as u64 && light.light_lost_rays == 0, "{light:?}");
    }
    assert!(errors[1] < 0.4 * errors[0], "the per-vertex error falls as h^2: {errors:?}");
    assert!(errors[1] < 4.0 * DEFAULT_TOLERANCE, "{errors:?}");
}

/// A dense ball above a plate, lit from above: the ball's shadow on the plate.
fn ball_over_plate(n: u32) -> Scene {
    let mesh = structured_grid([n, n, n], GridSplit::Five, |p| {
        let ball = (-(p - DVec3::new(0.0, 0.0, 0.35)).length_squared() / 0.08).exp();
        let plate = if p.z < -0.6 { 0.45 } else { 0.0 };
        (ball + plate) as f32
    });
    scene(mesh, "cool-warm", 0.15)
}

fn from_above() -> Lighting {
    Lighting { shadows: true, light: (0.0, 90.0), ..Lighting::default() }
}

#[test]
fn a_ball_s_shadow_on_a_plate_approaches_the_traced_truth_as_the_mesh_is_refined() {
    let mut errors = Vec::new();
    for n in [8, 16] {
        let scene = ball_over_plate(n);
        let options = options(from_above());
        let truth = truth(&scene, &options);
        let lit = frame(&scene, &options).image;
        let d = lit.diff(&truth).unwrap();
        let projected = frame(&scene, &RenderOptions { method: Method::Project, ..options.clone() }).image;
        let p = projected.diff(&lit).unwrap();
        assert!(p.max_abs < 1e-4, "projection is ray casting's picture: {p:?}");
        eprintln!("ball over plate, {n}^3 cells: per-vertex shadows against the traced truth {d:?}");
        errors.push(d.rmse);
        // The plate under the ball is in its shadow: darker than with the light unblocked.
        let open = frame(&scene, &RenderOptions { shade: Some(Lighting { shadows: false, ..from_above() }), ..options.clone() }).image;
        // The plate's middle (z about -0.9 in the framed view).
        let below = |image: &Image| image.pixels[(24 * 32 + 16) as usize];
        assert!(below(&lit)[1] < 0.8 * below(&open)[1], "the plate under the ball: {:?} against {:?}", below(&lit), below(&open));
    }
    assert!(errors[1] < 0.7 * errors[0], "the per-vertex error shrinks with the tets: {errors:?}");
}

/// The ball over a plate with an isosurface on each: the ball's at half its peak, the plate's where
/// it rises from the gap above it.
fn ball_and_plate_surfaces(n: u32) -> Scene {
    let mut scene = ball_over_plate(n);
    let isos = vec![IsoLayer { value: 0.5, color: [0.9, 0.45, 0.1], opacity: 0.8 }, IsoLayer { value: 0.2, color: [0.2, 0.5, 0.9], opacity: 0.6 }];
    scene = Scene::new(Input::from_mesh(scene.mesh().clone(), "lit"), &SceneOptions { tf: "cool-warm".into(), max_opacity: 0.9, opacity_unit: Some(0.15), isosurfaces: Some(isos), ..Default::default() }).unwrap();
    scene
}

#[test]
fn isosurfaces_are_lit_by_the_scene_s_light_and_shadowed_as_the_traced_truth() {
    let scene = ball_and_plate_surfaces(8);
    let options = options(from_above());
    let truth = truth(&scene, &options);
    let lit = frame(&scene, &options).image;
    let projected = frame(&scene, &RenderOptions { method: Method::Project, ..options.clone() }).image;
    // Each layer takes the vertex light where the ray crosses it (the truth traces it there).
    let d = lit.diff(&truth).unwrap();
    let p = projected.diff(&lit).unwrap();
    eprintln!("ball and plate surfaces, 8^3 cells: per-vertex shadows against the traced truth {d:?}; projection against ray casting {p:?}");
    assert!(p.max_abs < 1e-4, "projection is ray casting's picture: {p:?}");
    assert!(d.rmse < 2e-2 && d.max_abs < 0.15, "{d:?}");
    // The plate's surface under the ball is in its shadow; with the light unblocked it is not.
    let open = frame(&scene, &RenderOptions { shade: Some(Lighting { shadows: false, ..from_above() }), ..options.clone() }).image;
    let below = |image: &Image| image.pixels[(24 * 32 + 16) as usize];
    assert!(below(&lit)[2] < 0.8 * below(&open)[2], "the plate's surface under the ball: {:?} against {:?}", below(&lit), below(&open));
    // Unlit, the layers keep their headlight: the light changes them.
    let unlit = frame(&scene, &RenderOptions { shade: None, ..options.clone() }).image;
    assert!(unlit.diff(&open).unwrap().max_abs > 0.05);
}

#[test]
fn a_soft_light_s_penumbra_matches_the_traced_truth_of_the_same_cone() {
    let scene = ball_over_plate(12);
    let soft = options(Lighting { light_size: 30.0, ..from_above() });
    let hard = options(from_above());
    let (soft_image, hard_image) = (frame(&scene, &soft).image, frame(&scene, &hard).image);
    assert!(soft_image.diff(&hard_image).unwrap().max_abs > 0.01, "the penumbra changes the picture");
    // The truth sums the cone's 16 hard shadows, each with its edge; the vertex light averages them
    // at the vertices and interpolates between: the error is that of 16 edges, stated here for this
    // 12^3 grid.
    let d = soft_image.diff(&truth(&scene, &soft)).unwrap();
    let h = hard_image.diff(&truth(&scene, &hard)).unwrap();
    eprintln!("ball over plate, 12^3 cells: soft (30 degrees) against its traced truth {d:?}, hard {h:?}");
    assert!(d.rmse < 0.03 && h.rmse < 0.01, "soft {d:?}, hard {h:?}");
}

#[test]
fn the_light_pass_is_kept_while_the_light_does_not_move_and_redone_when_it_does() {
    let scene = ball_over_plate(6);
    let options = options(from_above());
    let r = Renderer::new(&scene, &options, &Backend::Cpu).unwrap();
    let camera = r.camera().unwrap();
    let first = r.render(&camera, &Quiet).unwrap().stats.light.unwrap();
    let again = r.render(&camera, &Quiet).unwrap().stats.light.unwrap();
    assert_eq!(first.light_ms, again.light_ms, "the same pass");
    let turned = CameraSpec { azimuth: 40.0, ..options.camera.clone() }.camera(scene.mesh().bounds()).unwrap();
    let moved = r.render(&turned, &Quiet).unwrap().stats.light.unwrap();
    assert_ne!(first.light_ms, moved.light_ms, "a light fixed to the camera turns with it");
}

#[test]
fn a_projected_shadowed_reference_is_refused_by_name() {
    let scene = ball_over_plate(4);
    let options = options(from_above());
    let projected_truth = RenderOptions { method: Method::Project, integration: Integration::Reference, ..options };
    let e = Renderer::new(&scene, &projected_truth, &Backend::Cpu).err().expect("refused").to_string();
    assert!(e.contains("--method raycast"), "{e}");
}


#[cfg(feature = "gpu")]
#[test]
fn the_gpu_shadows_as_the_cpu_does() {
    let Some(backend) = common::gpu_backend() else { return };
    // The light pass on the device: the slab's analytic transmittance, and the CPU's pass along an
    // oblique light through the ball and plate.
    let mesh = structured_grid([6, 6, 6], GridSplit::Five, |_| 0.5);
    let slab_options = SceneOptions { tf: "grayscale".into(), range: Some((RangeEnd::Value(0.0), RangeEnd::Value(1.0))), opacity_unit: Some(0.5), ..Default::default() };
    let slab = Scene::new(Input::from_mesh(mesh, "slab"), &slab_options).unwrap();
    let tau = slab.tf.extinction(0.5);
    let (table, _) = slab.table(None, DEFAULT_TOLERANCE).unwrap();
    let caster = Raycaster::new(slab.mesh(), &slab.field).unwrap();
    let (light, stats) = backend.walk(&caster).unwrap().vertex_light(&caster, &[DVec3::X], &table, 1.0).unwrap();
    assert_eq!((stats.light_rays, stats.light_lost_rays), (slab.mesh().point_count() as u64, 0));
    let origin = slab.mesh().origin();
    let worst = slab.mesh().positions().iter().zip(&light).map(|(p, &t)| (t as f64 - (-tau * (1.0 - (p[0] as f64 + origin.x))).exp()).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-5, "the GPU's transmittance off the analytic one by {worst:e}");
    let scene = ball_over_plate(6);
    let (table, _) = scene.table(None, DEFAULT_TOLERANCE).unwrap();
    let caster = Raycaster::new(scene.mesh(), &scene.field).unwrap();
    let oblique = [DVec3::new(0.4, -0.3, 0.87).normalize()];
    let (gpu, gs) = backend.walk(&caster).unwrap().vertex_light(&caster, &oblique, &table, 1.0).unwrap();
    let (cpu, cs) = caster.vertex_light(&oblique, Integrator::Table(&table), 1.0);
    let off = gpu.iter().zip(&cpu).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
    // (The step counts differ: an f32 ray through the plate reaches opacity 1 and stops.)
    assert!(off < 1e-5 && gs.light_lost_rays == 0 && cs.light_lost_rays == 0, "GPU light pass against the CPU's: {off:e}, {gs:?} vs {cs:?}");
    for (method, lighting) in [(Method::Raycast, from_above()), (Method::Project, from_above()), (Method::Raycast, from_the_right()), (Method::Project, Lighting { light_size: 20.0, ..from_the_right() })] {
        let options = RenderOptions { method, ..options(lighting) };
        let cpu = frame(&scene, &options).image;
        let r = Renderer::new(&scene, &options, &backend).unwrap();
        let gpu = r.render(&r.camera().unwrap(), &Quiet).unwrap().image;
        let d = gpu.diff(&cpu).unwrap();
        // The unlit pictures' bounds (tests/gpu_raycast.rs, tests/gpu_project.rs).
        assert!(d.rmse <= 1e-4 && d.max_abs <= 2.0 / 255.0, "{method:?} {lighting:?}: {d:?}");
    }
    // Isosurfaces lit and shadowed, walked and projected.
    let scene = ball_and_plate_surfaces(6);
    for (method, lighting) in [Method::Raycast, Method::Project].into_iter().flat_map(|m| [(m, from_above()), (m, Lighting { shadows: false, ..from_the_right() })]) {
        let options = RenderOptions { method, ..options(lighting) };
        let cpu = frame(&scene, &options).image;
        let r = Renderer::new(&scene, &options, &backend).unwrap();
        let d = r.render(&r.camera().unwrap(), &Quiet).unwrap().image.diff(&cpu).unwrap();
        assert!(d.rmse <= 1e-4 && d.max_abs <= 2.0 / 255.0, "surfaces {method:?} {lighting:?}: {d:?}");
    }
}

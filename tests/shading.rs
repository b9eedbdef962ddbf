//! Gradient shading (`--shade`, `optics::shading`) on every method and backend: exact where the
//! answer is known (a linear field has one gradient, so the shaded picture is the unlit one times one
//! factor), within the tolerance of the f64 reference elsewhere, the same on the GPU as on the CPU,
//! and refused by name where there is no gradient.

mod common;

#[cfg(feature = "gpu")]
use common::gpu_backend;
use common::{fixture, render_scene};
use glam::DVec3;
use tetvr::image::Image;
use tetvr::mesh::generate::{structured_grid, GridSplit};
use tetvr::optics::shading::{full_gradient, Lighting, Shading};
use tetvr::optics::tolerance::DEFAULT_TOLERANCE;
use tetvr::render::{Backend, CameraSpec, Input, Integration, Method, RangeEnd, RenderOptions, Renderer, Scene, SceneOptions};
use tetvr::FieldSelection;

/// Where the shaded and unlit pictures of one view differ by more than round-off.
const F32_ROUNDING: f64 = 2e-6;

fn linear_scene() -> Scene {
    // s = 2x - y + z/2 on [-1, 1]^3: the same gradient in every tet.
    let mesh = structured_grid([6, 6, 6], GridSplit::Five, |p| (2.0 * p.x - p.y + 0.5 * p.z) as f32);
    let options = SceneOptions { tf: "cool-warm".into(), max_opacity: 0.8, ..Default::default() };
    Scene::new(Input::from_mesh(mesh, "linear"), &options).unwrap()
}

fn file_scene(name: &str, field: &str) -> Scene {
    let input = Input::load(&fixture(name), &FieldSelection::Names(vec![field.into()]), tetvr::io::ReadOptions::default()).unwrap();
    Scene::new(input, &SceneOptions { field: Some(field.into()), ..Default::default() }).unwrap()
}

fn options(method: Method, shade: Option<Lighting>, ortho: bool) -> RenderOptions {
    RenderOptions { method, shade, camera: CameraSpec { size: (40, 36), ortho, ..Default::default() }, ..Default::default() }
}

/// A side light with a highlight, so ambient, diffuse and specular all count.
fn side_light() -> Lighting {
    Lighting { light: (50.0, 25.0), specular: 0.4, shininess: 4.0, ..Lighting::default() }
}

/// Every pixel of `shaded` is `unlit` with its colour scaled by `scale` plus `add` times its opacity.
fn assert_one_factor(shaded: &Image, unlit: &Image, scale: f64, add: f64, what: &str) {
    let mut worst = 0.0f64;
    for (s, u) in shaded.pixels.iter().zip(&unlit.pixels) {
        for k in 0..3 {
            worst = worst.max((s[k] as f64 - (u[k] as f64 * scale + add * u[3] as f64)).abs());
        }
        worst = worst.max((s[3] - u[3]).abs() as f64);
    }
    assert!(worst <= F32_ROUNDING, "{what}: off the one factor ({scale}, {add}) by {worst:e}");
    assert!(unlit.pixels.iter().any(|p| p[3] > 0.2), "{what}: the volume is in the picture");
}

/// The factor every segment of an orthographic view of `scene`'s linear field gets.
fn expected_factor(scene: &Scene, options: &RenderOptions, lighting: &Lighting) -> (f64, f64) {
    let camera = options.camera.camera(scene.mesh().bounds()).unwrap();
    let shading = lighting.for_camera(&camera, full_gradient(scene.range, scene.diagonal));
    let (forward, _, _) = camera.basis();
    let f = shading.factor(&Shading::for_ray(shading.light, forward), DVec3::new(2.0, -1.0, 0.5));
    (f.scale, f.add)
}

#[test]
fn a_linear_field_is_shaded_by_one_factor_on_every_cpu_method() {
    let scene = linear_scene();
    let lighting = side_light();
    for method in [Method::Raycast, Method::Project] {
        for integration in [Integration::Table(None), Integration::Reference] {
            let lit = RenderOptions { integration, ..options(method, Some(lighting), true) };
            let unlit = RenderOptions { shade: None, ..lit.clone() };
            let (scale, add) = expected_factor(&scene, &lit, &lighting);
            assert!(scale < 0.95 && add > 1e-3, "the view tests every term: {scale} {add}");
            assert_one_factor(&render_scene(&scene, &lit, &Backend::Cpu), &render_scene(&scene, &unlit, &Backend::Cpu), scale, add, &format!("{method:?} {integration:?}"));
        }
    }
}

#[cfg(feature = "gpu")]
#[test]
fn a_linear_field_is_shaded_by_one_factor_on_the_gpu() {
    let Some(backend) = gpu_backend() else { return };
    let scene = linear_scene();
    let lighting = side_light();
    for method in [Method::Raycast, Method::Project] {
        let lit = options(method, Some(lighting), true);
        let unlit = RenderOptions { shade: None, ..lit.clone() };
        let (scale, add) = expected_factor(&scene, &lit, &lighting);
        // The GPU's own unlit picture: the factor is all that may differ (f32 gradients and light).
        assert_one_factor(&render_scene(&scene, &lit, &backend), &render_scene(&scene, &unlit, &backend), scale, add, &format!("{method:?} on the GPU"));
    }
}

#[test]
fn shaded_pictures_keep_the_tolerance_of_the_shaded_reference() {
    for (name, field) in [("torus.vtu", "wave"), ("holed_block.vtu", "wave")] {
        let scene = file_scene(name, field);
        for lighting in [Lighting::default(), side_light()] {
            let truth = render_scene(&scene, &RenderOptions { integration: Integration::Reference, ..options(Method::Raycast, Some(lighting), false) }, &Backend::Cpu);
            let unlit = render_scene(&scene, &options(Method::Raycast, None, false), &Backend::Cpu);
            assert!(truth.diff(&unlit).unwrap().max_abs > 0.02, "{name}: the light changes the picture");
            for method in [Method::Raycast, Method::Project] {
                let d = render_scene(&scene, &options(method, Some(lighting), false), &Backend::Cpu).diff(&truth).unwrap();
                assert!(d.max_abs <= DEFAULT_TOLERANCE, "{name} {method:?} {lighting:?}: {d:?}");
            }
        }
    }
}

#[cfg(feature = "gpu")]
#[test]
fn the_gpu_shades_as_the_cpu_does() {
    let Some(backend) = gpu_backend() else { return };
    let scene = file_scene("torus.vtu", "wave");
    for method in [Method::Raycast, Method::Project] {
        let lit = options(method, Some(side_light()), false);
        let d = render_scene(&scene, &lit, &backend).diff(&render_scene(&scene, &lit, &Backend::Cpu)).unwrap();
        // The unlit pictures' bounds (tests/gpu_raycast.rs, tests/gpu_project.rs).
        assert!(d.rmse <= 1e-4 && d.max_abs <= 2.0 / 255.0, "{method:?}: {d:?}");
    }
}

#[test]
fn a_flat_field_is_left_unlit() {
    let mesh = structured_grid([4, 4, 4], GridSplit::Five, |_| 0.5);
    let options_scene = SceneOptions { range: Some((RangeEnd::Value(0.0), RangeEnd::Value(1.0))), ..Default::default() };
    let scene = Scene::new(Input::from_mesh(mesh, "flat"), &options_scene).unwrap();
    let lit = options(Method::Raycast, Some(side_light()), false);
    let unlit = RenderOptions { shade: None, ..lit.clone() };
    assert_eq!(render_scene(&scene, &lit, &Backend::Cpu), render_scene(&scene, &unlit, &Backend::Cpu));
}

#[test]
fn a_cell_field_is_refused_by_name_and_shades_through_cell_to_point() {
    let input = || {
        let mut mesh = structured_grid([4, 4, 4], GridSplit::Five, |p| p.x as f32);
        let values = (0..mesh.tet_count()).map(|t| t as f32).collect();
        mesh.add_field(tetvr::Field { name: "id".into(), association: tetvr::Association::Cell, components: 1, values }).unwrap();
        Input::from_mesh(mesh, "cells")
    };
    let cells = SceneOptions { field: Some("id".into()), ..Default::default() };
    let scene = Scene::new(input(), &cells).unwrap();
    let lit = options(Method::Raycast, Some(Lighting::default()), false);
    let e = Renderer::new(&scene, &lit, &Backend::Cpu).err().expect("refused").to_string();
    assert!(e.contains("'id' is a cell field") && e.contains("--cell-to-point"), "{e}");
    let pointed = Scene::new(input(), &SceneOptions { cell_to_point: true, ..cells }).unwrap();
    render_scene(&pointed, &lit, &Backend::Cpu);
}

#[test]
fn absurd_lights_are_refused_by_name() {
    let scene = linear_scene();
    let bad = Lighting { diffuse: 1.5, ..Lighting::default() };
    let e = Renderer::new(&scene, &options(Method::Raycast, Some(bad), false), &Backend::Cpu).err().expect("refused").to_string();
    assert!(e.contains("--diffuse"), "{e}");
}

#[test]
fn the_cli_shades_says_so_in_its_stats_and_asks_for_shade_before_its_coefficients() {
    let dir = std::env::temp_dir().join(format!("tetvr-shading-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (out, stats) = (dir.join("lit.png"), dir.join("lit.json"));
    let torus = fixture("torus.vtu");
    let (code, _, err) = common::tetvr(&["render", torus.to_str().unwrap(), "--size", "32x32", "--shade", "--light", "30,-20", "-o", out.to_str().unwrap(), "--stats", stats.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(json["shade"]["light"], serde_json::json!([30.0, -20.0]));
    assert_eq!(json["shade"]["ambient"], serde_json::json!(0.1));
    let (code, _, err) = common::tetvr(&["render", torus.to_str().unwrap(), "--ambient", "0.3"]);
    assert_ne!(code, 0);
    assert!(err.contains("--shade"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

//! Ambient occlusion (`--ambient-occlusion R`, `raycast::occlusion`): the per-vertex pass against
//! the analytic occlusion of a uniform and of a linear medium, pictures against the brute-force
//! truth (occlusion rays traced from every quadrature node), projection against ray casting, the
//! GPU's pass and pictures against the CPU's.

mod common;

use glam::DVec3;
use tetvr::mesh::generate::{structured_grid, GridSplit};
use tetvr::optics::shading::Lighting;
use tetvr::optics::tolerance::DEFAULT_TOLERANCE;
use tetvr::progress::Quiet;
use tetvr::raycast::occlusion::{hemisphere, slope_step, Occlusion, OCCLUSION_DIRECTIONS};
use tetvr::raycast::{Integrator, Raycaster};
use tetvr::render::{Backend, CameraSpec, Frame, Input, Integration, Method, RangeEnd, RenderOptions, Renderer, Scene, SceneOptions};
use tetvr::TetMesh;

const RADIUS: f64 = 0.3;

/// A field on [-1, 1]^3 under the grayscale map (opacity rising with the field), over 0..1.
fn scene(mesh: TetMesh) -> Scene {
    let options = SceneOptions { tf: "grayscale".into(), range: Some((RangeEnd::Value(0.0), RangeEnd::Value(1.0))), opacity_unit: Some(0.5), ..Default::default() };
    Scene::new(Input::from_mesh(mesh, "medium"), &options).unwrap()
}

/// The occlusion within `RADIUS` at every vertex, and the vertices' positions.
fn occlusion(scene: &Scene, exact: bool) -> (Vec<f32>, Vec<DVec3>) {
    let caster = Raycaster::new(scene.mesh(), &scene.field).unwrap();
    let starts = caster.occlusion_starts(&|s| scene.tf.extinction(s), slope_step(scene.range));
    let (table, _) = scene.table(None, DEFAULT_TOLERANCE).unwrap();
    let integrator = if exact { Integrator::Exact(&scene.tf) } else { Integrator::Table(&table) };
    let (ambient, stats) = caster.vertex_occlusion(&starts, Occlusion { radius: RADIUS, max_alpha: 1.0 }, integrator);
    assert_eq!((stats.light_rays, stats.light_lost_rays), ((scene.mesh().point_count() * OCCLUSION_DIRECTIONS) as u64, 0));
    let origin = scene.mesh().origin();
    (ambient, scene.mesh().positions().iter().map(|p| glam::Vec3::from_array(*p).as_dvec3() + origin).collect())
}

/// Farther than the radius from every face of the cube.
fn deep_inside(p: DVec3) -> bool {
    p.abs().max_element() < 1.0 - RADIUS - 1e-3
}

#[test]
fn a_uniform_medium_occludes_every_deep_vertex_by_its_radius_s_depth() {
    // No gradient: the whole sphere, every ray through RADIUS of extinction tau.
    let scene = scene(structured_grid([8, 8, 8], GridSplit::Five, |_| 0.5));
    let tau = scene.tf.extinction(0.5);
    let (ambient, points) = occlusion(&scene, false);
    let (mut deep, mut worst) = (0, 0.0f64);
    for (a, p) in ambient.iter().zip(&points) {
        let a = *a as f64;
        if deep_inside(*p) {
            deep += 1;
            worst = worst.max((a - (-tau * RADIUS).exp()).abs());
        } else {
            // Nearer the boundary some rays leave the medium: more light, never less.
            assert!(a >= (-tau * RADIUS).exp() - 1e-5 && a <= 1.0, "{p}: {a}");
        }
    }
    assert!(deep > 50 && worst < 1e-5, "{deep} deep vertices, off exp(-tau R) by {worst:e}");
    let (exact, _) = occlusion(&scene, true);
    let off = ambient.iter().zip(&exact).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
    assert!(off < 1e-5, "table against exact: {off:e}");
}

#[test]
fn a_linear_medium_is_seen_over_the_hemisphere_toward_its_thinner_side() {
    // The field rises with z and the extinction with the field: the outward side is -z, and ray k,
    // at cos theta_k = hemisphere()[k].z from it, runs through the optical depth of the field
    // falling along it.
    let field = |z: f64| 0.5 + 0.3 * z;
    let scene = scene(structured_grid([8, 8, 8], GridSplit::Five, |p| field(p.z) as f32));
    let (ambient, points) = occlusion(&scene, true);
    let expected = |p: DVec3| {
        let mean: f64 = hemisphere()
            .iter()
            .map(|d| {
                // Simpson over the ray's length.
                let n = 200;
                let sigma = |t: f64| scene.tf.extinction(field(p.z - t * d.z));
                let h = RADIUS / n as f64;
                let sum: f64 = (0..=n).map(|i| sigma(i as f64 * h) * if i == 0 || i == n { 1.0 } else if i % 2 == 1 { 4.0 } else { 2.0 }).sum();
                (-sum * h / 3.0).exp()
            })
            .sum();
        mean / OCCLUSION_DIRECTIONS as f64
    };
    let (mut deep, mut worst) = (0, 0.0f64);
    for (a, p) in ambient.iter().zip(&points).filter(|(_, p)| deep_inside(**p)) {
        deep += 1;
        worst = worst.max((*a as f64 - expected(*p)).abs());
    }
    assert!(deep > 50 && worst < 1e-4, "{deep} deep vertices, off the hemisphere's mean by {worst:e}");
    // The thinner side is the lighter one: more light than the thicker side would let through.
    let up = |p: DVec3| hemisphere().iter().map(|d| (-scene.tf.extinction(field(p.z + 0.5 * RADIUS * d.z)) * RADIUS).exp()).sum::<f64>() / OCCLUSION_DIRECTIONS as f64;
    let centre = points.iter().position(|p| p.length() < 1e-6).expect("a vertex at the centre");
    assert!(ambient[centre] as f64 > up(points[centre]), "{} against {}", ambient[centre], up(points[centre]));
}

/// A dense ball above a plate: the plate under the ball and the ball's lower side are occluded.
fn ball_over_plate(n: u32) -> Scene {
    let mesh = structured_grid([n, n, n], GridSplit::Five, |p| {
        let ball = (-(p - DVec3::new(0.0, 0.0, 0.35)).length_squared() / 0.08).exp();
        let plate = if p.z < -0.6 { 0.45 } else { 0.0 };
        (ball + plate) as f32
    });
    Scene::new(Input::from_mesh(mesh, "lit"), &SceneOptions { tf: "cool-warm".into(), max_opacity: 0.9, opacity_unit: Some(0.15), ..Default::default() }).unwrap()
}

/// Ambient light strong enough to show its occlusion; the camera looks along +y, 32 x 32.
fn options(ambient_occlusion: f64) -> RenderOptions {
    let lighting = Lighting { ambient: 0.6, diffuse: 0.4, ambient_occlusion, ..Lighting::default() };
    RenderOptions { shade: Some(lighting), camera: CameraSpec { size: (32, 32), ortho: true, azimuth: 0.0, elevation: 0.0, ..Default::default() }, ..Default::default() }
}

fn frame(scene: &Scene, options: &RenderOptions, backend: &Backend) -> Frame {
    let r = Renderer::new(scene, options, backend).unwrap();
    let frame = r.render(&r.camera().unwrap(), &Quiet).unwrap();
    assert_eq!(frame.lost_rays.unwrap_or(0), 0);
    frame
}

#[test]
fn occluded_pictures_approach_the_traced_truth_on_both_methods_as_the_mesh_is_refined() {
    let mut errors = Vec::new();
    for n in [8, 16] {
        let scene = ball_over_plate(n);
        let options = options(0.4);
        let truth = frame(&scene, &RenderOptions { integration: Integration::Reference, ..options.clone() }, &Backend::Cpu).image;
        let lit = frame(&scene, &options, &Backend::Cpu);
        let open = frame(&scene, &self::options(0.0), &Backend::Cpu).image;
        assert!(open.diff(&truth).unwrap().max_abs > 0.02, "occlusion darkens the ambient light");
        let projected = frame(&scene, &RenderOptions { method: Method::Project, ..options.clone() }, &Backend::Cpu).image;
        let p = projected.diff(&lit.image).unwrap();
        assert!(p.max_abs < 1e-4, "projection is ray casting's picture: {p:?}");
        let d = lit.image.diff(&truth).unwrap();
        eprintln!("ball over plate, {n}^3 cells: per-vertex occlusion against the traced truth {d:?}");
        errors.push(d.rmse);
        let stats = lit.stats.occlusion.expect("the occlusion pass is said");
        assert!(stats.light_ms > 0.0 && stats.light_rays == (scene.mesh().point_count() * OCCLUSION_DIRECTIONS) as u64, "{stats:?}");
        assert!(lit.stats.light.is_none(), "no shadow pass without --shadows");
    }
    assert!(errors[1] < 0.7 * errors[0], "the per-vertex error shrinks with the tets: {errors:?}");
}

#[test]
fn the_occlusion_is_made_once_per_scene_whatever_the_light_or_method() {
    let scene = ball_over_plate(6);
    let first = frame(&scene, &options(0.4), &Backend::Cpu).stats.occlusion.unwrap();
    let turned = RenderOptions { method: Method::Project, shade: Some(Lighting { light: (40.0, 30.0), shadows: true, ..options(0.4).shade.unwrap() }), ..options(0.4) };
    let again = frame(&scene, &turned, &Backend::Cpu);
    assert_eq!(first.light_ms, again.stats.occlusion.unwrap().light_ms, "the same pass");
    assert!(again.stats.light.is_some(), "the shadows' own pass");
    let wider = frame(&scene, &options(0.6), &Backend::Cpu).stats.occlusion.unwrap();
    assert_ne!(first.light_ms, wider.light_ms, "another radius, another pass");
}

#[cfg(feature = "gpu")]
#[test]
fn the_gpu_occludes_as_the_cpu_does() {
    let Some(backend) = common::gpu_backend() else { return };
    let scene = ball_over_plate(6);
    let (table, _) = scene.table(None, DEFAULT_TOLERANCE).unwrap();
    let caster = Raycaster::new(scene.mesh(), &scene.field).unwrap();
    let starts = caster.occlusion_starts(&|s| scene.tf.extinction(s), slope_step(scene.range));
    let occlusion = Occlusion { radius: 0.4, max_alpha: 1.0 };
    let (gpu, gs) = backend.walk(&caster).unwrap().vertex_occlusion(&caster, &starts, occlusion, &table).unwrap();
    let (cpu, cs) = caster.vertex_occlusion(&starts, occlusion, Integrator::Table(&table));
    let off = gpu.iter().zip(&cpu).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
    assert!(off < 1e-5 && gs.light_lost_rays == 0 && cs.light_lost_rays == 0, "GPU occlusion pass against the CPU's: {off:e}, {gs:?} vs {cs:?}");
    for method in [Method::Raycast, Method::Project] {
        let shadowed = Lighting { shadows: true, light: (0.0, 90.0), ..options(0.4).shade.unwrap() };
        for options in [RenderOptions { method, ..options(0.4) }, RenderOptions { method, shade: Some(shadowed), ..options(0.4) }] {
            let cpu = frame(&scene, &options, &Backend::Cpu).image;
            let d = frame(&scene, &options, &backend).image.diff(&cpu).unwrap();
            // The unlit pictures' bounds (tests/gpu_raycast.rs, tests/gpu_project.rs).
            assert!(d.rmse <= 1e-4 && d.max_abs <= 2.0 / 255.0, "{method:?} {:?}: {d:?}", options.shade);
        }
    }
}

//! The GPU ray caster (shaders/raycast.wgsl) against its CPU twin, on lavapipe in CI: the same
//! picture within RMSE 1e-4 and max 2/255 on every fixture and the real meshes, perspective and
//! orthographic, and zero lost and zero stuck rays on the cases where cell-to-cell walks fail.
//! Images stay small: lavapipe is a software driver.
#![cfg(feature = "gpu")]

mod common;
use common::{field_tf, fixture, flat_tets_scene, gpu, shared_data, table, top_down};
use glam::DVec3;
use tetvr::camera::{Camera, Projection};
use tetvr::gpu::{GpuContext, GpuRaycaster, GpuRenderStats, GpuTable, TableKind};
use tetvr::image::Image;
use tetvr::mesh::generate::{structured_grid, GridSplit};
use tetvr::optics::TransferFunction;
use tetvr::raycast::{Integrator, IsoLayer, RaycastSettings, Raycaster, RenderStats};
use tetvr::{FieldSelection, TetMesh};

/// The bounds every comparison must meet (the ones issue 13 states).
const MAX_RMSE: f64 = 1e-4;
const MAX_ABS: f64 = 2.0 / 255.0;

struct Both {
    cpu: Image,
    cpu_stats: RenderStats,
    gpu: Image,
    gpu_stats: GpuRenderStats,
}

fn render_both(gpu: &GpuContext, mesh: &TetMesh, field: &str, tf: &TransferFunction, camera: &Camera, isos: &[IsoLayer], ert: f64) -> Both {
    let table = table(mesh, field, tf);
    let caster = Raycaster::new(mesh, field).unwrap().with_isosurfaces(isos.to_vec()).unwrap();
    let settings = RaycastSettings { early_termination: ert, ..Default::default() };
    let (cpu, cpu_stats) = caster.render(camera, Integrator::Table(&table), settings.clone(), &|_| {});
    let gpu_caster = GpuRaycaster::new(gpu, &caster).unwrap();
    let (gpu_image, gpu_stats) = gpu_caster.render(camera, &GpuTable::upload(gpu, &table, TableKind::Buffer).unwrap(), settings).unwrap();
    Both { cpu, cpu_stats, gpu: gpu_image, gpu_stats }
}

/// GPU and CPU agree within the stated bounds and neither loses or traps a ray.
fn assert_same_picture(b: &Both, what: &str) {
    let d = b.gpu.diff(&b.cpu).unwrap();
    let g = &b.gpu_stats.render;
    eprintln!("{what}: GPU vs CPU RMSE {:.2e}, max {:.2e} at {:?}; steps GPU {} CPU {}", d.rmse, d.max_abs, d.max_at, g.tet_steps, b.cpu_stats.tet_steps);
    assert_eq!((b.cpu_stats.lost_rays, b.cpu_stats.stuck_rays), (0, 0), "{what}: CPU");
    assert_eq!((g.lost_rays, g.stuck_rays), (0, 0), "{what}: GPU");
    assert_eq!(g.rays, b.cpu_stats.rays);
    assert!(d.rmse <= MAX_RMSE && d.max_abs <= MAX_ABS, "{what}: {d:?}");
}

fn perspective(mesh: &TetMesh, az: f64, el: f64, size: u32) -> Camera {
    Camera::framing(mesh.bounds(), az, el, Projection::Perspective { fov_y_deg: 30.0 }, size, size)
}

fn orthographic(mesh: &TetMesh, az: f64, el: f64, size: u32) -> Camera {
    Camera::framing(mesh.bounds(), az, el, Projection::Orthographic { half_height: 1.0 }, size, size)
}

#[test]
fn every_fixture_gives_the_cpu_picture_perspective_and_orthographic() {
    let Some(gpu) = gpu() else { return };
    for (name, field) in [("sphere.vtu", "wave"), ("torus.vtu", "wave"), ("holed_block.vtu", "wave"), ("nested_shells.vtu", "radius"), ("slivers.vtu", "wave")] {
        let mesh = tetvr::load(&fixture(name), &FieldSelection::Names(vec![field.into()])).unwrap();
        let tf = field_tf(&mesh, field);
        for (az, el) in [(20.0, 30.0), (135.0, -10.0)] {
            for (kind, camera) in [("perspective", perspective(&mesh, az, el, 40)), ("orthographic", orthographic(&mesh, az, el, 40))] {
                let b = render_both(gpu, &mesh, field, &tf, &camera, &[], 0.99);
                assert_eq!(b.gpu_stats.render.convex, name == "sphere.vtu", "{name}");
                assert_same_picture(&b, &format!("{name} {kind} az {az} el {el}"));
            }
        }
    }
}

#[test]
fn isosurfaces_inside_the_volume_match_the_cpu() {
    let Some(gpu) = gpu() else { return };
    let mesh = tetvr::load(&fixture("torus.vtu"), &FieldSelection::Names(vec!["wave".into()])).unwrap();
    let tf = field_tf(&mesh, "wave");
    let isos = [IsoLayer { value: 0.3, color: [0.9, 0.5, 0.1], opacity: 1.0 }, IsoLayer { value: -0.2, color: [0.2, 0.3, 0.9], opacity: 0.4 }];
    let b = render_both(gpu, &mesh, "wave", &tf, &perspective(&mesh, 25.0, 35.0, 40), &isos, 0.99);
    assert_same_picture(&b, "torus with two isosurfaces");
    assert!(b.gpu.pixels.iter().filter(|p| p[3] > 0.9).count() > 100, "the opaque surface shows");
}

#[test]
fn the_real_meshes_give_the_cpu_picture() {
    let Some(gpu) = gpu() else { return };
    let Some(post) = shared_data("post.vtk") else { return };
    let mesh = tetvr::load(&post, &FieldSelection::Names(vec!["Pressure".into()])).unwrap();
    let tf = field_tf(&mesh, "Pressure");
    for (az, el) in [(0.0, 0.0), (30.0, 20.0), (90.0, 90.0)] {
        let b = render_both(gpu, &mesh, "Pressure", &tf, &perspective(&mesh, az, el, 48), &[], 0.99);
        assert_same_picture(&b, &format!("post.vtk az {az} el {el}"));
    }
    let b = render_both(gpu, &mesh, "Pressure", &tf, &orthographic(&mesh, 30.0, 20.0, 48), &[], 0.99);
    assert_same_picture(&b, "post.vtk orthographic");
    let Some(kiefer) = shared_data("kiefer/dataset.vtu") else { return };
    let name = "Equivalent (von-Mises) Stress (psi)";
    let mesh = tetvr::load(&kiefer, &FieldSelection::Names(vec![name.into()])).unwrap();
    let tf = field_tf(&mesh, name);
    for (kind, camera) in [("perspective", perspective(&mesh, 30.0, 20.0, 48)), ("orthographic", orthographic(&mesh, 30.0, 20.0, 48))] {
        let b = render_both(gpu, &mesh, name, &tf, &camera, &[], 0.99);
        assert_same_picture(&b, &format!("kiefer (cell field) {kind}"));
    }
}

#[test]
fn rays_exactly_along_grid_edges_and_through_vertices_are_never_lost() {
    let Some(gpu) = gpu() else { return };
    for split in [GridSplit::Five, GridSplit::Six] {
        let mesh = structured_grid([16, 16, 4], split, |p| (p.x + 2.0 * p.y + 3.0 * p.z) as f32);
        let tf = TransferFunction::new(&[(-3.0, [1.0, 1.0, 1.0])], &[(-3.0, 0.3)], 0.25).unwrap();
        let thickness = 4.0 / 8.0;
        let alpha = 1.0 - (-(-(0.7f64).ln() / 0.25) * thickness).exp();
        // 8 pixels: every ray on a vertical grid edge, through a vertex at every layer; 16: through face
        // diagonals and cube centres.
        for width in [8, 16, 32] {
            let b = render_both(gpu, &mesh, "f", &tf, &top_down(width), &[], 1.0);
            assert_same_picture(&b, &format!("{split:?} top-down {width}"));
            for (i, p) in b.gpu.pixels.iter().enumerate() {
                assert!((p[3] as f64 - alpha).abs() < 1e-4, "{split:?} width {width} pixel {i}: {} vs {alpha}", p[3]);
            }
        }
        // Down the cube diagonal: rays through vertices in every direction at once.
        let cam = Camera::framing(mesh.bounds(), 45.0, 35.264_389_682_754_654, Projection::Orthographic { half_height: 1.0 }, 32, 32);
        assert_same_picture(&render_both(gpu, &mesh, "f", &tf, &cam, &[], 1.0), &format!("{split:?} diagonal"));
    }
}

#[test]
fn a_camera_inside_the_mesh_starts_in_the_tet_around_the_eye() {
    let Some(gpu) = gpu() else { return };
    let mesh = structured_grid([8, 8, 4], GridSplit::Five, |p| (p.x * p.y + p.z) as f32);
    let tf = field_tf(&mesh, "f");
    let eye = DVec3::new(0.1, -0.2, 0.05);
    let camera = Camera { eye, target: eye + DVec3::new(1.0, 0.3, 0.2), up: DVec3::Z, projection: Projection::Perspective { fov_y_deg: 90.0 }, width: 24, height: 24 };
    let b = render_both(gpu, &mesh, "f", &tf, &camera, &[], 0.99);
    assert_same_picture(&b, "eye inside the grid");
    assert!(b.gpu.pixels.iter().all(|p| p[3] > 0.0), "every ray starts inside the mesh");
}

#[test]
fn disjoint_flat_tets_never_trap_a_ray() {
    let Some(gpu) = gpu() else { return };
    let (mesh, tf, camera) = flat_tets_scene();
    let b = render_both(gpu, &mesh, "f", &tf, &camera, &[], 1.0);
    assert_same_picture(&b, "two flat tets");
    assert!(b.gpu_stats.render.tet_steps >= 200, "most rays cross both tets: {:?}", b.gpu_stats.render);
}

#[test]
fn a_mesh_past_the_binding_limit_is_refused_by_name() {
    let Some(mut gpu) = GpuContext::for_tests() else { return };
    let mesh = structured_grid([8, 8, 8], GridSplit::Five, |p| p.x as f32);
    // 2,560 tets: 51,200 bytes of walk cells, past a binding limit lowered to 32 KiB.
    gpu.limits.max_storage_buffer_binding_size = 32 << 10;
    let caster = Raycaster::new(&mesh, "f").unwrap();
    let e = GpuRaycaster::new(&gpu, &caster).err().expect("refused").to_string();
    assert!(e.contains("walk cells") && e.contains("51200 bytes") && e.contains("32768 bytes") && e.contains("max_storage_buffer_binding_size"), "{e}");
}

#[test]
fn a_texture_table_filtered_by_the_sampler_stays_within_the_bounds() {
    let Some(gpu) = gpu() else { return };
    let mesh = tetvr::load(&fixture("holed_block.vtu"), &FieldSelection::Names(vec!["wave".into()])).unwrap();
    let tf = field_tf(&mesh, "wave");
    let table = table(&mesh, "wave", &tf);
    let caster = Raycaster::new(&mesh, "wave").unwrap();
    let camera = perspective(&mesh, 20.0, 30.0, 40);
    let settings = RaycastSettings::default();
    let (cpu, _) = caster.render(&camera, Integrator::Table(&table), settings.clone(), &|_| {});
    let walk = GpuRaycaster::new(gpu, &caster).unwrap();
    for kind in [TableKind::TextureF16, TableKind::TextureF32] {
        let uploaded = match GpuTable::upload(gpu, &table, kind) {
            Ok(t) => t,
            Err(e) => {
                // Only f32 filtering is optional, and the refusal names it.
                assert!(kind == TableKind::TextureF32 && e.to_string().contains("FLOAT32_FILTERABLE"), "{e}");
                continue;
            }
        };
        let (image, stats) = walk.render(&camera, &uploaded, settings.clone()).unwrap();
        assert_eq!(stats.gpu_table, kind.name());
        let d = image.diff(&cpu).unwrap();
        eprintln!("{}: GPU vs CPU RMSE {:.2e}, max {:.2e}", kind.name(), d.rmse, d.max_abs);
        assert_eq!((stats.render.lost_rays, stats.render.stuck_rays), (0, 0));
        assert!(d.rmse <= MAX_RMSE && d.max_abs <= MAX_ABS, "{}: {d:?}", kind.name());
    }
}

#[test]
fn the_context_layers_are_the_cpus_on_the_gpu() {
    use tetvr::optics::context::ContextKind;
    let Some(gpu) = gpu() else { return };
    let mesh = tetvr::load(&fixture("holed_block.vtu"), &FieldSelection::Names(vec!["wave".into()])).unwrap();
    let tf = field_tf(&mesh, "wave");
    let table = table(&mesh, "wave", &tf);
    let camera = perspective(&mesh, 25.0, 35.0, 40);
    let settings = RaycastSettings::default();
    let (plain, _) = Raycaster::new(&mesh, "wave").unwrap().render(&camera, Integrator::Table(&table), settings.clone(), &|_| {});
    for kind in [ContextKind::Surface, ContextKind::Outline] {
        let caster = Raycaster::new(&mesh, "wave").unwrap().with_context(kind);
        let (cpu, cpu_stats) = caster.render(&camera, Integrator::Table(&table), settings.clone(), &|_| {});
        let (image, gpu_stats) = GpuRaycaster::new(gpu, &caster).unwrap().render(&camera, &GpuTable::upload(gpu, &table, TableKind::Buffer).unwrap(), settings.clone()).unwrap();
        assert_same_picture(&Both { cpu: cpu.clone(), cpu_stats, gpu: image, gpu_stats }, &format!("holed block with its context {kind:?}"));
        // The layers are there: the picture differs from the one without them.
        assert!(plain.diff(&cpu).unwrap().max_abs > 0.05, "{kind:?}");
    }
}

#[test]
fn a_table_spaced_by_optical_depth_gives_the_cpu_picture_from_every_table_kind() {
    // An opacity unit of 1/500 of the longest edge: the fitted table's length axis is spaced by
    // depth (a logarithmic coordinate), which the buffer and texture lookups must both follow.
    let Some(gpu) = gpu() else { return };
    let mesh = tetvr::load(&fixture("holed_block.vtu"), &FieldSelection::Names(vec!["wave".into()])).unwrap();
    let (lo, hi) = mesh.field("wave").unwrap().range();
    let (lo, hi) = (lo as f64, hi as f64);
    let tf = TransferFunction::new(&[(lo, [0.2, 0.3, 0.9]), (hi, [0.9, 0.2, 0.1])], &[(lo, 0.02), (hi, 0.3)], mesh.longest_edge() / 500.0).unwrap();
    let table = tetvr::optics::PreintegrationTable::build_within(&tf, (lo, hi), mesh.longest_edge(), 5e-4, 5e-4).unwrap();
    assert!(table.header.length_warp > 0.0, "spaced by depth: {:?}", table.header);
    let caster = Raycaster::new(&mesh, "wave").unwrap();
    let camera = perspective(&mesh, 20.0, 30.0, 40);
    let settings = RaycastSettings { early_termination: 1.0, ..Default::default() };
    let (cpu, _) = caster.render(&camera, Integrator::Table(&table), settings.clone(), &|_| {});
    let walk = GpuRaycaster::new(gpu, &caster).unwrap();
    for kind in [TableKind::Buffer, TableKind::TextureF16, TableKind::TextureF32] {
        let Ok(uploaded) = GpuTable::upload(gpu, &table, kind) else { continue };
        let (image, _) = walk.render(&camera, &uploaded, settings.clone()).unwrap();
        let d = image.diff(&cpu).unwrap();
        eprintln!("{} spaced by depth: GPU vs CPU RMSE {:.2e}, max {:.2e}", kind.name(), d.rmse, d.max_abs);
        assert!(d.rmse <= MAX_RMSE && d.max_abs <= MAX_ABS, "{}: {d:?}", kind.name());
    }
}

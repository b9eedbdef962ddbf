//! The GPU projector (shaders/project.wgsl) against its CPU twin, on lavapipe in CI: the same
//! picture within RMSE 1e-4 and max 2/255 on every fixture, the real meshes, a grid whose pixel
//! centres lie exactly on edges and faces, a camera inside the mesh (tets across the near plane),
//! and the same visibility statistics (an MPVO order is the CPU's; a centroid order, sorted on the
//! device, gives the CPU's conflict count). Images stay small.
#![cfg(feature = "gpu")]

mod common;
use common::{field_tf, fixture, gpu, shared_data, table};
use glam::DVec3;
use tetvr::camera::{Camera, Projection};
use tetvr::gpu::{GpuContext, GpuProjector, GpuTable, TableKind};
use tetvr::mesh::generate::{structured_grid, GridSplit};
use tetvr::optics::shading::Shading;
use tetvr::optics::Integrator;
use tetvr::project::{Interpolation, ProjectSettings, Projector, VisibilitySort};
use tetvr::raycast::LightSource;
use tetvr::{FieldSelection, TetMesh};

const MAX_RMSE: f64 = 1e-4;
const MAX_ABS: f64 = 2.0 / 255.0;


/// Project on both backends with the same table and settings; assert the same picture and counts.
fn assert_same(gpu: &GpuContext, mesh: &TetMesh, field: &str, camera: &Camera, sort: VisibilitySort, settings: ProjectSettings, what: &str) {
    assert_same_projection(gpu, Projector::new(mesh, field, sort).unwrap(), camera, settings, what);
}

/// The same for `projector` (its mesh, field, order and layers); returns the CPU's picture.
fn assert_same_projection(gpu: &GpuContext, projector: Projector, camera: &Camera, settings: ProjectSettings, what: &str) -> tetvr::image::Image {
    let (mesh, field) = (projector.mesh(), projector.field().name.as_str());
    let sort = projector.sort();
    let tf = field_tf(mesh, field);
    let table = table(mesh, field, &tf);
    let projector = projector.with_conflict_count().unwrap();
    let (cpu, cs) = projector.render(camera, Integrator::Table(&table), settings.clone(), &|_| {});
    let (image, gs) = GpuProjector::new(gpu, &projector).unwrap().render(&projector, camera, &GpuTable::upload(gpu, &table, TableKind::Buffer).unwrap(), settings).unwrap();
    let d = image.diff(&cpu).unwrap();
    let g = &gs.project;
    eprintln!("{what}: GPU vs CPU RMSE {:.2e}, max {:.2e} at {:?}; fragments GPU {} CPU {}", d.rmse, d.max_abs, d.max_at, g.fragments, cs.fragments);
    assert!(d.rmse <= MAX_RMSE && d.max_abs <= MAX_ABS, "{what}: {d:?}");
    assert_eq!((g.three_triangle_tets, g.four_triangle_tets, g.clipped_tets, g.culled_tets, g.empty_tets), (cs.three_triangle_tets, cs.four_triangle_tets, cs.clipped_tets, cs.culled_tets, cs.empty_tets), "{what}: tet classes");
    let expected_sort = if sort == VisibilitySort::Centroid { "gpu" } else { "cpu" };
    assert_eq!(gs.sorted_on, expected_sort, "{what}: where the order was sorted");
    assert_eq!((g.order.cycle_breaks, g.order.order_conflicts, g.order.gap_constraints), (cs.order.cycle_breaks, cs.order.order_conflicts, cs.order.gap_constraints), "{what}: the order is the CPU's");
    let (a, b) = (g.fragments as f64, cs.fragments as f64);
    assert!((a - b).abs() <= 1e-3 * b + 4.0, "{what}: fragments GPU {a} CPU {b}");
    cpu
}

#[test]
fn every_fixture_gives_the_cpu_projection_with_both_orders() {
    let Some(gpu) = gpu() else { return };
    for (name, field) in [("sphere.vtu", "wave"), ("torus.vtu", "wave"), ("holed_block.vtu", "wave"), ("nested_shells.vtu", "radius"), ("slivers.vtu", "wave"), ("sphere.vtu", "centroid_x")] {
        let mesh = tetvr::load(&fixture(name), &FieldSelection::Names(vec![field.into()])).unwrap();
        for (az, el, projection) in [(20.0, 30.0, Projection::Perspective { fov_y_deg: 30.0 }), (135.0, -10.0, Projection::Orthographic { half_height: 1.2 })] {
            let camera = Camera::framing(mesh.bounds(), az, el, projection, 40, 40);
            for sort in [VisibilitySort::Mpvo, VisibilitySort::Centroid] {
                assert_same(gpu, &mesh, field, &camera, sort, ProjectSettings::default(), &format!("{name} {field} az {az} {sort:?}"));
            }
        }
    }
}

#[test]
fn shared_edges_tile_the_screen_on_the_gpu_with_the_analytic_opacity() {
    // A constant field on [-1, 1]^3 in cubes of 1/4 seen top-down, 16 pixels: every pixel centre lies
    // on a vertical grid edge and face (the worst case for a fill rule), each pixel exactly once.
    let Some(gpu) = gpu() else { return };
    for split in [GridSplit::Five, GridSplit::Six] {
        let mesh = structured_grid([8, 8, 8], split, |_| 1.0);
        let tf = tetvr::optics::TransferFunction::new(&[(0.0, [1.0, 1.0, 1.0])], &[(0.0, 0.5)], 1.0).unwrap();
        let table = tetvr::optics::PreintegrationTable::build(&tf, (0.0, 2.0), mesh.longest_edge(), Default::default()).unwrap();
        let top = Camera { eye: DVec3::new(0.0, 0.0, 5.0), target: DVec3::ZERO, up: DVec3::Y, projection: Projection::Orthographic { half_height: 1.0 }, width: 16, height: 16 };
        let projector = Projector::new(&mesh, "f", VisibilitySort::Mpvo).unwrap();
        let settings = ProjectSettings { early_termination: 1.0, ..Default::default() };
        let (image, _) = GpuProjector::new(gpu, &projector).unwrap().render(&projector, &top, &GpuTable::upload(gpu, &table, TableKind::Buffer).unwrap(), settings.clone()).unwrap();
        let alpha = 1.0 - 0.25f64;
        for (i, p) in image.pixels.iter().enumerate() {
            assert!((p[3] as f64 - alpha).abs() < 1e-5, "{split:?} pixel {i}: {} vs {alpha}", p[3]);
        }
        // With shadows every tet takes the lit path's lookups (more loop iterations toward lavapipe's
        // limit, project.wgsl's pass_slice): a flat field is lit by the ambient and half the
        // direct light (the ambient light at 0.8 of its occlusion), and no fragment may be lost.
        let shading = Shading { light: DVec3::Z, ambient: 0.2, diffuse: 0.8, specular: 0.0, shininess: 1.0, full_gradient: 1.0 };
        let shadowed = ProjectSettings { shading: Some(shading), light: LightSource::PerVertex(std::sync::Arc::new(vec![[0.5, 0.8]; mesh.point_count()])), ..settings };
        let lit_table = table.with_light_weights(&tf);
        let (image, _) = GpuProjector::new(gpu, &projector).unwrap().render(&projector, &top, &GpuTable::upload(gpu, &lit_table, TableKind::Buffer).unwrap(), shadowed).unwrap();
        for (i, p) in image.pixels.iter().enumerate() {
            let rgb = alpha * (0.2 * 0.8 + 0.8 * 0.5);
            assert!((p[3] as f64 - alpha).abs() < 1e-5 && (p[0] as f64 - rgb).abs() < 1e-5, "{split:?} shadowed pixel {i}: {p:?} vs {rgb}, {alpha}");
        }
    }
}

#[test]
fn a_camera_inside_the_mesh_and_the_cyclic_sticks_give_the_cpus_picture() {
    let Some(gpu) = gpu() else { return };
    let grid = structured_grid([10, 10, 10], GridSplit::Five, |p| (p.x + 0.5 * p.y * p.y + p.z) as f32);
    let eye = DVec3::new(0.13, -0.27, 0.05);
    let inside = Camera { eye, target: eye + DVec3::new(1.0, 0.4, -0.3), up: DVec3::Z, projection: Projection::Perspective { fov_y_deg: 100.0 }, width: 40, height: 40 };
    assert_same(gpu, &grid, "f", &inside, VisibilitySort::Mpvo, ProjectSettings::default(), "grid from inside");
    let sticks = tetvr::stability::cases::three_sticks();
    let top = Camera { eye: DVec3::new(0.0, 0.0, 10.0), target: DVec3::ZERO, up: DVec3::Y, projection: Projection::Orthographic { half_height: 3.0 }, width: 96, height: 96 };
    assert_same(gpu, &sticks, "f", &top, VisibilitySort::Mpvo, ProjectSettings::default(), "cyclic sticks");
    let linear = ProjectSettings { interpolation: Interpolation::Linear, ..Default::default() };
    assert_same(gpu, &grid, "f", &Camera::framing(grid.bounds(), 30.0, 20.0, Projection::Perspective { fov_y_deg: 40.0 }, 40, 40), VisibilitySort::Mpvo, linear, "linear interpolation");
}

/// The centroid order sorted on the device (many sort blocks) and the tile lists binned there, with
/// workgroups split over rows as past 65535 per dimension (the limit lowered to 5 here).
#[test]
fn a_centroid_order_sorted_on_the_gpu_is_the_cpus_with_dispatches_split_over_rows() {
    if gpu().is_none() {
        return;
    }
    let Some(mut gpu) = GpuContext::for_tests() else { return };
    gpu.limits.max_compute_workgroups_per_dimension = 5;
    let grid = structured_grid([18, 18, 18], GridSplit::Five, |p| (p.x * p.y + (3.0 * p.z).sin()) as f32);
    assert!(grid.tet_count() > 25_000);
    for (az, projection) in [(25.0, Projection::Perspective { fov_y_deg: 35.0 }), (200.0, Projection::Orthographic { half_height: 1.0 })] {
        let camera = Camera::framing(grid.bounds(), az, 35.0, projection, 48, 40);
        assert_same(&gpu, &grid, "f", &camera, VisibilitySort::Centroid, ProjectSettings::default(), &format!("grid centroid az {az}"));
        assert_same(&gpu, &grid, "f", &camera, VisibilitySort::Mpvo, ProjectSettings::default(), &format!("grid MPVO az {az}"));
    }
}

#[test]
fn the_real_meshes_give_the_cpus_projection() {
    let Some(gpu) = gpu() else { return };
    for (file, field) in [("post.vtk", "Pressure"), ("kiefer/dataset.vtu", "Equivalent (von-Mises) Stress (psi)")] {
        let Some(path) = shared_data(file) else { return };
        let mesh = tetvr::load(&path, &FieldSelection::Names(vec![field.into()])).unwrap();
        let camera = Camera::framing(mesh.bounds(), 30.0, 20.0, Projection::Perspective { fov_y_deg: 30.0 }, 48, 48);
        assert_same(gpu, &mesh, field, &camera, VisibilitySort::Mpvo, ProjectSettings::default(), file);
    }
}

#[test]
fn isosurfaces_in_the_volume_are_the_cpus_from_every_side() {
    let Some(gpu) = gpu() else { return };
    // The torus (non-convex) with three surfaces, and a grid's nested shells seen through each other.
    let torus = tetvr::load(&fixture("torus.vtu"), &FieldSelection::Names(vec!["wave".into()])).unwrap();
    let grid = structured_grid([6, 6, 6], GridSplit::Five, |p| p.length() as f32);
    for (name, mesh, field, values) in [("torus", &torus, "wave", vec![-0.3f64, 0.0, 0.4]), ("shells", &grid, "f", vec![0.5, 0.9])] {
        let range = mesh.field(field).unwrap().range();
        let isos: Vec<tetvr::optics::IsoLayer> = values.iter().enumerate().map(|(k, &v)| tetvr::optics::IsoLayer { value: v.max(range.0 as f64 + 1e-3).min(range.1 as f64 - 1e-3), color: [[0.9, 0.4, 0.1], [0.2, 0.5, 0.9], [0.3, 0.8, 0.3]][k], opacity: 0.5 }).collect();
        let tf = field_tf(mesh, field);
        let table = table(mesh, field, &tf);
        let projector = Projector::new(mesh, field, VisibilitySort::Mpvo).unwrap().with_isosurfaces(isos).unwrap();
        let upload = GpuTable::upload(gpu, &table, TableKind::Buffer).unwrap();
        for (az, el) in [(20.0, 30.0), (200.0, -40.0)] {
            let camera = Camera::framing(mesh.bounds(), az, el, Projection::Perspective { fov_y_deg: 30.0 }, 40, 40);
            let (cpu, _) = projector.render(&camera, Integrator::Table(&table), ProjectSettings::default(), &|_| {});
            let (image, _) = GpuProjector::new(gpu, &projector).unwrap().render(&projector, &camera, &upload, ProjectSettings::default()).unwrap();
            let d = image.diff(&cpu).unwrap();
            eprintln!("{name} az {az}: isosurfaces GPU vs CPU {d:?}");
            assert!(d.rmse <= MAX_RMSE && d.max_abs <= MAX_ABS, "{name} az {az}: {d:?}");
        }
    }
}

#[test]
fn the_context_layers_are_the_cpus_on_the_gpu() {
    // The holed block (non-convex: its hole's faces are seen from both sides) from outside in both
    // projections, a grid from inside and from inside its top layer (boundary tets across the near
    // plane: the clipped path leaves them by their top faces) and the cyclic sticks (every cell on
    // the boundary and in the cycle), with the surface and the outline.
    use tetvr::optics::context::ContextKind;
    let Some(gpu) = gpu() else { return };
    let block = tetvr::load(&fixture("holed_block.vtu"), &FieldSelection::Names(vec!["wave".into()])).unwrap();
    let grid = structured_grid([6, 6, 6], GridSplit::Five, |p| (p.x + 0.5 * p.y * p.y + p.z) as f32);
    let sticks = tetvr::stability::cases::three_sticks();
    let eye = DVec3::new(0.13, -0.27, 0.05);
    let top = DVec3::new(0.13, -0.27, 0.9);
    let views = [
        (&block, "wave", Camera::framing(block.bounds(), 25.0, 35.0, Projection::Perspective { fov_y_deg: 30.0 }, 48, 48), "holed block"),
        (&block, "wave", Camera::framing(block.bounds(), 160.0, -20.0, Projection::Orthographic { half_height: 1.2 }, 48, 48), "holed block, orthographic"),
        (&grid, "f", Camera { eye, target: eye + DVec3::new(1.0, 0.4, -0.3), up: DVec3::Z, projection: Projection::Perspective { fov_y_deg: 100.0 }, width: 40, height: 40 }, "grid from inside"),
        (&grid, "f", Camera { eye: top, target: top + DVec3::new(1.0, 0.4, 0.3), up: DVec3::Z, projection: Projection::Perspective { fov_y_deg: 100.0 }, width: 40, height: 40 }, "grid from inside its top layer"),
        (&sticks, "f", Camera { eye: DVec3::new(0.0, 0.0, 10.0), target: DVec3::ZERO, up: DVec3::Y, projection: Projection::Orthographic { half_height: 3.0 }, width: 48, height: 48 }, "cyclic sticks"),
    ];
    for (mesh, field, camera, name) in views {
        let tf = field_tf(mesh, field);
        let (plain, _) = Projector::new(mesh, field, VisibilitySort::Mpvo).unwrap().render(&camera, Integrator::Table(&table(mesh, field, &tf)), ProjectSettings::default(), &|_| {});
        for kind in [ContextKind::Surface, ContextKind::Outline] {
            let projector = Projector::new(mesh, field, VisibilitySort::Mpvo).unwrap().with_context(kind).unwrap();
            let cpu = assert_same_projection(gpu, projector, &camera, ProjectSettings::default(), &format!("{name}, {kind:?}"));
            // The layers are there: the CPU's picture differs from the one without them.
            assert!(plain.diff(&cpu).unwrap().max_abs > 0.02, "{name}, {kind:?}: no layer drawn");
        }
    }
}

#[test]
fn a_visibility_cycle_composites_in_ray_order_as_on_the_cpu() {
    // Three sticks each over the next: no order exists; both backends sort the cycle's crossings
    // per pixel, from above and from below, and draw the ray caster's picture.
    let Some(gpu) = gpu() else { return };
    let mesh = tetvr::stability::cases::three_sticks();
    for z in [10.0, -10.0] {
        let camera = Camera { eye: DVec3::new(0.0, 0.0, z), target: DVec3::ZERO, up: DVec3::Y, projection: Projection::Orthographic { half_height: 3.0 }, width: 96, height: 96 };
        assert_same(gpu, &mesh, "f", &camera, VisibilitySort::Mpvo, ProjectSettings { early_termination: 1.0, ..Default::default() }, &format!("cyclic sticks from z = {z}"));
        let tf = field_tf(&mesh, "f");
        let projector = Projector::new(&mesh, "f", VisibilitySort::Mpvo).unwrap();
        let (image, stats) = GpuProjector::new(gpu, &projector).unwrap().render(&projector, &camera, &GpuTable::upload(gpu, &table(&mesh, "f", &tf), TableKind::Buffer).unwrap(), ProjectSettings { early_termination: 1.0, ..Default::default() }).unwrap();
        let caster = tetvr::raycast::Raycaster::new(&mesh, "f").unwrap();
        let (cast, _) = caster.render(&camera, Integrator::Exact(&tf), tetvr::raycast::RaycastSettings { early_termination: 1.0, ..Default::default() }, &|_| {});
        let d = image.diff(&cast).unwrap();
        assert_eq!((stats.project.order.cycle_blocks, stats.project.order.cycle_breaks), (1, 0), "z = {z}");
        assert!(d.max_abs < 2e-3, "z = {z}: {d:?}");
    }
}

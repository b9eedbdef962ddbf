//! Cell projection against the ray caster and the f64 reference, and on the cases where projection
//! fails: cracks along shared edges, non-convex meshes (gaps), visibility cycles, cells crossing the
//! near plane, and strong perspective.

mod common;
use common::{field_tf, fixture};
use glam::DVec3;
use tetvr::camera::{Camera, Projection};
use tetvr::image::Image;
use tetvr::mesh::generate::{structured_grid, GridSplit};
use tetvr::optics::preintegration::TableSize;
use tetvr::optics::{Integrator, PreintegrationTable, TransferFunction};
use tetvr::project::{Interpolation, ProjectSettings, ProjectStats, Projector, VisibilitySort};
use tetvr::raycast::{RaycastSettings, Raycaster};
use tetvr::{FieldSelection, TetMesh};

fn quiet(_: u64) {}

fn project(mesh: &TetMesh, field: &str, camera: &Camera, integrator: Integrator, sort: VisibilitySort, interpolation: Interpolation) -> (Image, ProjectStats) {
    let projector = Projector::new(mesh, field, sort).unwrap().with_conflict_count().unwrap();
    projector.render(camera, integrator, ProjectSettings { interpolation, early_termination: 1.0, shading: None, light: Default::default() }, &quiet)
}

fn mpvo(mesh: &TetMesh, field: &str, camera: &Camera, integrator: Integrator) -> (Image, ProjectStats) {
    project(mesh, field, camera, integrator, VisibilitySort::Mpvo, Interpolation::Perspective)
}

fn raycast(mesh: &TetMesh, field: &str, camera: &Camera, integrator: Integrator) -> Image {
    let caster = Raycaster::new(mesh, field).unwrap();
    let (image, stats) = caster.render(camera, integrator, RaycastSettings { early_termination: 1.0, ..Default::default() }, &quiet);
    assert_eq!((stats.lost_rays, stats.stuck_rays), (0, 0));
    image
}

fn load(name: &str, field: &str) -> TetMesh {
    tetvr::load(&fixture(name), &FieldSelection::Names(vec![field.into()])).unwrap()
}

#[test]
fn projection_matches_the_ray_caster_and_the_reference_on_the_fixtures() {
    // With an exact order, projection composites the same segments as the ray caster: the same table
    // gives the same picture to rounding; against the f64 reference both carry the table's error.
    for (name, field) in [("sphere.vtu", "wave"), ("torus.vtu", "wave"), ("holed_block.vtu", "wave"), ("nested_shells.vtu", "radius"), ("slivers.vtu", "wave")] {
        let mesh = load(name, field);
        let tf = field_tf(&mesh, field);
        let (lo, hi) = mesh.field(field).unwrap().range();
        let table = PreintegrationTable::build(&tf, (lo as f64, hi as f64), mesh.longest_edge(), TableSize::default()).unwrap();
        for (az, el) in [(20.0, 30.0), (0.0, 90.0), (135.0, -10.0)] {
            let camera = Camera::framing(mesh.bounds(), az, el, Projection::Perspective { fov_y_deg: 30.0 }, 64, 64);
            let reference = raycast(&mesh, field, &camera, Integrator::Exact(&tf));
            let cast = raycast(&mesh, field, &camera, Integrator::Table(&table));
            let (projected, stats) = mpvo(&mesh, field, &camera, Integrator::Table(&table));
            let to_cast = projected.diff(&cast).unwrap();
            let to_reference = projected.diff(&reference).unwrap();
            eprintln!("{name} az {az} el {el}: vs ray caster {:.1e} (max {:.1e}), vs reference {:.1e}; {stats:?}", to_cast.rmse, to_cast.max_abs, to_reference.rmse);
            assert!(to_cast.rmse < 2e-5 && to_cast.max_abs < 2e-3, "{name} az {az} el {el}: {to_cast:?}");
            assert!(to_reference.rmse < 2e-3, "{name} az {az} el {el}: {to_reference:?}");
            assert_eq!((stats.order.cycle_breaks, stats.order.order_conflicts), (0, Some(0)), "{name}");
        }
    }
}

#[test]
fn mpvo_orders_non_convex_meshes_exactly_where_the_centroid_sort_does_not() {
    // Nested shells: rays leave the outer shell, cross the gap and enter the inner one (and back).
    let mesh = load("nested_shells.vtu", "radius");
    let tf = field_tf(&mesh, "radius");
    let camera = Camera::framing(mesh.bounds(), 20.0, 30.0, Projection::Perspective { fov_y_deg: 30.0 }, 96, 96);
    let reference = raycast(&mesh, "radius", &camera, Integrator::Exact(&tf));
    let (exact, stats) = mpvo(&mesh, "radius", &camera, Integrator::Exact(&tf));
    let (centroid, centroid_stats) = project(&mesh, "radius", &camera, Integrator::Exact(&tf), VisibilitySort::Centroid, Interpolation::Perspective);
    let (e, c) = (exact.diff(&reference).unwrap(), centroid.diff(&reference).unwrap());
    eprintln!("MPVO {e:?} {stats:?}\ncentroid {c:?} {centroid_stats:?}");
    assert!(stats.order.gap_constraints > 0, "the gap between the shells must be ordered");
    assert!(e.rmse < 1e-5, "MPVO with gap constraints is exact: {e:?}");
    assert!(centroid_stats.order.order_conflicts.unwrap() > 0);
    assert!(c.rmse > 20.0 * e.rmse && c.max_abs > 0.01, "the centroid sort misorders visible cells: {c:?} vs {e:?}");
}

/// 1 - exp(-tau L) for a constant field: every pixel's opacity says how much length it integrated.
fn constant_box(split: GridSplit) -> (TetMesh, TransferFunction, f64) {
    let mesh = structured_grid([8, 8, 8], split, |_| 1.0);
    let tf = TransferFunction::new(&[(0.0, [1.0, 1.0, 1.0])], &[(0.0, 0.5)], 1.0).unwrap();
    (mesh, tf, -(0.5f64).ln())
}

#[test]
fn shared_edges_tile_the_screen_without_cracks_or_double_counting() {
    for split in [GridSplit::Five, GridSplit::Six] {
        let (mesh, tf, tau) = constant_box(split);
        // The grid spans [-1, 1]^3 in cubes of 1/4: a 16-pixel top-down orthographic view puts every pixel
        // centre on a vertical grid edge and face (the worst case for a fill rule); then oblique views.
        let top = Camera { eye: DVec3::new(0.0, 0.0, 5.0), target: DVec3::ZERO, up: DVec3::Y, projection: Projection::Orthographic { half_height: 1.0 }, width: 16, height: 16 };
        let (image, stats) = mpvo(&mesh, "f", &top, Integrator::Exact(&tf));
        let alpha = 1.0 - (-tau * 2.0).exp();
        for (i, p) in image.pixels.iter().enumerate() {
            assert!((p[3] as f64 - alpha).abs() < 1e-5, "{split:?} top-down pixel {i}: {} vs {alpha}", p[3]);
        }
        assert!(stats.degenerate_tets > 0, "an axis view sees faces edge-on");
        // (The eye must not lie in a plane of mesh faces: see `a_plane_of_faces_seen_exactly_edge_on`.)
        for (az, el, projection) in [(30.0, 20.0, Projection::Perspective { fov_y_deg: 30.0 }), (45.0, 35.264_389_682_754_654, Projection::Orthographic { half_height: 1.0 }), (0.0, 0.0, Projection::Orthographic { half_height: 1.0 }), (10.0, 5.0, Projection::Perspective { fov_y_deg: 40.0 })] {
            let camera = Camera::framing(mesh.bounds(), az, el, projection, 80, 80);
            let (image, _) = mpvo(&mesh, "f", &camera, Integrator::Exact(&tf));
            let cast = raycast(&mesh, "f", &camera, Integrator::Exact(&tf));
            let d = image.diff(&cast).unwrap();
            assert!(d.max_abs < 1e-5, "{split:?} az {az} el {el}: {d:?}");
        }
    }
}

#[test]
fn a_plane_of_faces_seen_exactly_edge_on_is_the_known_limit() {
    // The eye in the 6-split grid's diagonal plane x + z = 0: pixel rays on the screen diagonal run inside
    // faces of that plane, where tets on both sides meet in T-junctions. The ray caster resolves this
    // exactly (symbolic perturbation); projection's 2D coverage sees nearly collinear edges rounded
    // differently and can count such a ray's chord twice or not at all: the error stays on that line.
    let (mesh, tf, _) = constant_box(GridSplit::Six);
    let camera = Camera::framing(mesh.bounds(), 0.0, 0.0, Projection::Perspective { fov_y_deg: 40.0 }, 80, 80);
    let (image, _) = mpvo(&mesh, "f", &camera, Integrator::Exact(&tf));
    let cast = raycast(&mesh, "f", &camera, Integrator::Exact(&tf));
    let off_line = image.pixels.iter().zip(&cast.pixels).enumerate().filter(|(i, (a, b))| (i % 80 + i / 80).abs_diff(79) > 1 && (a[3] - b[3]).abs() > 1e-5).count();
    assert_eq!(off_line, 0, "away from the edge-on plane's line the picture is exact");
    let d = image.diff(&cast).unwrap();
    eprintln!("edge-on plane: {d:?}");
    assert!(d.max_abs < 0.1, "{d:?}");
}

#[test]
fn a_camera_inside_the_mesh_sees_what_the_ray_caster_sees() {
    // Cells around the eye cross the near plane: they are clipped exactly, per pixel, from the eye on.
    let mesh = structured_grid([10, 10, 10], GridSplit::Five, |p| (p.x + 0.5 * p.y * p.y + p.z) as f32);
    let tf = field_tf(&mesh, "f");
    for eye in [DVec3::new(0.13, -0.27, 0.05), DVec3::new(0.2, 0.2, 0.2)] {
        let camera = Camera { eye, target: eye + DVec3::new(1.0, 0.4, -0.3), up: DVec3::Z, projection: Projection::Perspective { fov_y_deg: 100.0 }, width: 48, height: 48 };
        let (image, stats) = mpvo(&mesh, "f", &camera, Integrator::Exact(&tf));
        let cast = raycast(&mesh, "f", &camera, Integrator::Exact(&tf));
        let d = image.diff(&cast).unwrap();
        eprintln!("eye {eye}: {d:?}, {} clipped, {} culled", stats.clipped_tets, stats.culled_tets);
        assert!(stats.clipped_tets > 0 && stats.culled_tets > 0);
        assert!(d.rmse < 1e-5 && d.max_abs < 1e-3, "eye {eye}: {d:?}");
    }
}

#[test]
fn a_visibility_cycle_is_found_reported_and_drawn_exactly() {
    let mesh = tetvr::stability::cases::three_sticks();
    let tf = TransferFunction::new(&[(0.0, [1.0, 0.0, 0.0]), (1.0, [0.0, 1.0, 0.0]), (2.0, [0.0, 0.0, 1.0])], &[(0.0, 0.9)], 0.1).unwrap();
    let camera = Camera { eye: DVec3::new(0.0, 0.0, 10.0), target: DVec3::ZERO, up: DVec3::Y, projection: Projection::Orthographic { half_height: 3.0 }, width: 96, height: 96 };
    let (image, stats) = mpvo(&mesh, "f", &camera, Integrator::Exact(&tf));
    let reference = raycast(&mesh, "f", &camera, Integrator::Exact(&tf));
    let d = image.diff(&reference).unwrap();
    eprintln!("{stats:?} {d:?}");
    assert_eq!(stats.order.gap_constraints, 3, "each crossing orders one pair");
    assert_eq!((stats.order.cycle_cells, stats.order.cycle_blocks, stats.order.cycle_breaks), (3, 1, 0));
    assert_eq!(stats.order.order_conflicts, Some(0));
    // Each crossing composites its two sticks in the order its pixels' rays meet them: the picture
    // is the ray caster's to rounding (it was 0.59 off at the crossing whose relation was broken).
    assert!(d.max_abs < 1e-5, "{d:?}");
    // The same two sticks seen from below cross the other way round: still exact.
    let below = Camera { eye: DVec3::new(0.0, 0.0, -10.0), ..camera };
    let (image, stats) = mpvo(&mesh, "f", &below, Integrator::Exact(&tf));
    let d = image.diff(&raycast(&mesh, "f", &below, Integrator::Exact(&tf))).unwrap();
    assert_eq!(stats.order.cycle_blocks, 1);
    assert!(d.max_abs < 1e-5, "from below: {d:?}");
}

#[test]
fn perspective_correct_interpolation_is_exact_where_linear_interpolation_is_visibly_wrong() {
    // Two big tets reaching from near the eye far away, the field changing with depth, a 100 degree view.
    let points = [[-1.0, -1.0, 0.3], [1.0, -1.0, 0.3], [0.0, 1.0, 0.3], [0.0, 0.0, 6.0], [0.2, 0.1, -4.0]];
    let tets = vec![[0, 1, 2, 3], [0, 1, 2, 4]];
    let values = points.iter().map(|p| p[2] as f32).collect();
    let field = tetvr::Field { name: "depth".into(), association: tetvr::Association::Point, components: 1, values };
    let mesh = TetMesh::from_tets(&points, tets, vec![field]).unwrap();
    let tf = TransferFunction::new(&[(-4.0, [0.0, 0.0, 1.0]), (1.0, [1.0, 1.0, 0.0]), (6.0, [1.0, 0.0, 0.0])], &[(-4.0, 0.1), (6.0, 0.6)], 4.0).unwrap();
    let camera = Camera { eye: DVec3::new(0.1, -0.2, 7.0), target: DVec3::new(0.0, 0.0, 0.0), up: DVec3::Y, projection: Projection::Perspective { fov_y_deg: 100.0 }, width: 64, height: 64 };
    let reference = raycast(&mesh, "depth", &camera, Integrator::Exact(&tf));
    let (perspective, _) = project(&mesh, "depth", &camera, Integrator::Exact(&tf), VisibilitySort::Mpvo, Interpolation::Perspective);
    let (linear, _) = project(&mesh, "depth", &camera, Integrator::Exact(&tf), VisibilitySort::Mpvo, Interpolation::Linear);
    let (p, l) = (perspective.diff(&reference).unwrap(), linear.diff(&reference).unwrap());
    eprintln!("perspective {p:?}\nlinear {l:?}");
    assert!(p.max_abs < 1e-4, "{p:?}");
    assert!(l.max_abs > 0.05 && l.rmse > 100.0 * p.rmse, "{l:?}");
}

#[test]
fn isosurfaces_inside_the_volume_match_the_ray_caster() {
    use tetvr::optics::IsoLayer;
    let mesh = load("torus.vtu", "wave");
    let tf = field_tf(&mesh, "wave");
    let isos = vec![IsoLayer { value: 0.3, color: [0.9, 0.5, 0.1], opacity: 0.7 }, IsoLayer { value: -0.4, color: [0.2, 0.4, 0.9], opacity: 1.0 }];
    let camera = Camera::framing(mesh.bounds(), 25.0, 35.0, Projection::Perspective { fov_y_deg: 30.0 }, 64, 64);
    let caster = Raycaster::new(&mesh, "wave").unwrap().with_isosurfaces(isos.clone()).unwrap();
    let (cast, _) = caster.render(&camera, Integrator::Exact(&tf), RaycastSettings { early_termination: 1.0, ..Default::default() }, &quiet);
    let projector = Projector::new(&mesh, "wave", VisibilitySort::Mpvo).unwrap().with_isosurfaces(isos).unwrap();
    let (projected, _) = projector.render(&camera, Integrator::Exact(&tf), ProjectSettings { interpolation: Interpolation::Perspective, early_termination: 1.0, shading: None, light: Default::default() }, &quiet);
    let plain = raycast(&mesh, "wave", &camera, Integrator::Exact(&tf));
    let (d, surfaces) = (projected.diff(&cast).unwrap(), cast.diff(&plain).unwrap());
    eprintln!("isosurfaces: projection vs ray caster {d:?}; surfaces vs none {surfaces:?}");
    assert!(surfaces.max_abs > 0.1, "the surfaces show: {surfaces:?}");
    assert!(d.rmse < 1e-4 && d.max_abs < 1e-2, "{d:?}");
}

#[test]
fn stats_account_for_every_tet() {
    let mesh = load("torus.vtu", "wave");
    let tf = field_tf(&mesh, "wave");
    let camera = Camera::framing(mesh.bounds(), 10.0, 60.0, Projection::Perspective { fov_y_deg: 30.0 }, 48, 48);
    let (_, s) = mpvo(&mesh, "wave", &camera, Integrator::Exact(&tf));
    let classified = s.three_triangle_tets + s.four_triangle_tets + s.flat_tets;
    assert_eq!(classified + s.empty_tets + s.clipped_tets + s.culled_tets, s.tets, "{s:?}");
    assert!(s.fragments > 0 && s.bytes_per_tet > 0.0 && s.order.sort_ms >= 0.0);
}

#[test]
fn the_context_layers_match_the_ray_caster_from_outside_and_from_inside_the_mesh() {
    // The holed block (non-convex: rays cross the boundary up to four times; sharp edges) from outside,
    // and a grid seen from an eye inside it (boundary tets across the near plane, drawn per pixel).
    use tetvr::optics::context::ContextKind;
    let block = load("holed_block.vtu", "wave");
    let grid = structured_grid([6, 6, 6], GridSplit::Five, |p| (p.x + p.y * p.z) as f32);
    let outside = Camera::framing(block.bounds(), 25.0, 35.0, Projection::Perspective { fov_y_deg: 30.0 }, 64, 64);
    let eye = DVec3::new(0.9, 0.1, -0.2);
    let inside = Camera { eye, target: eye + DVec3::new(-1.0, 0.3, 0.2), up: DVec3::Z, projection: Projection::Perspective { fov_y_deg: 90.0 }, width: 48, height: 48 };
    for (mesh, field, camera, what) in [(&block, "wave", &outside, "holed block"), (&grid, "f", &inside, "grid from inside")] {
        let tf = field_tf(mesh, field);
        let settings = RaycastSettings { early_termination: 1.0, ..Default::default() };
        let plain = raycast(mesh, field, camera, Integrator::Exact(&tf));
        for kind in [ContextKind::Surface, ContextKind::Outline] {
            let (cast, _) = Raycaster::new(mesh, field).unwrap().with_context(kind).render(camera, Integrator::Exact(&tf), settings.clone(), &quiet);
            let projector = Projector::new(mesh, field, VisibilitySort::Mpvo).unwrap().with_context(kind).unwrap();
            let (projected, stats) = projector.render(camera, Integrator::Exact(&tf), ProjectSettings { interpolation: Interpolation::Perspective, early_termination: 1.0, shading: None, light: Default::default() }, &quiet);
            let (d, layers) = (projected.diff(&cast).unwrap(), cast.diff(&plain).unwrap());
            eprintln!("{what} {kind:?}: projection vs ray caster {d:?}; layers vs none {layers:?}; {} clipped", stats.clipped_tets);
            assert!(layers.max_abs > 0.05, "{what} {kind:?}: the layer shows: {layers:?}");
            assert!(d.rmse < 1e-6 && d.max_abs < 1e-5, "{what} {kind:?}: {d:?}");
        }
    }
}

#[test]
fn parts_meeting_at_coincident_faces_are_ordered_across_the_interface() {
    // A grid whose upper half has its own copies of the points on z = 0: two parts that touch without
    // sharing a face, so MPVO alone does not order them. A ray leaves one at the depth it enters the
    // other; the gap sampling must order the one it leaves first, though the two depths round apart.
    let grid = structured_grid([4, 4, 4], GridSplit::Five, |p| (p.x + p.y * p.z) as f32);
    let mut points: Vec<[f64; 3]> = grid.positions().iter().map(|p| (glam::Vec3::from_array(*p).as_dvec3() + grid.origin()).to_array()).collect();
    let n = points.len() as u32;
    points.extend_from_within(..);
    let tets: Vec<[u32; 4]> = (0..grid.tet_count()).map(|t| {
        let upper = grid.corners(t).iter().map(|p| p.z).sum::<f64>() > 0.0;
        grid.tets()[t].map(|v| if upper { v + n } else { v })
    }).collect();
    let values = grid.field("f").unwrap().values.repeat(2);
    let field = tetvr::Field { name: "f".into(), association: tetvr::Association::Point, components: 1, values };
    let mesh = TetMesh::from_tets(&points, tets, vec![field]).unwrap();
    let tf = field_tf(&mesh, "f");
    let table = PreintegrationTable::build(&tf, (-2.0, 2.0), mesh.longest_edge(), TableSize::default()).unwrap();
    for (az, el) in [(30.0, 40.0), (200.0, -35.0)] {
        let camera = Camera::framing(mesh.bounds(), az, el, Projection::Perspective { fov_y_deg: 30.0 }, 64, 64);
        let (projected, stats) = mpvo(&mesh, "f", &camera, Integrator::Table(&table));
        let d = projected.diff(&raycast(&mesh, "f", &camera, Integrator::Table(&table))).unwrap();
        eprintln!("az {az} el {el}: {d:?}, {} gap constraints", stats.order.gap_constraints);
        assert!(stats.order.gap_constraints > 0);
        assert!(d.rmse < 1e-5 && d.max_abs < 1e-3, "az {az} el {el}: {d:?}");
    }
}

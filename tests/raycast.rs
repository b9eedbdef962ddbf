//! The CPU ray caster against analytic answers and the f64 reference, and its robustness on the cases
//! where cell-to-cell walks fail: rays exactly through vertices and along edges, slivers, non-convex
//! boundaries, far-from-origin coordinates.

mod common;
use common::{field_tf, fixture, flat_tets_scene, shared_data, table, top_down};
use glam::DVec3;
use tetvr::camera::{Camera, Projection};
use tetvr::image::Image;
use tetvr::mesh::generate::{structured_grid, GridSplit};
use tetvr::optics::preintegration::TableSize;
use tetvr::optics::{PreintegrationTable, TransferFunction};
use tetvr::raycast::{Integrator, RaycastSettings, Raycaster, RenderStats};
use tetvr::{FieldSelection, TetMesh};

fn no_progress(_: u64) {}

fn render(mesh: &TetMesh, field: &str, camera: &Camera, integrator: Integrator, ert: f64) -> (Image, RenderStats) {
    let rc = Raycaster::new(mesh, field).unwrap();
    rc.render(camera, integrator, RaycastSettings { early_termination: ert, ..Default::default() }, &no_progress)
}

#[test]
fn a_homogeneous_slab_matches_its_analytic_transmittance() {
    // [-1, 1]^2 x [-1/8, 1/8], constant field: alpha = 1 - exp(-tau * 0.25) wherever a ray crosses it.
    let mesh = structured_grid([16, 16, 2], GridSplit::Five, |_| 1.0);
    let tf = TransferFunction::new(&[(0.0, [0.5, 0.5, 0.5])], &[(0.0, 0.7)], 0.1).unwrap();
    let alpha = 1.0 - (-(-(0.3f64).ln() / 0.1) * 0.25).exp();
    let t = PreintegrationTable::build(&tf, (0.0, 2.0), 0.5, TableSize::default()).unwrap();
    // Images store f32: the exact integral agrees to f32 rounding. The table interpolates alpha(L)
    // linearly between length samples dL apart: error at most dL^2 / 8 * max|alpha''| = dL^2 tau^2 / 8.
    let (tau, dl) = (-(0.3f64).ln() / 0.1, 0.5 / 63.0);
    let table_bound = dl * dl * tau * tau / 8.0;
    for (integrator, tol) in [(Integrator::Exact(&tf), 1e-6), (Integrator::Table(&t), table_bound)] {
        let (img, stats) = render(&mesh, "f", &top_down(32), integrator, 1.0);
        assert_eq!((stats.lost_rays, stats.stuck_rays), (0, 0));
        for p in &img.pixels {
            assert!((p[3] as f64 - alpha).abs() < tol, "{} vs {alpha}", p[3]);
        }
    }
}

#[test]
fn rays_exactly_through_vertices_and_along_edges_are_never_lost() {
    // 32 x 32 cubes of side 1/16: a 16-pixel top-down view puts every ray exactly on a vertical grid
    // edge (through a vertex at every layer); 32 pixels put them through face diagonals and cube centres.
    for split in [GridSplit::Five, GridSplit::Six] {
        let mesh = structured_grid([32, 32, 4], split, |p| (p.x + 2.0 * p.y + 3.0 * p.z) as f32);
        let tf = TransferFunction::new(&[(-3.0, [1.0, 1.0, 1.0])], &[(-3.0, 0.3)], 0.25).unwrap();
        let thickness = 4.0 / 16.0;
        let alpha = 1.0 - (-(-(0.7f64).ln() / 0.25) * thickness).exp();
        for width in [16, 32, 64] {
            let (img, stats) = render(&mesh, "f", &top_down(width), Integrator::Exact(&tf), 1.0);
            assert_eq!((stats.lost_rays, stats.stuck_rays), (0, 0), "{split:?} width {width}");
            for (i, p) in img.pixels.iter().enumerate() {
                assert!((p[3] as f64 - alpha).abs() < 1e-6, "{split:?} width {width} pixel {i}: {} vs {alpha}", p[3]);
            }
        }
        // Down the cube diagonal: rays through vertices in every direction at once.
        let cam = Camera::framing(mesh.bounds(), 45.0, 35.264_389_682_754_654, Projection::Orthographic { half_height: 1.0 }, 48, 48);
        let (_, stats) = render(&mesh, "f", &cam, Integrator::Exact(&tf), 1.0);
        assert_eq!((stats.lost_rays, stats.stuck_rays), (0, 0), "{split:?} diagonal");
    }
}

fn compare_to_reference(mesh: &TetMesh, field: &str, size: u32, az: f64, el: f64) -> (f64, RenderStats, RenderStats) {
    let tf = field_tf(mesh, field);
    let t = table(mesh, field, &tf);
    let cam = Camera::framing(mesh.bounds(), az, el, Projection::Perspective { fov_y_deg: 30.0 }, size, size);
    let (reference, rs) = render(mesh, field, &cam, Integrator::Exact(&tf), 1.0);
    let (fast, fs) = render(mesh, field, &cam, Integrator::Table(&t), 0.99);
    (fast.diff(&reference).unwrap().rmse, rs, fs)
}

#[test]
fn fixtures_match_the_reference_including_re_entry() {
    for (name, field) in [("sphere.vtu", "wave"), ("torus.vtu", "wave"), ("holed_block.vtu", "wave"), ("nested_shells.vtu", "radius"), ("slivers.vtu", "wave")] {
        let mesh = tetvr::load(&fixture(name), &FieldSelection::Names(vec![field.into()])).unwrap();
        for (az, el) in [(20.0, 30.0), (0.0, 90.0), (135.0, -10.0)] {
            let (rmse, rs, fs) = compare_to_reference(&mesh, field, 64, az, el);
            assert_eq!((rs.lost_rays, rs.stuck_rays, fs.lost_rays, fs.stuck_rays), (0, 0, 0, 0), "{name}");
            // Only the sphere is convex (the slivers' jittered boundary has reflex edges): the others
            // must take the re-entry search.
            assert_eq!(fs.convex, name == "sphere.vtu", "{name}");
            eprintln!("{name} az {az} el {el}: RMSE {rmse:.2e}, {} steps", fs.tet_steps);
            assert!(rmse < 2e-3, "{name} az {az} el {el}: RMSE {rmse}");
        }
    }
}

#[test]
fn post_vtk_slivers_lose_no_rays() {
    let Some(path) = shared_data("post.vtk") else { return };
    let mesh = tetvr::load(&path, &FieldSelection::Names(vec!["Pressure".into()])).unwrap();
    for (az, el) in [(0.0, 0.0), (30.0, 20.0), (90.0, 90.0)] {
        let (rmse, rs, fs) = compare_to_reference(&mesh, "Pressure", 96, az, el);
        assert_eq!((rs.lost_rays, rs.stuck_rays, fs.lost_rays, fs.stuck_rays), (0, 0, 0, 0));
        assert!(rmse < 2e-3, "RMSE {rmse}");
    }
}

#[test]
fn a_mesh_translated_by_a_million_renders_the_same_picture() {
    let mesh = tetvr::load(&fixture("torus.vtu"), &FieldSelection::Names(vec!["wave".into()])).unwrap();
    let world: Vec<[f64; 3]> = mesh.positions().iter().map(|p| (glam::Vec3::from_array(*p).as_dvec3() + mesh.origin() + DVec3::splat(1e6)).to_array()).collect();
    let far = TetMesh::from_tets(&world, mesh.tets().to_vec(), mesh.fields().to_vec()).unwrap();
    let tf = field_tf(&mesh, "wave");
    let t = table(&mesh, "wave", &tf);
    let cam = |m: &TetMesh| Camera::framing(m.bounds(), 30.0, 25.0, Projection::Perspective { fov_y_deg: 30.0 }, 64, 64);
    let (a, _) = render(&mesh, "wave", &cam(&mesh), Integrator::Table(&t), 0.99);
    let (b, _) = render(&far, "wave", &cam(&far), Integrator::Table(&t), 0.99);
    let d = a.diff(&b).unwrap();
    assert!(d.max_abs < 1e-4, "{d:?}");
}

#[test]
fn a_camera_inside_the_mesh_sees_the_analytic_distance_to_the_walls() {
    // Eye at (0.1, -0.2, 0.05) inside the box [-1, 1]^2 x [-0.5, 0.5], constant field: every ray's
    // opacity is 1 - exp(-tau t) with t the distance to the box wall along the ray.
    let mesh = structured_grid([8, 8, 4], GridSplit::Five, |_| 1.0);
    let tf = TransferFunction::new(&[(0.0, [1.0, 1.0, 1.0])], &[(0.0, 0.5)], 1.0).unwrap();
    let tau = -(0.5f64).ln();
    let eye = DVec3::new(0.1, -0.2, 0.05);
    let camera = Camera { eye, target: eye + DVec3::new(1.0, 0.3, 0.2), up: DVec3::Z, projection: Projection::Perspective { fov_y_deg: 90.0 }, width: 24, height: 24 };
    let (img, stats) = render(&mesh, "f", &camera, Integrator::Exact(&tf), 1.0);
    assert_eq!((stats.lost_rays, stats.stuck_rays), (0, 0));
    let half = DVec3::new(1.0, 1.0, 0.5);
    for y in 0..24 {
        for x in 0..24 {
            let d = camera.ray(x, y, DVec3::ZERO).direction;
            let t = (0..3).map(|k| if d[k] > 0.0 { (half[k] - eye[k]) / d[k] } else { (-half[k] - eye[k]) / d[k] }).fold(f64::INFINITY, f64::min);
            let got = img.pixels[(y * 24 + x) as usize][3] as f64;
            assert!((got - (1.0 - (-tau * t).exp())).abs() < 1e-6, "pixel {x},{y}: {got} vs t = {t}");
        }
    }
}

#[test]
fn kiefer_cell_field_renders_piecewise_constant_without_lost_rays() {
    let Some(path) = shared_data("kiefer/dataset.vtu") else { return };
    let name = "Equivalent (von-Mises) Stress (psi)";
    let mesh = tetvr::load(&path, &FieldSelection::Names(vec![name.into()])).unwrap();
    let (rmse, rs, fs) = compare_to_reference(&mesh, name, 96, 30.0, 20.0);
    assert_eq!((rs.lost_rays, rs.stuck_rays, fs.lost_rays, fs.stuck_rays), (0, 0, 0, 0));
    assert!(rmse < 2e-3, "RMSE {rmse}");
}

#[test]
fn post_classification_sampling_converges_to_the_reference() {
    let mesh = tetvr::load(&fixture("sphere.vtu"), &FieldSelection::Names(vec!["wave".into()])).unwrap();
    let tf = field_tf(&mesh, "wave");
    let cam = Camera::framing(mesh.bounds(), 20.0, 30.0, Projection::Perspective { fov_y_deg: 30.0 }, 48, 48);
    let (reference, _) = render(&mesh, "wave", &cam, Integrator::Exact(&tf), 1.0);
    let errors: Vec<f64> = [1, 4, 16]
        .iter()
        .map(|&n| render(&mesh, "wave", &cam, Integrator::Samples { n, tf: &tf }, 1.0).0.diff(&reference).unwrap().rmse)
        .collect();
    assert!(errors[0] > errors[1] && errors[1] > errors[2], "{errors:?}");
}

#[test]
fn ray_traced_isosurfaces_match_the_extracted_triangles_silhouette() {
    use tetvr::iso::extract;
    use tetvr::raycast::IsoLayer;
    let mesh = tetvr::load(&fixture("torus.vtu"), &FieldSelection::Names(vec!["wave".into()])).unwrap();
    let values = mesh.field("wave").unwrap().values.clone();
    let iso = 0.3f32;
    let surface = extract(&mesh, &values, &[iso], None, None);
    // A fully transparent volume: only the isosurface is seen.
    let tf = TransferFunction::new(&[(0.0, [1.0, 1.0, 1.0])], &[(0.0, 0.0)], 1.0).unwrap();
    let n = 64;
    let cam = Camera::framing(mesh.bounds(), 25.0, 35.0, Projection::Perspective { fov_y_deg: 30.0 }, n, n);
    let caster = Raycaster::new(&mesh, "wave").unwrap().with_isosurfaces(vec![IsoLayer { value: iso as f64, color: [1.0; 3], opacity: 1.0 }]).unwrap();
    let (img, stats) = caster.render(&cam, Integrator::Exact(&tf), RaycastSettings { early_termination: 1.0, ..Default::default() }, &no_progress);
    assert_eq!((stats.lost_rays, stats.stuck_rays), (0, 0));
    let traced: Vec<bool> = img.pixels.iter().map(|p| p[3] > 0.5).collect();
    // Brute-force ray/triangle tests against the extracted mesh.
    let tris: Vec<[DVec3; 3]> = surface.triangles.iter().map(|t| t.map(|i| glam::Vec3::from_array(surface.positions[i as usize]).as_dvec3())).collect();
    let hit = |x: u32, y: u32| {
        let r = cam.ray(x, y, mesh.origin());
        tris.iter().any(|&[a, b, c]| {
            let (e1, e2) = (b - a, c - a);
            let p = r.direction.cross(e2);
            let det = e1.dot(p);
            if det.abs() < 1e-14 {
                return false;
            }
            let s = r.origin - a;
            let u = s.dot(p) / det;
            let q = s.cross(e1);
            let v = r.direction.dot(q) / det;
            u >= 0.0 && v >= 0.0 && u + v <= 1.0 && e2.dot(q) / det > 0.0
        })
    };
    let extracted: Vec<bool> = (0..n * n).map(|i| hit(i % n, i / n)).collect();
    assert!(extracted.iter().filter(|&&h| h).count() > 100, "the surface covers part of the view");
    // Any disagreement must sit on the silhouette: a pixel whose neighbour differs in the extracted mask.
    for i in 0..(n * n) as usize {
        if traced[i] != extracted[i] {
            let (x, y) = ((i as u32 % n) as i64, (i as u32 / n) as i64);
            let edge = [(-1, 0), (1, 0), (0, -1), (0, 1)].iter().any(|(dx, dy)| {
                let (nx, ny) = (x + dx, y + dy);
                nx >= 0 && ny >= 0 && nx < n as i64 && ny < n as i64 && extracted[(ny * n as i64 + nx) as usize] != extracted[i]
            });
            assert!(edge, "pixel {x},{y}: traced {} extracted {}", traced[i], extracted[i]);
        }
    }
}

#[test]
fn flat_tets_thinner_than_the_reentry_slack_never_trap_a_ray() {
    // Two separate near-flat tets (1e-13 thick, far below the 1e-9 re-entry slack) one above the other:
    // a ray leaves each through its back face at almost the depth it entered, and the next entry search
    // must not find the same face again.
    let (mesh, tf, camera) = flat_tets_scene();
    let rc = Raycaster::new(&mesh, "f").unwrap();
    let (_, stats) = rc.render(&camera, Integrator::Exact(&tf), RaycastSettings { early_termination: 1.0, max_steps: 1000, shading: None, light: Default::default() }, &no_progress);
    assert_eq!((stats.lost_rays, stats.stuck_rays), (0, 0), "{stats:?}");
    assert!(stats.tet_steps >= 2 * 100, "most rays cross both tets: {stats:?}");
}

#[test]
fn the_context_surface_adds_one_faint_layer_per_boundary_crossing() {
    // A transparent volume: only the boundary shows. A convex sphere is crossed twice by every ray that
    // meets it, so its pixels are two layers of opacity 0.12 (1 - 0.88^2); the torus adds two more
    // where a ray passes through both sides of the ring.
    let clear = TransferFunction::new(&[(0.0, [1.0; 3])], &[(0.0, 0.0)], 1.0).unwrap();
    for (name, most) in [("sphere.vtu", 2), ("torus.vtu", 4)] {
        let mesh = tetvr::load(&fixture(name), &FieldSelection::Names(vec!["wave".into()])).unwrap();
        let cam = Camera::framing(mesh.bounds(), 20.0, 30.0, Projection::Perspective { fov_y_deg: 30.0 }, 48, 48);
        let caster = Raycaster::new(&mesh, "wave").unwrap().with_context(tetvr::optics::context::ContextKind::Surface);
        let (img, stats) = caster.render(&cam, Integrator::Exact(&clear), RaycastSettings { early_termination: 1.0, ..Default::default() }, &no_progress);
        assert_eq!((stats.lost_rays, stats.stuck_rays), (0, 0));
        let layers = |a: f32| ((1.0 - a as f64).ln() / (0.88f64).ln()).round() as u32;
        let counts: Vec<u32> = img.pixels.iter().map(|p| layers(p[3])).collect();
        assert!(counts.iter().all(|&n| n % 2 == 0 && n <= most), "{name}: {:?}", counts.iter().max());
        assert!(counts.contains(&most), "{name}");
        for p in img.pixels.iter().filter(|p| p[3] > 0.0) {
            let n = layers(p[3]) as i32;
            assert!((p[3] as f64 - (1.0 - 0.88f64.powi(n))).abs() < 1e-6, "{name}: alpha {}", p[3]);
        }
    }
}

#[test]
fn the_outline_draws_the_feature_edges_and_nothing_else() {
    // A grid box seen obliquely: its feature edges are the box's 12 edges. Every pixel the outline
    // changes lies within 1.5 pixels of a projected box edge (1.6: the walk measures pixels at the
    // crossing's distance along the ray, a few percent off the screen distance at the edge), and the
    // middle of every edge is drawn.
    use tetvr::optics::context::ContextKind;
    use tetvr::project::screen::ScreenTransform;
    let mesh = structured_grid([4, 3, 2], GridSplit::Six, |p| p.x as f32);
    let clear = TransferFunction::new(&[(0.0, [1.0; 3])], &[(0.0, 0.0)], 1.0).unwrap();
    for projection in [Projection::Perspective { fov_y_deg: 30.0 }, Projection::Orthographic { half_height: 1.6 }] {
        let cam = Camera::framing(mesh.bounds(), 30.0, 25.0, projection, 96, 80);
        let caster = Raycaster::new(&mesh, "f").unwrap().with_context(ContextKind::Outline);
        assert_eq!(caster.feature_edges().map(|e| e.len()), Some(4 * 4 + 3 * 4 + 2 * 4), "grid segments along the 12 box edges");
        let (img, stats) = caster.render(&cam, Integrator::Exact(&clear), RaycastSettings { early_termination: 1.0, ..Default::default() }, &no_progress);
        assert_eq!((stats.lost_rays, stats.stuck_rays), (0, 0));
        let view = ScreenTransform::new(&cam, DVec3::ZERO);
        let (lo, hi) = mesh.bounds();
        let corner = |i: usize| DVec3::new([lo.x, hi.x][i & 1], [lo.y, hi.y][(i >> 1) & 1], [lo.z, hi.z][i >> 2]);
        let edges: Vec<(DVec3, DVec3)> = (0..8).flat_map(|i| [1, 2, 4].into_iter().filter(move |b| i & b == 0).map(move |b| (corner(i), corner(i | b)))).collect();
        assert_eq!(edges.len(), 12);
        let screen = |p: DVec3| {
            let (x, y, _) = view.project(p);
            glam::DVec2::new(x, y)
        };
        let distance = |q: glam::DVec2, (a, b): (DVec3, DVec3)| {
            let (a, b) = (screen(a), screen(b));
            let u = ((q - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
            (a + (b - a) * u - q).length()
        };
        for (i, p) in img.pixels.iter().enumerate() {
            let q = glam::DVec2::new((i as u32 % cam.width) as f64 + 0.5, (i as u32 / cam.width) as f64 + 0.5);
            let nearest = edges.iter().map(|&e| distance(q, e)).fold(f64::INFINITY, f64::min);
            if p[3] > 0.0 {
                assert!(nearest < 1.6, "{projection:?}: pixel {q} drawn {nearest:.2} px from every edge");
            }
        }
        for &(a, b) in &edges {
            let m = screen((a + b) * 0.5);
            let (x, y) = (m.x.floor() as u32, m.y.floor() as u32);
            let near = (y.saturating_sub(1)..=y + 1).flat_map(|y| (x.saturating_sub(1)..=x + 1).map(move |x| (x, y)));
            let drawn = near.filter(|&(x, y)| x < cam.width && y < cam.height).map(|(x, y)| img.pixels[(y * cam.width + x) as usize][3]).fold(0.0f32, f32::max);
            assert!(drawn > 0.3, "{projection:?}: the edge {a} - {b} is not drawn at its middle ({drawn})");
        }
    }
}

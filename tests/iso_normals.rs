//! Smooth isosurfaces in the volume (`optics::iso_normals`): shaded from vertex gradients on every
//! method and backend. A linear field's smooth surface is its flat one; a curved field's loses its
//! facets; ray casting and projection draw the same surface, the GPU the CPU's; the volume's normals
//! agree with the ones `tetvr iso` exports.

mod common;

use common::render_scene;
use glam::DVec3;
use tetvr::image::Image;
use tetvr::mesh::generate::{structured_grid, GridSplit};
use tetvr::optics::iso_normals::{self, IsoNormals};
use tetvr::optics::shading::Lighting;
use tetvr::optics::IsoLayer;
use tetvr::render::{Backend, CameraSpec, Input, Method, RenderOptions, Scene, SceneOptions};
use tetvr::TetMesh;

/// An opaque white sphere of radius 0.6 in |p| on a coarse grid (every facet is large on screen),
/// with a faint volume around it.
fn sphere_scene(flat_shading: bool) -> Scene {
    scene(structured_grid([5, 5, 5], GridSplit::Five, |p| p.length() as f32), 0.6, flat_shading)
}

fn scene(mesh: TetMesh, iso: f64, flat_shading: bool) -> Scene {
    let surface = IsoLayer { value: iso, color: [0.9, 0.9, 0.9], opacity: 1.0 };
    let options = SceneOptions { max_opacity: 0.1, isosurfaces: Some(vec![surface]), flat_shading, context: Some(tetvr::optics::context::ContextKind::None), ..Default::default() };
    Scene::new(Input::from_mesh(mesh, "sphere"), &options).unwrap()
}

fn options(method: Method, shade: Option<Lighting>) -> RenderOptions {
    RenderOptions { method, shade, camera: CameraSpec { size: (64, 64), azimuth: 25.0, elevation: 20.0, ..Default::default() }, ..Default::default() }
}

/// A side light with a highlight.
fn side_light() -> Lighting {
    Lighting { light: (40.0, 30.0), specular: 0.4, shininess: 8.0, ..Lighting::default() }
}

/// The mean |second difference| of the red channel along rows and columns, over runs of three opaque
/// pixels: large where shading jumps from facet to facet, small on a smooth surface.
fn roughness(image: &Image) -> f64 {
    let (w, h) = (image.width as usize, image.height as usize);
    let at = |x: usize, y: usize| image.pixels[y * w + x];
    let (mut sum, mut n) = (0.0, 0usize);
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            for (a, b) in [((x - 1, y), (x + 1, y)), ((x, y - 1), (x, y + 1))] {
                let (p, q, r) = (at(a.0, a.1), at(x, y), at(b.0, b.1));
                if p[3] > 0.99 && q[3] > 0.99 && r[3] > 0.99 {
                    sum += (p[0] - 2.0 * q[0] + r[0]).abs() as f64;
                    n += 1;
                }
            }
        }
    }
    assert!(n > 200, "the surface covers the picture: {n} runs");
    sum / n as f64
}

#[test]
fn a_linear_fields_smooth_surface_is_its_flat_one() {
    // Every vertex gradient is the field's one gradient, so the interpolated normal is the tet's.
    let mesh = || structured_grid([5, 5, 5], GridSplit::Five, |p| (2.0 * p.x - p.y + 0.5 * p.z) as f32);
    let (smooth, flat) = (scene(mesh(), 0.3, false), scene(mesh(), 0.3, true));
    assert!(matches!(smooth.iso_normals().unwrap(), IsoNormals::Smooth(_)) && flat.iso_normals().unwrap() == IsoNormals::Flat);
    for method in [Method::Raycast, Method::Project] {
        for shade in [None, Some(side_light())] {
            let o = options(method, shade);
            let d = render_scene(&smooth, &o, &Backend::Cpu).diff(&render_scene(&flat, &o, &Backend::Cpu)).unwrap();
            eprintln!("{method:?} lit {}: smooth vs flat {d:?}", shade.is_some());
            assert!(d.max_abs < 1e-4, "{method:?} lit {}: {d:?}", shade.is_some());
        }
    }
}

#[test]
fn a_curved_surface_loses_its_facets() {
    let (smooth, flat) = (sphere_scene(false), sphere_scene(true));
    for method in [Method::Raycast, Method::Project] {
        for shade in [None, Some(side_light())] {
            let o = options(method, shade);
            let (s, f) = (roughness(&render_scene(&smooth, &o, &Backend::Cpu)), roughness(&render_scene(&flat, &o, &Backend::Cpu)));
            eprintln!("{method:?} lit {}: roughness smooth {s:.4}, flat {f:.4}", shade.is_some());
            assert!(s < 0.5 * f, "{method:?} lit {}: smooth {s} flat {f}", shade.is_some());
        }
    }
}

#[test]
fn ray_casting_and_projection_draw_the_same_smooth_surface() {
    let scene = sphere_scene(false);
    for shade in [None, Some(side_light())] {
        let (cast, projected) = (render_scene(&scene, &options(Method::Raycast, shade), &Backend::Cpu), render_scene(&scene, &options(Method::Project, shade), &Backend::Cpu));
        let d = projected.diff(&cast).unwrap();
        eprintln!("lit {}: projection vs ray casting {d:?}", shade.is_some());
        // The flat surfaces' bound (tests/project.rs): the crossing is found two ways, its normal the same.
        assert!(d.rmse < 1e-4 && d.max_abs < 1e-2, "lit {}: {d:?}", shade.is_some());
    }
}

#[test]
fn the_volumes_normals_are_the_exported_surfaces() {
    // `tetvr iso` gives each surface vertex (on a mesh edge) the sum of its crossing tets'
    // volume-weighted gradients; the volume interpolates the vertex gradients of the edge's ends, each
    // the mean over all their tets. They do not match: both approximate the sphere's radial normal,
    // the volume's closer (its means reach further).
    let mesh = structured_grid([8, 8, 8], GridSplit::Five, |p| p.length() as f32);
    let field = mesh.field("f").unwrap().clone();
    let IsoNormals::Smooth(gradients) = iso_normals::smooth(&mesh, &field) else { panic!("a point field is smooth") };
    let surface = tetvr::iso::marching_tets::extract(&mesh, &field.values, &[0.6], None, None);
    let locator = tetvr::mesh::locate::PointLocator::new(&mesh);
    let (mut angles, mut radial, mut exported_radial) = (Vec::new(), Vec::new(), Vec::new());
    for (p, n) in surface.positions.iter().zip(&surface.normals) {
        let p = glam::Vec3::from_array(*p).as_dvec3();
        let found = locator.locate(p + mesh.origin());
        let ids = mesh.tets()[found.tet as usize];
        let g: DVec3 = (0..4).map(|k| iso_normals::at(&gradients, ids[k]) * found.weights[k]).sum();
        let exported = glam::Vec3::from_array(*n).as_dvec3();
        angles.push(g.normalize().angle_between(exported).to_degrees());
        radial.push(g.normalize().angle_between((p + mesh.origin()).normalize()).to_degrees());
        exported_radial.push(exported.angle_between((p + mesh.origin()).normalize()).to_degrees());
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    eprintln!(
        "{} vertices: volume vs exported normal mean {:.2} max {:.2} degrees; against the radial normal, the volume's mean {:.2} max {:.2}, the exported mean {:.2} max {:.2}",
        angles.len(),
        mean(&angles),
        max(&angles),
        mean(&radial),
        max(&radial),
        mean(&exported_radial),
        max(&exported_radial)
    );
    assert!(mean(&angles) < 10.0 && max(&angles) < 20.0, "mean {} max {}", mean(&angles), max(&angles));
    assert!(mean(&radial) < 1.5 && max(&radial) < 5.0, "the volume's normal is the sphere's: mean {} max {}", mean(&radial), max(&radial));
    assert!(mean(&radial) < mean(&exported_radial), "the volume's normal is the closer one");
}

#[cfg(feature = "gpu")]
#[test]
fn the_gpu_draws_the_cpus_smooth_surfaces() {
    let Some(backend) = common::gpu_backend() else { return };
    let (smooth, flat) = (sphere_scene(false), sphere_scene(true));
    for method in [Method::Raycast, Method::Project] {
        for shade in [None, Some(side_light())] {
            let o = RenderOptions { camera: CameraSpec { size: (40, 40), ..options(method, shade).camera }, ..options(method, shade) };
            let gpu = render_scene(&smooth, &o, &backend);
            let d = gpu.diff(&render_scene(&smooth, &o, &Backend::Cpu)).unwrap();
            let from_flat = gpu.diff(&render_scene(&flat, &o, &backend)).unwrap();
            eprintln!("{method:?} lit {}: GPU vs CPU {d:?}; smooth vs flat on the GPU {from_flat:?}", shade.is_some());
            // The flat surfaces' bounds (tests/gpu_raycast.rs, tests/gpu_project.rs).
            assert!(d.rmse <= 1e-4 && d.max_abs <= 2.0 / 255.0, "{method:?} lit {}: {d:?}", shade.is_some());
            assert!(from_flat.max_abs > 0.02, "{method:?}: the GPU draws the smooth surface, not the flat one");
        }
    }
}

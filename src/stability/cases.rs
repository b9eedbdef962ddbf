//! The cases of the stability suite, and the small meshes they need (tests use them too).

use super::{Bound, Case, Env, Method, Scene, Setup, Truth};
use crate::camera::{Camera, Projection};
use crate::image::Image;
use crate::mesh::generate::structured::wavelet;
use crate::mesh::generate::{boundary_layer, structured_grid, BoundaryLayer, GridSplit};
use crate::optics::segment::{integrate_segment, Rgba};
use crate::optics::shading::Lighting;
use crate::optics::tolerance::DEFAULT_TOLERANCE;
use crate::optics::TransferFunction;
use crate::{Association, Field, FieldSelection, TetMesh};
use glam::DVec3;
use Method::*;

/// The default tolerance (`optics::tolerance`): what the table and the early termination at
/// `tetvr render`'s defaults must keep, a step or spikes in the transfer function included.
const TABLE: Bound = Bound::Within { rmse: DEFAULT_TOLERANCE, max: DEFAULT_TOLERANCE };
/// What the GPU's rows add to a CPU row's bound (`on_gpu`): its f32 arithmetic (the same table,
/// looked up and composited in f32 in another order; measured within 1.2e-4 of the CPU's picture
/// on every case).
pub const GPU_ROUNDING: f64 = 2e-4;
/// A uniform table on narrow opacity spikes, the comparison for the fitted one: each spike's
/// corners bend its entries between nodes that do not sit on them.
const UNIFORM: Bound = Bound::Within { rmse: 5e-3, max: 1e-1 };
/// The f64 reference of a mesh moved or scaled against the reference in place: rounding only.
const SAME: Bound = Bound::Within { rmse: 1e-4, max: 2e-3 };
/// The f64 reference against an analytic answer.
const EXACT: Bound = Bound::Within { rmse: 1e-6, max: 1e-5 };
/// Shadows against the traced truth: the per-vertex light's interpolation error, measured (the
/// README's and tests/shadows.rs's figures; it falls as h^2 as the mesh is refined).
const SHADOW_BALL: Bound = Bound::Within { rmse: 2e-2, max: 1e-1 };
const SHADOW_EDGE: Bound = Bound::Within { rmse: 3e-2, max: 2.5e-1 };
/// Occlusion against the traced truth within R of a boundary, where it rises faster than linearly:
/// the per-vertex occlusion's interpolation error, measured (RMSE 4.7e-3, max 2.5e-2 at h = R / 2).
const OCCLUSION_EDGE: Bound = Bound::Within { rmse: 6e-3, max: 3.5e-2 };
const CENTROID: &str = "a centroid sort is no visibility order on a non-convex mesh or one with long cells: cells composite out of order";

/// The methods that draw a volume, each held to `table` (the reference to `reference`).
fn volume_rows(reference: Bound, table: Bound) -> Vec<(Method, Bound)> {
    vec![(Reference, reference), (Raycast, table), (RaycastGpu, on_gpu(table)), (Project, table), (ProjectGpu, on_gpu(table))]
}

/// A CPU row's bound as the GPU's: plus its f32 rounding.
fn on_gpu(bound: Bound) -> Bound {
    match bound {
        Bound::Within { rmse, max } => Bound::Within { rmse, max: max + GPU_ROUNDING },
        other => other,
    }
}

pub fn all() -> Vec<Case> {
    let walk = |b: Bound| volume_rows(Bound::Truth, b);
    let mut non_convex = walk(TABLE);
    non_convex.push((ProjectCentroid, Bound::KnownLimit(CENTROID)));
    let sampled = |table: Bound| {
        let mut rows = walk(table);
        rows.extend([2, 8, 32].map(|n| (Samples(n), Bound::KnownLimit("post-classification sampling misses features narrower than its sample spacing; the table integrates them exactly"))));
        rows
    };
    vec![
        Case { name: "grid5-axis-rays", what: "orthographic rays exactly through the vertices, along the edges and inside the faces of a 5-tet grid; linear field, so each ray's exact answer is one segment", rows: volume_rows(EXACT, TABLE), setup: |_| axis_grid(GridSplit::Five, |p| (p.x + 2.0 * p.y + 3.0 * p.z) as f32) },
        Case { name: "grid6-axis-rays", what: "the same through a 6-tet (Kuhn) grid, whose diagonal faces the rays run inside", rows: volume_rows(EXACT, TABLE), setup: |_| axis_grid(GridSplit::Six, |p| (p.x + 2.0 * p.y + 3.0 * p.z) as f32) },
        Case { name: "constant-field", what: "s_front == s_back everywhere (the table's diagonal); exact answer 1 - exp(-tau L)", rows: volume_rows(EXACT, TABLE), setup: |_| axis_grid(GridSplit::Five, |_| 0.5) },
        Case { name: "cell-field", what: "a cell field (constant in each tet) on the sphere fixture, against brute force: every ray through every tet", rows: volume_rows(EXACT, TABLE), setup: |env| brute_force_scene(fixture_scene(env, "sphere.vtu", "centroid_x")) },
        Case { name: "kiefer", what: "kiefer (../shared/data): real FEM output, a cell field on 56,786 tets of a non-convex part, against brute force", rows: volume_rows(EXACT, TABLE), setup: |env| brute_force_scene(shared_scene(env, "kiefer/dataset.vtu", "Equivalent (von-Mises) Stress (psi)")) },
        Case { name: "slivers", what: "the sliver fixture: near-degenerate tets with dihedral angles near 0 and 180 degrees", rows: walk(TABLE), setup: |env| fixture_scene(env, "slivers.vtu", "wave") },
        Case { name: "boundary-layer", what: "a CFD boundary-layer mesh: needles and plates with aspect ratios in the hundreds", rows: walk(TABLE), setup: |_| boundary_layer_scene() },
        Case { name: "post-vtk", what: "post.vtk (../shared/data): a real mesh with 1,975 slivers", rows: walk(TABLE), setup: |env| shared_scene(env, "post.vtk", "Pressure") },
        Case { name: "flat-tets", what: "two tets 1e-13 thick, one above the other: exit and re-entry at almost the same depth", rows: walk(TABLE), setup: |_| flat_scene() },
        Case { name: "torus", what: "a non-convex ring: rays leave and re-enter", rows: non_convex.clone(), setup: |env| fixture_scene(env, "torus.vtu", "wave") },
        Case { name: "nested-shells", what: "two nested shells: a ray leaves and re-enters twice; MPVO needs gap constraints", rows: non_convex.clone(), setup: |env| fixture_scene(env, "nested_shells.vtu", "radius") },
        Case { name: "holed-block", what: "a block with a square through-hole: concave edges, re-entry through the hole", rows: non_convex, setup: |env| fixture_scene(env, "holed_block.vtu", "wave") },
        Case {
            name: "cyclic-sticks",
            what: "three sticks each lying over the next: no visibility order exists (MPVO finds the cycle; its fragments are sorted per pixel)",
            rows: walk(TABLE),
            setup: |_| sticks_scene(),
        },
        Case { name: "camera-inside", what: "the eye inside the mesh: rays start in the tet around the eye, cells cross the near plane", rows: walk(TABLE), setup: |_| inside_scene() },
        Case { name: "tf-spikes", what: "three opacity spikes 4% of the range wide (five table entries) on a smooth field: sampling misses them, the table must not", rows: sampled(TABLE), setup: |_| wavelet_scene(spikes_4_percent) },
        Case {
            name: "tf-spikes-narrow",
            what: "the spikes 0.5% of the range wide, narrower than one entry of a uniform 128-node table (the fitted table puts nodes on them; a uniform one of 1024 nodes is the comparison)",
            rows: {
                let mut rows = sampled(TABLE);
                rows.push((RaycastTable(1024), UNIFORM));
                rows
            },
            setup: |_| wavelet_scene(spikes_half_percent),
        },
        Case { name: "tf-step", what: "opacity stepping from 0 to 1 at mid-range, over 0.1% of the range", rows: sampled(TABLE), setup: |_| wavelet_scene(step) },
        Case { name: "tf-spikes-ten", what: "ten opacity spikes each 0.2% of the range wide: twenty corners the fitted table must each resolve", rows: sampled(TABLE), setup: |_| wavelet_scene(ten_spikes) },
        Case { name: "tf-two-level-step", what: "opacity 0.3 below mid-range and 0.9 above, the colour jumping from blue to orange at the same place over 0.01% of the range", rows: sampled(TABLE), setup: |_| wavelet_scene(two_level_step) },
        Case { name: "long-edge-1000", what: "a grid whose far layer is stretched until its longest edge is 1,000 times the median: the length axis spans both, the short segments in its first step", rows: walk(TABLE), setup: |_| long_edge_scene() },
        Case { name: "tolerance-1e-4", what: "the wavelet under viridis at a tolerance of 1e-4: the table and early termination that asks for, held to it", rows: volume_rows(Bound::Truth, Bound::Within { rmse: 1e-4, max: 1e-4 }), setup: |_| tolerance_scene(1e-4) },
        Case { name: "opacity-deep", what: "opacity unit 1e-6 of the mesh size: optical depths of millions (the table build must stay bounded)", rows: walk(TABLE), setup: |_| depth_scene(1e-6) },
        Case { name: "opacity-thin", what: "opacity unit 1e6 of the mesh size: optical depths near zero", rows: walk(TABLE), setup: |_| depth_scene(1e6) },
        Case { name: "long-segments", what: "a table whose lengths reach 1/8 of the longest edge: longer segments are looked up in pieces", rows: walk(TABLE), setup: |_| long_segment_scene() },
        Case { name: "translated-1e7", what: "the torus moved by 1e7 along every axis: the same picture as in place", rows: volume_rows(SAME, TABLE), setup: |env| transformed_scene(env, DVec3::splat(1e7), 1.0) },
        Case { name: "scaled-1e-6", what: "the torus scaled by 1e-6 (opacity unit too): the same picture", rows: volume_rows(SAME, TABLE), setup: |env| transformed_scene(env, DVec3::ZERO, 1e-6) },
        Case {
            name: "shadow-slab",
            what: "a constant slab lit from the side (--shade --shadows): the light falls as exp(-tau (1 - x)), analytic; the vertex light is linear in each tet, so the methods carry its interpolation error ((tau h)^2 / 8 of the light, h = 1/4 here)",
            rows: volume_rows(EXACT, TABLE),
            setup: |_| shadow_slab(),
        },
        Case {
            name: "shadow-ball-plate",
            what: "a dense ball over a plate, lit from above (8^3 cells): the shadow's edge crosses big tets, where the linear vertex light blurs it and overestimates the light in the first cell of the ball (measured RMSE 1.3e-2, max 6.3e-2; 2.9e-3 RMSE at 16^3, tests/shadows.rs)",
            rows: walk(SHADOW_BALL),
            setup: |_| ball_over_plate(),
        },
        Case {
            name: "shadow-edge-on-faces",
            what: "a dense block whose shadow edge lies along a plane of tet faces, the light running exactly in the plane: shadow rays along faces and through the vertices on them. The block is optically deep (the light falls to 1% within a cell), which the linear vertex light cannot follow (measured RMSE 2.2e-2, max 1.6e-1 at 8^3 cells)",
            rows: walk(SHADOW_EDGE),
            setup: |_| shadow_along_faces(),
        },
        Case {
            name: "light-grazing-sphere",
            what: "the sphere fixture (3,014 tets), translucent, lit from the camera's right: shadow rays graze the boundary where the light is tangent to it",
            rows: walk(TABLE),
            setup: |env| lit(translucent(fixture_scene(env, "sphere.vtu", "wave")), Lighting { shadows: true, light: (90.0, 0.0), ..Lighting::default() }),
        },
        Case {
            name: "light-through-ring",
            what: "the torus under a soft light (20 degrees) from above: shadow rays leave the ring and re-enter it. tetvr's light is directional, never inside the bounding box; this is the case where it shines from inside it, through the hole",
            rows: walk(TABLE),
            setup: |env| lit(translucent(fixture_scene(env, "torus.vtu", "wave")), Lighting { shadows: true, light: (20.0, 60.0), light_size: 20.0, ..Lighting::default() }),
        },
        Case {
            name: "occlusion-uniform-cube",
            what: "a constant medium in a cube under ambient light occluded within 0.5 (--ambient-occlusion): no gradient, so the whole sphere; deep inside the occlusion is exp(-tau R) at every point, near the faces rays leave the medium and it rises, which the per-vertex occlusion, linear in each tet, follows to its interpolation error (measured RMSE 4.7e-3, max 2.5e-2 at 8^3 cells, tet edges half the radius)",
            rows: walk(OCCLUSION_EDGE),
            setup: |_| occluded_cube(),
        },
        Case {
            name: "occlusion-through-ring",
            what: "the torus under ambient light occluded within a quarter of its diagonal: occlusion rays start inside the ring, leave it and re-enter it across the hole",
            rows: walk(TABLE),
            setup: |env| {
                let ambient = Lighting { ambient: 0.5, diffuse: 0.5, ..Lighting::default() };
                let setup = translucent(fixture_scene(env, "torus.vtu", "wave"));
                let radius = match &setup {
                    Setup::Render(scene) => {
                        let (a, b) = scene.mesh.bounds();
                        0.25 * (b - a).length()
                    }
                    _ => 1.0,
                };
                lit(setup, Lighting { ambient_occlusion: radius, ..ambient })
            },
        },
        Case { name: "iso-at-vertex-values", what: "isovalues exactly equal to vertex values (|p|^2 on a dyadic grid): the surfaces stay closed", rows: vec![(Iso, Bound::Closed), (IsoGpu, Bound::Closed)], setup: |_| iso_at_vertices() },
        Case { name: "nan-field", what: "a NaN field value: refused, naming the point", rows: vec![(Load, Bound::Refused("non-finite value (NaN) at point 7"))], setup: |_| Setup::Refusal(with_bad_value(f32::NAN)) },
        Case { name: "infinite-field", what: "an infinite field value: refused, naming the point", rows: vec![(Load, Bound::Refused("non-finite value (inf) at point 7"))], setup: |_| Setup::Refusal(with_bad_value(f32::INFINITY)) },
    ]
}

fn viridis(range: (f64, f64), unit: f64) -> TransferFunction {
    TransferFunction::preset("viridis", range, 1.0, unit).expect("a known preset")
}

/// A picture whose every pixel is `pixel(ray origin, ray direction)` (world coordinates).
fn analytic(camera: &Camera, pixel: impl Fn(DVec3, DVec3) -> Rgba) -> Image {
    let mut image = Image::new(camera.width, camera.height);
    for y in 0..camera.height {
        for x in 0..camera.width {
            let ray = camera.ray(x, y, DVec3::ZERO);
            image.pixels[(y * camera.width + x) as usize] = pixel(ray.origin, ray.direction).map(|c| c as f32);
        }
    }
    image
}

/// An 8^3 grid over [-1, 1]^3 seen straight down z, orthographically, with pixel centres every 1/32:
/// every 8th pixel's ray runs exactly along a vertex line (through vertices and along edges), the
/// rows and columns between run inside faces. All the coordinates are dyadic, so exact in f32 and f64.
/// `field` must be linear: the truth is one exact segment from z = 1 to z = -1.
fn axis_grid(split: GridSplit, field: fn(DVec3) -> f32) -> Setup {
    let mesh = structured_grid([8, 8, 8], split, field);
    let (lo, hi) = mesh.field("f").expect("the grid's field").range();
    let range = if lo < hi { (lo as f64, hi as f64) } else { (lo as f64 - 1.0, hi as f64 + 1.0) };
    let tf = viridis(range, 1.0);
    let offset = DVec3::new(1.0 / 64.0, 1.0 / 64.0, 0.0);
    let camera = Camera { eye: offset + DVec3::Z * 3.0, target: offset, up: DVec3::Y, projection: Projection::Orthographic { half_height: 0.5 }, width: 32, height: 32 };
    let truth = analytic(&camera, |o, _| integrate_segment(&tf, field(DVec3::new(o.x, o.y, 1.0)) as f64, field(DVec3::new(o.x, o.y, -1.0)) as f64, 2.0));
    Setup::Render(Scene { mesh, field: "f".into(), tf, camera, truth: Truth::Image(truth), table_length: None, tolerance: DEFAULT_TOLERANCE })
}

/// A mesh with `field` over its range, viridis with an opacity unit of 1/8 of the diagonal, seen in
/// perspective from azimuth 30, elevation 20.
fn scene(mesh: TetMesh, field: &str) -> Setup {
    let (lo, hi) = mesh.field(field).expect("a loaded field").range();
    let (a, b) = mesh.bounds();
    let tf = viridis((lo as f64, hi as f64), (b - a).length() / 8.0);
    let camera = Camera::framing(mesh.bounds(), 30.0, 20.0, Projection::Perspective { fov_y_deg: 30.0 }, 48, 48);
    Setup::Render(Scene { mesh, field: field.into(), tf, camera, truth: Truth::Reference, table_length: None, tolerance: DEFAULT_TOLERANCE })
}

/// The scene held to the brute-force truth instead of the reference walk.
fn brute_force_scene(setup: Setup) -> Setup {
    match setup {
        Setup::Render(scene) => Setup::Render(Scene { truth: Truth::BruteForce, ..scene }),
        other => other,
    }
}

fn load(path: &std::path::Path, field: &str) -> Result<TetMesh, String> {
    if !path.exists() {
        return Err(format!("{} is not here", path.display()));
    }
    crate::load(path, &FieldSelection::Names(vec![field.into()])).map_err(|e| e.to_string())
}

fn fixture_scene(env: &Env, name: &str, field: &str) -> Setup {
    match load(&env.fixtures.join(name), field) {
        Ok(mesh) => scene(mesh, field),
        Err(e) => Setup::Skip(e),
    }
}

fn shared_scene(env: &Env, name: &str, field: &str) -> Setup {
    let Some(dir) = &env.shared_data else { return Setup::Skip("../shared/data is not here".into()) };
    match load(&dir.join(name), field) {
        Ok(mesh) => scene(mesh, field),
        Err(e) => Setup::Skip(e),
    }
}

fn boundary_layer_scene() -> Setup {
    match boundary_layer(BoundaryLayer { wall_points_per_side: 10, layers: 12, ..Default::default() }) {
        Ok(mesh) => scene(mesh, "u"),
        Err(e) => Setup::Skip(e.to_string()),
    }
}

fn point_field(name: &str, values: Vec<f32>) -> Field {
    Field { name: name.into(), association: Association::Point, components: 1, values }
}

/// Two separate near-flat tets (1e-13 thick, below any re-entry slack) one above the other, with a
/// constant field: a ray leaves each tet at almost the depth it entered, and the next entry search must
/// not find the same face again. Seen orthographically from above, 16 pixels square.
pub fn flat_tets() -> (TetMesh, Camera) {
    let mut points = Vec::new();
    for z in [0.0, 0.5] {
        points.extend([[-1.0, -1.0, z], [1.0, -1.0, z], [0.0, 1.0, z], [0.1, 0.0, z + 1e-13]]);
    }
    let mesh = TetMesh::from_tets(&points, vec![[0, 1, 2, 3], [4, 5, 6, 7]], vec![point_field("f", vec![1.0; 8])]).expect("two valid tets");
    let camera = Camera { eye: DVec3::new(0.0, 0.0, 5.0), target: DVec3::new(0.0, 0.0, 0.25), up: DVec3::Y, projection: Projection::Orthographic { half_height: 1.0 }, width: 16, height: 16 };
    (mesh, camera)
}

fn flat_scene() -> Setup {
    let (mesh, camera) = flat_tets();
    let tf = TransferFunction::new(&[(0.0, [1.0; 3])], &[(0.0, 0.5)], 1.0).expect("a valid transfer function");
    Setup::Render(Scene { mesh, field: "f".into(), tf, camera, truth: Truth::Reference, table_length: None, tolerance: DEFAULT_TOLERANCE })
}

/// Three long thin tets, each lying over the next where they cross on screen (seen from +z): no
/// visibility order exists. Field "f" is constant on each stick (0, 1, 2), so the order shows.
pub fn three_sticks() -> TetMesh {
    let (r, h, w) = (1.0f64, 0.6f64, 0.35f64);
    let half = 1.3 * r * 3f64.sqrt();
    let mut points = Vec::new();
    for k in 0..3 {
        let phi = (120.0 * k as f64).to_radians();
        let (n, t) = (DVec3::new(phi.cos(), phi.sin(), 0.0), DVec3::new(-phi.sin(), phi.cos(), 0.0));
        let centre = n * r;
        // z rises along the stick, so stick k is on top where it crosses stick k + 1.
        let rise = h * half / (r * 3f64.sqrt());
        points.push(centre - t * half - DVec3::Z * rise);
        points.push(centre + t * half + DVec3::Z * rise);
        // Both side corners lift by w: the stick has a ridge, so its four corners are not coplanar.
        points.push(centre + n * w + DVec3::Z * w);
        points.push(centre - n * w + DVec3::Z * w);
    }
    let points: Vec<[f64; 3]> = points.iter().map(|p| p.to_array()).collect();
    let tets = (0..3u32).map(|k| [4 * k, 4 * k + 1, 4 * k + 2, 4 * k + 3]).collect();
    TetMesh::from_tets(&points, tets, vec![point_field("f", (0..12).map(|i| (i / 4) as f32).collect())]).expect("three valid tets")
}

fn sticks_scene() -> Setup {
    let tf = TransferFunction::new(&[(0.0, [1.0, 0.0, 0.0]), (1.0, [0.0, 1.0, 0.0]), (2.0, [0.0, 0.0, 1.0])], &[(0.0, 0.9)], 0.1).expect("a valid transfer function");
    let camera = Camera { eye: DVec3::new(0.0, 0.0, 10.0), target: DVec3::ZERO, up: DVec3::Y, projection: Projection::Orthographic { half_height: 3.0 }, width: 96, height: 96 };
    Setup::Render(Scene { mesh: three_sticks(), field: "f".into(), tf, camera, truth: Truth::Reference, table_length: None, tolerance: DEFAULT_TOLERANCE })
}

fn inside_scene() -> Setup {
    let mesh = structured_grid([10, 10, 10], GridSplit::Five, |p| (p.x + 0.5 * p.y * p.y + p.z) as f32);
    let Setup::Render(mut s) = scene(mesh, "f") else { unreachable!("scene renders") };
    let eye = DVec3::new(0.13, -0.27, 0.05);
    s.camera = Camera { eye, target: eye + DVec3::new(1.0, 0.4, -0.3), up: DVec3::Z, projection: Projection::Perspective { fov_y_deg: 100.0 }, width: 48, height: 48 };
    Setup::Render(s)
}

/// The wavelet on a coarse 6^3 grid (a tet's scalars span about a tenth of the range, so sampling
/// steps over narrow features) under transfer function `tf(range, unit)`.
fn wavelet_scene(tf: fn((f64, f64), f64) -> TransferFunction) -> Setup {
    let mesh = structured_grid([6, 6, 6], GridSplit::Five, wavelet);
    let Setup::Render(mut s) = scene(mesh, "f") else { unreachable!("scene renders") };
    let (lo, hi) = s.mesh.field("f").expect("the grid's field").range();
    let (a, b) = s.mesh.bounds();
    s.tf = tf((lo as f64, hi as f64), (b - a).length() / 4.0);
    Setup::Render(s)
}

/// Three opacity spikes `width` of the range wide (peak 0.8) at 30, 50 and 70% of the range, over
/// a blue-yellow-red map, opacities per `unit` / 8 (`tetvr bench`'s high-frequency scene uses it too).
pub fn spikes((lo, hi): (f64, f64), unit: f64, width: f64) -> TransferFunction {
    let at = |f: f64| lo + f * (hi - lo);
    let mut opacity = vec![(lo, 0.0)];
    for c in [0.3, 0.5, 0.7] {
        opacity.extend([(at(c - width / 2.0), 0.0), (at(c), 0.8), (at(c + width / 2.0), 0.0)]);
    }
    opacity.push((hi, 0.0));
    let colour = [(lo, [0.2, 0.3, 0.9]), (at(0.5), [0.9, 0.9, 0.2]), (hi, [0.9, 0.2, 0.1])];
    TransferFunction::new(&colour, &opacity, unit / 8.0).expect("a valid transfer function")
}

fn spikes_4_percent(range: (f64, f64), unit: f64) -> TransferFunction {
    spikes(range, unit, 0.04)
}

fn spikes_half_percent(range: (f64, f64), unit: f64) -> TransferFunction {
    spikes(range, unit, 0.005)
}

/// Opacity 0 below mid-range, 1 above (a step of 0.1% of the range).
fn step((lo, hi): (f64, f64), unit: f64) -> TransferFunction {
    let mid = 0.5 * (lo + hi);
    let opacity = [(lo, 0.0), (mid, 0.0), (mid + 1e-3 * (hi - lo), 1.0), (hi, 1.0)];
    TransferFunction::new(&[(lo, [0.2, 0.3, 0.9]), (hi, [0.9, 0.2, 0.1])], &opacity, unit).expect("a valid transfer function")
}

/// Ten opacity spikes (peak 0.8), each 0.2% of the range wide, evenly over the range.
fn ten_spikes((lo, hi): (f64, f64), unit: f64) -> TransferFunction {
    let at = |f: f64| lo + f * (hi - lo);
    let mut opacity = vec![(lo, 0.0)];
    for k in 0..10 {
        let c = (k as f64 + 0.5) / 10.0;
        opacity.extend([(at(c - 0.001), 0.0), (at(c), 0.8), (at(c + 0.001), 0.0)]);
    }
    opacity.push((hi, 0.0));
    TransferFunction::new(&[(lo, [0.2, 0.3, 0.9]), (at(0.5), [0.9, 0.9, 0.2]), (hi, [0.9, 0.2, 0.1])], &opacity, unit / 8.0).expect("a valid transfer function")
}

/// Opacity 0.3 below mid-range, 0.9 above, and the colour jumping from blue to orange there, both
/// over 0.01% of the range.
fn two_level_step((lo, hi): (f64, f64), unit: f64) -> TransferFunction {
    let (mid, above) = (0.5 * (lo + hi), 0.5 * (lo + hi) + 1e-4 * (hi - lo));
    let opacity = [(lo, 0.3), (mid, 0.3), (above, 0.9), (hi, 0.9)];
    let colour = [(lo, [0.1, 0.2, 0.8]), (mid, [0.2, 0.4, 0.9]), (above, [1.0, 0.5, 0.05]), (hi, [0.9, 0.3, 0.0])];
    TransferFunction::new(&colour, &opacity, unit).expect("a valid transfer function")
}

/// The 6^3 wavelet grid over [-1, 1]^3 with its far z layer pulled back until its longest edge is
/// 1,000 times the grid's median, seen straight down z (orthographic) through the near layers
/// first: segments from a tenth of the median to 1,000 times it in one picture.
fn long_edge_scene() -> Setup {
    let grid = structured_grid([6, 6, 6], GridSplit::Five, wavelet);
    let median = median_edge(&grid);
    let far = -1.0 + 2.0 / 6.0;
    let stretch = |p: DVec3| if p.z < far + 1e-9 { DVec3::new(p.x, p.y, far - (far - p.z) / (2.0 / 6.0) * 1000.0 * median) } else { p };
    let world: Vec<[f64; 3]> = grid.positions().iter().map(|p| stretch(glam::Vec3::from_array(*p).as_dvec3() + grid.origin()).to_array()).collect();
    let field = grid.field("f").expect("the grid's field").clone();
    let mesh = match TetMesh::from_tets(&world, grid.tets().to_vec(), vec![field]) {
        Ok(m) => m,
        Err(e) => return Setup::Skip(e.to_string()),
    };
    let (lo, hi) = mesh.field("f").expect("the field").range();
    // Opacity per 20 median edges: the near layers are translucent, the far one nearly opaque.
    let tf = viridis((lo as f64, hi as f64), 20.0 * median);
    let camera = Camera { eye: DVec3::new(0.01, 0.02, 3.0), target: DVec3::new(0.01, 0.02, 0.0), up: DVec3::Y, projection: Projection::Orthographic { half_height: 1.1 }, width: 48, height: 48 };
    Setup::Render(Scene { mesh, field: "f".into(), tf, camera, truth: Truth::Reference, table_length: None, tolerance: DEFAULT_TOLERANCE })
}

/// The median edge length of a mesh's tets (each tet's six edges, shared ones counted per tet).
pub fn median_edge(mesh: &TetMesh) -> f64 {
    let p = mesh.positions();
    let mut lengths: Vec<f64> = mesh.tets().iter().flat_map(|t| {
        [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)].map(|(a, b)| (glam::Vec3::from_array(p[t[a] as usize]) - glam::Vec3::from_array(p[t[b] as usize])).length() as f64)
    }).collect();
    lengths.sort_by(f64::total_cmp);
    lengths[lengths.len() / 2]
}

/// The 12^3 wavelet grid under viridis, rendered for `tolerance`.
fn tolerance_scene(tolerance: f64) -> Setup {
    let Setup::Render(s) = scene(structured_grid([12, 12, 12], GridSplit::Five, wavelet), "f") else { unreachable!("scene renders") };
    Setup::Render(Scene { tolerance, ..s })
}

/// The wavelet grid with the opacity unit at `factor` times the mesh's diagonal.
fn depth_scene(factor: f64) -> Setup {
    let mesh = structured_grid([12, 12, 12], GridSplit::Five, wavelet);
    let Setup::Render(mut s) = scene(mesh, "f") else { unreachable!("scene renders") };
    let (lo, hi) = s.mesh.field("f").expect("the grid's field").range();
    let (a, b) = s.mesh.bounds();
    s.tf = viridis((lo as f64, hi as f64), factor * (b - a).length());
    Setup::Render(s)
}

fn long_segment_scene() -> Setup {
    let mesh = structured_grid([6, 6, 6], GridSplit::Five, wavelet);
    let Setup::Render(mut s) = scene(mesh, "f") else { unreachable!("scene renders") };
    s.table_length = Some(s.mesh.longest_edge() / 8.0);
    Setup::Render(s)
}

/// The torus moved by `offset` and scaled by `scale` (its opacity unit and camera with it); the truth
/// is the f64 reference of the torus in place.
fn transformed_scene(env: &Env, offset: DVec3, scale: f64) -> Setup {
    let Setup::Render(base) = fixture_scene(env, "torus.vtu", "wave") else { return Setup::Skip("the torus fixture is not here".into()) };
    let world: Vec<[f64; 3]> = base.mesh.positions().iter().map(|p| ((glam::Vec3::from_array(*p).as_dvec3() + base.mesh.origin()) * scale + offset).to_array()).collect();
    let field = base.mesh.field("wave").expect("the torus field").clone();
    let mesh = match TetMesh::from_tets(&world, base.mesh.tets().to_vec(), vec![field]) {
        Ok(m) => m,
        Err(e) => return Setup::Skip(e.to_string()),
    };
    let caster = crate::raycast::Raycaster::new(&base.mesh, "wave").expect("the torus builds");
    let settings = crate::raycast::RaycastSettings { early_termination: 1.0, ..Default::default() };
    let (truth, _) = caster.render(&base.camera, crate::optics::Integrator::Exact(&base.tf), settings, &|_| {});
    let (lo, hi) = mesh.field("wave").expect("the field").range();
    let (a, b) = base.mesh.bounds();
    let tf = viridis((lo as f64, hi as f64), (b - a).length() / 8.0 * scale);
    let c = base.camera;
    let camera = Camera { eye: c.eye * scale + offset, target: c.target * scale + offset, ..c };
    Setup::Render(Scene { mesh, field: "wave".into(), tf, camera, truth: Truth::Image(truth), table_length: None, tolerance: DEFAULT_TOLERANCE })
}

/// |p|^2 on an 8^3 grid over [-1, 1]^3 (vertex values are multiples of 1/16, exact), cut at values
/// that many vertices have exactly.
fn iso_at_vertices() -> Setup {
    let mesh = structured_grid([8, 8, 8], GridSplit::Five, |p| p.length_squared() as f32);
    Setup::Iso { mesh, field: "f".into(), isovalues: vec![0.0625, 0.25, 0.5, 0.5625] }
}

/// A small grid whose field has `bad` at point 7.
fn with_bad_value(bad: f32) -> crate::Result<TetMesh> {
    let grid = structured_grid([2, 2, 2], GridSplit::Five, |p| p.x as f32);
    let world: Vec<[f64; 3]> = grid.positions().iter().map(|p| (glam::Vec3::from_array(*p).as_dvec3() + grid.origin()).to_array()).collect();
    let mut values = grid.field("f").expect("the grid's field").values.clone();
    values[7] = bad;
    TetMesh::from_tets(&world, grid.tets().to_vec(), vec![point_field("f", values)])
}

/// A scene lit (`Setup::Lit`).
fn lit(setup: Setup, lighting: Lighting) -> Setup {
    match setup {
        Setup::Render(scene) => Setup::Lit(scene, lighting),
        other => other,
    }
}

/// A fixture scene under a thinner viridis (opacity 0.5 at the top, unit half the diagonal), so the
/// light reaches through it and a lit case measures the walk of its shadow rays more than the
/// vertex light's interpolation inside optically deep cells.
fn translucent(setup: Setup) -> Setup {
    match setup {
        Setup::Render(scene) => {
            let (lo, hi) = scene.mesh.field(&scene.field).expect("a loaded field").range();
            let (a, b) = scene.mesh.bounds();
            let tf = TransferFunction::preset("viridis", (lo as f64, hi as f64), 0.5, (b - a).length() / 2.0).expect("a known preset");
            Setup::Render(Scene { tf, ..scene })
        }
        other => other,
    }
}

/// Looking along +y at [-1, 1]^3 orthographically (the camera's right is +x, its up +z), 32 pixels.
fn side_view(half_height: f64) -> Camera {
    Camera { eye: DVec3::new(0.0, -3.0, 0.0), target: DVec3::ZERO, up: DVec3::Z, projection: Projection::Orthographic { half_height }, width: 32, height: 32 }
}

/// A constant field on an 8^3 grid lit from +x: every ray runs 2 through the slab at one light,
/// exp(-tau (1 - x)). The field is flat, so the shading is the ambient plus the rest times the light.
fn shadow_slab() -> Setup {
    let mesh = structured_grid([8, 8, 8], GridSplit::Five, |_| 0.5);
    let tf = TransferFunction::new(&[(0.0, [1.0, 0.8, 0.6])], &[(0.0, 0.5)], 1.0).expect("a valid transfer function");
    let lighting = Lighting { shadows: true, light: (90.0, 0.0), ..Lighting::default() };
    let camera = side_view(1.0);
    let tau = tf.extinction(0.5);
    let seg = integrate_segment(&tf, 0.5, 0.5, 2.0);
    let truth = analytic(&camera, |o, _| {
        let k = lighting.ambient + (1.0 - lighting.ambient) * (-tau * (1.0 - o.x)).exp();
        [seg[0] * k, seg[1] * k, seg[2] * k, seg[3]]
    });
    Setup::Lit(Scene { mesh, field: "f".into(), tf, camera, truth: Truth::Image(truth), table_length: None, tolerance: DEFAULT_TOLERANCE }, lighting)
}

/// A constant field on an 8^3 grid under an ambient light occluded within 0.5: the shading is the
/// ambient share times the occlusion plus the rest (a flat field takes the light less its ambient
/// share, unshadowed).
fn occluded_cube() -> Setup {
    let mesh = structured_grid([8, 8, 8], GridSplit::Five, |_| 0.5);
    let tf = TransferFunction::new(&[(0.0, [1.0, 0.8, 0.6])], &[(0.0, 0.5)], 1.0).expect("a valid transfer function");
    let lighting = Lighting { ambient: 0.6, ambient_occlusion: 0.5, ..Lighting::default() };
    Setup::Lit(Scene { mesh, field: "f".into(), tf, camera: side_view(1.1), truth: Truth::Reference, table_length: None, tolerance: DEFAULT_TOLERANCE }, lighting)
}

/// tests/shadows.rs's ball over a plate at 8^3 cells, lit from above.
fn ball_over_plate() -> Setup {
    let mesh = structured_grid([8, 8, 8], GridSplit::Five, |p| {
        let ball = (-(p - DVec3::new(0.0, 0.0, 0.35)).length_squared() / 0.08).exp();
        let plate = if p.z < -0.6 { 0.45 } else { 0.0 };
        (ball + plate) as f32
    });
    lit_grid(mesh, "cool-warm", 0.15, Lighting { shadows: true, light: (0.0, 90.0), ..Lighting::default() })
}

/// A dense block over x >= 1/2, z >= 1/4 of an 8^3 grid (grid planes), lit from +x: its shadow's
/// lower edge runs along the plane z = 1/4 of tet faces, and the light along it.
fn shadow_along_faces() -> Setup {
    let mesh = structured_grid([8, 8, 8], GridSplit::Five, |p| if p.x > 0.49 && p.z > 0.24 { 1.0 } else { 0.0 });
    lit_grid(mesh, "grayscale", 0.3, Lighting { shadows: true, light: (90.0, 0.0), ..Lighting::default() })
}

/// A grid's field over its range under `preset` (max opacity 0.9, `unit`), seen from the side.
fn lit_grid(mesh: TetMesh, preset: &str, unit: f64, lighting: Lighting) -> Setup {
    let (lo, hi) = mesh.field("f").expect("the grid's field").range();
    let tf = TransferFunction::preset(preset, (lo as f64, hi as f64), 0.9, unit).expect("a known preset");
    Setup::Lit(Scene { mesh, field: "f".into(), tf, camera: side_view(1.1), truth: Truth::Reference, table_length: None, tolerance: DEFAULT_TOLERANCE }, lighting)
}

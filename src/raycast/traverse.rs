//! The cell-to-cell walk of one ray: enter at a boundary face, leave each tet through the face the
//! Plücker signs pick, integrate the segment, continue in the neighbour; after a boundary face, look for
//! the next entry (non-convex meshes). Flat arrays, no recursion, no allocation.

use super::bvh::{entry_near, BoundaryBvh, Entry};
use super::empty_space::HiddenTets;
use super::plucker::{Projected, RayFrame};
use crate::mesh::adjacency::BOUNDARY;
use crate::mesh::convexity::ConvexBoundary;
use crate::mesh::piece_boundary::PieceBoundary;
use crate::mesh::split::TET_FACES;
use crate::mesh::{Association, FaceAdjacency, TetMesh};
use crate::optics::context::{face_cos, ContextLayer};
use crate::optics::iso_layer::composite_segment;
use crate::optics::iso_normals::SurfaceFrame;
use crate::optics::segment::{composite, integrate_weighted, Rgba, MAX_PIECE_DEPTH};
use crate::optics::shading::{LightTerms, RayLight, ShadeFactor, Shading};
pub use crate::optics::{Integrator, IsoLayer};
use crate::raycast::vertex_light::VertexLight;
use glam::{DVec2, DVec3, Vec3};

/// Everything the walk reads, built once per mesh and field.
pub struct Walker<'a> {
    pub mesh: &'a TetMesh,
    pub adjacency: &'a FaceAdjacency,
    /// Where empty space is skipped (`empty_space`), the tets the walk treats as outside the mesh:
    /// a face into one ends the stretch, and `bvh` (the visible part's) finds the next entry.
    pub hidden: Option<&'a HiddenTets>,
    pub bvh: &'a BoundaryBvh,
    pub values: &'a [f32],
    pub association: Association,
    /// Slack for finding the re-entry face at the exit point of a concave edge (1e-9 of the diagonal):
    /// used only to search the boundary, never inside the walk.
    pub reentry_slack: f64,
    /// Present when the mesh is convex (`mesh::convexity`): a ray that leaves it is done, with no
    /// re-entry search, and its entry is first looked for next to the previous ray's. (Rounded
    /// projections can fold the boundary by a rounding-level amount where the ray grazes the
    /// silhouette; a second entry there would add a segment of rounding-level length, nothing visible.)
    pub convex: Option<&'a ConvexBoundary>,
    /// Isosurfaces to draw (point fields only).
    pub isos: &'a [IsoLayer],
    /// The vertex gradients smooth isosurfaces are shaded by (`optics::iso_normals`); None: flat.
    pub vertex_gradients: Option<&'a [[f32; 3]]>,
    /// The layer drawn where a ray crosses the boundary (`optics::context`).
    pub context: ContextLayer<'a>,
    /// A distributed mesh's piece: its interface faces get no context layer.
    pub piece: Option<&'a PieceBoundary>,
    /// Gradient shading of each segment (`optics::shading`), or unlit.
    pub shading: Option<Shading>,
    /// How much of the light reaches each point (`--shadows`).
    pub light: Light<'a>,
}

/// How much of the light reaches the volume.
#[derive(Clone, Copy)]
pub enum Light<'a> {
    /// All of it (no shadows).
    Full,
    /// The light at each mesh vertex (`VertexLight`: the light's transmittance, the ambient
    /// light's visibility), linear in each tet: each segment is lit by it exactly
    /// (`LightTerms::apply_varying`).
    PerVertex(&'a [VertexLight]),
    /// The light at any point (relative to the mesh origin) in tet `tet` where the field is `s`,
    /// traced there: the brute-force reference, at every quadrature node of every segment (exact
    /// integration only).
    Traced(&'a (dyn Fn(glam::DVec3, usize, f64) -> DVec2 + Sync)),
}

#[derive(Debug, Clone, Copy, Default)]
pub struct RayResult {
    pub rgba: Rgba,
    pub steps: u32,
    /// A tet where no face qualified as the exit (rounding made the edge signs inconsistent): the walk
    /// took the least-violated face and may have left the ray's true path.
    pub lost: bool,
    /// Hit the step cap.
    pub stuck: bool,
}

/// One contiguous stretch of a ray inside the mesh: where it entered and left (depth along the ray)
/// and what it integrated there, premultiplied RGBA. A deep image keeps these per pixel, so the
/// stretches of a mesh's pieces, walked apart, composite into the whole mesh's pixel exactly.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Run {
    pub t_in: f64,
    pub t_out: f64,
    pub rgba: Rgba,
}

/// Collects a ray's runs while it walks.
struct RunSink<'r> {
    runs: &'r mut Vec<Run>,
    /// Where the current stretch began (NaN between stretches), and the depth walked to.
    t_in: f64,
    t_last: f64,
}

impl RunSink<'_> {
    /// Close the current stretch at `t_out` with what it gathered (nothing for a stretch not begun).
    fn close(&mut self, rgba: &mut Rgba, t_out: f64) {
        if !self.t_in.is_nan() {
            self.runs.push(Run { t_in: self.t_in, t_out, rgba: std::mem::take(rgba) });
        }
        self.t_in = f64::NAN;
    }
}

/// Where a ray starts: outside the mesh, or inside tet `tet` at its origin with these corner weights.
#[derive(Debug, Clone, Copy)]
pub enum Start {
    Outside,
    Inside { tet: u32, weights: [f64; 4] },
}

/// The face the ray entered the current tet through, one corner per slot, in the order the ray sees
/// counter-clockwise: the edge products cross(b, c), cross(c, a), cross(a, b) of slots (a, b, c) are all
/// resolved positive, and each is the (unnormalised) barycentric weight of the slot opposite it.
#[derive(Clone, Copy, Default)]
struct Corner {
    id: u32,
    proj: Projected,
    value: f64,
    /// The product of the edge opposite this corner, clamped at 0.
    weight: f64,
}

/// The slot a step replaces, from the signs of cross(d, a), cross(d, b), cross(d, c) as bits 0, 1, 2
/// (d: the tet's fourth vertex). The ray leaves through the face that keeps d and drops slot m exactly
/// when cross(d, succ(m)) > 0 > cross(d, pred(m)); 3: all signs equal, which consistent signs never give.
const DROP: [usize; 8] = [3, 2, 0, 0, 1, 2, 1, 3];
const SUCC: [usize; 3] = [1, 2, 0];
const PRED: [usize; 3] = [2, 0, 1];

/// The tet the walk is in and the face it entered through (local index `face`: the fourth vertex
/// `ids[face]` is the only one not yet projected).
struct Cell {
    tet: usize,
    ids: [u32; 4],
    face: usize,
    corners: [Corner; 3],
}

impl Walker<'_> {
    /// The light at mesh vertex `v` (`VertexLight`; full without a vertex light).
    #[inline(always)]
    fn light_at(&self, v: u32) -> DVec2 {
        match self.light {
            Light::PerVertex(l) => glam::Vec2::from_array(l[v as usize]).as_dvec2(),
            _ => DVec2::ONE,
        }
    }

    /// The field at mesh vertex `v` (a cell field has none: its value is the tet's).
    #[inline(always)]
    fn value_at(&self, v: u32) -> f64 {
        match self.association {
            Association::Point => self.values[v as usize] as f64,
            Association::Cell => 0.0,
        }
    }

    #[inline(always)]
    fn vertex(&self, ray: &RayFrame, v: u32) -> (Projected, f64) {
        let p = Vec3::from_array(self.mesh.positions()[v as usize]).as_dvec3();
        (ray.project(p), self.value_at(v))
    }

    /// The cell a boundary entry leads into: the face's corners in counter-clockwise order (the reverse
    /// of its outward `TET_FACES` order, which the ray crosses against).
    fn entered(&self, e: &Entry) -> Cell {
        let (tet, face) = ((e.tet_face / 4) as usize, (e.tet_face % 4) as usize);
        let corners = [0, 2, 1].map(|k| Corner { id: e.ids[k], proj: e.proj[k], value: self.value_at(e.ids[k]), weight: e.products[k] });
        Cell { tet, ids: self.mesh.tets()[tet], face, corners }
    }

    /// The cell of a ray that starts inside `tet`: entered, behind the origin, through the face whose
    /// edge signs are all negative in outward order (the least violated one if rounding leaves none).
    fn started_in(&self, ray: &RayFrame, tet: usize) -> (Cell, bool) {
        let ids = self.mesh.tets()[tet];
        let proj = ids.map(|v| self.vertex(ray, v));
        let mut best = (0, f64::NEG_INFINITY, [Corner::default(); 3]);
        for (face, &[x, y, z]) in TET_FACES.iter().enumerate() {
            let corner = |k: usize, i: usize, j: usize| {
                let side = ray.side(ids[i], proj[i].0, ids[j], proj[j].0);
                (Corner { id: ids[k], proj: proj[k].0, value: proj[k].1, weight: (-side.value).max(0.0) }, !side.positive, -side.value)
            };
            // Counter-clockwise as the ray sees it: (x, z, y), each with the product of its opposite edge.
            let c = [corner(x, y, z), corner(z, x, y), corner(y, z, x)];
            let worst = c.iter().map(|c| if c.1 { f64::INFINITY } else { c.2 }).fold(f64::INFINITY, f64::min);
            if c.iter().all(|c| c.1) {
                return (Cell { tet, ids, face, corners: c.map(|c| c.0) }, false);
            }
            if worst > best.1 {
                best = (face, worst, c.map(|c| c.0));
            }
        }
        (Cell { tet, ids, face: best.0, corners: best.2 }, true)
    }

    /// Where the ray next enters the mesh. For a convex mesh `hint` holds the boundary face (its position
    /// in the adjacency's list) the previous ray entered through, or `NO_HINT`, and is updated.
    fn entry(&self, ray: &RayFrame, t_min: f64, after: (f64, u32), hint: &mut u32) -> Option<Entry> {
        let Some(boundary) = self.convex else {
            return self.bvh.first_entry(self.mesh, ray, t_min, after, false);
        };
        let faces = self.adjacency.boundary_faces();
        if let Some((e, i)) = entry_near(self.mesh, boundary, faces, ray, *hint, t_min) {
            *hint = i;
            return Some(e);
        }
        let e = self.bvh.first_entry(self.mesh, ray, t_min, after, true)?;
        *hint = faces.binary_search(&e.tet_face).map_or(NO_HINT, |i| i as u32);
        Some(e)
    }

    /// Composite the context layer where the ray crosses the boundary face with vertices `ids` (their
    /// projections `face`) at distance `t`; true once opaque enough to stop.
    fn context_layer(&self, r: &mut RayResult, ids: [u32; 3], face: [Projected; 3], t: f64, max_alpha: f64) -> bool {
        if self.piece.is_some_and(|p| p.is_interface(ids)) {
            return false;
        }
        let p = face.map(|q| [q.x, q.y, q.z]);
        let Some(layer) = self.context.at_crossing(ids, face.map(|q| [q.x, q.y]), t, || face_cos(p[0], p[1], p[2])) else {
            return false;
        };
        composite(&mut r.rgba, layer);
        r.rgba[3] >= max_alpha
    }

    /// Walk one ray; stop at `max_alpha` accumulated opacity or `max_steps` tets. `hint`: see `entry`
    /// (one per run of neighbouring rays).
    ///
    /// Each step projects the tet's one new vertex d and takes the three products cross(d, a),
    /// cross(d, b), cross(d, c) with the entry face's corners; their signs pick the exit face (`DROP`),
    /// which keeps d in place of one corner. The exit face's three weights are two of the new products
    /// and the dropped corner's old one, so every edge product is computed once per ray.
    pub fn cast(&self, ray: &RayFrame, start: Start, integrator: Integrator, max_alpha: f64, max_steps: u32, hint: &mut u32) -> RayResult {
        self.walk(ray, start, integrator, max_alpha, max_steps, f64::INFINITY, hint, None)
    }

    /// The walk of `cast` up to depth `t_stop` along the ray, the last segment cut there: what a
    /// shadow ray integrates from outside the mesh to the point it lights, or an occlusion ray from
    /// inside out to its radius.
    #[allow(clippy::too_many_arguments)]
    pub fn cast_to(&self, ray: &RayFrame, start: Start, integrator: Integrator, max_alpha: f64, max_steps: u32, t_stop: f64, hint: &mut u32) -> RayResult {
        self.walk(ray, start, integrator, max_alpha, max_steps, t_stop, hint, None)
    }

    /// The same walk without early termination, keeping each stretch inside the mesh as a `Run` in
    /// `runs` (front to back) instead of compositing them together; the result's colour is left
    /// empty (the runs hold it).
    pub fn cast_runs(&self, ray: &RayFrame, start: Start, integrator: Integrator, max_steps: u32, hint: &mut u32, runs: &mut Vec<Run>) -> RayResult {
        let mut sink = RunSink { runs, t_in: f64::NAN, t_last: 0.0 };
        let mut r = self.walk(ray, start, integrator, f64::INFINITY, max_steps, f64::INFINITY, hint, Some(&mut sink));
        // A walk that stopped inside (stuck, or a layer that made it opaque) ends its stretch there.
        let t_last = sink.t_last;
        sink.close(&mut r.rgba, t_last);
        r
    }

    /// Inlined into `cast` and `cast_runs` alike, so the plain walk carries no test of the sink.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn walk(&self, ray: &RayFrame, start: Start, integrator: Integrator, max_alpha: f64, max_steps: u32, t_stop: f64, hint: &mut u32, mut sink: Option<&mut RunSink>) -> RayResult {
        let mut r = RayResult::default();
        // (cell, entry depth, entry scalar)
        let mut state = match start {
            Start::Inside { tet, weights } => {
                let (c, lost) = self.started_in(ray, tet as usize);
                r.lost = lost;
                let s = match self.association {
                    Association::Cell => self.values[tet as usize] as f64,
                    Association::Point => (0..4).map(|k| weights[k] * self.value_at(c.ids[k])).sum(),
                };
                let l = (0..4).map(|k| weights[k] * self.light_at(c.ids[k])).sum::<DVec2>();
                if let Some(sink) = sink.as_deref_mut() {
                    sink.t_in = 0.0;
                }
                Some((c, 0.0f64, s, l))
            }
            Start::Outside => None,
        };
        let mut t_min = 0.0;
        let mut last_entry = (f64::NEG_INFINITY, 0u32);
        // Without isosurfaces, segments wait in a short queue and are looked up a few steps behind the
        // walk, so the table lookups (long dependent chains) overlap with the walk's own work. Compositing
        // still stops at the same segment: the picture is the same, the walk may run LAG - 1 steps on.
        // A deep walk composites each segment at once, so every run ends where its last segment does.
        let queued = (self.isos.is_empty() || self.association == Association::Cell) && matches!(self.context, ContextLayer::None) && sink.is_none() && matches!(self.light, Light::Full);
        let mut queue = [Queued { s_in: 0.0, s_out: 0.0, length: 0.0, shade: ShadeFactor::NONE }; LAG];
        // The light in the ray's frame, where the walk's gradients are (the ray is +z there).
        let light = self.shading.map(|s| (s, Shading::for_ray(ray.rotate(s.light), glam::DVec3::Z)));
        let mut waiting = 0;
        loop {
            let (mut cell, mut t_in, mut s_in, mut l_in) = match state.take() {
                Some(s) => s,
                None => match self.entry(ray, t_min, last_entry, hint) {
                    None => {
                        drain(&mut r, integrator, &queue[..waiting], max_alpha);
                        return r;
                    }
                    Some(e) if e.t >= t_stop => {
                        drain(&mut r, integrator, &queue[..waiting], max_alpha);
                        return r;
                    }
                    Some(e) => {
                        last_entry = (e.t, e.tet_face);
                        if let Some(sink) = sink.as_deref_mut() {
                            (sink.t_in, sink.t_last) = (e.t, e.t);
                        }
                        if self.context_layer(&mut r, e.ids, e.proj, e.t, max_alpha) {
                            return r;
                        }
                        let c = self.entered(&e);
                        let s = match self.association {
                            Association::Cell => self.values[c.tet] as f64,
                            Association::Point => (0..3).map(|k| e.weights[k] * self.value_at(e.ids[k])).sum(),
                        };
                        let l = (0..3).map(|k| e.weights[k] * self.light_at(e.ids[k])).sum::<DVec2>();
                        (c, e.t, s, l)
                    }
                },
            };
            loop {
                if r.steps >= max_steps {
                    r.stuck = true;
                    drain(&mut r, integrator, &queue[..waiting], max_alpha);
                    return r;
                }
                r.steps += 1;
                let d = cell.ids[cell.face];
                let (d_proj, d_value) = self.vertex(ray, d);
                let c = &cell.corners;
                let q = ray.sides_from(d, d_proj, [(c[0].id, c[0].proj), (c[1].id, c[1].proj), (c[2].id, c[2].proj)]);
                let signs = q[0].positive as usize | (q[1].positive as usize) << 1 | (q[2].positive as usize) << 2;
                let m = match DROP[signs] {
                    3 => {
                        // All three signs equal (rounding made them inconsistent with the entry face):
                        // drop the slot whose condition fails by the least.
                        r.lost = true;
                        let violation = |m: usize| if signs == 7 { q[PRED[m]].value.abs() } else { q[SUCC[m]].value.abs() };
                        (0..3).min_by(|&a, &b| violation(a).total_cmp(&violation(b))).unwrap_or(0)
                    }
                    m => m,
                };
                // The exit face keeps d in slot m: slot m keeps its weight, the other two take new ones.
                let mut raw = [c[0].weight, c[1].weight, c[2].weight];
                raw[SUCC[m]] = (-q[PRED[m]].value).max(0.0);
                raw[PRED[m]] = q[SUCC[m]].value.max(0.0);
                let (mut z, mut v) = ([c[0].proj.z, c[1].proj.z, c[2].proj.z], [c[0].value, c[1].value, c[2].value]);
                (z[m], v[m]) = (d_proj.z, d_value);
                // Weighted means of the exit corners: one division for depth and scalar.
                let sum = raw[0] + raw[1] + raw[2];
                let (w, inv) = if sum > 0.0 { (raw, 1.0 / sum) } else { ([1.0; 3], 1.0 / 3.0) };
                let mut t_out = ((w[0] * z[0] + w[1] * z[1] + w[2] * z[2]) * inv).max(t_in);
                let mut s_out = match self.association {
                    Association::Cell => self.values[cell.tet] as f64,
                    Association::Point => (w[0] * v[0] + w[1] * v[1] + w[2] * v[2]) * inv,
                };
                let l_out = match self.light {
                    Light::PerVertex(_) => {
                        let mut ids = [c[0].id, c[1].id, c[2].id];
                        ids[m] = d;
                        (w[0] * self.light_at(ids[0]) + w[1] * self.light_at(ids[1]) + w[2] * self.light_at(ids[2])) * inv
                    }
                    _ => DVec2::ONE,
                };
                // A ray that ends in this tet (`cast_to`): its last segment is cut where it ends.
                let ends = t_out >= t_stop;
                if ends {
                    let u = if t_out > t_in { ((t_stop - t_in) / (t_out - t_in)).clamp(0.0, 1.0) } else { 1.0 };
                    (t_out, s_out) = (t_stop.max(t_in), s_in + (s_out - s_in) * u);
                }
                if let Some(sink) = sink.as_deref_mut() {
                    sink.t_last = t_out;
                }
                let terms = light.as_ref().map(|(shading, ray_light)| (tet_terms(shading, ray_light, &cell.corners, d_proj, d_value), (shading, ray_light)));
                let shade = terms.map_or(ShadeFactor::NONE, |((t, _), _)| t.full());
                let length = t_out - t_in;
                // An isosurface crossing's normal: the tet's gradient (flat), or the vertex gradients
                // at the crossing (t_in + u length on the ray, the ray frame's +z axis). Built only at
                // a crossing: most segments cross nothing.
                let surface = |facet: DVec3| self.surface_frame(ray, &cell.corners, (d, d_proj), facet, (t_in, s_in, length, s_out));
                if queued {
                    queue[waiting] = Queued { s_in, s_out, length: t_out - t_in, shade };
                    waiting += 1;
                    if waiting == LAG {
                        if drain(&mut r, integrator, &queue, max_alpha) {
                            return r;
                        }
                        waiting = 0;
                    }
                } else {
                    // Isosurfaces on a point field, or a light that varies: each segment composites at
                    // once, with its crossings. Unlit, the volume between them is the table's alone
                    // (the lit pieces stay out of the walk's loop: `composite_lit`).
                    let isos = if self.association == Association::Cell { &[][..] } else { self.isos };
                    let done = match terms {
                        None => {
                            let layer = |iso: &IsoLayer, _| crate::optics::iso_layer::shade(iso, surface(headlight_gradient(&cell.corners, d_proj, d_value)).headlight_cos(iso.value));
                            composite_segment(&mut r.rgba, isos, s_in, s_out, |sa, sb, ua, ub| integrator.segment(sa, sb, (ub - ua) * length), layer, max_alpha)
                        }
                        Some(((terms, g), lighting)) => {
                            let normal = |value: f64| surface(g).gradient(value);
                            let segment = LitSegment { s: (s_in, s_out), t_in, length, light: (l_in, l_out), terms, normal: &normal, lighting, tet: cell.tet };
                            self.composite_lit(&mut r.rgba, isos, ray, &segment, integrator, max_alpha)
                        }
                    };
                    if done {
                        return r;
                    }
                }
                if ends {
                    drain(&mut r, integrator, &queue[..waiting], max_alpha);
                    return r;
                }
                // The exit face is the one opposite the dropped corner.
                let next = self.adjacency.neighbor(cell.tet, local_index(cell.ids, c[m].id));
                if next == BOUNDARY || self.hidden.is_some_and(|h| h.contains((next / 4) as usize)) {
                    // The exit face: d in slot m, the two other slots kept.
                    let face = ([d, c[SUCC[m]].id, c[PRED[m]].id], [d_proj, c[SUCC[m]].proj, c[PRED[m]].proj]);
                    if self.context_layer(&mut r, face.0, face.1, t_out, max_alpha) {
                        return r;
                    }
                    if let Some(sink) = sink.as_deref_mut() {
                        sink.close(&mut r.rgba, t_out);
                    }
                    if self.convex.is_some() {
                        drain(&mut r, integrator, &queue[..waiting], max_alpha);
                        return r;
                    }
                    t_min = t_out - self.reentry_slack;
                    break;
                }
                // Into the neighbour, in place (the cell is larger than a copy should be).
                cell.corners[m] = Corner { id: d, proj: d_proj, value: d_value, weight: raw[m] };
                cell.corners[SUCC[m]].weight = raw[SUCC[m]];
                cell.corners[PRED[m]].weight = raw[PRED[m]];
                cell.tet = (next / 4) as usize;
                cell.ids = self.mesh.tets()[cell.tet];
                cell.face = (next % 4) as usize;
                // A point field goes on from the exit value; a cell field is constant in each tet, so the
                // next segment has the neighbour's value at both ends (carrying this tet's value in
                // made every segment a ramp between two cells).
                t_in = t_out;
                s_in = match self.association {
                    Association::Cell => self.values[cell.tet] as f64,
                    Association::Point => s_out,
                };
                l_in = l_out;
            }
        }
    }
}

/// The position of vertex `v` in `ids` (which holds it), without branches.
#[inline(always)]
fn local_index(ids: [u32; 4], v: u32) -> usize {
    (ids[1] == v) as usize | ((ids[2] == v) as usize) << 1 | ((ids[3] == v) as usize * 3)
}

/// No entry face known yet (see `Walker::entry`).
pub const NO_HINT: u32 = u32::MAX;

/// Segments a ray may walk ahead of its compositing.
const LAG: usize = 4;

/// A shaded segment that composites at once: its scalars, where it starts along the ray, its length,
/// the vertex light at its ends, its tet's light for the volume, and what an isosurface in it is lit
/// by (its normal where it crosses a value, the light in the ray frame).
struct LitSegment<'a> {
    s: (f64, f64),
    t_in: f64,
    length: f64,
    light: (DVec2, DVec2),
    terms: LightTerms,
    normal: &'a dyn Fn(f64) -> DVec3,
    lighting: (&'a Shading, &'a RayLight),
    tet: usize,
}

impl Walker<'_> {
    /// `composite_segment` of a shaded segment: the volume between crossings and the isosurfaces
    /// lit by the vertex light, by the light traced at each quadrature node and crossing (the
    /// reference), or in full light.
    #[inline(never)]
    fn composite_lit(&self, acc: &mut Rgba, isos: &[IsoLayer], ray: &RayFrame, seg: &LitSegment, integrator: Integrator, max_alpha: f64) -> bool {
        let (terms, length, (l_in, l_out)) = (seg.terms, seg.length, seg.light);
        let layer = |iso: &IsoLayer, u: f64| {
            let light = match (self.light, integrator) {
                (Light::PerVertex(_), _) => l_in + (l_out - l_in) * u,
                (Light::Traced(trace), Integrator::Exact(_)) => trace(ray.origin + ray.direction * (seg.t_in + u * length), seg.tet, iso.value),
                _ => DVec2::ONE,
            };
            let (shading, ray_light) = seg.lighting;
            shading.surface_terms(ray_light, (seg.normal)(iso.value)).layer(iso.color, iso.opacity, light.x, light.y)
        };
        let piece = |sa: f64, sb: f64, ua: f64, ub: f64| match (self.light, integrator) {
            (Light::PerVertex(_), _) => {
                let (c, far) = integrator.segment_lit(sa, sb, (ub - ua) * length);
                let (a, b) = (l_in + (l_out - l_in) * ua, l_in + (l_out - l_in) * ub);
                terms.apply_varying(c, far, (a.x, b.x), (a.y, b.y))
            }
            (Light::Traced(trace), Integrator::Exact(tf)) => {
                // The light at each quadrature node, traced there.
                let at = |u: f64| ray.origin + ray.direction * (seg.t_in + (ua + (ub - ua) * u) * length);
                let (rgb, highlight, alpha) = integrate_weighted(tf, sa, sb, (ub - ua) * length, MAX_PIECE_DEPTH, |u| {
                    let light = trace(at(u), seg.tet, sa + (sb - sa) * u);
                    (terms.ambient * light.y + terms.direct * light.x, terms.highlight * light.x)
                });
                [rgb[0] + highlight, rgb[1] + highlight, rgb[2] + highlight, alpha]
            }
            _ => terms.full().apply(integrator.segment(sa, sb, (ub - ua) * length)),
        };
        composite_segment(acc, isos, seg.s.0, seg.s.1, piece, layer, max_alpha)
    }
}

/// A segment waiting for its lookup: its scalars, its length and its shading.
#[derive(Clone, Copy)]
struct Queued {
    s_in: f64,
    s_out: f64,
    length: f64,
    shade: ShadeFactor,
}

/// Composite queued segments front to back; true once opaque enough to stop (the rest of the queue
/// is dropped, as if the walk had stopped there).
fn drain(r: &mut RayResult, integrator: Integrator, queue: &[Queued], max_alpha: f64) -> bool {
    for q in queue {
        composite(&mut r.rgba, q.shade.apply(integrator.segment(q.s_in, q.s_out, q.length)));
        if r.rgba[3] >= max_alpha {
            return true;
        }
    }
    false
}

/// The light of the tet the walk is in for its volume, and its field gradient in the ray frame (what
/// a flat isosurface in it is lit by), from the entry face's corners and the fourth vertex.
fn tet_terms(shading: &Shading, light: &RayLight, corners: &[Corner; 3], d: Projected, d_value: f64) -> (LightTerms, DVec3) {
    let g = crate::optics::shading::gradient(ray_frame_corners(corners, d), [corners[0].value, corners[1].value, corners[2].value, d_value]);
    (shading.terms(light, g), g)
}

/// The tet's field gradient in the ray frame (the ray is +z), from the entry face's corners and the
/// fourth vertex, as marching tets computes it: an unlit isosurface's flat normal.
fn headlight_gradient(corners: &[Corner; 3], d: Projected, d_value: f64) -> DVec3 {
    let values = [corners[0].value, corners[1].value, corners[2].value, d_value].map(|v| v as f32);
    crate::iso::marching_tets::tet_gradient(ray_frame_corners(corners, d), values)
}

/// The corners of the tet the walk is in, in the ray frame: the entry face's, then d.
fn ray_frame_corners(corners: &[Corner; 3], d: Projected) -> [DVec3; 4] {
    [corners[0].proj, corners[1].proj, corners[2].proj, d].map(|q| DVec3::new(q.x, q.y, q.z))
}

impl Walker<'_> {
    /// How an isosurface crossing the segment `seg` (t_in, s_in, length, s_out) of the tet with entry
    /// face `corners` and fourth vertex `d` is shaded: by `facet`, its gradient in the ray frame, or with
    /// vertex gradients by theirs at the crossing.
    fn surface_frame(&self, ray: &RayFrame, corners: &[Corner; 3], d: (u32, Projected), facet: DVec3, seg: (f64, f64, f64, f64)) -> SurfaceFrame {
        let Some(gradients) = self.vertex_gradients else {
            return SurfaceFrame::flat(facet, DVec3::Z);
        };
        let (t_in, s_in, length, s_out) = seg;
        let ids = [corners[0].id, corners[1].id, corners[2].id, d.0];
        SurfaceFrame {
            corners: ray_frame_corners(corners, d.1),
            gradients: ids.map(|v| ray.rotate(crate::optics::iso_normals::at(gradients, v))),
            facet,
            origin: DVec3::ZERO,
            direction: DVec3::Z,
            t0: t_in,
            s0: s_in,
            dt_ds: length / (s_out - s_in),
            interpolated: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cross(a: (f64, f64), b: (f64, f64)) -> f64 {
        a.0 * b.1 - a.1 * b.0
    }

    #[test]
    fn the_dropped_slot_leaves_a_face_around_the_ray() {
        // The ray is the origin of the plane. Entry faces (a, b, c) around it, counter-clockwise, and a
        // fourth vertex d anywhere (a fixed-seed generator): the face that keeps d in place of slot
        // DROP[signs] must hold the origin, with all three products positive in slot order.
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut checked = 0;
        while checked < 10_000 {
            let mut c = [(next(), next()), (next(), next()), (next(), next())];
            if cross(c[1], c[2]) < 0.0 {
                c.swap(1, 2);
            }
            if !(cross(c[1], c[2]) > 0.0 && cross(c[2], c[0]) > 0.0 && cross(c[0], c[1]) > 0.0) {
                continue;
            }
            let d = (next(), next());
            let q = c.map(|x| cross(d, x));
            let signs = (q[0] > 0.0) as usize | ((q[1] > 0.0) as usize) << 1 | ((q[2] > 0.0) as usize) << 2;
            let m = DROP[signs];
            assert!(m < 3, "signs {signs:03b} from a consistent picture");
            let mut exit = c;
            exit[m] = d;
            let holds = cross(exit[1], exit[2]) >= 0.0 && cross(exit[2], exit[0]) >= 0.0 && cross(exit[0], exit[1]) >= 0.0;
            assert!(holds, "entry {c:?}, d {d:?}: dropping slot {m} loses the ray");
            // The exit face's weights (each slot's opposite edge) are what the step assigns: slot m keeps
            // its own, SUCC[m] takes -q[PRED[m]], PRED[m] takes q[SUCC[m]].
            let weight = |s: usize| cross(exit[SUCC[s]], exit[PRED[s]]);
            assert_eq!(weight(m), cross(c[SUCC[m]], c[PRED[m]]));
            assert_eq!(weight(SUCC[m]), -q[PRED[m]]);
            assert_eq!(weight(PRED[m]), q[SUCC[m]]);
            checked += 1;
        }
    }
}

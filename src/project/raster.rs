//! The software rasterizer: Shirley–Tuchman triangles into one screen tile, one fragment per covered
//! pixel centre, composited front to back.
//!
//! Coverage is crack-free: an edge function is always evaluated from the edge's lower-keyed end (the
//! global vertex index; a class-4 thick vertex sorts last) and negated for the other direction, so two
//! triangles sharing an edge, inside one tet or across neighbouring tets, compute bit-identical values
//! of opposite sign. A pixel centre exactly on an edge goes to the side that "owns" the edge (a top-left
//! rule: of the two directions of an edge exactly one owns). Every pixel centre is therefore covered
//! once by the triangles around it, never twice or not at all.
//!
//! Each fragment takes its front and back depth and scalar from the triangle's corners, perspective-
//! correct: 1/z and s/z are linear on screen over a planar face, so `z = 1 / lerp(1/z)`, `s = lerp(s/z) z`
//! (Kraus, Qiao & Ebert 2004). The segment length is `(z_back - z_front)` times the pixel's ray length
//! per unit depth, the same segment the ray caster integrates. `Interpolation::Linear` instead
//! interpolates thickness and scalars linearly on screen, the classic approximation, kept for comparison.
//!
//! Tets with a vertex behind the near plane or far off screen cannot be snapped; `draw_clipped` draws them
//! by intersecting each pixel's ray with the tet's four face planes in f64 (rays start at the eye, like
//! the ray caster's from inside the mesh).

use super::classify::{orient, Corner};
use super::screen::ScreenTransform;
use crate::optics::iso_layer::composite_segment;
use crate::optics::iso_normals::SurfaceFrame;
use crate::optics::shading::{self, ShadeFactor};
use crate::optics::{Integrator, IsoLayer};
use glam::DVec3;

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Interpolation {
    /// Depth and scalar interpolated perspective-correctly: exact for a linear field in a planar-faced tet.
    Perspective,
    /// Thickness and scalars interpolated linearly in screen space (what classic projected-tetrahedra
    /// renderers do); wrong under strong perspective.
    Linear,
}

/// Beyond any pixel coordinate: values are clamped here before the integer cast (a nearly horizontal
/// edge can put a row crossing far beyond i64; every caller clamps the result to a pixel range).
const FAR: f64 = (1u64 << 40) as f64;

/// `v` within [-FAR, FAR], NaN to -FAR (`f64::clamp` would keep a NaN, which no integer cast may see).
#[inline(always)]
#[allow(clippy::manual_clamp)]
fn near(v: f64) -> f64 {
    v.max(-FAR).min(FAR)
}

/// floor to i64 of `near(v)`. Inlined and without Rust's saturating cast, which costs twice the rest:
/// this runs for every triangle edge on every row.
#[inline(always)]
fn floor(v: f64) -> i64 {
    let v = near(v);
    // SAFETY: v is finite and within +-2^40, so it fits an i64.
    let i = unsafe { v.to_int_unchecked::<i64>() };
    i - i64::from((i as f64) > v)
}

/// ceil, likewise.
#[inline(always)]
fn ceil(v: f64) -> i64 {
    let v = near(v);
    // SAFETY: as in `floor`.
    let i = unsafe { v.to_int_unchecked::<i64>() };
    i + i64::from((i as f64) < v)
}

/// The pixels `first..first + len` whose centres (`i + 0.5`) lie in [lo, hi], as an inclusive range, or
/// None. Every pixel range in projection (tiles, tet and face bounds) comes from here.
pub(super) fn centre_span(lo: f64, hi: f64, first: u32, len: u32) -> Option<(u32, u32)> {
    let a = ceil(lo - 0.5).max(first as i64);
    let b = floor(hi - 0.5).min(first as i64 + len as i64 - 1);
    (a <= b).then_some((a as u32, b as u32))
}

/// A rectangle of the image and its pixels, composited in place.
pub struct Tile<'a> {
    pub x0: u32,
    pub y0: u32,
    pub width: u32,
    pub height: u32,
    /// Premultiplied RGBA, row-major within the tile.
    pub pixels: &'a mut [[f32; 4]],
    /// Squared tangents per image column and row (see `ScreenTransform::length_factors`).
    pub columns: &'a [f64],
    pub rows: &'a [f64],
    /// One tet's fragments, waiting for `flush` (reused: no allocation per tet); in a visibility
    /// cycle, all the cycle's tets' fragments, waiting for `flush_sorted`.
    pub pending: Vec<Fragment>,
    /// The pending tet's field gradient (shades the volume and isosurfaces).
    pub gradient: DVec3,
    /// With a vertex light: the pending tet's light and ambient light, linear in it
    /// (`Shading::vertex_light`).
    pub light_field: Option<[ClippedTet; 2]>,
    /// With smooth isosurfaces: the pending tet's corners and vertex gradients.
    pub surface: Option<TetSurface>,
    /// A cycle's tets drawn so far, in drawing order.
    pub deferred: Vec<Deferred>,
}

/// One tet of a visibility cycle whose fragments wait in `Tile::pending` for `flush_sorted`: where
/// they end there, the tet (its faces order them along each ray, its gradient shades isosurfaces)
/// and its centroid.
#[derive(Debug, Clone, Copy)]
pub struct Deferred {
    end: usize,
    tet: ClippedTet,
    centroid: DVec3,
    light_field: Option<[ClippedTet; 2]>,
    surface: Option<TetSurface>,
}

/// A covered pixel (index in the tile) and its segment, between rasterization and compositing.
#[derive(Debug, Clone, Copy)]
pub struct Fragment {
    pub index: u32,
    pub s_front: f32,
    pub s_back: f32,
    pub length: f32,
}

/// What drawing needs besides the geometry.
#[derive(Clone, Copy)]
pub struct Shading<'a> {
    pub integrator: Integrator<'a>,
    /// Isosurfaces to draw inside the volume (point fields only).
    pub isos: &'a [IsoLayer],
    pub interpolation: Interpolation,
    /// Perspective view: 1/z is linear on screen (orthographic: z itself is).
    pub perspective: bool,
    /// Stop compositing into a pixel at this opacity.
    pub max_alpha: f32,
    /// Gradient shading of the volume (`optics::shading`), or unlit.
    pub light: Option<shading::Shading>,
    /// With shadows or ambient occlusion: the light at each mesh vertex (`VertexLight`).
    pub vertex_light: Option<&'a [crate::raycast::vertex_light::VertexLight]>,
    /// The vertex gradients smooth isosurfaces are shaded by (`optics::iso_normals`); None: flat.
    pub vertex_gradients: Option<&'a [[f32; 3]]>,
}

/// What a smooth isosurface in the pending tet is shaded by: its corners, their vertex gradients, and
/// the field at corner 0 (its gradient is the tile's).
#[derive(Debug, Clone, Copy)]
pub struct TetSurface {
    pub corners: [DVec3; 4],
    pub gradients: [DVec3; 4],
    pub value0: f64,
}

impl Tile<'_> {
    /// Composite one segment, shaded by `shade`, into the tile pixel at `index` (front to back).
    #[inline(always)]
    fn composite(&mut self, index: usize, shading: &Shading, s_front: f32, s_back: f32, length: f32, shade: ShadeFactor) {
        let seg = shade.apply_f32(shading.integrator.segment_f32(s_front, s_back, length));
        let p = &mut self.pixels[index];
        let t = 1.0 - p[3];
        for k in 0..4 {
            p[k] += t * seg[k];
        }
    }

    /// Composite the pending fragments (one tet's: each pixel at most once, so their order is free).
    /// Kept apart from rasterization so the table lookups, each a long dependent chain, overlap in the
    /// CPU instead of queueing behind each pixel's interpolation.
    pub fn flush(&mut self, shading: &Shading, view: &ScreenTransform) -> u64 {
        let pending = std::mem::take(&mut self.pending);
        if shading.isos.is_empty() && shading.light.is_none() {
            for f in &pending {
                self.composite(f.index as usize, shading, f.s_front, f.s_back, f.length, ShadeFactor::NONE);
            }
        } else if shading.isos.is_empty() && self.light_field.is_none() {
            let g = self.gradient;
            for f in &pending {
                let shade = self.shade(f.index, g, shading, view);
                self.composite(f.index as usize, shading, f.s_front, f.s_back, f.length, shade);
            }
        } else {
            let (g, light_field, surface) = (self.gradient, self.light_field, self.surface);
            for f in &pending {
                self.composite_with_isos(f, g, light_field.as_ref(), surface.as_ref(), shading, view);
            }
        }
        let n = pending.len() as u64;
        self.pending = pending;
        self.pending.clear();
        n
    }

    /// The volume's shading at the tile pixel `index` of a tet with field gradient `g`: the pixel's
    /// ray gives the view.
    fn shade(&self, index: u32, g: DVec3, shading: &Shading, view: &ScreenTransform) -> ShadeFactor {
        let Some(light) = shading.light else {
            return ShadeFactor::NONE;
        };
        let d = view.ray(self.x0 + index % self.width, self.y0 + index / self.width).1.normalize();
        light.factor(&shading::Shading::for_ray(light.light, d), g)
    }

    /// A fragment and the isosurfaces it crosses, shaded by the field gradient `g` of its tet (the
    /// volume, and flat isosurfaces) or by its vertex gradients `surface` (smooth isosurfaces), and lit
    /// by its light `light_field` where there are shadows.
    fn composite_with_isos(&mut self, f: &Fragment, g: DVec3, light_field: Option<&[ClippedTet; 2]>, surface: Option<&TetSurface>, shading: &Shading, view: &ScreenTransform) {
        let (x, y) = (self.x0 + f.index % self.width, self.y0 + f.index / self.width);
        let frame = |o: DVec3, d: DVec3| match surface {
            Some(s) => SurfaceFrame::on_ray(s.corners, s.gradients, g, s.value0, o, d),
            None => SurfaceFrame::flat(g, d),
        };
        let mut acc = self.pixels[f.index as usize].map(|v| v as f64);
        let (integrator, length) = (shading.integrator, f.length as f64);
        let (s_front, s_back, max_alpha) = (f.s_front as f64, f.s_back as f64, shading.max_alpha as f64);
        let Some(light) = shading.light else {
            // Unlit: the layers by the headlight, the pixel's ray only where a crossing asks for it.
            let layer = |iso: &IsoLayer, _| {
                let (o, d) = view.ray(x, y);
                crate::optics::iso_layer::shade(iso, frame(o, d).headlight_cos(iso.value))
            };
            composite_segment(&mut acc, shading.isos, s_front, s_back, |sa, sb, ua, ub| integrator.segment(sa, sb, (ub - ua) * length), layer, max_alpha);
            self.pixels[f.index as usize] = acc.map(|v| v as f32);
            return;
        };
        let (o, d) = view.ray(x, y);
        let ray_light = shading::Shading::for_ray(light.light, d.normalize());
        let terms = light.terms(&ray_light, g);
        let frame = frame(o, d);
        let surface = |iso: &IsoLayer| light.surface_terms(&ray_light, frame.gradient(iso.value));
        match light_field {
            None => {
                let shade = terms.full();
                let layer = |iso: &IsoLayer, _| surface(iso).layer(iso.color, iso.opacity, 1.0, 1.0);
                composite_segment(&mut acc, shading.isos, s_front, s_back, |sa, sb, ua, ub| shade.apply(integrator.segment(sa, sb, (ub - ua) * length)), layer, max_alpha);
            }
            Some([direct, ambient]) => {
                // The light where the pixel's ray enters and leaves the tet, linear between.
                let ((l0, l1), (q0, q1)) = (direct.along(o, d), ambient.along(o, d));
                let (light, seen) = (|u: f64| l0 + (l1 - l0) * u, |u: f64| q0 + (q1 - q0) * u);
                let piece = |sa: f64, sb: f64, ua: f64, ub: f64| {
                    let (seg, far) = integrator.segment_lit(sa, sb, (ub - ua) * length);
                    terms.apply_varying(seg, far, (light(ua), light(ub)), (seen(ua), seen(ub)))
                };
                let layer = |iso: &IsoLayer, u: f64| surface(iso).layer(iso.color, iso.opacity, light(u), seen(u));
                composite_segment(&mut acc, shading.isos, s_front, s_back, piece, layer, max_alpha);
            }
        }
        self.pixels[f.index as usize] = acc.map(|v| v as f32);
    }

    /// Hold the pending fragments of `tet` (centroid `centroid`) with the cycle's others.
    pub fn defer(&mut self, tet: ClippedTet, centroid: DVec3) {
        self.deferred.push(Deferred { end: self.pending.len(), tet, centroid, light_field: self.light_field, surface: self.surface });
    }

    /// Composite a visibility cycle's fragments (`defer`red tet by tet), each pixel's in the order
    /// its ray meets them: by the middle of the ray's stretch inside the fragment's tet (the
    /// cycle's tets are disjoint, so any point of that stretch orders them), or, where rounding puts
    /// the ray just outside, by the tet's centroid along it.
    pub fn flush_sorted(&mut self, shading: &Shading, view: &ScreenTransform) -> u64 {
        let pending = std::mem::take(&mut self.pending);
        let deferred = std::mem::take(&mut self.deferred);
        let mut keyed: Vec<(u32, f64, usize, usize)> = Vec::with_capacity(pending.len());
        let mut start = 0;
        for (k, d) in deferred.iter().enumerate() {
            for (i, f) in pending.iter().enumerate().take(d.end).skip(start) {
                let (o, dir) = view.ray(self.x0 + f.index % self.width, self.y0 + f.index / self.width);
                let depth = d.tet.interval(o, dir).map_or_else(|| (d.centroid - o).dot(dir) / dir.length_squared(), |(t0, t1)| 0.5 * (t0 + t1));
                keyed.push((f.index, depth, i, k));
            }
            start = d.end;
        }
        keyed.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
        let mut drawn = 0;
        for &(index, _, i, k) in &keyed {
            if self.pixels[index as usize][3] >= shading.max_alpha {
                continue;
            }
            let f = pending[i];
            let d = &deferred[k];
            if shading.isos.is_empty() && d.light_field.is_none() {
                let shade = self.shade(f.index, d.tet.gradient, shading, view);
                self.composite(index as usize, shading, f.s_front, f.s_back, f.length, shade);
            } else {
                self.composite_with_isos(&f, d.tet.gradient, d.light_field.as_ref(), d.surface.as_ref(), shading, view);
            }
            drawn += 1;
        }
        (self.pending, self.deferred) = (pending, deferred);
        self.pending.clear();
        self.deferred.clear();
        drawn
    }

}

/// A triangle edge, stored from its lower-keyed end, with the sign that turns it to the triangle's
/// direction and whether that direction owns pixel centres exactly on it.
#[derive(Clone, Copy)]
struct Edge {
    ax: f64,
    ay: f64,
    dx: f64,
    dy: f64,
    /// dx / dy, from the canonical end (so both triangles of the edge compute the same crossings).
    slope: f64,
    sign: f64,
    owns: bool,
}

/// Where one edge limits a row: pixel centres `px` with `px > x` (Lower) or `px < x` (Upper), plus
/// `px == x` when the edge owns it; or all of the row, or none of it (a horizontal edge).
enum Limit {
    Lower(f64, bool),
    Upper(f64, bool),
    All,
    None,
}

impl Edge {
    fn new(a: &Corner, b: &Corner) -> Edge {
        let (lo, hi, sign) = if a.key <= b.key { (a, b, 1.0) } else { (b, a, -1.0) };
        let (dx, dy) = (hi.x as f64 - lo.x as f64, hi.y as f64 - lo.y as f64);
        let canonical_owns = dy < 0.0 || (dy == 0.0 && dx > 0.0);
        Edge { ax: lo.x as f64, ay: lo.y as f64, dx, dy, slope: dx / dy, sign, owns: canonical_owns == (sign > 0.0) }
    }

    /// The edge function `sign * (dx (y - ay) - dy (x - ax))` is positive inside a positively oriented
    /// triangle. Along the row `y` it changes sign at `x = ax + (dx / dy) (y - ay)`, computed from the
    /// canonical end, so the triangle on the other side of the edge gets the same crossing.
    #[inline(always)]
    fn limit(&self, y: f64) -> Limit {
        if self.dy == 0.0 {
            let e = self.sign * self.dx * (y - self.ay);
            return if e > 0.0 || (e == 0.0 && self.owns) { Limit::All } else { Limit::None };
        }
        let x = self.ax + self.slope * (y - self.ay);
        if self.sign * self.dy < 0.0 {
            Limit::Lower(x, self.owns)
        } else {
            Limit::Upper(x, self.owns)
        }
    }
}

/// An attribute as a plane over the screen: `value = c + gx x + gy y`.
#[derive(Clone, Copy)]
struct Plane {
    c: f64,
    gx: f64,
    gy: f64,
}

impl Plane {
    fn through(p: [(f64, f64); 3], v: [f64; 3], inv_area: f64) -> Plane {
        let (d1, d2) = ((p[1].0 - p[0].0, p[1].1 - p[0].1), (p[2].0 - p[0].0, p[2].1 - p[0].1));
        let (v1, v2) = (v[1] - v[0], v[2] - v[0]);
        let gx = (v1 * d2.1 - v2 * d1.1) * inv_area;
        let gy = (v2 * d1.0 - v1 * d2.0) * inv_area;
        Plane { c: v[0] - gx * p[0].0 - gy * p[0].1, gx, gy }
    }
}

/// The pixels of one row (`y`: pixel centre) with centres inside all three edges, within [x0, x1].
#[inline(always)]
fn row_span(edges: &[Edge; 3], y: f64, x0: u32, x1: u32) -> Option<(u32, u32)> {
    let (mut first, mut last) = (x0 as i64, x1 as i64);
    for e in edges {
        match e.limit(y) {
            Limit::All => {}
            Limit::None => return None,
            // Pixel i has centre i + 0.5: the first with centre > x (>= x when owning), the last < x (<= x).
            Limit::Lower(x, owns) => {
                let f = floor(x - 0.5);
                first = first.max(if owns && f as f64 == x - 0.5 { f } else { f + 1 });
            }
            Limit::Upper(x, owns) => {
                let f = floor(x - 0.5);
                last = last.min(if !owns && f as f64 == x - 0.5 { f - 1 } else { f });
            }
        }
    }
    (first <= last).then_some((first as u32, last as u32))
}

/// Rasterize one triangle (positive orientation; zero area covers nothing) into `tile.pending`.
pub fn draw_triangle(tile: &mut Tile, tri: &[Corner; 3], shading: &Shading) {
    let [c0, c1, c2] = tri;
    let p = [c0, c1, c2].map(|c| (c.x as f64, c.y as f64));
    let area = orient(p[0], p[1], p[2]);
    // Zero, negative or NaN area covers nothing.
    if area.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return;
    }
    let (min_x, max_x) = (c0.x.min(c1.x).min(c2.x), c0.x.max(c1.x).max(c2.x));
    let (min_y, max_y) = (c0.y.min(c1.y).min(c2.y), c0.y.max(c1.y).max(c2.y));
    let (Some((x0, x1)), Some((y0, y1))) = (centre_span(min_x as f64, max_x as f64, tile.x0, tile.width), centre_span(min_y as f64, max_y as f64, tile.y0, tile.height)) else {
        return;
    };
    let edges = [Edge::new(c1, c2), Edge::new(c2, c0), Edge::new(c0, c1)];
    // The attributes that are linear on screen, as planes.
    let inv_area = 1.0 / area;
    // Perspective-correct needs 1/z; orthographic views and the linear approximation interpolate directly.
    let perspective = shading.interpolation == Interpolation::Perspective && shading.perspective;
    let values: [[f64; 4]; 3] = [c0, c1, c2].map(|c| {
        let (zf, zb) = (c.z_front as f64, c.z_back as f64);
        if perspective {
            [1.0 / zf, c.s_front as f64 / zf, 1.0 / zb, c.s_back as f64 / zb]
        } else {
            [zb - zf, c.s_front as f64, c.s_back as f64, 0.0]
        }
    });
    let planes: [Plane; 4] = [0, 1, 2, 3].map(|k| Plane::through(p, [values[0][k], values[1][k], values[2][k]], inv_area));
    // Interpolated values stay within the corners' range (a rounding guard: plane evaluation may overshoot).
    let lo: [f64; 4] = [0, 1, 2, 3].map(|k| values[0][k].min(values[1][k]).min(values[2][k]));
    let hi: [f64; 4] = [0, 1, 2, 3].map(|k| values[0][k].max(values[1][k]).max(values[2][k]));
    for y in y0..=y1 {
        let py = y as f64 + 0.5;
        let Some((first, last)) = row_span(&edges, py, x0, x1) else { continue };
        let row_factor = tile.rows[y as usize];
        let row = ((y - tile.y0) * tile.width) as usize;
        let px = first as f64 + 0.5;
        let mut a = planes.map(|q| q.c + q.gx * px + q.gy * py);
        let step = planes.map(|q| q.gx);
        for x in first..=last {
            let index = row + (x - tile.x0) as usize;
            if tile.pixels[index][3] < shading.max_alpha {
                let a = [a[0].clamp(lo[0], hi[0]), a[1].clamp(lo[1], hi[1]), a[2].clamp(lo[2], hi[2]), a[3].clamp(lo[3], hi[3])];
                let factor = (1.0 + tile.columns[x as usize] + row_factor).sqrt();
                let (s_front, s_back, length) = if perspective {
                    // One division for both depths: z_f = 1 / a0, z_b = 1 / a2.
                    let r = 1.0 / (a[0] * a[2]);
                    let (zf, zb) = (a[2] * r, a[0] * r);
                    (a[1] * zf, a[3] * zb, (zb - zf).max(0.0) * factor)
                } else {
                    (a[1], a[2], a[0].max(0.0) * factor)
                };
                tile.pending.push(Fragment { index: index as u32, s_front: s_front as f32, s_back: s_back as f32, length: length as f32 });
            }
            for k in 0..4 {
                a[k] += step[k];
            }
        }
    }
}

/// Visit the image pixels a triangle (either orientation) covers, with the view depth of its plane at
/// each (perspective-correct), by the same coverage rule as `draw_triangle`.
pub fn covered_depths(tri: &[Corner; 3], width: u32, height: u32, perspective: bool, mut visit: impl FnMut(u32, u32, f64)) {
    let depth = |c: &Corner| if perspective { 1.0 / c.z_front as f64 } else { c.z_front as f64 };
    // The plane through three points is the same in either orientation (both signs flip).
    let p = tri.map(|c| (c.x as f64, c.y as f64));
    let plane = Plane::through(p, [depth(&tri[0]), depth(&tri[1]), depth(&tri[2])], 1.0 / orient(p[0], p[1], p[2]));
    covered_pixels(tri, (0, 0, width, height), |x, y| {
        let v = plane.c + plane.gx * (x as f64 + 0.5) + plane.gy * (y as f64 + 0.5);
        visit(x, y, if perspective { 1.0 / v } else { v });
    });
}

/// Visit the pixels of the rectangle `(x0, y0, width, height)` a triangle (either orientation) covers,
/// by the same coverage rule as `draw_triangle`.
pub fn covered_pixels(tri: &[Corner; 3], rect: (u32, u32, u32, u32), mut visit: impl FnMut(u32, u32)) {
    let mut t = *tri;
    let mut p = t.map(|c| (c.x as f64, c.y as f64));
    let mut area = orient(p[0], p[1], p[2]);
    if area < 0.0 {
        t.swap(1, 2);
        p.swap(1, 2);
        area = -area;
    }
    // Zero or NaN area covers nothing.
    if area.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return;
    }
    let (min_x, max_x) = (t[0].x.min(t[1].x).min(t[2].x), t[0].x.max(t[1].x).max(t[2].x));
    let (min_y, max_y) = (t[0].y.min(t[1].y).min(t[2].y), t[0].y.max(t[1].y).max(t[2].y));
    let (Some((x0, x1)), Some((y0, y1))) = (centre_span(min_x as f64, max_x as f64, rect.0, rect.2), centre_span(min_y as f64, max_y as f64, rect.1, rect.3)) else {
        return;
    };
    let edges = [Edge::new(&t[1], &t[2]), Edge::new(&t[2], &t[0]), Edge::new(&t[0], &t[1])];
    for y in y0..=y1 {
        let Some((first, last)) = row_span(&edges, y as f64 + 0.5, x0, x1) else { continue };
        for x in first..=last {
            visit(x, y);
        }
    }
}

/// A tet prepared for the exact per-pixel path: outward face planes and the linear field.
#[derive(Debug, Clone, Copy)]
pub struct ClippedTet {
    /// (outward normal, offset): inside is `n . p <= offset`.
    planes: [(DVec3, f64); 4],
    /// s(p) = gradient . p + constant (constant only, for cell fields).
    pub gradient: DVec3,
    constant: f64,
    /// The mean of the corners, and the least and greatest corner value.
    centre: DVec3,
    span: (f64, f64),
    /// Inclusive pixel bounds, or None when nothing is in front of the near plane.
    pub pixels: Option<(u32, u32, u32, u32)>,
}

impl ClippedTet {
    /// `p`: mesh-relative corners of a positively oriented tet; `s`: corner scalars.
    pub fn new(p: [DVec3; 4], s: [f32; 4], view: &ScreenTransform) -> ClippedTet {
        let planes = crate::mesh::split::TET_FACES.map(|[a, b, c]| {
            let n = (p[b] - p[a]).cross(p[c] - p[a]);
            (n, n.dot(p[a]))
        });
        let gradient = crate::iso::marching_tets::tet_gradient(p, s);
        let constant = s[0] as f64 - gradient.dot(p[0]);
        let span = s.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v as f64), hi.max(v as f64)));
        ClippedTet { planes, gradient, constant, centre: p.iter().sum::<DVec3>() * 0.25, span, pixels: clipped_bounds(&p, view) }
    }

    /// The field where the ray through `o` along `d` enters and leaves the tet; at its centre, both,
    /// where rounding puts the ray just outside (a pixel at the tet's silhouette). Within the
    /// corners' range, as the linear field inside the tet is (a sliver's gradient may round past it).
    pub fn along(&self, o: DVec3, d: DVec3) -> (f64, f64) {
        let (a, b) = match self.interval(o, d) {
            Some((t0, t1)) => (self.scalar(o + d * t0), self.scalar(o + d * t1)),
            None => (self.scalar(self.centre), self.scalar(self.centre)),
        };
        (a.clamp(self.span.0, self.span.1), b.clamp(self.span.0, self.span.1))
    }

    /// Queue in the tile the part of every pixel's ray (from the eye on) inside the tet.
    pub fn draw(&self, tile: &mut Tile, view: &ScreenTransform, shading: &Shading) {
        let Some((x0, y0, x1, y1)) = self.pixels else { return };
        let (x0, x1) = (x0.max(tile.x0), x1.min(tile.x0 + tile.width - 1));
        let (y0, y1) = (y0.max(tile.y0), y1.min(tile.y0 + tile.height - 1));
        for y in y0..=y1 {
            for x in x0..=x1 {
                let index = ((y - tile.y0) * tile.width + (x - tile.x0)) as usize;
                if tile.pixels[index][3] >= shading.max_alpha {
                    continue;
                }
                let (o, d) = view.ray(x, y);
                if let Some((t0, t1)) = self.interval(o, d) {
                    let (s0, s1) = (self.scalar(o + d * t0) as f32, self.scalar(o + d * t1) as f32);
                    tile.pending.push(Fragment { index: index as u32, s_front: s0, s_back: s1, length: ((t1 - t0) * d.length()) as f32 });
                }
            }
        }
    }

    /// The ray parameters (view depths, from 0 on) where the ray is inside every face plane.
    pub fn interval(&self, o: DVec3, d: DVec3) -> Option<(f64, f64)> {
        self.crossing(o, d).map(|c| (c.t0, c.t1))
    }

    /// Where the ray through `o` along `d` is inside the tet, and the faces it enters and leaves by.
    pub fn crossing(&self, o: DVec3, d: DVec3) -> Option<Crossing> {
        let mut c = Crossing { t0: 0.0, t1: f64::INFINITY, entry: None, exit: 0 };
        for (f, &(n, offset)) in self.planes.iter().enumerate() {
            let (start, slope) = (n.dot(o) - offset, n.dot(d));
            if slope > 0.0 {
                let t = -start / slope;
                if t < c.t1 {
                    (c.t1, c.exit) = (t, f);
                }
            } else if slope < 0.0 {
                let t = -start / slope;
                if t > c.t0 {
                    (c.t0, c.entry) = (t, Some(f));
                }
            } else if start > 0.0 {
                return None;
            }
        }
        (c.t0 < c.t1).then_some(c)
    }

    fn scalar(&self, p: DVec3) -> f64 {
        self.gradient.dot(p) + self.constant
    }
}

/// A pixel ray's passage through a clipped tet: view depths and the faces (local indices) it enters
/// by (None: it starts inside, at the eye) and leaves by.
#[derive(Debug, Clone, Copy)]
pub struct Crossing {
    pub t0: f64,
    pub t1: f64,
    pub entry: Option<usize>,
    pub exit: usize,
}

/// Pixels the part of a tet or triangle (`p`, 3 or 4 corners) in front of the near plane can cover: the
/// bounds of its projected in-front corners and of the points where its edges cross the near plane.
pub fn clipped_bounds(p: &[DVec3], view: &ScreenTransform) -> Option<(u32, u32, u32, u32)> {
    let mut depth = [0.0; 4];
    for (d, q) in depth.iter_mut().zip(p) {
        *d = (*q - view.eye).dot(view.forward);
    }
    let mut points = [DVec3::ZERO; 10];
    let mut n = 0;
    for i in 0..p.len() {
        if depth[i] >= view.z_near {
            points[n] = p[i];
            n += 1;
        }
        for j in i + 1..p.len() {
            if (depth[i] < view.z_near) != (depth[j] < view.z_near) {
                let u = (view.z_near - depth[i]) / (depth[j] - depth[i]);
                points[n] = p[i] + (p[j] - p[i]) * u;
                n += 1;
            }
        }
    }
    if n == 0 {
        return None;
    }
    let (mut lo, mut hi) = ((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY));
    for q in &points[..n] {
        let (x, y, _) = view.project(*q);
        lo = (lo.0.min(x), lo.1.min(y));
        hi = (hi.0.max(x), hi.1.max(y));
    }
    let (x0, x1) = centre_span(lo.0, hi.0, 0, view.width)?;
    let (y0, y1) = centre_span(lo.1, hi.1, 0, view.height)?;
    Some((x0, y0, x1, y1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_and_ceil_match_the_float_ones_and_clamp_what_no_pixel_range_holds() {
        for v in [-2.5, -1.0, -0.25, 0.0, 0.5, 1.0, 3.75, 511.5, 1e9 + 0.5] {
            assert_eq!(floor(v), v.floor() as i64, "floor {v}");
            assert_eq!(ceil(v), v.ceil() as i64, "ceil {v}");
        }
        assert_eq!((floor(1e300), ceil(-1e300)), (FAR as i64, -FAR as i64));
        assert_eq!((floor(f64::INFINITY), floor(f64::NAN)), (FAR as i64, -FAR as i64));
        // Far-off crossings still give the right (empty or whole) spans.
        assert_eq!(centre_span(-1e300, 1e300, 16, 64), Some((16, 79)));
        assert_eq!(centre_span(1e300, f64::INFINITY, 0, 64), None);
    }
}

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
use crate::optics::Integrator;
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
}

/// What drawing needs besides the geometry.
#[derive(Clone, Copy)]
pub struct Shading<'a> {
    pub integrator: Integrator<'a>,
    pub interpolation: Interpolation,
    /// Stop compositing into a pixel at this opacity.
    pub max_alpha: f32,
}

impl Tile<'_> {
    /// Composite one segment into the tile pixel at `index` (front to back).
    #[inline]
    fn composite(&mut self, index: usize, shading: &Shading, s_front: f64, s_back: f64, length: f64) {
        let seg = shading.integrator.segment(s_front, s_back, length);
        let p = &mut self.pixels[index];
        let t = 1.0 - p[3];
        for k in 0..4 {
            p[k] += t * seg[k] as f32;
        }
    }

    /// The image pixels of this tile whose centres lie in [lo, hi] along one axis (inclusive), or None.
    fn span(lo: f32, hi: f32, tile0: u32, tile_len: u32) -> Option<(u32, u32)> {
        let first = (lo as f64 - 0.5).ceil().max(tile0 as f64);
        let last = (hi as f64 - 0.5).floor().min((tile0 + tile_len - 1) as f64);
        (first <= last).then_some((first as u32, last as u32))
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
    sign: f64,
    owns: bool,
}

impl Edge {
    fn new(a: &Corner, b: &Corner) -> Edge {
        let (lo, hi, sign) = if a.key <= b.key { (a, b, 1.0) } else { (b, a, -1.0) };
        let (dx, dy) = (hi.x as f64 - lo.x as f64, hi.y as f64 - lo.y as f64);
        let canonical_owns = dy < 0.0 || (dy == 0.0 && dx > 0.0);
        Edge { ax: lo.x as f64, ay: lo.y as f64, dx, dy, sign, owns: canonical_owns == (sign > 0.0) }
    }

    /// Positive on the inside of a positively oriented triangle.
    #[inline]
    fn at(&self, x: f64, y: f64) -> f64 {
        self.sign * (self.dx * (y - self.ay) - self.dy * (x - self.ax))
    }

    #[inline]
    fn covers(&self, e: f64) -> bool {
        e > 0.0 || (e == 0.0 && self.owns)
    }
}

/// Rasterize one triangle (positive orientation; zero area covers nothing); returns fragments drawn.
pub fn draw_triangle(tile: &mut Tile, tri: &[Corner; 3], shading: &Shading) -> u64 {
    let [c0, c1, c2] = tri;
    let area = orient((c0.x as f64, c0.y as f64), (c1.x as f64, c1.y as f64), (c2.x as f64, c2.y as f64));
    if !(area > 0.0) {
        return 0;
    }
    let (min_x, max_x) = (c0.x.min(c1.x).min(c2.x), c0.x.max(c1.x).max(c2.x));
    let (min_y, max_y) = (c0.y.min(c1.y).min(c2.y), c0.y.max(c1.y).max(c2.y));
    let (Some((x0, x1)), Some((y0, y1))) = (Tile::span(min_x, max_x, tile.x0, tile.width), Tile::span(min_y, max_y, tile.y0, tile.height)) else {
        return 0;
    };
    // Edge k is opposite corner k, so its (normalised) function is corner k's barycentric weight.
    let edges = [Edge::new(c1, c2), Edge::new(c2, c0), Edge::new(c0, c1)];
    // Per corner: the attributes that are linear on screen.
    let attrs: [[f64; 4]; 3] = [c0, c1, c2].map(|c| match shading.interpolation {
        Interpolation::Perspective => {
            let (zf, zb) = (1.0 / c.z_front as f64, 1.0 / c.z_back as f64);
            [zf, c.s_front as f64 * zf, zb, c.s_back as f64 * zb]
        }
        Interpolation::Linear => [(c.z_back - c.z_front) as f64, c.s_front as f64, c.s_back as f64, 0.0],
    });
    let mut fragments = 0;
    for y in y0..=y1 {
        let py = y as f64 + 0.5;
        let row_factor = tile.rows[y as usize];
        let row = ((y - tile.y0) * tile.width) as usize;
        for x in x0..=x1 {
            let px = x as f64 + 0.5;
            let e = edges.map(|ed| ed.at(px, py));
            if !(edges[0].covers(e[0]) && edges[1].covers(e[1]) && edges[2].covers(e[2])) {
                continue;
            }
            let index = row + (x - tile.x0) as usize;
            if tile.pixels[index][3] >= shading.max_alpha {
                continue;
            }
            let sum = e[0] + e[1] + e[2];
            let w = [e[0] / sum, e[1] / sum, e[2] / sum];
            let a = |k: usize| w[0] * attrs[0][k] + w[1] * attrs[1][k] + w[2] * attrs[2][k];
            let factor = (1.0 + tile.columns[x as usize] + row_factor).sqrt();
            let (s_front, s_back, length) = match shading.interpolation {
                Interpolation::Perspective => {
                    let (zf, zb) = (1.0 / a(0), 1.0 / a(2));
                    (a(1) * zf, a(3) * zb, (zb - zf).max(0.0) * factor)
                }
                Interpolation::Linear => (a(1), a(2), a(0).max(0.0) * factor),
            };
            tile.composite(index, shading, s_front, s_back, length);
            fragments += 1;
        }
    }
    fragments
}

/// A tet prepared for the exact per-pixel path: outward face planes and the linear field.
#[derive(Debug, Clone, Copy)]
pub struct ClippedTet {
    /// (outward normal, offset): inside is `n . p <= offset`.
    planes: [(DVec3, f64); 4],
    /// s(p) = gradient . p + constant (constant only, for cell fields).
    gradient: DVec3,
    constant: f64,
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
        ClippedTet { planes, gradient, constant, pixels: clipped_bounds(&p, view) }
    }

    /// Draw into the tile the part of every pixel's ray (from the eye on) inside the tet.
    pub fn draw(&self, tile: &mut Tile, view: &ScreenTransform, shading: &Shading) -> u64 {
        let Some((x0, y0, x1, y1)) = self.pixels else { return 0 };
        let (x0, x1) = (x0.max(tile.x0), x1.min(tile.x0 + tile.width - 1));
        let (y0, y1) = (y0.max(tile.y0), y1.min(tile.y0 + tile.height - 1));
        let mut fragments = 0;
        for y in y0..=y1 {
            for x in x0..=x1 {
                let index = ((y - tile.y0) * tile.width + (x - tile.x0)) as usize;
                if tile.pixels[index][3] >= shading.max_alpha {
                    continue;
                }
                let (o, d) = view.ray(x, y);
                if let Some((t0, t1)) = self.interval(o, d) {
                    let (s0, s1) = (self.scalar(o + d * t0), self.scalar(o + d * t1));
                    tile.composite(index, shading, s0, s1, (t1 - t0) * d.length());
                    fragments += 1;
                }
            }
        }
        fragments
    }

    /// The ray parameters (view depths, from 0 on) where the ray is inside every face plane.
    fn interval(&self, o: DVec3, d: DVec3) -> Option<(f64, f64)> {
        let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
        for &(n, offset) in &self.planes {
            let (start, slope) = (n.dot(o) - offset, n.dot(d));
            if slope > 0.0 {
                t1 = t1.min(-start / slope);
            } else if slope < 0.0 {
                t0 = t0.max(-start / slope);
            } else if start > 0.0 {
                return None;
            }
        }
        (t0 < t1).then_some((t0, t1))
    }

    fn scalar(&self, p: DVec3) -> f64 {
        self.gradient.dot(p) + self.constant
    }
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
    // Pixel centres i + 0.5 within [lo, hi], clamped to the image.
    let first = |v: f64, n: u32| (v - 0.5).ceil().clamp(0.0, n as f64) as u32;
    let last = |v: f64, n: u32| (v - 0.5).floor().clamp(-1.0, n as f64 - 1.0) as i64;
    let (x0, y0) = (first(lo.0, view.width), first(lo.1, view.height));
    let (x1, y1) = (last(hi.0, view.width), last(hi.1, view.height));
    (x1 >= x0 as i64 && y1 >= y0 as i64).then_some((x0, y0, x1 as u32, y1 as u32))
}

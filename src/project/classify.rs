//! Shirley–Tuchman classification: a tet's projection is a triangle or a quadrilateral, cut into 3 or 4
//! triangles that meet at the *thick vertex*, the one screen point where the tet is thickest. Corners on
//! the silhouette have zero thickness; the thick vertex carries the front and back depth and scalar.
//! Across each triangle the front and the back surface are each one planar tet face, so a renderer can
//! interpolate depth and scalar on both exactly (perspective-correct) from the three corners.
//!
//! The class comes from the signs of the four faces' projected areas:
//! - one face alone in its sign (3:1): a vertex projects inside the opposite face; that vertex is the
//!   thick vertex, and the point behind (or in front of) it lies on the opposite face (3 triangles);
//! - two and two (2:2): the two front faces share an edge that crosses, on screen, the edge shared by
//!   the two back faces; the crossing is the thick vertex (4 triangles).
//!
//! The projected areas of a closed surface sum to zero, so these are the only patterns: a face seen
//! edge-on (zero area) or an edge seen end-on (two zero areas) falls into one of them with some
//! triangles of zero area, which cover nothing. No cell is dropped.

use super::screen::ScreenVertex;
use crate::mesh::split::TET_FACES;

/// A triangle corner: screen position, a key naming the point (the global vertex index, or `THICK` for
/// a crossing), view depth and scalar on the front and back surface.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Corner {
    pub x: f32,
    pub y: f32,
    pub key: u32,
    pub z_front: f32,
    pub z_back: f32,
    pub s_front: f32,
    pub s_back: f32,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Class {
    /// A vertex inside the opposite face: 3 triangles.
    Three,
    /// Two edges crossing: 4 triangles.
    Four,
    /// Everything on one line or point: covers nothing.
    Flat,
}

/// The triangles of one tet, all oriented with positive area (`orient > 0`); some may have zero area.
#[derive(Debug, Clone, Copy)]
pub struct Splat {
    pub triangles: [[Corner; 3]; 4],
    pub count: usize,
    pub class: Class,
    /// A face seen edge-on or an edge end-on (some triangle has zero area).
    pub degenerate: bool,
}

/// The key of a class-4 thick vertex (a crossing of two edges, not a mesh vertex).
pub const THICK: u32 = u32::MAX;

/// Twice the signed area of (a, b, c).
#[inline]
pub fn orient(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> f64 {
    (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
}

fn silhouette(v: &ScreenVertex, key: u32, s: f32) -> Corner {
    Corner { x: v.x, y: v.y, key, z_front: v.z, z_back: v.z, s_front: s, s_back: s }
}

/// Depth and scalar of the point of a planar piece under screen-space barycentric weights `w` of its
/// corners: perspective-correct (1/z is linear on screen), or plainly linear for orthographic views.
fn on_plane(w: &[f64], z: &[f32], s: &[f32], perspective: bool) -> (f32, f32) {
    if perspective {
        let inv: f64 = w.iter().zip(z).map(|(w, z)| w / *z as f64).sum();
        let sw: f64 = w.iter().zip(z).zip(s).map(|((w, z), s)| w / *z as f64 * *s as f64).sum();
        ((1.0 / inv) as f32, (sw / inv) as f32)
    } else {
        let zi: f64 = w.iter().zip(z).map(|(w, z)| w * *z as f64).sum();
        let si: f64 = w.iter().zip(s).map(|(w, s)| w * *s as f64).sum();
        (zi as f32, si as f32)
    }
}

/// The thick vertex at (x, y) from two points on the same ray, whichever is nearer in front.
fn thick(x: f32, y: f32, key: u32, a: (f32, f32), b: (f32, f32)) -> Corner {
    let (front, back) = if a.0 <= b.0 { (a, b) } else { (b, a) };
    Corner { x, y, key, z_front: front.0, z_back: back.0, s_front: front.1, s_back: back.1 }
}

/// Classify a tet whose four vertices (global indices `ids`) are on screen (none clipped), with vertex
/// scalars `s`. Inlined into the draw loop, so the splat is built where it is used, not copied out.
#[inline(always)]
pub fn classify(v: &[ScreenVertex; 4], ids: [u32; 4], s: [f32; 4], perspective: bool) -> Splat {
    let p = v.map(|q| (q.x as f64, q.y as f64));
    let area = TET_FACES.map(|[a, b, c]| orient(p[a], p[b], p[c]));
    let positive = area.iter().filter(|&&a| a > 0.0).count();
    let negative = area.iter().filter(|&&a| a < 0.0).count();
    let degenerate = area.contains(&0.0);
    if positive == 0 {
        return Splat { triangles: [[Corner::default(); 3]; 4], count: 0, class: Class::Flat, degenerate };
    }
    let corners = [0, 1, 2, 3].map(|k| silhouette(&v[k], ids[k], s[k]));
    // Built whole, not filled into a zeroed splat: this runs once per tet and tile.
    let (mut splat, hull_sign) = if positive == 1 || negative == 1 {
        // The lone face's opposite vertex i projects inside (or on the border of) face (j, k, l).
        let lone_positive = positive == 1;
        let i = (0..4).find(|&f| if lone_positive { area[f] > 0.0 } else { area[f] < 0.0 }).expect("one lone face");
        let [j, k, l] = TET_FACES[i];
        let a = area[i];
        let w = [orient(p[i], p[k], p[l]) / a, orient(p[j], p[i], p[l]) / a, orient(p[j], p[k], p[i]) / a].map(|w| w.clamp(0.0, 1.0));
        let sum = w[0] + w[1] + w[2];
        let opposite = on_plane(&w.map(|x| x / sum), &[v[j].z, v[k].z, v[l].z], &[s[j], s[k], s[l]], perspective);
        let t = thick(v[i].x, v[i].y, ids[i], (v[i].z, s[i]), opposite);
        // The fourth slot repeats the third (unused: `count` is 3).
        let last = [t, corners[l], corners[j]];
        (Splat { triangles: [[t, corners[j], corners[k]], [t, corners[k], corners[l]], last, last], count: 3, class: Class::Three, degenerate }, area[i])
    } else {
        // 2:2. The positive faces f1, f2 share the edge (a, b) = the other two vertices; it crosses (c, d) = (f1, f2).
        let mut pos = (0..4).filter(|&f| area[f] > 0.0);
        let (c, d) = (pos.next().expect("two positive faces"), pos.next().expect("two positive faces"));
        let mut rest = (0..4).filter(|&k| k != c && k != d);
        let (a, b) = (rest.next().expect("four vertices"), rest.next().expect("four vertices"));
        let (da, db) = (orient(p[c], p[d], p[a]), orient(p[c], p[d], p[b]));
        let (dc, dd) = (orient(p[a], p[b], p[c]), orient(p[a], p[b], p[d]));
        let u = (da / (da - db)).clamp(0.0, 1.0);
        let t = (dc / (dc - dd)).clamp(0.0, 1.0);
        let x = (p[a].0 + u * (p[b].0 - p[a].0)) as f32;
        let y = (p[a].1 + u * (p[b].1 - p[a].1)) as f32;
        let on_ab = on_plane(&[1.0 - u, u], &[v[a].z, v[b].z], &[s[a], s[b]], perspective);
        let on_cd = on_plane(&[1.0 - t, t], &[v[c].z, v[d].z], &[s[c], s[d]], perspective);
        let x_corner = thick(x, y, THICK, on_ab, on_cd);
        // Around the quadrilateral a, c, b, d (the diagonals are ab and cd).
        let triangles = [[x_corner, corners[a], corners[c]], [x_corner, corners[c], corners[b]], [x_corner, corners[b], corners[d]], [x_corner, corners[d], corners[a]]];
        (Splat { triangles, count: 4, class: Class::Four, degenerate }, orient(p[a], p[c], p[b]))
    };
    if hull_sign < 0.0 {
        for tri in &mut splat.triangles[..splat.count] {
            tri.swap(1, 2);
        }
    }
    splat
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sv(x: i32, y: i32, z: f32) -> ScreenVertex {
        ScreenVertex { x: x as f32, y: y as f32, z, clipped: 0 }
    }

    fn area(t: &[Corner; 3]) -> f64 {
        orient((t[0].x as f64, t[0].y as f64), (t[1].x as f64, t[1].y as f64), (t[2].x as f64, t[2].y as f64))
    }

    const IDS: [u32; 4] = [0, 1, 2, 3];

    #[test]
    fn a_vertex_inside_gives_three_triangles_with_the_thickness_at_that_vertex() {
        // Vertex 3 straight above the centroid of the base (orthographic: depth = z).
        let v = [sv(0, 0, 5.0), sv(30, 0, 5.0), sv(0, 30, 5.0), sv(10, 10, 2.0)];
        let splat = classify(&v, IDS, [1.0, 1.0, 1.0, 4.0], false);
        assert_eq!((splat.class, splat.count, splat.degenerate), (Class::Three, 3, false));
        let t = splat.triangles[0][0];
        assert_eq!((t.x, t.y, t.z_front, t.z_back, t.s_front, t.s_back), (10.0, 10.0, 2.0, 5.0, 4.0, 1.0));
        let total: f64 = splat.triangles[..3].iter().map(area).sum();
        assert!(splat.triangles[..3].iter().all(|t| area(t) > 0.0));
        assert_eq!(total, 30.0 * 30.0);
    }

    #[test]
    fn crossing_edges_give_four_triangles_around_the_crossing() {
        // Edge 0-1 in front (z = 1) crosses edge 2-3 behind (z = 3) at (10, 10).
        let v = [sv(0, 0, 1.0), sv(20, 20, 1.0), sv(20, 0, 3.0), sv(0, 20, 3.0)];
        let splat = classify(&v, IDS, [0.0, 2.0, 5.0, 7.0], true);
        assert_eq!((splat.class, splat.count), (Class::Four, 4));
        let t = splat.triangles[0][0];
        assert_eq!((t.x, t.y, t.key), (10.0, 10.0, THICK));
        assert!((t.z_front - 1.0).abs() < 1e-6 && (t.z_back - 3.0).abs() < 1e-6);
        assert!((t.s_front - 1.0).abs() < 1e-6 && (t.s_back - 6.0).abs() < 1e-6, "{t:?}");
        assert!(splat.triangles.iter().all(|t| area(t) > 0.0));
    }

    #[test]
    fn perspective_puts_the_crossing_where_the_ray_meets_the_edges() {
        // Edge a-b runs from depth 1 to depth 3: the screen midpoint is 1/4 of the way in 3D
        // (1/z is linear on screen: 1/z = (1 + 1/3) / 2 -> z = 1.5).
        let v = [sv(0, 0, 1.0), sv(20, 20, 3.0), sv(20, 0, 2.0), sv(0, 20, 2.0)];
        let splat = classify(&v, IDS, [0.0, 8.0, 1.0, 1.0], true);
        let t = splat.triangles[0][0];
        assert_eq!(splat.class, Class::Four);
        assert!((t.z_front - 1.5).abs() < 1e-6 && (t.s_front - 2.0).abs() < 1e-5, "{t:?}");
        assert!((t.z_back - 2.0).abs() < 1e-6 && (t.s_back - 1.0).abs() < 1e-6, "{t:?}");
    }

    #[test]
    fn edge_on_faces_and_end_on_edges_keep_their_coverage() {
        // Vertex 3 on the edge 0-1 (a face seen edge-on), then vertex 3 on vertex 0 (an edge end-on).
        for top in [sv(15, 0, 1.0), sv(0, 0, 1.0)] {
            let v = [sv(0, 0, 5.0), sv(30, 0, 5.0), sv(0, 30, 5.0), top];
            let splat = classify(&v, IDS, [0.0; 4], false);
            assert!(splat.degenerate && splat.count >= 3);
            let total: f64 = splat.triangles[..splat.count].iter().map(area).sum();
            assert_eq!(total, 30.0 * 30.0, "the whole base triangle stays covered");
            assert!(splat.triangles[..splat.count].iter().all(|t| area(t) >= 0.0));
        }
        let line = [sv(0, 0, 1.0), sv(1, 1, 2.0), sv(2, 2, 3.0), sv(3, 3, 4.0)];
        assert_eq!(classify(&line, IDS, [0.0; 4], false).class, Class::Flat);
    }
}

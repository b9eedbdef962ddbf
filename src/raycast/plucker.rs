//! Which side of an edge a ray passes, in a ray-centred frame, with an exact, consistent tie-break.
//!
//! Every vertex is projected once per ray onto an orthonormal frame (e1, e2, d) at the ray origin:
//! (x, y) across the ray and z along it (Aman et al. 2022). The Plücker product of the ray with an edge
//! a -> b is then the 2D cross product a.x b.y - a.y b.x: positive when the ray passes the edge on one
//! side, negative on the other. A ray leaves a tet through face (a, b, c) (outward order) exactly when
//! the products of its three edges are all positive, and the exit point's barycentric weights are those
//! products (for a: the edge b -> c, and so on), so its depth is their weighted z.
//!
//! Two tets sharing a face compute the same numbers for the same edge (projections depend only on the
//! vertex and the ray; the product is always taken from the lower to the higher global vertex index,
//! then negated), so they never disagree about which face a ray crosses: the walk can neither leak nor
//! loop. Within one tet the six signs must also be consistent with one planar picture of its four
//! projected vertices, or no face qualifies as the exit (a lost ray): near a vertex the rounded product
//! can have the wrong sign, so a product within Shewchuk's error bound of zero takes its sign from an
//! exact adaptive evaluation (`robust::orient2d`) on the same projected coordinates. A product of exactly zero (the ray through a vertex or along an edge, common in axis-aligned
//! views of structured grids) is resolved as for a perturbed ray, origin shifted by e u + e^2 v and
//! direction tilted by e^3 w for fixed generic u, v, w and infinitesimal e: the sign is that of the
//! first non-zero term of the expansion, the same in every tet. No epsilon anywhere.

use glam::{DVec2, DVec3};

#[derive(Debug, Clone, Copy)]
pub struct RayFrame {
    pub origin: DVec3,
    pub direction: DVec3,
    e1: DVec3,
    e2: DVec3,
}

/// A vertex in the ray's frame: across (x, y) and along (z) the ray.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Projected {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// A signed edge product and its resolved sign (never zero).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Side {
    pub value: f64,
    pub positive: bool,
}

// Generic perturbation directions in the ray's cross plane.
const U: DVec2 = DVec2::new(0.754_877_666_246_692_7, 0.569_840_290_998_053_2);
const V: DVec2 = DVec2::new(-0.381_966_011_250_105_1, 0.618_033_988_749_894_8);
const W: DVec2 = DVec2::new(0.267_949_192_431_122_7, -0.414_213_562_373_095);

#[inline]
fn cross(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

impl RayFrame {
    /// `direction` must be unit length.
    pub fn new(origin: DVec3, direction: DVec3) -> RayFrame {
        let (e1, e2) = direction.any_orthonormal_pair();
        RayFrame { origin, direction, e1, e2 }
    }

    /// A direction in the ray's frame (across, across, along).
    pub fn rotate(&self, v: DVec3) -> DVec3 {
        DVec3::new(v.dot(self.e1), v.dot(self.e2), v.dot(self.direction))
    }

    #[inline(always)]
    pub fn project(&self, p: DVec3) -> Projected {
        let q = p - self.origin;
        Projected { x: q.dot(self.e1), y: q.dot(self.e2), z: q.dot(self.direction) }
    }

    /// The side of the edge from vertex `ia` to vertex `ib` (global indices) given their projections.
    /// The product is exactly antisymmetric in IEEE arithmetic (a.x b.y - a.y b.x = -(b.x a.y - b.y a.x)),
    /// so only the tie-break needs the edge in canonical (low to high index) order.
    #[inline(always)]
    pub fn side(&self, ia: u32, a: Projected, ib: u32, b: Projected) -> Side {
        let (p, q) = (a.x * b.y, a.y * b.x);
        let value = p - q;
        if rounded_sign_holds(p, q) {
            return Side { value, positive: value > 0.0 };
        }
        let exact = robust::orient2d(robust::Coord { x: a.x, y: a.y }, robust::Coord { x: b.x, y: b.y }, robust::Coord { x: 0.0, y: 0.0 });
        if exact != 0.0 {
            return Side { value, positive: exact > 0.0 };
        }
        let positive = if ia < ib { tie_break(a, b) > 0.0 } else { tie_break(b, a) < 0.0 };
        Side { value, positive }
    }

    /// `side` of the three edges from vertex `id` (projected `d`) to each of `others`, with one error
    /// test for all three: the usual case, every product clear of its bound, needs no branch per edge.
    #[inline(always)]
    pub fn sides_from(&self, id: u32, d: Projected, others: [(u32, Projected); 3]) -> [Side; 3] {
        let p = others.map(|(_, o)| d.x * o.y);
        let q = others.map(|(_, o)| d.y * o.x);
        let value = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
        if rounded_sign_holds(p[0], q[0]) & rounded_sign_holds(p[1], q[1]) & rounded_sign_holds(p[2], q[2]) {
            return value.map(|v| Side { value: v, positive: v > 0.0 });
        }
        others.map(|(o, op)| self.side(id, d, o, op))
    }
}

/// (3 + 16 eps) eps: where `a.x b.y - a.y b.x` rounded may have the wrong sign (Shewchuk 1997).
const ORIENT_BOUND: f64 = (3.0 + 16.0 * f64::EPSILON / 2.0) * f64::EPSILON / 2.0;

/// Whether the rounded `p - q` (two rounded products) has the exact sign: Shewchuk's error bound for a
/// 2x2 determinant. `side` and `sides_from` both decide by it.
#[inline(always)]
fn rounded_sign_holds(p: f64, q: f64) -> bool {
    (p - q).abs() > ORIENT_BOUND * (p.abs() + q.abs())
}

/// The first non-zero term of the perturbed product (see the module comment).
#[cold]
fn tie_break(a: Projected, b: Projected) -> f64 {
    let (pa, pb) = (DVec2::new(a.x, a.y), DVec2::new(b.x, b.y));
    let e = pb - pa;
    let terms = [cross(e, U), cross(e, V), a.z * cross(pb, W) - b.z * cross(pa, W), (b.z - a.z) * cross(U, W)];
    terms.into_iter().find(|&t| t != 0.0).unwrap_or(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ray_through_shared_edges_or_a_shared_vertex_crosses_exactly_one_triangle() {
        // A square fanned around its centre vertex 4; rays straight down through the centre vertex, the
        // inner edges and the interior, and rays lying in the square's plane along an edge.
        let p = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.5, 0.5, 0.0),
        ];
        let tris = [[0u32, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]];
        for hit in [[0.5, 0.5], [0.25, 0.25], [0.75, 0.25], [0.75, 0.75], [0.25, 0.75], [0.3, 0.6], [0.5, 0.1]] {
            for direction in [DVec3::new(0.0, 0.0, -1.0), DVec3::new(0.0, 0.0, 1.0)] {
                let ray = RayFrame::new(DVec3::new(hit[0], hit[1], 0.0) - direction, direction);
                let q = p.map(|v| ray.project(v));
                let crosses = |t: [u32; 3]| {
                    let s = |i: usize, j: usize| ray.side(t[i], q[t[i] as usize], t[j], q[t[j] as usize]).positive;
                    let signs = [s(0, 1), s(1, 2), s(2, 0)];
                    signs.iter().all(|&x| x) || signs.iter().all(|&x| !x)
                };
                let count = tris.iter().filter(|&&t| crosses(t)).count();
                assert_eq!(count, 1, "ray through {hit:?} along {direction}");
            }
        }
    }

    #[test]
    fn the_sign_flips_with_the_edge_direction_even_in_a_tie() {
        let ray = RayFrame::new(DVec3::ZERO, DVec3::Z);
        let (a, b) = (ray.project(DVec3::new(0.0, 0.0, 1.0)), ray.project(DVec3::new(0.0, 0.0, 2.0)));
        let s = ray.side(3, a, 7, b);
        assert_eq!(s.value, 0.0);
        assert_eq!(ray.side(7, b, 3, a).positive, !s.positive);
    }
}

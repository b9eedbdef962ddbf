//! Which side of an edge a ray passes: the Plücker product, with an exact, consistent tie-break.
//!
//! `side(a, b) = d . ((a - o) x (b - o))` is positive when the ray passes an edge a->b on one side and
//! negative on the other; a ray crosses triangle (a, b, c) leaving along its normal exactly when the
//! products of its three edges are all positive. Two tets sharing a face compute the *same* numbers for
//! the same edges (the edge is always evaluated from its lower to its higher global vertex index, then
//! negated if needed), so they never disagree about which face a ray crosses, and the walk can neither
//! leak through a crack nor loop.
//!
//! A product of exactly zero (the ray through a vertex or along an edge, common with axis-aligned views
//! of structured grids) is resolved by simulating a perturbed ray: origin o + e u + e^2 v and direction
//! d + e^3 w for fixed generic u, v, w and infinitesimal e. The sign is that of the first non-zero term of
//! the expansion, so every tet sees the same perturbed ray and every decision stays consistent, with no
//! epsilon anywhere.

use glam::DVec3;

#[derive(Debug, Clone, Copy)]
pub struct RayFrame {
    pub origin: DVec3,
    pub direction: DVec3,
    u: DVec3,
    v: DVec3,
    w: DVec3,
}

/// A signed edge product and its resolved sign (never zero).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Side {
    pub value: f64,
    pub positive: bool,
}

impl Side {
    fn flip(self) -> Side {
        Side { value: -self.value, positive: !self.positive }
    }
}

impl RayFrame {
    pub fn new(origin: DVec3, direction: DVec3) -> RayFrame {
        // Generic perturbation directions: irrational-looking, not aligned with any axis or with each other.
        let u = DVec3::new(0.754_877_666_246_692_7, 0.569_840_290_998_053_2, 0.325_042_112_773_918_6);
        let v = DVec3::new(-0.381_966_011_250_105_1, 0.618_033_988_749_894_8, 0.723_606_797_749_979);
        let w = DVec3::new(0.267_949_192_431_122_7, -0.414_213_562_373_095, 0.870_828_693_386_970_7);
        RayFrame { origin, direction, u, v, w }
    }

    /// The side of the edge from vertex `ia` (at `a`) to `ib` (at `b`), positions relative to the mesh.
    #[inline]
    pub fn side(&self, ia: u32, a: DVec3, ib: u32, b: DVec3) -> Side {
        if ia > ib {
            return self.side(ib, b, ia, a).flip();
        }
        let (ao, bo) = (a - self.origin, b - self.origin);
        let value = self.direction.dot(ao.cross(bo));
        if value != 0.0 {
            return Side { value, positive: value > 0.0 };
        }
        let e = b - a;
        let terms = [self.direction.dot(e.cross(self.u)), self.direction.dot(e.cross(self.v)), self.w.dot(ao.cross(bo)), self.w.dot(e.cross(self.u))];
        let first = terms.iter().copied().find(|&t| t != 0.0).unwrap_or(1.0);
        Side { value, positive: first > 0.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ray_through_shared_edges_or_a_shared_vertex_crosses_exactly_one_triangle() {
        // A square fanned around its centre vertex 4; rays straight down through the centre vertex, the
        // inner edges and the interior.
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
                let crosses = |t: [u32; 3]| {
                    let s = |i: usize, j: usize| ray.side(t[i], p[t[i] as usize], t[j], p[t[j] as usize]).positive;
                    let signs = [s(0, 1), s(1, 2), s(2, 0)];
                    signs.iter().all(|&x| x) || signs.iter().all(|&x| !x)
                };
                let count = tris.iter().filter(|&&t| crosses(t)).count();
                assert_eq!(count, 1, "ray through {hit:?} along {direction}");
            }
        }
    }
}

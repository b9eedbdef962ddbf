//! The cell-to-cell walk of one ray: enter at a boundary face, leave each tet through the face the
//! Plücker signs pick, integrate the segment, continue in the neighbour; after a boundary face, look for
//! the next entry (non-convex meshes). Flat arrays, no recursion, no allocation.

use super::bvh::BoundaryBvh;
use super::plucker::{RayFrame, Side};
use crate::mesh::adjacency::BOUNDARY;
use crate::mesh::split::TET_FACES;
use crate::mesh::{Association, FaceAdjacency, TetMesh};
use crate::optics::segment::{composite, integrate_segment, Rgba};
use crate::optics::{PreintegrationTable, TransferFunction};
use glam::{DVec3, Vec3};

/// How a segment's colour and opacity are computed.
#[derive(Clone, Copy)]
pub enum Integrator<'a> {
    /// Pre-integrated: one trilinear lookup per segment.
    Table(&'a PreintegrationTable),
    /// Post-classification sampling, the classical baseline: `n` midpoint samples per segment.
    Samples { n: u32, tf: &'a TransferFunction },
    /// The exact integral in f64 (the reference).
    Exact(&'a TransferFunction),
}

impl Integrator<'_> {
    #[inline]
    pub fn segment(&self, s0: f64, s1: f64, length: f64) -> Rgba {
        match *self {
            Integrator::Table(table) => table.lookup(s0 as f32, s1 as f32, length as f32).map(|v| v as f64),
            Integrator::Exact(tf) => integrate_segment(tf, s0, s1, length),
            Integrator::Samples { n, tf } => {
                let mut acc = [0.0; 4];
                let h = length / n as f64;
                for k in 0..n {
                    let s = s0 + (s1 - s0) * (k as f64 + 0.5) / n as f64;
                    let a = 1.0 - (-tf.extinction(s) * h).exp();
                    let c = tf.color(s);
                    composite(&mut acc, [c[0] * a, c[1] * a, c[2] * a, a]);
                }
                acc
            }
        }
    }
}

/// Everything the walk reads, built once per mesh and field.
pub struct Walker<'a> {
    pub mesh: &'a TetMesh,
    pub adjacency: &'a FaceAdjacency,
    pub bvh: &'a BoundaryBvh,
    pub values: &'a [f32],
    pub association: Association,
    /// Slack for finding the re-entry face at the exit point of a concave edge (1e-9 of the diagonal):
    /// used only to search the boundary, never inside the walk.
    pub reentry_slack: f64,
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

/// Where a ray starts: outside the mesh, or inside tet `tet` at its origin with these corner weights.
#[derive(Debug, Clone, Copy)]
pub enum Start {
    Outside,
    Inside { tet: u32, weights: [f64; 4] },
}

impl Walker<'_> {
    fn corner(&self, v: u32) -> DVec3 {
        Vec3::from_array(self.mesh.positions()[v as usize]).as_dvec3()
    }

    fn point_value(&self, tet: usize, local: [usize; 3], w: [f64; 3]) -> f64 {
        match self.association {
            Association::Cell => self.values[tet] as f64,
            Association::Point => {
                let t = self.mesh.tets()[tet];
                (0..3).map(|k| w[k] * self.values[t[local[k]] as usize] as f64).sum()
            }
        }
    }

    /// Walk one ray; stop at `max_alpha` accumulated opacity or `max_steps` tets.
    pub fn cast(&self, ray: &RayFrame, start: Start, integrator: Integrator, max_alpha: f64, max_steps: u32) -> RayResult {
        let mut r = RayResult::default();
        let tets = self.mesh.tets();
        // (tet, entry face or 4 for "starts inside", entry parameter, entry scalar)
        let mut state = match start {
            Start::Inside { tet, weights } => {
                let t = tets[tet as usize];
                let s = match self.association {
                    Association::Cell => self.values[tet as usize] as f64,
                    Association::Point => (0..4).map(|k| weights[k] * self.values[t[k] as usize] as f64).sum(),
                };
                Some((tet as usize, 4usize, 0.0f64, s))
            }
            Start::Outside => None,
        };
        let mut t_min = 0.0;
        loop {
            let (mut tet, mut face, mut t_in, mut s_in) = match state.take() {
                Some(s) => s,
                None => match self.bvh.first_entry(self.mesh, ray, t_min) {
                    None => return r,
                    Some(e) => {
                        let (tet, face) = ((e.tet_face / 4) as usize, (e.tet_face % 4) as usize);
                        (tet, face, e.t, self.point_value(tet, TET_FACES[face], e.weights))
                    }
                },
            };
            loop {
                if r.steps >= max_steps {
                    r.stuck = true;
                    return r;
                }
                r.steps += 1;
                let ids = tets[tet];
                let p = ids.map(|v| self.corner(v));
                let side = |i: usize, j: usize| -> Side { ray.side(ids[i], p[i], ids[j], p[j]) };
                // Edge signs for all six edges, local i < j.
                let e = [side(0, 1), side(0, 2), side(0, 3), side(1, 2), side(1, 3), side(2, 3)];
                let edge = |i: usize, j: usize| -> Side {
                    let k = match (i.min(j), i.max(j)) {
                        (0, 1) => 0,
                        (0, 2) => 1,
                        (0, 3) => 2,
                        (1, 2) => 3,
                        (1, 3) => 4,
                        _ => 5,
                    };
                    if i < j { e[k] } else { Side { value: -e[k].value, positive: !e[k].positive } }
                };
                let mut exit = None;
                let mut fallback = (4usize, f64::NEG_INFINITY);
                for k in 0..4 {
                    if k == face {
                        continue;
                    }
                    let [x, y, z] = TET_FACES[k];
                    let s = [edge(y, z), edge(z, x), edge(x, y)];
                    if s.iter().all(|v| v.positive) {
                        exit = Some((k, s));
                        break;
                    }
                    let worst = s.iter().map(|v| v.value).fold(f64::INFINITY, f64::min);
                    if worst > fallback.1 {
                        fallback = (k, worst);
                    }
                }
                let (k, s) = exit.unwrap_or_else(|| {
                    r.lost = true;
                    let [x, y, z] = TET_FACES[fallback.0];
                    (fallback.0, [edge(y, z), edge(z, x), edge(x, y)])
                });
                let local = TET_FACES[k];
                let w = s.map(|v| v.value.max(0.0));
                let sum = w[0] + w[1] + w[2];
                let w = if sum > 0.0 { w.map(|x| x / sum) } else { [1.0 / 3.0; 3] };
                let point = p[local[0]] * w[0] + p[local[1]] * w[1] + p[local[2]] * w[2];
                let t_out = (point - ray.origin).dot(ray.direction).max(t_in);
                let s_out = self.point_value(tet, local, w);
                let seg = integrator.segment(s_in, s_out, t_out - t_in);
                composite(&mut r.rgba, seg);
                if r.rgba[3] >= max_alpha {
                    return r;
                }
                let next = self.adjacency.neighbor(tet, k);
                if next == BOUNDARY {
                    t_min = t_out - self.reentry_slack;
                    break;
                }
                (tet, face, t_in, s_in) = ((next / 4) as usize, (next % 4) as usize, t_out, s_out);
            }
        }
    }
}

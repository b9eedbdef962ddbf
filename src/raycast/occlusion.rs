//! Ambient occlusion of the volume (`--ambient-occlusion R`): at every vertex, the mean
//! transmittance of the volume within distance R over `OCCLUSION_DIRECTIONS` directions of the
//! hemisphere around the field's gradient, turned toward where the volume thins (the transfer
//! function's extinction falls that way). That is what the ambient light, coming from everywhere at
//! once, sees of the vertex; like the light it is taken as linear in each tet and integrated exactly
//! with each segment (`LightTerms::apply_varying`'s ambient part).
//!
//! What we take from Ament and Dachsbacher's ambient volume shading: the ambient light is occluded
//! only by the volume near the point (within R), so a crevice or the inside of a dense shell darkens
//! and a thin layer does not; they integrate the neighbourhood's extinction in a sphere, we walk its
//! rays exactly, on the same watertight walk as the picture's. The directions are cosine-weighted
//! (their plain mean is the cosine-weighted occlusion of surface AO). Where no side is outward (no
//! gradient, or the extinction flat at the vertex's value) the whole sphere is sampled, half the
//! directions each way.
//!
//! The per-vertex starts (point, tet, outward normal) are built here on the CPU for both backends;
//! the walks run on either (`vertex_occlusion`, and `vertex_occlusion_pass` in shaders/raycast.wgsl,
//! whose `occlusion_direction` is the twin of `direction`).

use super::traverse::{Integrator, Start, NO_HINT};
use super::vertex_light::LightStats;
use super::Raycaster;
use crate::optics::shading::gradient;
use glam::DVec3;
use rayon::prelude::*;

/// Directions per vertex: as many as a soft light's, so the pass costs what a soft shadow's does.
pub const OCCLUSION_DIRECTIONS: usize = 16;

/// The directions around +z: a Fibonacci spiral over the unit disc, lifted onto the hemisphere
/// (Malley's method: cosine-weighted).
pub fn hemisphere() -> [DVec3; OCCLUSION_DIRECTIONS] {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    std::array::from_fn(|k| {
        let r2 = (k as f64 + 0.5) / OCCLUSION_DIRECTIONS as f64;
        let (r, phi) = (r2.sqrt(), golden * k as f64);
        DVec3::new(r * phi.cos(), r * phi.sin(), (1.0 - r2).sqrt())
    })
}

/// Two unit vectors completing unit `n` to an orthonormal basis, without branches on its direction
/// (Duff et al. 2017), so both backends turn the hemisphere the same way.
pub fn basis(n: DVec3) -> (DVec3, DVec3) {
    let sign = if n.z >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), DVec3::new(b, sign + n.y * n.y * a, -n.y))
}

/// Direction `k` (`local`: `hemisphere()[k]`) around the outward unit normal `n`; with no normal
/// (zero) the sphere around +z, odd directions turned down.
pub fn direction(k: usize, local: DVec3, n: DVec3) -> DVec3 {
    if n == DVec3::ZERO {
        return DVec3::new(local.x, local.y, if k % 2 == 1 { -local.z } else { local.z });
    }
    let (t, b) = basis(n);
    t * local.x + b * local.y + n * local.z
}

/// The side the volume thins toward, from the field gradient `g` and the extinction's change
/// `slope` with the field there: unit, or zero where neither says.
pub fn outward(g: DVec3, slope: f64) -> DVec3 {
    let magnitude = g.length();
    if !(magnitude > 0.0 && magnitude.is_finite()) || slope == 0.0 || !slope.is_finite() {
        return DVec3::ZERO;
    }
    -g / magnitude * slope.signum()
}

/// How far apart in the field the extinction's slope is taken (`outward`): a thousandth of the
/// colour range `range`.
pub fn slope_step(range: (f64, f64)) -> f64 {
    match 1e-3 * (range.1 - range.0).abs() {
        step if step > 0.0 && step.is_finite() => step,
        _ => 1e-3,
    }
}

/// The weights of point `p` at the corners `c` of a tet (summing to 1; a flat tet: its first corner).
pub fn barycentric(p: DVec3, c: [DVec3; 4]) -> [f64; 4] {
    let (e1, e2, e3, q) = (c[1] - c[0], c[2] - c[0], c[3] - c[0], p - c[0]);
    let det = e1.dot(e2.cross(e3));
    if det == 0.0 || !det.is_finite() {
        return [1.0, 0.0, 0.0, 0.0];
    }
    let (w1, w2, w3) = (q.dot(e2.cross(e3)) / det, e1.dot(q.cross(e3)) / det, e1.dot(e2.cross(q)) / det);
    [1.0 - w1 - w2 - w3, w1, w2, w3]
}

/// How far from its vertex toward the centroid of a tet around it an occlusion ray starts. A shadow
/// ray only ends there (a millionth of the way, `light_points`); an occlusion ray starts there and
/// its first step decides which of the tet's faces it leaves by, which the GPU's f32 cannot tell
/// apart within a millionth of a tet of a boundary face: a thousandth of the way keeps the start
/// clear of the faces by more than f32 rounding, and moves the point by a thousandth of a tet.
const START_FRACTION: f64 = 1e-3;

/// Where a vertex's occlusion rays start: just inside tet `tet` (`START_FRACTION`), with the
/// point's weights at the tet's corners, and the vertex's outward normal (`outward`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OcclusionStart {
    pub point: DVec3,
    pub tet: u32,
    pub weights: [f64; 4],
    pub normal: DVec3,
}

/// How the rays of one point end: within `radius`, stopped at `max_alpha` opacity.
#[derive(Debug, Clone, Copy)]
pub struct Occlusion {
    pub radius: f64,
    pub max_alpha: f64,
}

impl Raycaster<'_> {
    /// Each vertex's occlusion start. The vertex's gradient is the volume-weighted mean of its tets'
    /// (exact in each); `extinction` is the transfer function's, and `step` how far apart in the
    /// field its slope is taken.
    pub fn occlusion_starts(&self, extinction: &(dyn Fn(f64) -> f64 + Sync), step: f64) -> Vec<OcclusionStart> {
        let (mesh, values) = (self.mesh, &self.field.values);
        let mut sums = vec![(DVec3::ZERO, 0.0f64); mesh.positions().len()];
        for (t, ids) in mesh.tets().iter().enumerate() {
            let p = mesh.corners(t);
            let g = gradient(p, ids.map(|v| values[v as usize] as f64));
            let volume = ((p[1] - p[0]).dot((p[2] - p[0]).cross(p[3] - p[0])) / 6.0).abs();
            for &v in ids {
                let s = &mut sums[v as usize];
                (s.0, s.1) = (s.0 + g * volume, s.1 + volume);
            }
        }
        self.light_starts(START_FRACTION)
            .into_par_iter()
            .enumerate()
            .map(|(v, (point, tet, slot))| {
                let (g, volume) = sums[v];
                let s = values[v] as f64;
                let normal = if volume > 0.0 { outward(g / volume, extinction(s + step) - extinction(s - step)) } else { DVec3::ZERO };
                let mut weights = [0.25 * START_FRACTION; 4];
                weights[slot] = 1.0 - 0.75 * START_FRACTION;
                OcclusionStart { point, tet, weights, normal }
            })
            .collect()
    }

    /// The mean transmittance within `occlusion.radius` over the hemisphere of each start, through
    /// the volume `integrator` integrates.
    pub fn vertex_occlusion(&self, starts: &[OcclusionStart], occlusion: Occlusion, integrator: Integrator) -> (Vec<f32>, LightStats) {
        let start = web_time::Instant::now();
        let walker = self.light_walker();
        let hemisphere = hemisphere();
        let totals: Vec<(f32, [u64; 2])> = starts
            .par_iter()
            .map(|s| {
                let (t, steps, lost) = occluded_from(&walker, s, &hemisphere, occlusion, integrator);
                (t as f32, [steps, lost])
            })
            .collect();
        let stats = LightStats {
            light_ms: start.elapsed().as_secs_f64() * 1e3,
            light_rays: (totals.len() * OCCLUSION_DIRECTIONS) as u64,
            light_steps: totals.iter().map(|t| t.1[0]).sum(),
            light_lost_rays: totals.iter().map(|t| t.1[1]).sum(),
        };
        (totals.into_iter().map(|t| t.0).collect(), stats)
    }
}

/// The mean transmittance from `start` over its hemisphere: (transmittance, tet steps, lost rays).
pub(super) fn occluded_from(walker: &super::traverse::Walker, start: &OcclusionStart, hemisphere: &[DVec3; OCCLUSION_DIRECTIONS], occlusion: Occlusion, integrator: Integrator) -> (f64, u64, u64) {
    if start.tet == u32::MAX {
        return (1.0, 0, 0);
    }
    let (mut sum, mut steps, mut lost) = (0.0, 0u64, 0u64);
    for (k, &local) in hemisphere.iter().enumerate() {
        let ray = super::plucker::RayFrame::new(start.point, direction(k, local, start.normal));
        let inside = Start::Inside { tet: start.tet, weights: start.weights };
        let mut hint = NO_HINT;
        let r = walker.cast_to(&ray, inside, integrator, occlusion.max_alpha, 1 << 20, occlusion.radius, &mut hint);
        sum += 1.0 - r.rgba[3];
        steps += r.steps as u64;
        lost += r.lost as u64;
    }
    (sum / OCCLUSION_DIRECTIONS as f64, steps, lost)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hemisphere_is_cosine_weighted_and_turns_onto_any_normal() {
        let h = hemisphere();
        // Cosine-weighted: the mean of cos theta over the hemisphere is 2/3.
        let mean_cos = h.iter().map(|d| d.z).sum::<f64>() / OCCLUSION_DIRECTIONS as f64;
        assert!((mean_cos - 2.0 / 3.0).abs() < 0.02, "{mean_cos}");
        for n in [DVec3::Z, DVec3::NEG_Z, DVec3::new(0.3, -0.8, 0.1).normalize(), DVec3::new(-1.0, 0.0, -1e-9).normalize()] {
            let (t, b) = basis(n);
            assert!(t.dot(n).abs() < 1e-12 && b.dot(n).abs() < 1e-12 && t.dot(b).abs() < 1e-12, "{n}");
            for (k, &l) in h.iter().enumerate() {
                let d = direction(k, l, n);
                assert!((d.length() - 1.0).abs() < 1e-12 && (d.dot(n) - l.z).abs() < 1e-12, "{n} {d}");
            }
        }
        // No normal: the whole sphere, half each way.
        let down = h.iter().enumerate().filter(|&(k, &l)| direction(k, l, DVec3::ZERO).z < 0.0).count();
        assert_eq!(down, OCCLUSION_DIRECTIONS / 2);
    }

    #[test]
    fn barycentric_weights_rebuild_the_point() {
        let c = [DVec3::new(0.1, 0.0, 0.0), DVec3::new(2.0, 0.3, 0.0), DVec3::new(0.0, 1.5, 0.2), DVec3::new(0.4, 0.2, 1.1)];
        let w = [0.1, 0.2, 0.3, 0.4];
        let p = (0..4).map(|k| c[k] * w[k]).sum::<DVec3>();
        let b = barycentric(p, c);
        assert!((0..4).all(|k| (b[k] - w[k]).abs() < 1e-12), "{b:?}");
    }

    #[test]
    fn the_outward_side_is_where_the_extinction_falls() {
        let g = DVec3::new(0.0, 2.0, 0.0);
        assert_eq!(outward(g, 1.0), DVec3::NEG_Y);
        assert_eq!(outward(g, -0.5), DVec3::Y);
        assert_eq!(outward(g, 0.0), DVec3::ZERO);
        assert_eq!(outward(DVec3::ZERO, 1.0), DVec3::ZERO);
    }
}

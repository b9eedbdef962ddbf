//! The light's transmittance at every mesh vertex (`--shadows`, `--light-size`): the same watertight
//! walk as the picture's, one shadow ray per vertex and light direction, from outside the mesh's
//! bounds to the vertex (so the walk enters through the boundary, re-enters a non-convex mesh, and
//! stops at the vertex with its last segment cut there). The light is then taken as linear inside
//! each tet, which every method integrates exactly (`LightTerms::apply_varying`); what that linear
//! interpolation misses against the light at every point is what the brute-force reference
//! (`reference_light`) measures.

use super::plucker::RayFrame;
use super::traverse::{Integrator, Light, Start, Walker, NO_HINT};
use super::Raycaster;
use glam::DVec3;
use rayon::prelude::*;

/// Directions a soft light's cone is sampled with: a Fibonacci spiral over the cap, the same
/// directions for every vertex (the averaged shadow is the cone's box filter, as Ament et al.'s
/// low-pass filtered shadows filter the light over its extent; they filter the transmittance
/// field, we average its exact walks). 16 walks per vertex keep the pass near one frame's cost at
/// 1M vertices against a 1024 x 1024 picture's million rays.
pub const SOFT_LIGHT_DIRECTIONS: usize = 16;

/// The directions toward a light of angular diameter `size_deg` around `light` (unit): `light`
/// alone for a point-like light (0).
pub fn light_directions(light: DVec3, size_deg: f64) -> Vec<DVec3> {
    if size_deg <= 0.0 {
        return vec![light];
    }
    let (u, v) = light.any_orthonormal_pair();
    let cos_max = (size_deg.to_radians() / 2.0).cos();
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..SOFT_LIGHT_DIRECTIONS)
        .map(|k| {
            // Uniform in solid angle over the cap: cos theta evenly from 1 to cos_max.
            let cos_t = 1.0 - (1.0 - cos_max) * (k as f64 + 0.5) / SOFT_LIGHT_DIRECTIONS as f64;
            let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
            let phi = golden * k as f64;
            (light * cos_t + (u * phi.cos() + v * phi.sin()) * sin_t).normalize()
        })
        .collect()
}

/// The light at one vertex: the light's transmittance (`--shadows`; 1 without) and the ambient
/// light's visibility (`--ambient-occlusion`, `raycast::occlusion`; 1 without).
pub type VertexLight = [f32; 2];

/// The vertex light of `vertices` vertices from the light's transmittance `direct` and the ambient
/// light's visibility `ambient` at each (full where absent).
pub fn combine(vertices: usize, direct: Option<&[f32]>, ambient: Option<&[f32]>) -> Vec<VertexLight> {
    let at = |c: Option<&[f32]>, v: usize| c.map_or(1.0, |c| c[v]);
    (0..vertices).map(|v| [at(direct, v), at(ambient, v)]).collect()
}

/// What the light pass measured.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct LightStats {
    /// Wall milliseconds of the pass (reused by every frame while the light does not change).
    pub light_ms: f64,
    pub light_rays: u64,
    pub light_steps: u64,
    pub light_lost_rays: u64,
}

impl Raycaster<'_> {
    /// The mean transmittance toward `directions` (unit, toward the light) at every vertex, through
    /// the volume `integrator` integrates; a ray stops at `max_alpha` (its transmittance is then
    /// what is left, at most 1 - max_alpha).
    pub fn vertex_light(&self, directions: &[DVec3], integrator: Integrator, max_alpha: f64) -> (Vec<f32>, LightStats) {
        let start = web_time::Instant::now();
        let walker = self.light_walker();
        let bounds = self.relative_bounds();
        let totals: Vec<(f32, [u64; 2])> = self
            .light_points()
            .par_iter()
            .map_init(
                || NO_HINT,
                |hint, &p| {
                    let (mut sum, mut counts) = (0.0, [0u64; 2]);
                    for &l in directions {
                        let (t, steps, lost) = transmittance_to(&walker, bounds, p, l, integrator, max_alpha, hint);
                        sum += t;
                        counts[0] += steps;
                        counts[1] += lost as u64;
                    }
                    ((sum / directions.len() as f64) as f32, counts)
                },
            )
            .collect();
        let stats = LightStats {
            light_ms: start.elapsed().as_secs_f64() * 1e3,
            light_rays: (totals.len() * directions.len()) as u64,
            light_steps: totals.iter().map(|t| t.1[0]).sum(),
            light_lost_rays: totals.iter().map(|t| t.1[1]).sum(),
        };
        (totals.into_iter().map(|t| t.0).collect(), stats)
    }

    /// Where each vertex's shadow rays end: a millionth of the way from the vertex toward the
    /// centroid of a tet around it. The light is continuous inside the mesh but not across its
    /// boundary: a light grazing a boundary face (an axis-aligned light on a box) would otherwise
    /// reach the face's vertices unattenuated along the face, where the volume behind them sees it
    /// shadowed. Inside the tet the ray has the light the volume there has, to a millionth of the
    /// tet's size.
    pub fn light_points(&self) -> Vec<DVec3> {
        self.light_starts(1e-6).into_iter().map(|s| s.0).collect()
    }

    /// Points `fraction` of the way from each vertex toward the centroid of a tet around it, with
    /// that tet and the vertex's slot in it (a vertex in no tet: the vertex itself, tet `u32::MAX`).
    pub(super) fn light_starts(&self, fraction: f64) -> Vec<(DVec3, u32, usize)> {
        let positions = self.mesh.positions();
        let mut around = vec![u32::MAX; positions.len()];
        for (t, ids) in self.mesh.tets().iter().enumerate() {
            for &v in ids {
                if around[v as usize] == u32::MAX {
                    around[v as usize] = t as u32;
                }
            }
        }
        let at = |v: u32| glam::Vec3::from_array(positions[v as usize]).as_dvec3();
        around
            .par_iter()
            .enumerate()
            .map(|(v, &t)| {
                let p = at(v as u32);
                if t == u32::MAX {
                    return (p, t, 0);
                }
                let ids = self.mesh.tets()[t as usize];
                let centroid = ids.iter().map(|&i| at(i)).sum::<DVec3>() * 0.25;
                (p + (centroid - p) * fraction, t, ids.iter().position(|&i| i == v as u32).unwrap_or(0))
            })
            .collect()
    }

    /// The walk a shadow ray takes: the volume alone (no layers, no light of its own).
    pub(super) fn light_walker(&self) -> Walker<'_> {
        let (lo, hi) = self.mesh.bounds();
        let (bvh, hidden, convex) = self.topology();
        Walker {
            mesh: self.mesh,
            adjacency: &self.adjacency,
            hidden,
            bvh,
            values: &self.field.values,
            association: self.field.association,
            reentry_slack: 1e-9 * (hi - lo).length(),
            convex,
            isos: &[],
            vertex_gradients: None,
            context: crate::optics::context::ContextLayer::None,
            piece: None,
            shading: None,
            light: Light::Full,
        }
    }

    /// The mesh's bounds relative to its origin (where its positions and rays are).
    pub(super) fn relative_bounds(&self) -> (DVec3, DVec3) {
        let (lo, hi) = self.mesh.bounds();
        (lo - self.mesh.origin(), hi - self.mesh.origin())
    }
}

/// One shadow ray to `p` from outside `bounds` along `light`: (transmittance, tet steps, lost).
pub(super) fn transmittance_to(walker: &Walker, bounds: (DVec3, DVec3), p: DVec3, light: DVec3, integrator: Integrator, max_alpha: f64, hint: &mut u32) -> (f64, u64, bool) {
    // How far along the light p is from leaving the bounds, and a margin so the ray starts outside.
    let exit = (0..3)
        .map(|k| match light[k] {
            l if l > 0.0 => (bounds.1[k] - p[k]) / l,
            l if l < 0.0 => (bounds.0[k] - p[k]) / l,
            _ => f64::INFINITY,
        })
        .fold(f64::INFINITY, f64::min)
        .max(0.0);
    let distance = exit + 1e-3 * (bounds.1 - bounds.0).length();
    let ray = RayFrame::new(p + light * distance, -light);
    let r = walker.cast_to(&ray, Start::Outside, integrator, max_alpha, 1 << 20, distance, hint);
    (1.0 - r.rgba[3], r.steps as u64, r.lost)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_soft_light_s_directions_lie_in_its_cone_around_it() {
        let light = DVec3::new(0.3, -0.5, 0.8).normalize();
        assert_eq!(light_directions(light, 0.0), vec![light]);
        let dirs = light_directions(light, 20.0);
        assert_eq!(dirs.len(), SOFT_LIGHT_DIRECTIONS);
        let mean = dirs.iter().sum::<DVec3>().normalize();
        assert!(mean.dot(light) > 0.9999, "centred: {mean}");
        for d in &dirs {
            assert!((d.length() - 1.0).abs() < 1e-12 && d.dot(light) >= 10f64.to_radians().cos() - 1e-12, "{d}");
        }
    }
}

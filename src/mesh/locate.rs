//! Find the tet that contains a point (a uniform grid over tet bounding boxes, then barycentric tests),
//! and sample a mesh's fields at arbitrary points: linear inside a tet for point fields, the tet's value
//! for cell fields.

use super::{Association, Field, TetMesh};
use glam::DVec3;
use rayon::prelude::*;

pub struct PointLocator<'a> {
    mesh: &'a TetMesh,
    lo: DVec3,
    cell: DVec3,
    dims: [usize; 3],
    starts: Vec<u32>,
    tets: Vec<u32>,
}

/// Where a point fell: the tet and its barycentric weights. `inside` is false when the point lies
/// outside the mesh and the weights were clamped onto the nearest candidate tet.
#[derive(Debug, Clone, Copy)]
pub struct Located {
    pub tet: u32,
    pub weights: [f64; 4],
    pub inside: bool,
}

impl<'a> PointLocator<'a> {
    pub fn new(mesh: &'a TetMesh) -> PointLocator<'a> {
        let boxes: Vec<(DVec3, DVec3)> = (0..mesh.tet_count())
            .into_par_iter()
            .map(|t| {
                let c = mesh.corners(t);
                (c.iter().fold(c[0], |a, &b| a.min(b)), c.iter().fold(c[0], |a, &b| a.max(b)))
            })
            .collect();
        let (lo, hi) = boxes.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(l, h), b| (l.min(b.0), h.max(b.1)));
        let extent = (hi - lo).max(DVec3::splat(1e-30));
        // About one grid cell per tet, shaped like the bounds.
        let scale = (mesh.tet_count() as f64 / (extent.x * extent.y * extent.z)).cbrt();
        let dims = [0, 1, 2].map(|k| ((extent[k] * scale).ceil() as usize).clamp(1, 1024));
        let cell = extent / DVec3::new(dims[0] as f64, dims[1] as f64, dims[2] as f64);
        let mut locator = PointLocator { mesh, lo, cell, dims, starts: vec![0; dims[0] * dims[1] * dims[2] + 1], tets: Vec::new() };
        let mut counts = vec![0u32; locator.starts.len()];
        for b in &boxes {
            locator.each_cell(b, |c| counts[c + 1] += 1);
        }
        for i in 1..counts.len() {
            counts[i] += counts[i - 1];
        }
        let mut cursor = counts.clone();
        let mut tets = vec![0; *counts.last().unwrap() as usize];
        for (t, b) in boxes.iter().enumerate() {
            locator.each_cell(b, |c| {
                tets[cursor[c] as usize] = t as u32;
                cursor[c] += 1;
            });
        }
        locator.tets = tets;
        locator.starts = counts;
        locator
    }

    /// Call `f` with the index of every grid cell a bounding box overlaps.
    fn each_cell(&self, b: &(DVec3, DVec3), mut f: impl FnMut(usize)) {
        let (a, z) = (self.cell_of(b.0), self.cell_of(b.1));
        for k in a[2]..=z[2] {
            for j in a[1]..=z[1] {
                for i in a[0]..=z[0] {
                    f(self.index([i, j, k]));
                }
            }
        }
    }

    fn cell_of(&self, p: DVec3) -> [usize; 3] {
        let q = (p - self.lo) / self.cell;
        [0, 1, 2].map(|k| (q[k].floor().max(0.0) as usize).min(self.dims[k] - 1))
    }

    fn index(&self, c: [usize; 3]) -> usize {
        c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])
    }

    /// Locate a world-space point.
    pub fn locate(&self, world: DVec3) -> Located {
        let p = world - self.mesh.origin();
        let home = self.cell_of(p);
        let mut best: Option<Located> = None;
        // Search rings of grid cells outward until a candidate appears (at once, inside the mesh).
        for ring in 0..=self.dims.iter().copied().max().unwrap() {
            let lo = home.map(|c| c.saturating_sub(ring));
            let hi = [0, 1, 2].map(|k| (home[k] + ring).min(self.dims[k] - 1));
            for k in lo[2]..=hi[2] {
                for j in lo[1]..=hi[1] {
                    for i in lo[0]..=hi[0] {
                        let on_ring = [i, j, k].iter().zip(lo.iter().zip(&hi)).any(|(&c, (&l, &h))| c == l || c == h) || ring == 0;
                        if !on_ring {
                            continue;
                        }
                        let c = self.index([i, j, k]);
                        for &t in &self.tets[self.starts[c] as usize..self.starts[c + 1] as usize] {
                            let w = barycentric(self.mesh.corners(t as usize), p);
                            let worst = w.iter().copied().fold(f64::INFINITY, f64::min);
                            if worst >= -1e-9 {
                                return Located { tet: t, weights: w, inside: true };
                            }
                            let better = best.is_none_or(|b| worst > b.weights.iter().copied().fold(f64::INFINITY, f64::min));
                            if better {
                                best = Some(Located { tet: t, weights: w, inside: false });
                            }
                        }
                    }
                }
            }
            if best.is_some() {
                break;
            }
        }
        let mut b = best.expect("a mesh has at least one tet");
        let clamped = b.weights.map(|w| w.max(0.0));
        let sum: f64 = clamped.iter().sum();
        b.weights = if sum > 0.0 { clamped.map(|w| w / sum) } else { [0.25; 4] };
        b
    }
}

/// Barycentric weights of `p` in the tet with corners `c` (sum to 1; all >= 0 inside).
pub fn barycentric(c: [DVec3; 4], p: DVec3) -> [f64; 4] {
    let vol = |a: DVec3, b: DVec3, cc: DVec3, d: DVec3| (b - a).cross(cc - a).dot(d - a);
    let total = vol(c[0], c[1], c[2], c[3]);
    if total == 0.0 {
        return [-1.0; 4];
    }
    [vol(p, c[1], c[2], c[3]) / total, vol(c[0], p, c[2], c[3]) / total, vol(c[0], c[1], p, c[3]) / total, vol(c[0], c[1], c[2], p) / total]
}

/// Every field of `source` sampled at `points` (world space), as point fields; and how many points lay
/// outside the source mesh (those take the value of the nearest tet found, weights clamped onto it).
pub fn sample_fields(source: &TetMesh, points: &[[f64; 3]]) -> (Vec<Field>, usize) {
    let locator = PointLocator::new(source);
    let located: Vec<Located> = points.par_iter().map(|p| locator.locate(DVec3::from_array(*p))).collect();
    let outside = located.iter().filter(|l| !l.inside).count();
    let fields = source
        .fields()
        .iter()
        .map(|f| {
            let values = located
                .par_iter()
                .map(|l| match f.association {
                    Association::Cell => f.values[l.tet as usize],
                    Association::Point => {
                        let t = source.tets()[l.tet as usize];
                        (0..4).map(|k| l.weights[k] * f.values[t[k] as usize] as f64).sum::<f64>() as f32
                    }
                })
                .collect();
            Field { name: f.name.clone(), association: Association::Point, components: f.components, values }
        })
        .collect();
    (fields, outside)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate::{structured_grid, GridSplit};

    #[test]
    fn a_linear_field_is_sampled_exactly_inside_and_outside_points_are_counted() {
        let mesh = structured_grid([5, 4, 3], GridSplit::Five, |p| (p.x + 2.0 * p.y - p.z) as f32);
        let pts: Vec<[f64; 3]> = (0..200)
            .map(|i| {
                let t = i as f64 / 200.0;
                [-0.9 + 1.8 * t, 0.7 * (7.0 * t).sin(), 0.5 * (3.0 * t).cos() - 0.1]
            })
            .chain([[5.0, 0.0, 0.0]])
            .collect();
        let (fields, outside) = sample_fields(&mesh, &pts);
        assert_eq!(outside, 1);
        for (p, v) in pts.iter().zip(&fields[0].values).take(200) {
            assert!((p[0] + 2.0 * p[1] - p[2] - *v as f64).abs() < 1e-5, "{p:?}: {v}");
        }
    }
}

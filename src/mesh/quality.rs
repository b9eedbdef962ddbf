//! Per-tet quality: volume, radius ratio, dihedral angles, edge ratio; summaries, counts and a chart.
//!
//! Each metric is also a cell field (`quality:volume`, `quality:radius_ratio`, `quality:min_dihedral`,
//! `quality:max_dihedral`, `quality:edge_ratio`), so any render method can colour the bad cells.

use super::split::TET_FACES;
use super::tet_mesh::TetMesh;
use super::{Association, Field};
use crate::{Error, Result};
use glam::DVec3;
use rayon::prelude::*;
use std::path::Path;

/// A tet is a sliver when its smallest dihedral angle is below this, in degrees.
pub const SLIVER_DIHEDRAL_DEG: f64 = 5.0;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TetQuality {
    pub volume: f64,
    /// 3 x inradius / circumradius: 1 for a regular tet, 0 for a flat one.
    pub radius_ratio: f64,
    pub min_dihedral_deg: f64,
    pub max_dihedral_deg: f64,
    /// Longest edge / shortest edge: 1 for a regular tet.
    pub edge_ratio: f64,
}

/// The quality of the tet with corners `p` (any orientation; volume is signed).
pub fn tet_quality(p: [DVec3; 4]) -> TetQuality {
    let (a, b, c) = (p[1] - p[0], p[2] - p[0], p[3] - p[0]);
    let volume = a.dot(b.cross(c)) / 6.0;
    let edges = [a, b, c, p[2] - p[1], p[3] - p[1], p[3] - p[2]].map(|e| e.length());
    let (lo, hi) = edges.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &e| (lo.min(e), hi.max(e)));
    // Outward face normals, with length twice the face area.
    let normals = TET_FACES.map(|[i, j, k]| (p[j] - p[i]).cross(p[k] - p[i]) * volume.signum());
    let area: f64 = normals.iter().map(|n| n.length() * 0.5).sum();
    // Circumcentre offset from p[0] (standard closed form).
    let denom = 2.0 * a.dot(b.cross(c));
    let center = (b.cross(c) * a.length_squared() + c.cross(a) * b.length_squared() + a.cross(b) * c.length_squared()) / denom;
    let circumradius = center.length();
    let inradius = 3.0 * volume.abs() / area;
    let radius_ratio = if denom != 0.0 && circumradius.is_finite() && area > 0.0 {
        (3.0 * inradius / circumradius).min(1.0)
    } else {
        0.0
    };
    let (mut min_d, mut max_d) = (180.0f64, 0.0f64);
    for i in 0..4 {
        for j in i + 1..4 {
            let (ni, nj) = (normals[i], normals[j]);
            let len = ni.length() * nj.length();
            // The interior dihedral angle on the shared edge is pi minus the angle between outward normals.
            let angle = if len > 0.0 {
                180.0 - (ni.dot(nj) / len).clamp(-1.0, 1.0).acos().to_degrees()
            } else {
                0.0
            };
            min_d = min_d.min(angle);
            max_d = max_d.max(if len > 0.0 { angle } else { 180.0 });
        }
    }
    TetQuality {
        volume,
        radius_ratio,
        min_dihedral_deg: min_d,
        max_dihedral_deg: max_d,
        edge_ratio: if lo > 0.0 { hi / lo } else { f64::INFINITY },
    }
}

#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Summary {
    pub min: f64,
    pub median: f64,
    pub max: f64,
}

impl Summary {
    fn of(values: &[f64]) -> Summary {
        let mut v = values.to_vec();
        v.par_sort_unstable_by(f64::total_cmp);
        Summary { min: v[0], median: v[v.len() / 2], max: v[v.len() - 1] }
    }
}

/// A per-tet metric, read off its `TetQuality`.
pub type Metric = fn(&TetQuality) -> f64;

/// The metrics by the names their cell fields and `tetvr quality --show` use.
pub const METRICS: [(&str, Metric); 5] = [
    ("volume", |q| q.volume),
    ("radius_ratio", |q| q.radius_ratio),
    ("min_dihedral", |q| q.min_dihedral_deg),
    ("max_dihedral", |q| q.max_dihedral_deg),
    ("edge_ratio", |q| q.edge_ratio),
];

/// The metric named `name`, if there is one.
pub fn metric(name: &str) -> Option<Metric> {
    METRICS.iter().find(|m| m.0 == name).map(|m| m.1)
}

/// Quality of a whole mesh: per-tet metrics and their summary.
#[derive(Debug, Clone)]
pub struct MeshQuality {
    pub per_tet: Vec<TetQuality>,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct QualityReport {
    pub tets: usize,
    pub volume: Summary,
    pub radius_ratio: Summary,
    pub min_dihedral_deg: Summary,
    pub max_dihedral_deg: Summary,
    pub edge_ratio: Summary,
    /// Min dihedral below `SLIVER_DIHEDRAL_DEG`.
    pub slivers: usize,
    /// Tets the input gave with negative orientation (reoriented on load).
    pub inverted: usize,
    /// |volume| at most 1e-12 x bounding-box volume.
    pub degenerate: usize,
    pub sliver_threshold_deg: f64,
}

impl MeshQuality {
    pub fn compute(mesh: &TetMesh) -> MeshQuality {
        MeshQuality { per_tet: (0..mesh.tet_count()).into_par_iter().map(|t| tet_quality(mesh.corners(t))).collect() }
    }

    fn metric(&self, f: impl Fn(&TetQuality) -> f64 + Sync + Send) -> Vec<f64> {
        self.per_tet.par_iter().map(f).collect()
    }

    pub fn report(&self, mesh: &TetMesh) -> QualityReport {
        QualityReport {
            tets: self.per_tet.len(),
            volume: Summary::of(&self.metric(|q| q.volume)),
            radius_ratio: Summary::of(&self.metric(|q| q.radius_ratio)),
            min_dihedral_deg: Summary::of(&self.metric(|q| q.min_dihedral_deg)),
            max_dihedral_deg: Summary::of(&self.metric(|q| q.max_dihedral_deg)),
            edge_ratio: Summary::of(&self.metric(|q| q.edge_ratio)),
            slivers: self.per_tet.par_iter().filter(|q| q.min_dihedral_deg < SLIVER_DIHEDRAL_DEG).count(),
            inverted: mesh.report().inverted_fixed,
            degenerate: mesh.degenerate_tets().len(),
            sliver_threshold_deg: SLIVER_DIHEDRAL_DEG,
        }
    }

    /// The metrics as cell fields named `quality:<metric>`. Infinite edge ratios (a zero-length edge) are
    /// stored as f32::MAX so the field stays finite.
    pub fn fields(&self) -> Vec<Field> {
        METRICS.iter().map(|&(name, _)| self.field(name).expect("a listed metric")).collect()
    }

    /// The metric `name` (one of `METRICS`) as the cell field `quality:<name>`.
    pub fn field(&self, name: &str) -> Option<Field> {
        let metric = metric(name)?;
        Some(Field {
            name: format!("quality:{name}"),
            association: Association::Cell,
            components: 1,
            values: self.per_tet.par_iter().map(|q| (metric(q).min(f32::MAX as f64)) as f32).collect(),
        })
    }

    /// Write histograms of radius ratio, min and max dihedral angle and edge ratio to an SVG file.
    pub fn write_histogram(&self, path: &Path, title: &str) -> Result<()> {
        use plotters::prelude::*;
        let plot_err = |e: &dyn std::fmt::Display| Error::Usage(format!("{}: cannot draw histogram: {e}", path.display()));
        let root = SVGBackend::new(path, (1200, 800)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(&e))?;
        let root = root.titled(title, ("sans-serif", 22)).map_err(|e| plot_err(&e))?;
        let panels = root.split_evenly((2, 2));
        let edge_cap = 20.0;
        let specs: [(&str, Vec<f64>, f64, f64); 4] = [
            ("radius ratio (1 = regular)", self.metric(|q| q.radius_ratio), 0.0, 1.0),
            ("min dihedral angle (deg)", self.metric(|q| q.min_dihedral_deg), 0.0, 90.0),
            ("max dihedral angle (deg)", self.metric(|q| q.max_dihedral_deg), 60.0, 180.0),
            ("edge ratio (capped at 20)", self.metric(|q| q.edge_ratio.min(edge_cap)), 1.0, edge_cap),
        ];
        const BINS: usize = 45;
        for (area, (label, values, lo, hi)) in panels.iter().zip(specs) {
            let mut counts = [0u32; BINS];
            for v in values {
                let bin = (((v - lo) / (hi - lo)) * BINS as f64).floor().clamp(0.0, (BINS - 1) as f64) as usize;
                counts[bin] += 1;
            }
            let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.05;
            let mut chart = ChartBuilder::on(area)
                .caption(label, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(56)
                .build_cartesian_2d(lo..hi, 0.0..top)
                .map_err(|e| plot_err(&e))?;
            chart.configure_mesh().y_desc("tets").draw().map_err(|e| plot_err(&e))?;
            let w = (hi - lo) / BINS as f64;
            chart
                .draw_series(counts.iter().enumerate().map(|(i, &c)| {
                    let x0 = lo + i as f64 * w;
                    Rectangle::new([(x0, 0.0), (x0 + w * 0.9, c as f64)], BLUE.mix(0.7).filled())
                }))
                .map_err(|e| plot_err(&e))?;
        }
        root.present().map_err(|e| plot_err(&e))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn regular() -> [DVec3; 4] {
        [DVec3::new(1.0, 1.0, 1.0), DVec3::new(1.0, -1.0, -1.0), DVec3::new(-1.0, 1.0, -1.0), DVec3::new(-1.0, -1.0, 1.0)]
    }

    #[test]
    fn a_regular_tet_scores_one_and_has_arccos_one_third_dihedrals() {
        let q = tet_quality(regular());
        assert!((q.radius_ratio - 1.0).abs() < 1e-12);
        let expected = (1.0f64 / 3.0).acos().to_degrees(); // 70.5288 degrees
        assert!((q.min_dihedral_deg - expected).abs() < 1e-9 && (q.max_dihedral_deg - expected).abs() < 1e-9);
        assert!((q.edge_ratio - 1.0).abs() < 1e-12);
        assert!((q.volume.abs() - 8.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn the_corner_tet_of_a_cube_has_right_dihedrals() {
        let q = tet_quality([DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z]);
        assert!((q.max_dihedral_deg - 90.0).abs() < 1e-9);
        assert!((q.min_dihedral_deg - (1.0f64 / 3.0f64.sqrt()).acos().to_degrees()).abs() < 1e-9);
        assert!((q.edge_ratio - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn a_sliver_has_small_ratio_and_tiny_and_huge_dihedrals() {
        // Four nearly coplanar points on a square: the classic sliver.
        let q = tet_quality([DVec3::new(0.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 0.0), DVec3::new(1.0, 1.0, 0.01), DVec3::new(0.0, 1.0, 0.0)].map(|p| p));
        assert!(q.radius_ratio < 0.05, "{q:?}");
        assert!(q.min_dihedral_deg < SLIVER_DIHEDRAL_DEG && q.max_dihedral_deg > 170.0, "{q:?}");
        let flat = tet_quality([DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)]);
        assert_eq!(flat.radius_ratio, 0.0);
        assert!(flat.min_dihedral_deg.is_finite() && flat.max_dihedral_deg.is_finite());
    }
}

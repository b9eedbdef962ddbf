//! `TetMesh`: the one mesh model every method reads.
//!
//! Positions are f32 *relative to an f64 origin* (the centre of the bounds): FEM/CFD meshes often sit at
//! absolute coordinates like 1e6, where f32 world coordinates would have a resolution of 0.06 and render
//! garbage; relative to the centre, the mesh keeps f32's full relative precision wherever it lies.
//! Tets are `[u32; 4]`, all positively oriented: det(v1 - v0, v2 - v0, v3 - v0) > 0.

pub use super::raw_mesh::Association;
use crate::{Error, Result};
use glam::DVec3;
use rayon::prelude::*;

/// A named scalar field, one f32 per point or per tet.
#[derive(Debug, Clone)]
pub struct Field {
    pub name: String,
    pub association: Association,
    /// Components per tuple in the source (a 3-vector is stored as its magnitude).
    pub components: usize,
    pub values: Vec<f32>,
}

impl Field {
    /// (min, max) over the values; (0, 0) for an empty field.
    pub fn range(&self) -> (f32, f32) {
        let fold = |(lo, hi): (f32, f32), &v: &f32| (lo.min(v), hi.max(v));
        let (lo, hi) = self.values.par_iter().fold(|| (f32::INFINITY, f32::NEG_INFINITY), fold).reduce(
            || (f32::INFINITY, f32::NEG_INFINITY),
            |a, b| (a.0.min(b.0), a.1.max(b.1)),
        );
        if lo > hi {
            (0.0, 0.0)
        } else {
            (lo, hi)
        }
    }

    /// The point field of cell field `cell` from each point's (weighted sum, volume) (`TetMesh::cell_sums_at_points`).
    pub fn from_point_sums(cell: &Field, sums: &[[f64; 2]]) -> Field {
        let values = sums.iter().map(|&[sum, volume]| if volume > 0.0 { (sum / volume) as f32 } else { 0.0 }).collect();
        Field { name: cell.name.clone(), association: Association::Point, components: cell.components, values }
    }

    /// The `p`-th percentile (0..=100) of the values, by nearest rank; None for an empty field.
    pub fn percentile(&self, p: f64) -> Option<f32> {
        self.percentiles(&[p]).map(|v| v[0])
    }

    /// Several percentiles from one copy of the values (each selection leaves it partitioned, which
    /// the next one may start from); None for an empty field.
    pub fn percentiles(&self, ps: &[f64]) -> Option<Vec<f32>> {
        let mut v = self.values.clone();
        if v.is_empty() {
            return None;
        }
        let last = (v.len() - 1) as f64;
        Some(ps.iter().map(|p| *v.select_nth_unstable_by(((p.clamp(0.0, 100.0) / 100.0) * last).round() as usize, f32::total_cmp).1).collect())
    }

    /// The field on a log10 scale (for positive, heavy-tailed fields: stress, energy, density), or an
    /// error naming the smallest value where one is not positive.
    pub fn log10(&self) -> Result<Field> {
        if let Some((i, &v)) = self.values.iter().enumerate().filter(|(_, &v)| v <= 0.0).min_by(|a, b| a.1.total_cmp(b.1)) {
            return Err(Error::Usage(format!(
                "field '{}' has values <= 0 (minimum {v} at {} {i}): a log scale needs a positive field; use --range and a linear scale",
                self.name, self.association
            )));
        }
        Ok(Field { values: self.values.par_iter().map(|v| v.log10()).collect(), ..self.clone() })
    }
}

/// What loading did to the input, so a user can tell a faithful mesh from a repaired one.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct BuildReport {
    pub points_in_file: usize,
    pub cells_in_file: usize,
    /// Points, lines and surface cells, skipped.
    pub lower_dimensional_skipped: usize,
    /// Hexahedra, wedges and pyramids split into tets.
    pub cells_split: usize,
    /// Quadratic and higher-order cells reduced to their corner nodes.
    pub higher_order_cells: usize,
    /// Tets with a repeated vertex (from collapsed hexes or wedges): they have no volume, dropped.
    pub collapsed_tets_dropped: usize,
    /// Points no kept tet uses (mid-edge nodes of quadratic cells, for example): dropped.
    pub unused_points_dropped: usize,
    /// Tets given with negative orientation, reoriented.
    pub inverted_fixed: usize,
    /// Points the pieces of a partitioned file (.pvtu, .pvd parts) shared, welded into one.
    pub points_welded: usize,
    /// Pentagonal and hexagonal prisms and polyhedra split around a point added inside each.
    pub prism_centroids_added: usize,
    /// Polyhedral cells (OpenFOAM's, say) that are no tet, hex, wedge or pyramid, split into tets.
    pub polyhedra_split: usize,
    /// Polyhedra no interior point or corner sees every face of: their tets overlap, so the mesh's
    /// volume exceeds theirs (counted, and warned of).
    pub polyhedra_overlapping: usize,
    /// The tets' total volume, summed in f64 from the file's coordinates (before the f32 positions):
    /// what a split must conserve.
    pub volume: f64,
    pub warnings: Vec<String>,
    /// The file's dataset-level values (VTK field data such as TimeValue), by name.
    pub metadata: Vec<Metadata>,
}

/// One dataset-level array: a name and its values.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Metadata {
    pub name: String,
    pub values: Vec<f64>,
}

#[derive(Debug, Clone)]
pub struct TetMesh {
    origin: DVec3,
    positions: Vec<[f32; 3]>,
    tets: Vec<[u32; 4]>,
    fields: Vec<Field>,
    /// Indices of tets with |volume| at most 1e-12 x the bounding-box volume: kept, flagged.
    degenerate: Vec<u32>,
    report: BuildReport,
}

impl TetMesh {
    /// Build from world-space points and tets of any orientation: validates indices and coordinates,
    /// reorients negative tets (counted in the report) and flags degenerate ones.
    pub fn from_tets(points: &[[f64; 3]], tets: Vec<[u32; 4]>, fields: Vec<Field>) -> Result<TetMesh> {
        let report = BuildReport { points_in_file: points.len(), cells_in_file: tets.len(), ..Default::default() };
        check_points(points)?;
        for (i, t) in tets.iter().enumerate() {
            if let Some(&v) = t.iter().find(|&&v| v as usize >= points.len()) {
                return Err(Error::mesh(format!(
                    "tet {i}: point index {v} out of range (the mesh has {} points)",
                    points.len()
                )));
            }
        }
        TetMesh::assemble(points, tets, fields, report)
    }

    /// The last step of every construction path: origin, relative positions, orientation, checks.
    pub(crate) fn assemble(
        points: &[[f64; 3]],
        mut tets: Vec<[u32; 4]>,
        fields: Vec<Field>,
        mut report: BuildReport,
    ) -> Result<TetMesh> {
        if tets.is_empty() {
            return Err(Error::mesh("the mesh has no tets"));
        }
        let (lo, hi) = bounds_of(points);
        let origin = (lo + hi) * 0.5;
        let positions: Vec<[f32; 3]> =
            points.par_iter().map(|p| (DVec3::from_array(*p) - origin).as_vec3().to_array()).collect();
        let extent = hi - lo;
        let degenerate_volume = 1e-12 * extent.x * extent.y * extent.z;
        // No per-tet array of flags: at 30M tets it would be the largest temporary of a load.
        let inverted = std::sync::atomic::AtomicUsize::new(0);
        let degenerate: Vec<u32> = tets
            .par_iter_mut()
            .enumerate()
            .filter_map(|(i, t)| {
                let v = six_volume(&positions, *t);
                if v < 0.0 {
                    t.swap(2, 3);
                    inverted.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                }
                (v.abs() / 6.0 <= degenerate_volume).then_some(i as u32)
            })
            .collect();
        report.inverted_fixed = inverted.into_inner();
        let mut mesh = TetMesh { origin, positions, tets, fields: Vec::new(), degenerate, report };
        for f in fields {
            mesh.add_field(f)?;
        }
        Ok(mesh)
    }

    /// This mesh's origin and report with other positions, tets, fields and degenerate flags, as
    /// `order::MeshOrder::renumber` permutes them (nothing is checked again: they are this mesh's own).
    pub(crate) fn with_parts(&self, positions: Vec<[f32; 3]>, tets: Vec<[u32; 4]>, fields: Vec<Field>, degenerate: Vec<u32>) -> TetMesh {
        TetMesh { origin: self.origin, positions, tets, fields, degenerate, report: self.report.clone() }
    }

    pub fn point_count(&self) -> usize {
        self.positions.len()
    }

    pub fn tet_count(&self) -> usize {
        self.tets.len()
    }

    /// The f64 origin that `positions` are relative to.
    pub fn origin(&self) -> DVec3 {
        self.origin
    }

    pub fn positions(&self) -> &[[f32; 3]] {
        &self.positions
    }

    pub fn tets(&self) -> &[[u32; 4]] {
        &self.tets
    }

    pub fn fields(&self) -> &[Field] {
        &self.fields
    }

    pub fn degenerate_tets(&self) -> &[u32] {
        &self.degenerate
    }

    pub fn report(&self) -> &BuildReport {
        &self.report
    }

    /// A field by name, or an error listing the fields there are.
    pub fn field(&self, name: &str) -> Result<&Field> {
        self.fields.iter().find(|f| f.name == name).ok_or_else(|| {
            let names: Vec<String> = self.fields.iter().map(|f| format!("'{}'", f.name)).collect();
            Error::Usage(format!(
                "no field named '{name}'; the mesh has {}",
                if names.is_empty() { "no fields".to_string() } else { names.join(", ") }
            ))
        })
    }

    /// Add (or replace) a field, checking its length and that every value is finite.
    pub fn add_field(&mut self, field: Field) -> Result<()> {
        let expected = match field.association {
            Association::Point => self.point_count(),
            Association::Cell => self.tet_count(),
        };
        if field.values.len() != expected {
            return Err(Error::mesh(format!(
                "{} field '{}' has {} values but the mesh has {expected} {}s",
                field.association,
                field.name,
                field.values.len(),
                if field.association == Association::Point { "point" } else { "tet" }
            )));
        }
        if let Some(i) = field.values.par_iter().position_first(|v| !v.is_finite()) {
            return Err(Error::mesh(format!(
                "{} field '{}' has a non-finite value ({}) at {} {i}",
                field.association, field.name, field.values[i], field.association
            )));
        }
        self.fields.retain(|f| f.name != field.name);
        self.fields.push(field);
        Ok(())
    }

    /// A cell field as a point field of the same name (`--cell-to-point`): each point takes the mean of
    /// the tets around it weighted by their volumes, so a hexahedron split into five or six tets counts
    /// as the one cell it was (ParaView's Cell Data to Point Data weights the cells around a point
    /// equally; on cells of equal volume the two agree). A point no tet uses takes 0. A point field
    /// comes back as it is.
    pub fn cell_to_point(&self, field: &Field) -> Field {
        if field.association == Association::Point {
            return field.clone();
        }
        Field::from_point_sums(field, &self.cell_sums_at_points(field))
    }

    /// For each point, the sums `cell_to_point` divides: of its tets' volumes times their values,
    /// and of their volumes (six times, which cancels). A distributed mesh adds them over the ranks
    /// sharing the point first.
    pub fn cell_sums_at_points(&self, field: &Field) -> Vec<[f64; 2]> {
        let mut sums = vec![[0.0f64; 2]; self.point_count()];
        for (t, &tet) in self.tets.iter().enumerate() {
            let volume = six_volume(&self.positions, tet).abs();
            let weighted = volume * field.values[t] as f64;
            for v in tet {
                let s = &mut sums[v as usize];
                *s = [s[0] + weighted, s[1] + volume];
            }
        }
        sums
    }

    /// Corner positions of tet `t` relative to the origin, in f64 for geometry that must not round.
    pub fn corners(&self, t: usize) -> [DVec3; 4] {
        self.tets[t].map(|v| glam::Vec3::from_array(self.positions[v as usize]).as_dvec3())
    }

    /// World-space bounds (min, max).
    pub fn bounds(&self) -> (DVec3, DVec3) {
        let (lo, hi) = self
            .positions
            .par_iter()
            .map(|p| {
                let q = glam::Vec3::from_array(*p).as_dvec3();
                (q, q)
            })
            .reduce(|| (DVec3::INFINITY, DVec3::NEG_INFINITY), |a, b| (a.0.min(b.0), a.1.max(b.1)));
        (lo + self.origin, hi + self.origin)
    }

    /// The longest tet edge: no chord of any tet is longer (the pre-integration table's length range).
    pub fn longest_edge(&self) -> f64 {
        (0..self.tet_count())
            .into_par_iter()
            .map(|t| {
                let p = self.corners(t);
                [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)].iter().map(|&(a, b)| (p[a] - p[b]).length()).fold(0.0, f64::max)
            })
            .reduce(|| 0.0, f64::max)
    }

    /// Bytes held by the mesh itself: positions, tets, fields and flags (not derived structures).
    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of_val(self.positions.as_slice())
            + std::mem::size_of_val(self.tets.as_slice())
            + self.fields.iter().map(|f| std::mem::size_of_val(f.values.as_slice())).sum::<usize>()
            + std::mem::size_of_val(self.degenerate.as_slice())
    }
}

/// Six times the signed volume of tet `t`, computed in f64 from the stored f32 positions so every later
/// stage sees the same sign.
pub fn six_volume(positions: &[[f32; 3]], t: [u32; 4]) -> f64 {
    let p = |i: usize| glam::Vec3::from_array(positions[t[i] as usize]).as_dvec3();
    let a = p(0);
    (p(1) - a).cross(p(2) - a).dot(p(3) - a)
}

pub(crate) fn check_points(points: &[[f64; 3]]) -> Result<()> {
    match points.par_iter().position_first(|p| !p.iter().all(|c| c.is_finite())) {
        Some(i) => Err(Error::mesh(format!(
            "point {i} has a non-finite coordinate ({}, {}, {})",
            points[i][0], points[i][1], points[i][2]
        ))),
        None => Ok(()),
    }
}

fn bounds_of(points: &[[f64; 3]]) -> (DVec3, DVec3) {
    points.par_iter().map(|p| (DVec3::from_array(*p), DVec3::from_array(*p))).reduce(
        || (DVec3::INFINITY, DVec3::NEG_INFINITY),
        |a, b| (a.0.min(b.0), a.1.max(b.1)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const UNIT: [[f64; 3]; 4] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

    #[test]
    fn negative_tets_are_reoriented_and_counted() {
        let mesh = TetMesh::from_tets(&UNIT, vec![[0, 2, 1, 3]], vec![]).unwrap();
        assert_eq!(mesh.report().inverted_fixed, 1);
        assert!(six_volume(mesh.positions(), mesh.tets()[0]) > 0.0);
    }

    #[test]
    fn translated_mesh_keeps_its_relative_positions() {
        let far: Vec<[f64; 3]> = UNIT.iter().map(|p| [p[0] + 1e6, p[1] - 1e6, p[2] + 1e6]).collect();
        let a = TetMesh::from_tets(&UNIT, vec![[0, 1, 2, 3]], vec![]).unwrap();
        let b = TetMesh::from_tets(&far, vec![[0, 1, 2, 3]], vec![]).unwrap();
        assert_eq!(a.positions(), b.positions());
        assert_eq!(b.origin(), a.origin() + DVec3::new(1e6, -1e6, 1e6));
    }

    #[test]
    fn a_cell_field_on_points_is_the_volume_weighted_mean_of_the_tets_around_each_point() {
        // Two tets sharing the face (1, 2, 3): the second twice the first's volume.
        let points = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]];
        let cells = Field { name: "s".into(), association: Association::Cell, components: 1, values: vec![3.0, 6.0] };
        let mesh = TetMesh::from_tets(&points, vec![[0, 1, 2, 3], [1, 2, 3, 4]], vec![cells.clone()]).unwrap();
        let ratio = six_volume(mesh.positions(), mesh.tets()[1]).abs();
        assert!((ratio - 2.0).abs() < 1e-12, "the second tet has six-volume {ratio}");
        let on_points = mesh.cell_to_point(mesh.field("s").unwrap());
        assert_eq!(on_points.association, Association::Point);
        // Point 0 and 4 see one tet each; points 1-3 both: (3 * 1 + 6 * 2) / 3 = 5.
        assert_eq!(on_points.values, vec![3.0, 5.0, 5.0, 5.0, 6.0]);
        assert_eq!(mesh.cell_to_point(&on_points).values, on_points.values);
    }

    #[test]
    fn bad_values_are_errors_that_name_the_index() {
        let nan = [[0.0, 0.0, 0.0], [1.0, f64::NAN, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let e = TetMesh::from_tets(&nan, vec![[0, 1, 2, 3]], vec![]).unwrap_err().to_string();
        assert!(e.contains("point 1"), "{e}");
        let e = TetMesh::from_tets(&UNIT, vec![[0, 1, 2, 7]], vec![]).unwrap_err().to_string();
        assert!(e.contains("tet 0") && e.contains("7"), "{e}");
        let f = Field { name: "p".into(), association: Association::Point, components: 1, values: vec![0.0, 1.0, f32::NAN, 2.0] };
        let e = TetMesh::from_tets(&UNIT, vec![[0, 1, 2, 3]], vec![f]).unwrap_err().to_string();
        assert!(e.contains("'p'") && e.contains("point 2"), "{e}");
    }

    #[test]
    fn flat_tets_are_flagged_degenerate() {
        let flat = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mesh = TetMesh::from_tets(&flat, vec![[0, 1, 2, 3], [0, 1, 2, 4]], vec![]).unwrap();
        assert_eq!(mesh.degenerate_tets(), &[0]);
    }
}

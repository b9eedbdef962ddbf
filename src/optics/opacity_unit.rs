//! The default opacity unit: the length a transfer function's opacities refer to, chosen from the mesh
//! and the field so the first picture shows the data.
//!
//! A fixed fraction of the bounding box (the old default, diagonal / 20) leaves thin parts and
//! heavy-tailed fields (stress concentrating at a notch) nearly transparent. Instead the unit is set so
//! that a ray through a typical chord of the mesh accumulates opacity `TARGET_OPACITY` on average:
//! the typical chord is the mean chord 4 V / S (Cauchy's formula: V the mesh volume, S its boundary
//! area), and the average is the volume-weighted mean of the transfer function's extinction over the
//! tets (each tet at its mean value), so wherever the field is, the depth along a typical ray is
//! -ln(1 - TARGET_OPACITY).

use super::TransferFunction;
use crate::mesh::split::TET_FACES;
use crate::mesh::tet_mesh::six_volume;
use crate::mesh::{Association, FaceAdjacency, Field, TetMesh};
use glam::Vec3;
use rayon::prelude::*;

/// The opacity a ray through the mean chord reaches with the default unit.
pub const TARGET_OPACITY: f64 = 0.5;

/// 4 V / S: the mean length of the chords random lines cut through the mesh.
pub fn mean_chord(mesh: &TetMesh, adjacency: &FaceAdjacency) -> f64 {
    4.0 * volume(mesh) / area(mesh, adjacency.boundary_faces())
}

fn volume(mesh: &TetMesh) -> f64 {
    let pos = mesh.positions();
    mesh.tets().par_iter().map(|&t| six_volume(pos, t).abs() / 6.0).sum()
}

/// The area of the faces `faces` (tet * 4 + face, as `FaceAdjacency::boundary_faces` names them).
fn area(mesh: &TetMesh, faces: &[u32]) -> f64 {
    let pos = mesh.positions();
    faces
        .par_iter()
        .map(|&tf| {
            let t = mesh.tets()[(tf / 4) as usize];
            let [a, b, c] = TET_FACES[(tf % 4) as usize].map(|k| Vec3::from_array(pos[t[k] as usize]).as_dvec3());
            (b - a).cross(c - a).length() / 2.0
        })
        .sum()
}

/// What the default unit is computed from, as sums a distributed mesh adds over its pieces: the
/// volume, the boundary area, and the volume-weighted extinction of the transfer function with unit 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChordSums {
    pub volume: f64,
    pub boundary_area: f64,
    pub weighted_extinction: f64,
}

impl ChordSums {
    /// The sums over `mesh`, with `boundary` its boundary faces (a piece's own, without interfaces).
    pub fn of(mesh: &TetMesh, boundary: &[u32], field: &Field, tf_per_unit_one: &TransferFunction) -> ChordSums {
        let pos = mesh.positions();
        let weighted_extinction = mesh
            .tets()
            .par_iter()
            .enumerate()
            .map(|(i, &t)| {
                let s = match field.association {
                    Association::Cell => field.values[i] as f64,
                    Association::Point => t.iter().map(|&k| field.values[k as usize] as f64).sum::<f64>() / 4.0,
                };
                six_volume(pos, t).abs() / 6.0 * tf_per_unit_one.extinction(s)
            })
            .sum();
        ChordSums { volume: volume(mesh), boundary_area: area(mesh, boundary), weighted_extinction }
    }

    /// The unit for which a mean chord through the field reaches `TARGET_OPACITY`; None where the
    /// field is transparent everywhere or the mesh has no volume (the caller keeps its fallback).
    pub fn unit(&self) -> Option<f64> {
        let mean_extinction = self.weighted_extinction / self.volume;
        let unit = 4.0 * self.volume / self.boundary_area * mean_extinction / -(1.0 - TARGET_OPACITY).ln();
        (unit > 0.0 && unit.is_finite()).then_some(unit)
    }
}

/// The unit for which a mean chord through `field` reaches `TARGET_OPACITY`, given the transfer
/// function built with unit 1 (its extinction is then -ln(1 - opacity)); None where the field is
/// transparent everywhere or the mesh has no volume (the caller keeps its fallback).
pub fn chord_unit(mesh: &TetMesh, adjacency: &FaceAdjacency, field: &Field, tf_per_unit_one: &TransferFunction) -> Option<f64> {
    ChordSums::of(mesh, adjacency.boundary_faces(), field, tf_per_unit_one).unit()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate::{structured_grid, GridSplit};

    #[test]
    fn the_mean_chord_of_a_box_is_four_volumes_over_its_area() {
        // 2 x 1 x 0.5: V = 1, S = 2 (2 + 1 + 0.5) = 7.
        let mesh = structured_grid([8, 4, 2], GridSplit::Six, |_| 0.0);
        let adjacency = FaceAdjacency::build(&mesh).unwrap();
        assert!((mean_chord(&mesh, &adjacency) - 4.0 / 7.0).abs() < 1e-6);
    }

    #[test]
    fn a_mean_chord_through_a_constant_field_reaches_the_target_opacity() {
        let mesh = structured_grid([8, 4, 2], GridSplit::Five, |_| 1.0);
        let adjacency = FaceAdjacency::build(&mesh).unwrap();
        let tf = TransferFunction::new(&[(0.0, [1.0; 3])], &[(0.0, 0.2)], 1.0).unwrap();
        let unit = chord_unit(&mesh, &adjacency, mesh.field("f").unwrap(), &tf).unwrap();
        let tau = -(0.8f64).ln() / unit;
        let reached = 1.0 - (-tau * 4.0 / 7.0).exp();
        assert!((reached - TARGET_OPACITY).abs() < 1e-9, "{reached}");
        let clear = TransferFunction::new(&[(0.0, [1.0; 3])], &[(0.0, 0.0)], 1.0).unwrap();
        assert_eq!(chord_unit(&mesh, &adjacency, mesh.field("f").unwrap(), &clear), None);
    }
}

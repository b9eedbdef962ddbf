//! A box of `nx x ny x nz` cubes, each split into 5 or 6 tets, with one analytic point field.

use crate::mesh::{Association, Field, TetMesh};
use glam::DVec3;
use rayon::prelude::*;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GridSplit {
    /// Five tets per cube (four corners and a central tet), alternating by cube parity so faces match.
    Five,
    /// Six tets per cube around its main diagonal (Kuhn / Freudenthal): every cube alike.
    Six,
}

impl GridSplit {
    pub fn tets_per_cube(self) -> usize {
        match self {
            GridSplit::Five => 5,
            GridSplit::Six => 6,
        }
    }
}

/// Cube corners in VTK hexahedron order, as (x, y, z) offsets.
const CORNER: [[u32; 3]; 8] = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]];
const SIX: [[usize; 4]; 6] = [[0, 1, 2, 6], [0, 2, 3, 6], [0, 3, 7, 6], [0, 7, 4, 6], [0, 4, 5, 6], [0, 5, 1, 6]];
const FIVE_EVEN: [[usize; 4]; 5] = [[1, 0, 2, 5], [3, 2, 0, 7], [4, 5, 7, 0], [6, 7, 5, 2], [0, 2, 5, 7]];
const FIVE_ODD: [[usize; 4]; 5] = [[0, 1, 3, 4], [2, 3, 1, 6], [5, 4, 6, 1], [7, 6, 4, 3], [1, 3, 4, 6]];

/// Orient a template positively on the unit cube (every cube is a translate, so once is enough).
fn oriented<const N: usize>(template: [[usize; 4]; N]) -> [[usize; 4]; N] {
    template.map(|mut t| {
        let p = |i: usize| DVec3::new(CORNER[t[i]][0] as f64, CORNER[t[i]][1] as f64, CORNER[t[i]][2] as f64);
        if (p(1) - p(0)).cross(p(2) - p(0)).dot(p(3) - p(0)) < 0.0 {
            t.swap(2, 3);
        }
        t
    })
}

/// A grid of `cells` cubes filling [-1, 1] along its longest axis (cubes stay cubes), with point field
/// `"f"` = `field(world position)`. Tet count: `cells.x * cells.y * cells.z * split.tets_per_cube()`.
pub fn structured_grid(cells: [u32; 3], split: GridSplit, field: impl Fn(DVec3) -> f32 + Sync) -> TetMesh {
    grid_layers(cells, split, field, 0..cells[2]).0
}

/// The layers `layers` (cube indices along z) of that grid, and the global id of each of their points
/// (its index in the whole grid): one piece of a partitioned grid, made without the rest, so a grid
/// larger than one process's memory can be written piece by piece.
pub fn grid_layers(cells: [u32; 3], split: GridSplit, field: impl Fn(DVec3) -> f32 + Sync, layers: std::ops::Range<u32>) -> (TetMesh, Vec<u64>) {
    let [nx, ny, nz] = cells;
    assert!(nx > 0 && ny > 0 && nz > 0, "a grid needs at least one cube per axis");
    assert!(layers.start < layers.end && layers.end <= nz, "layers {layers:?} of {nz}");
    let h = 2.0 / nx.max(ny).max(nz) as f64;
    let (px, py) = (nx + 1, ny + 1);
    let half = DVec3::new(nx as f64, ny as f64, nz as f64) * h * 0.5;
    let k0 = layers.start;
    let index = |i: u32, j: u32, k: u32| i + px * (j + py * (k - k0));
    let global = |v: u32| v as u64 + (px * py) as u64 * k0 as u64;
    let points: Vec<[f64; 3]> = (0..px * py * (layers.len() as u32 + 1))
        .into_par_iter()
        .map(|v| {
            let (i, j, k) = (v % px, (v / px) % py, k0 + v / (px * py));
            (DVec3::new(i as f64, j as f64, k as f64) * h - half).to_array()
        })
        .collect();
    let (six, even, odd) = (oriented(SIX), oriented(FIVE_EVEN), oriented(FIVE_ODD));
    let per = split.tets_per_cube();
    let tets: Vec<[u32; 4]> = (0..nx * ny * layers.len() as u32)
        .into_par_iter()
        .flat_map_iter(|c| {
            let (i, j, k) = (c % nx, (c / nx) % ny, k0 + c / (nx * ny));
            let corner = move |n: usize| index(i + CORNER[n][0], j + CORNER[n][1], k + CORNER[n][2]);
            let template: &[[usize; 4]] = match split {
                GridSplit::Six => &six,
                GridSplit::Five if (i + j + k) % 2 == 0 => &even,
                GridSplit::Five => &odd,
            };
            (0..per).map(move |t| template[t].map(corner))
        })
        .collect();
    let values: Vec<f32> = points.par_iter().map(|p| field(DVec3::from_array(*p))).collect();
    let ids = (0..points.len() as u32).map(global).collect();
    let f = Field { name: "f".into(), association: Association::Point, components: 1, values };
    (TetMesh::from_tets(&points, tets, vec![f]).expect("a generated grid is valid"), ids)
}

/// VTK's wavelet source (vtkRTAnalyticSource, array "RTData") with its default parameters, its whole
/// extent mapped onto [-1, 1]^3: VTK's normalised coordinate is (centre - index) / extent range, in
/// [-1/2, 1/2]; the value is Maximum exp(-r^2 / (2 StandardDeviation^2)) + XMag sin(XFreq x) +
/// YMag sin(YFreq y) + ZMag cos(ZFreq z) with Maximum 255, StandardDeviation 0.5, magnitudes (10, 18, 5)
/// and frequencies (60, 30, 40). The usual benchmark field for unstructured volume renderers.
pub fn wavelet(p: DVec3) -> f32 {
    let q = -p * 0.5;
    (255.0 * (-q.length_squared() / (2.0 * 0.25)).exp() + 10.0 * (60.0 * q.x).sin() + 18.0 * (30.0 * q.y).sin()
        + 5.0 * (40.0 * q.z).cos()) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_have_the_expected_counts_and_fill_the_box() {
        for split in [GridSplit::Five, GridSplit::Six] {
            let mesh = structured_grid([3, 2, 2], split, |p| p.x as f32);
            assert_eq!(mesh.tet_count(), 12 * split.tets_per_cube());
            assert_eq!(mesh.report().inverted_fixed, 0);
            let volume: f64 = (0..mesh.tet_count())
                .map(|t| crate::mesh::tet_mesh::six_volume(mesh.positions(), mesh.tets()[t]) / 6.0)
                .sum();
            // Cube side 2/3: 12 cubes of (2/3)^3.
            assert!((volume - 12.0 * (8.0 / 27.0)).abs() < 1e-5, "{volume}");
        }
    }
}

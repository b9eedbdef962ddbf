//! `MeshOrder`: the tets and points of a mesh renumbered along a Morton curve, so that tets near in
//! space are near in memory, and the permutation that takes every index back to the file's.
//!
//! A ray walks from a tet to its neighbour; in a file's order (a solver's, a mesher's) the neighbour's
//! vertices and cell often lie megabytes away. Sorted by the Morton code of their centroids, a tet's
//! neighbours are mostly a few cache lines away, and numbering the points in the order the sorted
//! tets first use them keeps the vertices a step reads together too. A scene renumbers its mesh once
//! (`SceneOptions::mesh_order`); whatever a user sees of cells and points is in the file's numbering
//! (`MeshOrder::file_tet`, `MeshOrder::file_point`).

use super::adjacency::{FaceAdjacency, BOUNDARY};
use super::tet_mesh::{Field, TetMesh};
use crate::Association;
use rayon::prelude::*;

/// How a scene numbers its mesh's tets and points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Ordering {
    /// Morton order where the file's is scattered (`is_scattered`), else the file's: a file already
    /// in a local order (a structured grid's rows, a mesher's front) renders as fast as its Morton
    /// order, and renumbering it would only cost time.
    #[default]
    Auto,
    /// Tets by the Morton code of their centroids, points as the sorted tets first use them.
    Morton,
    /// As the file has them.
    File,
}

impl Ordering {
    pub fn name(self) -> &'static str {
        match self {
            Ordering::Auto => "auto",
            Ordering::Morton => "morton",
            Ordering::File => "file",
        }
    }

    /// Whether `mesh` is to be renumbered.
    pub fn renumbers(self, mesh: &TetMesh) -> bool {
        match self {
            Ordering::Auto => is_scattered(mesh),
            Ordering::Morton => true,
            Ordering::File => false,
        }
    }
}

/// Consecutive tets (or points) this many edge lengths apart, in the median, make an order
/// scattered: in a local order they are neighbours (about half an edge apart), in a shuffled one
/// a good part of the mesh's size.
const SCATTERED_EDGES: f32 = 4.0;
/// Consecutive pairs sampled, evenly over the mesh.
const SAMPLED_PAIRS: usize = 1 << 14;

/// Whether the mesh's file order is scattered in space: the median distance between consecutive
/// tets' centroids, or between consecutive points, is over `SCATTERED_EDGES` times the median edge.
pub fn is_scattered(mesh: &TetMesh) -> bool {
    let (positions, tets) = (mesh.positions(), mesh.tets());
    let at = |v: u32| glam::Vec3::from_array(positions[v as usize]);
    let centroid = |t: usize| tets[t].iter().map(|&v| at(v)).sum::<glam::Vec3>() * 0.25;
    // The median of `distance` over up to SAMPLED_PAIRS indices spread evenly over 0..n.
    let sampled_median = |n: usize, distance: &dyn Fn(usize) -> f32| {
        let mut d: Vec<f32> = (0..n).step_by((n / SAMPLED_PAIRS).max(1)).map(distance).collect();
        median(&mut d)
    };
    let edge = sampled_median(tets.len(), &|t| at(tets[t][0]).distance(at(tets[t][1])));
    let tet_step = sampled_median(tets.len().saturating_sub(1), &|t| centroid(t).distance(centroid(t + 1)));
    let point_step = sampled_median(positions.len().saturating_sub(1), &|p| at(p as u32).distance(at(p as u32 + 1)));
    tet_step.max(point_step) > SCATTERED_EDGES * edge
}

fn median(values: &mut [f32]) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    let mid = values.len() / 2;
    *values.select_nth_unstable_by(mid, f32::total_cmp).1
}

/// A renumbering: for each new tet and point, the file's index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MeshOrder {
    /// `tets[new] = file`.
    pub tets: Vec<u32>,
    /// `points[new] = file`.
    pub points: Vec<u32>,
}

impl MeshOrder {
    /// The Morton order of `mesh`: tets by their centroids' codes (ties by file index, so the order
    /// is the same on every run), points by the first sorted tet that uses them; points no tet uses
    /// come last, in the file's order.
    pub fn morton(mesh: &TetMesh) -> MeshOrder {
        let positions = mesh.positions();
        let (lo, hi) = positions.par_iter().fold(|| ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]), |(lo, hi), p| (min3(lo, *p), max3(hi, *p))).reduce(|| ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]), |a, b| (min3(a.0, b.0), max3(a.1, b.1)));
        let scale: [f32; 3] = std::array::from_fn(|k| if hi[k] > lo[k] { MORTON_CELLS / (hi[k] - lo[k]) } else { 0.0 });
        let mut keyed: Vec<(u64, u32)> = mesh
            .tets()
            .par_iter()
            .enumerate()
            .map(|(t, tet)| {
                let centroid: [f32; 3] = std::array::from_fn(|k| tet.iter().map(|&v| positions[v as usize][k]).sum::<f32>() * 0.25);
                let cell = std::array::from_fn(|k| (((centroid[k] - lo[k]) * scale[k]) as u32).min(MORTON_CELLS as u32 - 1));
                (morton_code(cell), t as u32)
            })
            .collect();
        keyed.par_sort_unstable();
        let tets: Vec<u32> = keyed.into_iter().map(|(_, t)| t).collect();
        let mut new_point = vec![u32::MAX; mesh.point_count()];
        let mut points = Vec::with_capacity(mesh.point_count());
        for &t in &tets {
            for v in mesh.tets()[t as usize] {
                if new_point[v as usize] == u32::MAX {
                    new_point[v as usize] = points.len() as u32;
                    points.push(v);
                }
            }
        }
        points.extend((0..mesh.point_count() as u32).filter(|&p| new_point[p as usize] == u32::MAX));
        MeshOrder { tets, points }
    }

    /// The file's index of tet `t` of the renumbered mesh.
    pub fn file_tet(&self, t: usize) -> u32 {
        self.tets[t]
    }

    /// The file's index of point `p` of the renumbered mesh.
    pub fn file_point(&self, p: usize) -> u32 {
        self.points[p]
    }

    /// `mesh` renumbered: positions, tets (each keeping its vertices' order, so its orientation),
    /// every field, the degenerate tets' flags; the origin and the build report are the file's.
    pub fn renumber(&self, mesh: &TetMesh) -> TetMesh {
        let new_point = inverse(&self.points);
        let positions = gather(mesh.positions(), &self.points);
        let tets = self.tets.par_iter().map(|&t| mesh.tets()[t as usize].map(|v| new_point[v as usize])).collect();
        let fields = mesh.fields().iter().map(|f| self.field(f)).collect();
        let new_tet = inverse(&self.tets);
        let mut degenerate: Vec<u32> = mesh.degenerate_tets().iter().map(|&t| new_tet[t as usize]).collect();
        degenerate.sort_unstable();
        mesh.with_parts(positions, tets, fields, degenerate)
    }

    /// A field of the file's mesh in the renumbered mesh's order.
    pub fn field(&self, field: &Field) -> Field {
        Field { values: gather(&field.values, self.of(field.association)), ..field.clone() }
    }

    /// A field of the renumbered mesh in the file's order (what a user sees or writes).
    pub fn field_in_file_order(&self, field: &Field) -> Field {
        Field { values: gather(&field.values, &inverse(self.of(field.association))), ..field.clone() }
    }

    /// The order of the points or of the tets: the one a field of `association` follows.
    fn of(&self, association: Association) -> &[u32] {
        match association {
            Association::Point => &self.points,
            Association::Cell => &self.tets,
        }
    }

    /// The face adjacency of the file's mesh for the renumbered one: the same faces (a tet keeps its
    /// vertices' order, so its face numbers), under the new tet numbers.
    pub fn adjacency(&self, adjacency: &FaceAdjacency) -> FaceAdjacency {
        let new_tet = inverse(&self.tets);
        let moved = |n: u32| if n == BOUNDARY { BOUNDARY } else { new_tet[(n / 4) as usize] * 4 + n % 4 };
        let neighbors = self.tets.par_iter().flat_map_iter(|&t| (0..4).map(move |f| moved(adjacency.neighbor(t as usize, f)))).collect();
        let mut boundary_faces: Vec<u32> = adjacency.boundary_faces().par_iter().map(|&n| moved(n)).collect();
        boundary_faces.par_sort_unstable();
        FaceAdjacency::from_parts(neighbors, boundary_faces)
    }

    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of_val(self.tets.as_slice()) + std::mem::size_of_val(self.points.as_slice())
    }
}

/// Cells per axis of the Morton grid: 2^21, so a code of three axes fits 63 bits.
const MORTON_CELLS: f32 = (1u32 << 21) as f32;

/// The bits of the three cell coordinates interleaved (x lowest).
fn morton_code(cell: [u32; 3]) -> u64 {
    cell.iter().enumerate().fold(0, |code, (k, &c)| code | spread(c) << k)
}

/// The low 21 bits of `c`, two zero bits between each.
fn spread(c: u32) -> u64 {
    let mut x = (c & 0x1f_ffff) as u64;
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    x = (x | x << 2) & 0x1249_2492_4924_9249;
    x
}

fn inverse(order: &[u32]) -> Vec<u32> {
    let mut inverse = vec![0; order.len()];
    for (new, &file) in order.iter().enumerate() {
        inverse[file as usize] = new as u32;
    }
    inverse
}

fn gather<T: Copy + Send + Sync>(values: &[T], order: &[u32]) -> Vec<T> {
    order.par_iter().map(|&i| values[i as usize]).collect()
}

fn min3(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    std::array::from_fn(|k| a[k].min(b[k]))
}

fn max3(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    std::array::from_fn(|k| a[k].max(b[k]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate::{structured_grid, GridSplit};

    #[test]
    fn spread_interleaves_every_bit() {
        assert_eq!(morton_code([1, 0, 0]), 1);
        assert_eq!(morton_code([0, 1, 0]), 2);
        assert_eq!(morton_code([0, 0, 1]), 4);
        assert_eq!(morton_code([0x1f_ffff, 0, 0]), 0x1249_2492_4924_9249);
        assert_eq!(morton_code([0x1f_ffff; 3]), (1 << 63) - 1);
    }

    #[test]
    fn a_renumbered_mesh_is_the_same_mesh() {
        let mesh = structured_grid([5, 4, 3], GridSplit::Six, |p| (p.x + 2.0 * p.y * p.z) as f32);
        let order = MeshOrder::morton(&mesh);
        assert_ne!(order.tets, (0..mesh.tet_count() as u32).collect::<Vec<_>>(), "a grid's file order is not its Morton order");
        let renumbered = order.renumber(&mesh);
        for (new, &file) in order.tets.iter().enumerate() {
            assert_eq!(renumbered.corners(new), mesh.corners(file as usize));
        }
        let field = renumbered.field("f").unwrap();
        assert_eq!(order.field_in_file_order(field).values, mesh.field("f").unwrap().values);
        let adjacency = order.adjacency(&FaceAdjacency::build(&mesh).unwrap());
        adjacency.verify(&renumbered).unwrap();
        let built = FaceAdjacency::build(&renumbered).unwrap();
        assert_eq!(adjacency.neighbors(), built.neighbors());
        assert_eq!(adjacency.boundary_faces(), built.boundary_faces());
    }

    #[test]
    fn a_grid_is_local_and_a_shuffled_grid_scattered() {
        let grid = structured_grid([12, 12, 12], GridSplit::Five, |p| p.x as f32);
        assert!(!is_scattered(&grid), "a grid's rows are a local order");
        let renumbered = MeshOrder::morton(&grid).renumber(&grid);
        assert!(!is_scattered(&renumbered), "a Morton order is local");
        // A fixed shuffle (Fisher-Yates by xorshift) of tets and points.
        let shuffle = |n: usize| {
            let (mut order, mut state) = ((0..n as u32).collect::<Vec<_>>(), 0x9e37_79b9_7f4a_7c15u64);
            for i in (1..n).rev() {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                order.swap(i, (state % (i as u64 + 1)) as usize);
            }
            order
        };
        let tets_only = MeshOrder { tets: shuffle(grid.tet_count()), points: (0..grid.point_count() as u32).collect() };
        assert!(is_scattered(&tets_only.renumber(&grid)), "shuffled tets");
        let points_only = MeshOrder { tets: (0..grid.tet_count() as u32).collect(), points: shuffle(grid.point_count()) };
        assert!(is_scattered(&points_only.renumber(&grid)), "shuffled points");
        assert!(Ordering::Auto.renumbers(&tets_only.renumber(&grid)) && !Ordering::Auto.renumbers(&grid));
    }

    #[test]
    fn points_follow_the_tets_that_first_use_them() {
        let mesh = structured_grid([6, 6, 6], GridSplit::Five, |p| p.x as f32);
        let renumbered = MeshOrder::morton(&mesh).renumber(&mesh);
        let mut seen = 0;
        for tet in renumbered.tets() {
            for &v in tet {
                assert!(v <= seen, "point {v} used before point {seen}");
                seen = seen.max(v + 1);
            }
        }
    }
}

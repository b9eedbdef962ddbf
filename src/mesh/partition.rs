//! A mesh's tets split into parts, as a distributed run reads them: recursive coordinate bisection
//! of the tet centroids (compact parts, few interface faces), or a seeded random assignment (every
//! tet to any part: the harshest partition for compositing, where a pixel sees hundreds of runs).

use crate::{Error, Result, TetMesh};
use glam::DVec3;

/// How tets are assigned to parts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PartitionMethod {
    /// Recursive coordinate bisection of the centroids: each split halves (in proportion to the
    /// parts on either side) along the longest axis of the part's centroid box.
    Rcb,
    /// A seeded shuffle dealt round-robin: parts of equal size (within one), tets scattered.
    Random { seed: u64 },
}

/// The part (0..`parts`) of each tet. Every part gets at least one tet; sizes differ by at most one.
pub fn partition(mesh: &TetMesh, parts: u32, method: PartitionMethod) -> Result<Vec<u32>> {
    let n = mesh.tet_count();
    if parts == 0 || parts as usize > n {
        return Err(Error::Usage(format!("{parts} parts of {n} tets: give 1 to {n} parts")));
    }
    let mut part = vec![0u32; n];
    let mut order: Vec<u32> = (0..n as u32).collect();
    match method {
        PartitionMethod::Rcb => {
            let centroids: Vec<DVec3> = (0..n).map(|t| mesh.corners(t).iter().sum::<DVec3>() / 4.0).collect();
            bisect(&centroids, &mut order, parts, 0, &mut part);
        }
        PartitionMethod::Random { seed } => {
            let mut state = seed;
            // Fisher-Yates with splitmix64: the same seed gives the same partition everywhere.
            for i in (1..n).rev() {
                let j = (splitmix64(&mut state) % (i as u64 + 1)) as usize;
                order.swap(i, j);
            }
            for (k, &t) in order.iter().enumerate() {
                part[t as usize] = (k % parts as usize) as u32;
            }
        }
    }
    Ok(part)
}

/// Split `tets` into `parts` parts numbered from `first`, writing each tet's part into `part`.
fn bisect(centroids: &[DVec3], tets: &mut [u32], parts: u32, first: u32, part: &mut [u32]) {
    if parts == 1 {
        for &t in tets.iter() {
            part[t as usize] = first;
        }
        return;
    }
    let left_parts = parts / 2;
    let split = tets.len() * left_parts as usize / parts as usize;
    let (lo, hi) = tets.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &t| (lo.min(centroids[t as usize]), hi.max(centroids[t as usize])));
    let extent = hi - lo;
    let axis = if extent.x >= extent.y && extent.x >= extent.z { 0 } else if extent.y >= extent.z { 1 } else { 2 };
    // Ties broken by tet index, so the split does not depend on the order tets arrive in.
    tets.select_nth_unstable_by(split, |&a, &b| centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis]).then(a.cmp(&b)));
    let (left, right) = tets.split_at_mut(split);
    bisect(centroids, left, left_parts, first, part);
    bisect(centroids, right, parts - left_parts, first + left_parts, part);
}

fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Some of a mesh's tets with what they use: the points in global order (world coordinates) with
/// their global ids, the tets renumbered onto them, and every field restricted to them.
pub struct Subset {
    pub ids: Vec<u64>,
    pub points: Vec<[f64; 3]>,
    pub tets: Vec<[u32; 4]>,
    pub fields: Vec<crate::Field>,
}

/// The tets `tets` (indices into `mesh`) and what they use.
pub fn subset(mesh: &TetMesh, tets: &[u32]) -> Subset {
    let mut ids: Vec<u64> = tets.iter().flat_map(|&t| mesh.tets()[t as usize]).map(u64::from).collect();
    ids.sort_unstable();
    ids.dedup();
    let mut local = vec![u32::MAX; mesh.point_count()];
    for (i, &g) in ids.iter().enumerate() {
        local[g as usize] = i as u32;
    }
    let origin = mesh.origin();
    let points = ids.iter().map(|&g| (glam::Vec3::from_array(mesh.positions()[g as usize]).as_dvec3() + origin).to_array()).collect();
    let cells = tets.iter().map(|&t| mesh.tets()[t as usize].map(|v| local[v as usize])).collect();
    let fields = mesh
        .fields()
        .iter()
        .map(|f| {
            let values = match f.association {
                crate::Association::Point => ids.iter().map(|&g| f.values[g as usize]).collect(),
                crate::Association::Cell => tets.iter().map(|&t| f.values[t as usize]).collect(),
            };
            crate::Field { name: f.name.clone(), association: f.association, components: f.components, values }
        })
        .collect();
    Subset { ids, points, tets: cells, fields }
}

/// Part `p` of `mesh` as a mesh of its own (its tets, the points they use, every field), with each
/// point's index in `mesh` (its global id).
pub fn piece(mesh: &TetMesh, part_of: &[u32], p: u32) -> Result<(TetMesh, Vec<u64>)> {
    let tets: Vec<u32> = (0..mesh.tet_count() as u32).filter(|&t| part_of[t as usize] == p).collect();
    if tets.is_empty() {
        return Err(Error::Usage(format!("part {p} has no tets")));
    }
    let part = subset(mesh, &tets);
    Ok((TetMesh::from_tets(&part.points, part.tets, part.fields)?, part.ids))
}

/// Tets in each part.
pub fn part_sizes(part: &[u32], parts: u32) -> Vec<usize> {
    let mut sizes = vec![0; parts as usize];
    for &p in part {
        sizes[p as usize] += 1;
    }
    sizes
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate::{structured_grid, GridSplit};

    #[test]
    fn every_method_gives_nonempty_parts_within_one_tet_of_each_other() {
        let mesh = structured_grid([6, 5, 4], GridSplit::Five, |p| p.x as f32);
        for method in [PartitionMethod::Rcb, PartitionMethod::Random { seed: 7 }] {
            for parts in [1, 2, 3, 5, 8, 600] {
                let sizes = part_sizes(&partition(&mesh, parts, method).unwrap(), parts);
                let (min, max) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
                assert!(*min >= 1 && max - min <= 1, "{method:?} {parts}: {sizes:?}");
            }
        }
        assert!(partition(&mesh, 601, PartitionMethod::Rcb).is_err() && partition(&mesh, 0, PartitionMethod::Rcb).is_err());
    }

    #[test]
    fn bisection_cuts_along_the_longest_axis_and_the_seed_fixes_a_random_partition() {
        // 8 x 1 x 1 cubes: two parts are the left and right halves.
        let mesh = structured_grid([8, 1, 1], GridSplit::Six, |p| p.x as f32);
        let part = partition(&mesh, 2, PartitionMethod::Rcb).unwrap();
        for (t, &p) in part.iter().enumerate() {
            let x = mesh.corners(t).iter().map(|c| c.x).sum::<f64>() / 4.0;
            assert_eq!(p, (x > 0.0) as u32, "tet {t} at x {x}");
        }
        let a = partition(&mesh, 3, PartitionMethod::Random { seed: 1 }).unwrap();
        assert_eq!(a, partition(&mesh, 3, PartitionMethod::Random { seed: 1 }).unwrap());
        assert_ne!(a, partition(&mesh, 3, PartitionMethod::Random { seed: 2 }).unwrap());
    }
}

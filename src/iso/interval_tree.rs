//! `IntervalTree`: each tet's [min, max] field interval, indexed so that the tets an isovalue crosses are
//! found in O(log n + k) (Edelsbrunner's centred interval tree; Cignoni et al. 1996 for isosurfaces).
//! Built only when isosurfaces are asked for.
//!
//! Layout: flat arrays. Every node keeps the intervals that contain its centre twice, once sorted by min
//! (ascending) and once by max (descending); an isovalue below the centre scans the first list until a
//! min exceeds it, above the centre the second until a max falls below it, then descends to one child.

use crate::mesh::TetMesh;
use rayon::prelude::*;

#[derive(Debug, Clone, Copy)]
struct Node {
    center: f32,
    /// Range of this node's entries in `by_min` and `by_max`.
    start: u32,
    len: u32,
    /// Children (u32::MAX: none).
    left: u32,
    right: u32,
}

pub struct IntervalTree {
    nodes: Vec<Node>,
    /// (min, tet) sorted by min ascending within each node's range.
    by_min: Vec<(f32, u32)>,
    /// (max, tet) sorted by max descending within each node's range.
    by_max: Vec<(f32, u32)>,
}

const NONE: u32 = u32::MAX;

/// Per-tet (min, max) of a point field.
pub fn tet_intervals(mesh: &TetMesh, values: &[f32]) -> Vec<(f32, f32)> {
    mesh.tets()
        .par_iter()
        .map(|t| {
            let v = t.map(|i| values[i as usize]);
            (v[0].min(v[1]).min(v[2]).min(v[3]), v[0].max(v[1]).max(v[2]).max(v[3]))
        })
        .collect()
}

impl IntervalTree {
    pub fn build(intervals: &[(f32, f32)]) -> IntervalTree {
        let mut tree = IntervalTree { nodes: Vec::new(), by_min: Vec::with_capacity(intervals.len()), by_max: Vec::with_capacity(intervals.len()) };
        let mut ids: Vec<u32> = (0..intervals.len() as u32).collect();
        // An explicit stack of (ids, parent slot) instead of recursion keeps deep trees safe.
        // (intervals of a subtree, (parent node, is left child)).
        type Pending = (Vec<u32>, Option<(usize, bool)>);
        let mut work: Vec<Pending> = vec![(std::mem::take(&mut ids), None)];
        while let Some((ids, parent)) = work.pop() {
            if ids.is_empty() {
                continue;
            }
            // Centre: the median of the interval midpoints keeps the tree balanced.
            let mut mids: Vec<f32> = ids.iter().map(|&i| 0.5 * (intervals[i as usize].0 + intervals[i as usize].1)).collect();
            let m = mids.len() / 2;
            mids.select_nth_unstable_by(m, f32::total_cmp);
            let center = mids[m];
            let (mut left, mut right, mut here) = (Vec::new(), Vec::new(), Vec::new());
            for &i in &ids {
                let (lo, hi) = intervals[i as usize];
                if hi < center {
                    left.push(i);
                } else if lo > center {
                    right.push(i);
                } else {
                    here.push(i);
                }
            }
            let start = tree.by_min.len() as u32;
            let mut a: Vec<(f32, u32)> = here.iter().map(|&i| (intervals[i as usize].0, i)).collect();
            a.sort_unstable_by(|x, y| x.0.total_cmp(&y.0));
            let mut b: Vec<(f32, u32)> = here.iter().map(|&i| (intervals[i as usize].1, i)).collect();
            b.sort_unstable_by(|x, y| y.0.total_cmp(&x.0));
            tree.by_min.extend(a);
            tree.by_max.extend(b);
            let index = tree.nodes.len();
            tree.nodes.push(Node { center, start, len: here.len() as u32, left: NONE, right: NONE });
            if let Some((p, is_left)) = parent {
                if is_left {
                    tree.nodes[p].left = index as u32;
                } else {
                    tree.nodes[p].right = index as u32;
                }
            }
            work.push((left, Some((index, true))));
            work.push((right, Some((index, false))));
        }
        tree
    }

    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of_val(self.nodes.as_slice()) + std::mem::size_of_val(self.by_min.as_slice()) + std::mem::size_of_val(self.by_max.as_slice())
    }

    /// Every tet whose interval satisfies min <= value <= max, appended to `out` (unordered).
    pub fn query(&self, value: f32, out: &mut Vec<u32>) {
        let mut node = if self.nodes.is_empty() { NONE } else { 0 };
        while node != NONE {
            let n = self.nodes[node as usize];
            let range = n.start as usize..(n.start + n.len) as usize;
            if value < n.center {
                out.extend(self.by_min[range].iter().take_while(|e| e.0 <= value).map(|e| e.1));
                node = n.left;
            } else {
                out.extend(self.by_max[range].iter().take_while(|e| e.0 >= value).map(|e| e.1));
                node = n.right;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn queries_return_exactly_what_a_scan_returns() {
        let mut seed = 99u64;
        let mut rand = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 40) as f32 / (1u64 << 24) as f32
        };
        let intervals: Vec<(f32, f32)> = (0..20_000)
            .map(|i| {
                // Some point intervals and some integer endpoints (queried exactly below): the edge
                // cases of the comparisons.
                let a = if i % 5 == 0 { (rand() * 10.0).floor() } else { rand() * 10.0 };
                let b = if i % 7 == 0 { a } else { a + rand() * rand() * 3.0 };
                (a, b)
            })
            .collect();
        let tree = IntervalTree::build(&intervals);
        let mut got = Vec::new();
        for k in 0..300 {
            let v = if k % 10 == 0 { (k / 10) as f32 } else { rand() * 12.0 - 1.0 };
            got.clear();
            tree.query(v, &mut got);
            got.sort_unstable();
            let want: Vec<u32> = (0..intervals.len() as u32).filter(|&i| intervals[i as usize].0 <= v && v <= intervals[i as usize].1).collect();
            assert_eq!(got, want, "value {v}");
        }
    }
}

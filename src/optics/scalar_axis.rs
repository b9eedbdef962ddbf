//! `ScalarAxis`: where the pre-integration table's scalar nodes lie, and the monotone map from a
//! scalar to its table coordinate (the same on both scalar axes, s_front and s_back).
//!
//! The nodes are fitted to the transfer function: one at every control point of colour and
//! opacity inside the range (the integrand of a piecewise-linear transfer function has its kinks
//! exactly there, so no table cell straddles one) and the rest spread over the intervals between
//! them by their width. A uniform table put a step or a spike narrower than one entry inside a
//! cell, where interpolation smeared it (errors of 0.5 in the picture); with a node on each of its
//! control points it is resolved at any width.
//!
//! The map is one small lookup, the same on CPU and GPU (`shaders/common/scalar_axis.wgsl`): a
//! uniform grid over the range gives, for each of its cells, the node interval where the cell
//! starts; a short walk from there finds the interval holding the scalar (more than one step only
//! where nodes crowd inside one grid cell, at a narrow feature), and the position inside it is a
//! multiply by the interval's stored inverse width. Both backends do that arithmetic on the same
//! f32 values, so they index the table with the same bits.

use super::segment::{integrate_segment_with, mean_colour, mean_extinction};
use super::transfer_function::TransferFunction;

/// Grid cells per table node: enough that a walk rarely takes a step.
const GRID_PER_NODE: usize = 4;

#[derive(Debug, Clone, PartialEq)]
pub struct ScalarAxis {
    /// The node scalars, strictly increasing in f32, the first and last at the range's ends (private:
    /// `coordinate` reads them unchecked, trusting `from_nodes`'s shape).
    nodes: Vec<f32>,
    /// 1 / (nodes[k + 1] - nodes[k]) for each interval k.
    inverse_widths: Vec<f32>,
    /// For each grid cell, the interval its start lies in.
    grid: Vec<u32>,
    /// (s - s_min) * grid_scale is the grid coordinate.
    pub grid_scale: f32,
    /// The last grid cell as f32 and the last interval: `coordinate`'s clamps, computed once.
    last_cell: f32,
    last_interval: usize,
    /// The worst midpoint miss `refine` left (0 for an axis not refined): the scalar axes' share of
    /// the table's error, estimated.
    pub estimated_miss: f64,
}

impl ScalarAxis {
    /// `n` nodes (more if the transfer function has more control points inside `range`) fitted to
    /// `tf` over `range` for segments up to `max_length`: a node at every control point, a quarter
    /// of the rest spread by width, the others placed where the table would miss most
    /// (`refine`).
    pub fn fitted(tf: &TransferFunction, range: (f64, f64), max_length: f64, n: usize) -> ScalarAxis {
        let fixed = fixed_nodes(tf, range);
        let base = spread(&fixed, fixed.len() + n.saturating_sub(fixed.len()) / 4);
        let (nodes, miss) = refine(tf, base, &fixed, max_length, n, 0.0);
        ScalarAxis { estimated_miss: miss, ..ScalarAxis::from_nodes(nodes, range) }
    }

    /// The fewest nodes (at most `max_nodes`) fitted to `tf` over `range` whose every interval's
    /// midpoint misses by no more than `target` (`refine`): a node at every control point, a few
    /// spread by width, the rest where the misses are. `estimated_miss` says what was left where
    /// `max_nodes` ran out first.
    pub fn within(tf: &TransferFunction, range: (f64, f64), max_length: f64, target: f64, max_nodes: usize) -> ScalarAxis {
        let fixed = fixed_nodes(tf, range);
        let base = spread(&fixed, fixed.len() + MIN_SPREAD_NODES);
        let (nodes, miss) = refine(tf, base, &fixed, max_length, max_nodes, target);
        ScalarAxis { estimated_miss: miss, ..ScalarAxis::from_nodes(nodes, range) }
    }

    /// `n` nodes evenly spaced over `range` (the table of a fixed `--preint` size before fitting,
    /// kept for comparison).
    pub fn uniform(range: (f64, f64), n: usize) -> ScalarAxis {
        ScalarAxis::from_nodes(spread(&[range.0, range.1], n), range)
    }

    fn from_nodes(candidates: Vec<f64>, range: (f64, f64)) -> ScalarAxis {
        // Strictly increasing in f32: nodes closer than f32 tells apart are one node.
        let mut nodes: Vec<f32> = Vec::with_capacity(candidates.len());
        let last = candidates.len().saturating_sub(1);
        for (k, s) in candidates.into_iter().enumerate() {
            // The ends round outward, so the f32 axis holds the whole range: a first node rounded
            // up past a transparent range start would see the first opacity ramp's start (and make
            // every value below the range, which reads that node, faintly visible).
            let s = match (k, s as f32) {
                (0, f) if f as f64 > s => f.next_down(),
                (k, f) if k == last && (f as f64) < s => f.next_up(),
                (_, f) => f,
            };
            if nodes.last().is_none_or(|&last| s > last) {
                nodes.push(s);
            }
        }
        if nodes.len() < 2 {
            // An empty range (a constant field): two nodes a unit apart keep every width finite.
            let s = range.0 as f32;
            nodes = vec![s, s + 1.0];
        }
        let inverse_widths = nodes.windows(2).map(|w| 1.0 / (w[1] - w[0])).collect();
        let (s_min, s_max) = (nodes[0], nodes[nodes.len() - 1]);
        let cells = GRID_PER_NODE * nodes.len();
        let grid_scale = cells as f32 / (s_max - s_min);
        // Each cell's interval, found with the f32 arithmetic `coordinate` uses, so the walk only
        // ever goes forward from it (the backward step in `coordinate` is for rounding only).
        let mut grid = Vec::with_capacity(cells);
        let mut k = 0usize;
        for c in 0..cells {
            let start = s_min + c as f32 / grid_scale;
            while k + 2 < nodes.len() && start >= nodes[k + 1] {
                k += 1;
            }
            grid.push(k as u32);
        }
        let (last_cell, last_interval) = ((cells - 1) as f32, nodes.len() - 2);
        ScalarAxis { nodes, inverse_widths, grid, grid_scale, last_cell, last_interval, estimated_miss: 0.0 }
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// The node scalars, strictly increasing in f32, the first and last at the range's ends.
    pub fn nodes(&self) -> &[f32] {
        &self.nodes
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The node scalars in f64 (where the table's entries are integrated).
    pub fn node(&self, k: usize) -> f64 {
        self.nodes[k] as f64
    }

    /// The number of the map's grid cells.
    pub fn grid_cells(&self) -> usize {
        self.grid.len()
    }

    /// The interval holding `s` and the position in it (0..=1), clamped to the range; NaN gives the
    /// first node, as the table's other axes send it. `shaders/common/scalar_axis.wgsl` is the twin.
    #[inline(always)]
    #[allow(clippy::manual_clamp)] // clamp keeps NaN; max sends it to 0
    pub fn coordinate(&self, s: f32) -> (usize, f32) {
        // Unchecked reads: the lookup runs twice per segment, and its bounds checks were half of its
        // instructions (62 a call). SAFETY of every read below: `from_nodes` makes at least two nodes,
        // one inverse width per interval and grid entries that are intervals, so k stays in
        // [0, last_interval] = [0, nodes.len() - 2] and k + 1 is a node.
        let (nodes, last) = (&self.nodes, self.last_interval);
        let node = |k: usize| unsafe { *nodes.get_unchecked(k) };
        let g = ((s - node(0)) * self.grid_scale).max(0.0).min(self.last_cell);
        // SAFETY: g is finite and in [0, grid.len() - 1] (clamped above; NaN went to 0).
        let mut k = unsafe { *self.grid.get_unchecked(g.to_int_unchecked::<u32>() as usize) } as usize;
        while k > 0 && s < node(k) {
            k -= 1;
        }
        while k < last && s >= node(k + 1) {
            k += 1;
        }
        let t = (s - node(k)) * unsafe { *self.inverse_widths.get_unchecked(k) };
        (k, t.max(0.0).min(1.0))
    }

    /// The axis as the GPU reads it (one f32 array): the nodes, the inverse widths, then the grid's
    /// intervals as f32 (exact: fewer than 2^24 nodes).
    pub fn device_words(&self) -> Vec<f32> {
        let mut out = self.nodes.clone();
        out.extend(&self.inverse_widths);
        out.extend(self.grid.iter().map(|&k| k as f32));
        out
    }

    pub fn memory_bytes(&self) -> usize {
        4 * (self.nodes.len() + self.inverse_widths.len() + self.grid.len())
    }
}

/// The range's ends and every control point of `tf` inside it, sorted.
fn fixed_nodes(tf: &TransferFunction, (lo, hi): (f64, f64)) -> Vec<f64> {
    let mut fixed: Vec<f64> = vec![lo];
    fixed.extend(tf.breaks().iter().copied().filter(|&b| b > lo && b < hi));
    fixed.push(hi);
    fixed
}

/// Nodes spread by width before a tolerance's refinement: a coarse start that probes every part of
/// the range, so a smooth stretch is not judged from its ends alone.
const MIN_SPREAD_NODES: usize = 16;

/// Lengths at which `refine` measures an interval: the longest segment, an eighth of it, and where
/// the transfer function's largest extinction reaches optical depths of 1/2, 2 and 8 if those are
/// shorter still. The scalar axes' error is largest where segments are neither thin nor opaque:
/// on a mesh whose longest segments are hundreds of depths deep the first two see only opaque
/// segments (a test missed errors of 3e-3 at a hundredth of the longest length without the others).
fn probe_lengths(tf: &TransferFunction, max_length: f64) -> Vec<f64> {
    let mut lengths = vec![max_length, max_length / 8.0];
    let extinction = tf.max_extinction();
    if extinction > 0.0 && extinction.is_finite() {
        lengths.extend([0.5, 2.0, 8.0].map(|depth| depth / extinction).into_iter().filter(|&l| l < max_length / 16.0));
    }
    lengths
}

/// Evenly spread probes of the other scalar axis, besides the control points.
const PROBE_SCALARS: usize = 16;

/// Gauss pieces of this optical depth integrate a probe to about 1e-12 (`preintegration`'s
/// `TABLE_PIECE_DEPTH`), cheaper than the reference's.
const PROBE_PIECE_DEPTH: f64 = 4.0;

/// A scalar's segments against every probe (as front, then as back, at each probe length): the
/// exact premultiplied colour and the table's stored form of each.
struct Probed {
    exact: Vec<[f64; 4]>,
    stored: Vec<[f64; 4]>,
}

/// `nodes` (sorted) grown by halving, each time, the interval whose midpoint the table's
/// interpolation gets most wrong, until `n` nodes or until no midpoint misses by more than
/// `target`: the midpoint's exact segments (as front and as back, against a probe set of the other
/// scalar and `probe_lengths`) against the mean of its ends' stored entries (chromaticity, depth)
/// decoded, as `PreintegrationTable::lookup` would. This is the curvature estimate: it puts the
/// nodes where a step's or a spike's corner bends the entries most, and few on a smooth ramp.
/// Returns the nodes and the worst midpoint miss left.
pub fn refine(tf: &TransferFunction, nodes: Vec<f64>, fixed: &[f64], max_length: f64, n: usize, target: f64) -> (Vec<f64>, f64) {
    use rayon::prelude::*;
    use std::collections::BinaryHeap;
    let (lo, hi) = (nodes[0], nodes[nodes.len() - 1]);
    if hi <= lo {
        return (nodes, 0.0);
    }
    let mut probes: Vec<f64> = fixed.to_vec();
    probes.extend((0..PROBE_SCALARS).map(|k| lo + (hi - lo) * (k as f64 + 0.5) / PROBE_SCALARS as f64));
    let lengths = probe_lengths(tf, max_length);
    let probe = |s: f64| -> Probed {
        let mut out = Probed { exact: Vec::new(), stored: Vec::new() };
        for &p in &probes {
            for &length in &lengths {
                for (s0, s1) in [(s, p), (p, s)] {
                    let (exact, stored) = entry(tf, s0, s1, length);
                    out.exact.push(exact);
                    out.stored.push(stored);
                }
            }
        }
        out
    };
    let miss = |a: &Probed, m: &Probed, b: &Probed| -> f64 { (0..m.exact.len()).map(|k| miss_between(m.exact[k], a.stored[k], b.stored[k])).fold(0.0, f64::max) };
    let mut probed: Vec<Probed> = nodes.par_iter().map(|&s| probe(s)).collect();
    // (miss, interval start, end, and the probes' indices of the start, the midpoint and the end),
    // worst first; f64 ordered through its bits (all are >= 0). Node k's probes are probed[k]; a
    // midpoint's are pushed after them.
    let mids: Vec<Probed> = nodes.par_windows(2).map(|w| probe(0.5 * (w[0] + w[1]))).collect();
    let mut heap = BinaryHeap::new();
    let first = nodes.len();
    for (k, m) in mids.into_iter().enumerate() {
        let e = miss(&probed[k], &m, &probed[k + 1]);
        heap.push((e.to_bits(), nodes[k].to_bits(), nodes[k + 1].to_bits(), k, first + k, k + 1));
        probed.push(m);
    }
    let mut out = nodes;
    // The misses of intervals too narrow to halve in f64: they stay in the estimate.
    let mut unsplit = 0.0f64;
    while let Some(&(e, ..)) = heap.peek() {
        if out.len() >= n || f64::from_bits(e) <= target {
            break;
        }
        let (e, a, b, ia, im, ib) = heap.pop().expect("peeked");
        let (a, b) = (f64::from_bits(a), f64::from_bits(b));
        let m = 0.5 * (a + b);
        if !(m > a && m < b) {
            unsplit = unsplit.max(f64::from_bits(e));
            continue;
        }
        out.push(m);
        let (l, r) = (0.5 * (a + m), 0.5 * (m + b));
        let (left, right) = rayon::join(|| probe(l), || probe(r));
        let (il, ir) = (probed.len(), probed.len() + 1);
        let (el, er) = (miss(&probed[ia], &left, &probed[im]), miss(&probed[im], &right, &probed[ib]));
        probed.push(left);
        probed.push(right);
        heap.push((el.to_bits(), a.to_bits(), m.to_bits(), ia, il, im));
        heap.push((er.to_bits(), m.to_bits(), b.to_bits(), im, ir, ib));
    }
    let worst = heap.peek().map_or(0.0, |top| f64::from_bits(top.0)).max(unsplit);
    out.sort_by(f64::total_cmp);
    (out, worst)
}

/// A segment's exact premultiplied colour, and the table's stored form of it: chromaticity (colour
/// / opacity; `segment::mean_colour` where there is no extinction) and optical depth.
fn entry(tf: &TransferFunction, s0: f64, s1: f64, length: f64) -> ([f64; 4], [f64; 4]) {
    let rgba = integrate_segment_with(tf, s0, s1, length, PROBE_PIECE_DEPTH);
    let depth = mean_extinction(tf, s0, s1) * length;
    if depth == 0.0 {
        let [r, g, b] = mean_colour(tf, s0, s1);
        return (rgba, [r, g, b, 0.0]);
    }
    let alpha = rgba[3].max(1e-300);
    (rgba, [rgba[0] / alpha, rgba[1] / alpha, rgba[2] / alpha, depth])
}

/// Premultiplied RGBA of a stored form (chromaticity, optical depth), in f64.
pub(super) fn decoded(e: [f64; 4]) -> [f64; 4] {
    let alpha = -(-e[3]).exp_m1();
    [e[0] * alpha, e[1] * alpha, e[2] * alpha, alpha]
}

/// The largest channel error of the mean of two stored forms, decoded, against `exact`.
pub(super) fn miss_between(exact: [f64; 4], ea: [f64; 4], eb: [f64; 4]) -> f64 {
    let mean = decoded(std::array::from_fn(|k| 0.5 * (ea[k] + eb[k])));
    (0..4).map(|k| (mean[k] - exact[k]).abs()).fold(0.0, f64::max)
}

/// At least `n` nodes: every one of `fixed` (sorted), the rest given to the intervals between them
/// in proportion to their widths (largest remainders first), evenly spaced inside each.
fn spread(fixed: &[f64], n: usize) -> Vec<f64> {
    let intervals = fixed.len() - 1;
    let extra = n.saturating_sub(fixed.len());
    let total = fixed[intervals] - fixed[0];
    let share: Vec<f64> = fixed.windows(2).map(|w| if total > 0.0 { extra as f64 * (w[1] - w[0]) / total } else { 0.0 }).collect();
    let mut count: Vec<usize> = share.iter().map(|s| s.floor() as usize).collect();
    let left = extra - count.iter().sum::<usize>().min(extra);
    let mut order: Vec<usize> = (0..intervals).collect();
    order.sort_by(|&a, &b| (share[b] - share[b].floor()).total_cmp(&(share[a] - share[a].floor())));
    for &k in order.iter().cycle().take(left) {
        count[k] += 1;
    }
    let mut out = Vec::with_capacity(n.max(fixed.len()));
    for (k, w) in fixed.windows(2).enumerate() {
        let pieces = count[k] + 1;
        out.extend((0..pieces).map(|i| w[0] + (w[1] - w[0]) * i as f64 / pieces as f64));
    }
    out.push(fixed[intervals]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tf_with_step(at: f64, width: f64) -> TransferFunction {
        let opacity = [(0.0, 0.0), (at, 0.0), (at + width, 1.0), (1.0, 1.0)];
        TransferFunction::new(&[(0.0, [0.2, 0.3, 0.9]), (1.0, [0.9, 0.2, 0.1])], &opacity, 1.0).unwrap()
    }

    #[test]
    fn nodes_sit_on_every_control_point_and_number_at_least_n() {
        let tf = tf_with_step(0.5003, 1e-4);
        let axis = ScalarAxis::fitted(&tf, (0.0, 1.0), 1.0, 128);
        assert_eq!(axis.len(), 128);
        for b in [0.0, 0.5003, 0.5004, 1.0] {
            assert!(axis.nodes().contains(&(b as f32)), "{b} is not a node");
        }
        assert!(axis.nodes().windows(2).all(|w| w[0] < w[1]));
        // More control points than nodes asked for: every one is still a node.
        let many: Vec<(f64, f64)> = (0..=40).map(|k| (k as f64 / 40.0, (k % 2) as f64 * 0.5)).collect();
        let tf = TransferFunction::new(&[(0.0, [0.0; 3]), (1.0, [1.0; 3])], &many, 1.0).unwrap();
        assert_eq!(ScalarAxis::fitted(&tf, (0.0, 1.0), 1.0, 16).len(), 41);
    }

    #[test]
    fn the_coordinate_is_monotone_exact_at_nodes_and_clamped() {
        let tf = tf_with_step(0.3, 1e-5);
        let axis = ScalarAxis::fitted(&tf, (-2.0, 5.0), 1.0, 64);
        for (k, &s) in axis.nodes().iter().enumerate().take(axis.len() - 1) {
            assert_eq!(axis.coordinate(s), (k, 0.0), "node {k}");
        }
        let mut last = (0, 0.0);
        for i in 0..=70_000 {
            let s = -2.5 + 8.0 * i as f32 / 70_000.0;
            let c = axis.coordinate(s);
            assert!(c.0 > last.0 || (c.0 == last.0 && c.1 >= last.1), "{s}: {c:?} after {last:?}");
            assert!((0.0..=1.0).contains(&c.1));
            last = c;
        }
        assert_eq!(axis.coordinate(-10.0), (0, 0.0));
        assert_eq!(axis.coordinate(10.0), (axis.len() - 2, 1.0));
        assert_eq!(axis.coordinate(f32::NAN), (0, 0.0));
    }

    #[test]
    fn a_uniform_axis_spaces_its_nodes_evenly_and_a_constant_range_stays_finite() {
        let axis = ScalarAxis::uniform((0.0, 1.0), 5);
        assert_eq!(axis.nodes(), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(axis.coordinate(0.625), (2, 0.5));
        let flat = ScalarAxis::uniform((3.0, 3.0), 8);
        assert_eq!(flat.len(), 2);
        assert_eq!(flat.coordinate(3.0), (0, 0.0));
    }
}

//! `PreintegrationTable`: segment colour and opacity for every (s_front, s_back, length), so a renderer
//! pays one trilinear lookup per tet instead of integrating the transfer function.
//!
//! Its size follows the tolerance (`optics::tolerance`, `build_within`): the scalar nodes are fitted
//! to the transfer function (`scalar_axis`), one on each of its control points and the rest where
//! the entries bend most, so a step or a spike far narrower than the range's 1/128 is resolved (a
//! uniform table smeared such a feature over one entry: errors up to 0.64), and a smooth ramp needs
//! a few dozen. Lengths run from 0 to `max_length`, the mesh's longest edge (no chord of a tet is
//! longer), so every in-tet segment is inside the table; they are spaced uniformly or, where the
//! longest segments are optically deep and the common ones thin (a mesh whose longest edge is 1,000
//! times its median), evenly in ln(1 + k L) (`LengthAxis`), in as few entries as the tolerance
//! allows (`length_steps`). Longer segments (a user-set smaller range) are split into equal pieces
//! and composited. A fixed size (`build`, `--preint`) keeps a uniform length axis.
//!
//! Entries are the exact segment integral of `segment.rs` (diagonal s_front == s_back included: no
//! 1/(s_back - s_front) singularity), stored as chromaticity (colour / opacity) and the optical depth
//! over the whole length range rather than premultiplied RGBA, and decoded after interpolation for the
//! segment's length (`decode`). For one (s_front, s_back) pair the depth is exactly linear in the length
//! (the scalar runs from s_front to s_back whatever the length), so its depth over the range scaled by
//! the length is exact at any length and any spacing; opacity itself saturates within one length step
//! once the depth per step is large (--opacity-unit 1e-6 of the mesh put errors of 0.7 into the picture
//! that way), and the chromaticity, a weighted mean of the colour map, stays within the map's range
//! and varies slowly. Built fast by reusing work along the length axis: for one (s_front, s_back) pair
//! the Gauss nodes and their optical depth per unit length are computed once, with pieces fine enough
//! for `max_length`; each length step then multiplies every node's transmittance by a factor, so the
//! whole length row costs one multiply-add per node and step.

use super::scalar_axis::{decoded, miss_between, ScalarAxis};
use super::segment::{control_pieces, mean_colour, GAUSS8, INVISIBLE_DEPTH};
use super::transfer_function::TransferFunction;
use crate::{Error, Result};
use glam::Vec4;
use rayon::prelude::*;

pub use crate::layout::TableHeader;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TableSize {
    pub scalar: usize,
    pub length: usize,
}

impl Default for TableSize {
    fn default() -> Self {
        TableSize { scalar: 128, length: 64 }
    }
}

#[derive(Debug, Clone)]
pub struct PreintegrationTable {
    pub header: TableHeader,
    /// (chromaticity r, g, b, optical depth), index `(front * n_scalar + back) * n_length + length_step`;
    /// `decode` turns an interpolated entry into premultiplied RGBA.
    pub data: Vec<[f32; 4]>,
    /// The scalar nodes of both scalar axes and the map to them.
    pub axis: ScalarAxis,
    /// The length axis's worst midpoint miss (`length_steps`), where its steps were chosen for a
    /// tolerance; None for a fixed size.
    pub length_miss: Option<f64>,
    /// Where the light varies along segments (`--shadows`, `--ambient-occlusion`): each entry's
    /// far-end shares (`with_light_weights`), indexed as `data`.
    pub light: Option<Vec<[f32; 4]>>,
    /// How the length axis's entries are spaced.
    pub spacing: LengthAxis,
    /// Shape constants of the lookup, computed once: the largest length coordinate as f32 (n - 1),
    /// the last length cell's first entry (n - 2), and the step between front and back entries.
    last_length: f32,
    last_length_cell: usize,
    front_stride: usize,
}

/// One quadrature node of a (s_front, s_back) pair: weight x extinction x colour, and optical depth
/// per unit segment length from the segment start.
#[derive(Clone, Copy)]
struct Node {
    weighted: [f64; 3],
    depth: f64,
    /// Where along the segment (0 at the front, 1 at the back) and weight x extinction.
    u: f64,
    extinction: f64,
}

impl PreintegrationTable {
    /// The table fitted to `tf` (`ScalarAxis::fitted`): `size.scalar` scalar nodes or more, one at
    /// each of its control points.
    pub fn build(tf: &TransferFunction, range: (f64, f64), max_length: f64, size: TableSize) -> Result<PreintegrationTable> {
        Self::check(range, max_length, size)?;
        Self::build_on(tf, ScalarAxis::fitted(tf, range, max_length, size.scalar), LengthAxis::Uniform, max_length, size.length)
    }

    /// The table on evenly spaced scalar nodes, blind to the transfer function's control points (the
    /// table before fitting, kept to compare against).
    pub fn build_uniform(tf: &TransferFunction, range: (f64, f64), max_length: f64, size: TableSize) -> Result<PreintegrationTable> {
        Self::check(range, max_length, size)?;
        Self::build_on(tf, ScalarAxis::uniform(range, size.scalar), LengthAxis::Uniform, max_length, size.length)
    }

    /// The smallest table fitted to `tf` whose scalar axes miss one segment by at most
    /// `scalar_target` (`ScalarAxis::within`) and whose length axis by at most `length_target`
    /// (`length_steps`), within `MAX_FITTED_NODES` and `MAX_FITTED_BYTES`; the misses it estimates
    /// are in `axis.estimated_miss` and `length_miss` (above the targets where a cap came first).
    pub fn build_within(tf: &TransferFunction, range: (f64, f64), max_length: f64, scalar_target: f64, length_target: f64) -> Result<PreintegrationTable> {
        Self::check(range, max_length, TableSize { scalar: 2, length: 2 })?;
        let axis = ScalarAxis::within(tf, range, max_length, scalar_target, MAX_FITTED_NODES);
        let per_step = std::mem::size_of::<[f32; 4]>() * axis.len() * axis.len();
        let (steps, spacing, miss) = length_steps(tf, &axis, max_length, length_target, MAX_FITTED_BYTES / per_step);
        let mut table = Self::build_on(tf, axis, spacing, max_length, steps)?;
        table.length_miss = Some(miss);
        Ok(table)
    }

    fn check(range: (f64, f64), max_length: f64, size: TableSize) -> Result<()> {
        if size.scalar < 2 || size.length < 2 {
            return Err(Error::Usage(format!("table size {}x{}x{}: each axis needs at least 2 entries", size.scalar, size.scalar, size.length)));
        }
        if !(max_length > 0.0 && max_length.is_finite() && range.0.is_finite() && range.1.is_finite() && range.1 >= range.0) {
            return Err(Error::Usage(format!("table ranges must be finite: scalar {range:?}, length {max_length}")));
        }
        Ok(())
    }

    fn build_on(tf: &TransferFunction, axis: ScalarAxis, spacing: LengthAxis, max_length: f64, nl: usize) -> Result<PreintegrationTable> {
        let ns = axis.len();
        let lengths = spacing.lengths(max_length, nl);
        let mut data = vec![[0f32; 4]; ns * ns * nl];
        data.par_chunks_mut(nl).enumerate().for_each_init(
            || (Vec::new(), Vec::new()),
            |(cuts, nodes), (pair, row)| {
                let (s0, s1) = (axis.node(pair / ns), axis.node(pair % ns));
                let total_depth = pair_nodes(tf, s0, s1, max_length, lengths[1], cuts, nodes);
                let clear = if total_depth > 0.0 { [0.0; 3] } else { mean_colour(tf, s0, s1) };
                fill_row(nodes, total_depth, clear, &lengths, row);
            },
        );
        let (length_warp, length_scale) = match spacing {
            LengthAxis::Uniform => (0.0, (nl - 1) as f32 / max_length as f32),
            LengthAxis::ByDepth { warp } => (warp as f32, ((nl - 1) as f64 / (warp * max_length).ln_1p()) as f32),
        };
        let header = TableHeader {
            s_min: axis.nodes()[0],
            s_max: axis.nodes()[ns - 1],
            max_length: max_length as f32,
            n_scalar: ns as u32,
            n_length: nl as u32,
            grid_scale: axis.grid_scale,
            length_scale,
            n_grid: axis.grid_cells() as u32,
            length_warp,
            depth_scale: 1.0 / max_length as f32,
            light_offset: 0,
            _pad: 0,
        };
        Ok(PreintegrationTable { header, data, axis, length_miss: None, light: None, spacing, last_length: (nl - 1) as f32, last_length_cell: nl - 2, front_stride: ns * nl })
    }

    /// The length axis's coordinate of a segment length (not clamped): uniform, or uniform in
    /// ln(1 + k length). `shaders/common/preintegration.wgsl` is the twin.
    #[inline(always)]
    fn length_coordinate(&self, length: f32) -> f32 {
        let h = &self.header;
        let u = if h.length_warp > 0.0 { (1.0 + h.length_warp * length).ln() } else { length };
        u * h.length_scale
    }

    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of_val(self.data.as_slice()) + self.light.as_ref().map_or(0, |l| std::mem::size_of_val(l.as_slice())) + self.axis.memory_bytes()
    }

    /// The table with the light's weights: where the light falls linearly along a segment,
    /// L(u) = L0 (1 - u) + L1 u, the segment emits L0 C + (L1 - L0) C_u, C_u = integral of u c tau
    /// exp(-D) (and its opacity, weighted alike, A_u for the white highlight). Each entry stores the
    /// shares C_u / C per channel and A_u / A, in [0, 1] (1/2 for a homogeneous thin segment, towards
    /// 0 as the front hides the back), from the entry's own Gauss nodes; a channel without emission
    /// takes the opacity's share. Built only where the light varies: twice the table's bytes.
    pub fn with_light_weights(mut self, tf: &TransferFunction) -> PreintegrationTable {
        let (ns, nl) = (self.axis.len(), self.header.n_length as usize);
        let max_length = self.header.max_length as f64;
        let lengths = self.spacing.lengths(max_length, nl);
        let mut light = vec![[0f32; 4]; ns * ns * nl];
        let axis = &self.axis;
        light.par_chunks_mut(nl).enumerate().for_each_init(
            || (Vec::new(), Vec::new()),
            |(cuts, nodes), (pair, row)| {
                let (s0, s1) = (axis.node(pair / ns), axis.node(pair % ns));
                pair_nodes(tf, s0, s1, max_length, lengths[1], cuts, nodes);
                for (entry, &length) in row.iter_mut().zip(&lengths) {
                    *entry = far_shares(nodes, length);
                }
            },
        );
        self.light = Some(light);
        self
    }

    /// `lookup` and the far end's part of it (`with_light_weights`): premultiplied RGBA and
    /// (C_u, A_u). Without light weights the far end's part is half (a light that does not vary
    /// needs none).
    #[inline(always)]
    pub fn lookup_lit(&self, s_front: f32, s_back: f32, length: f32) -> ([f32; 4], [f32; 4]) {
        if length.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return ([0.0; 4], [0.0; 4]);
        }
        if length > self.header.max_length {
            return self.lookup_lit_split(s_front, s_back, length);
        }
        let rgba = decode(self.lookup_in_range(s_front, s_back, length), length * self.header.depth_scale);
        let shares = match &self.light {
            Some(light) => self.trilinear(light, s_front, s_back, length),
            None => [0.5; 4],
        };
        (rgba, [rgba[0] * shares[0], rgba[1] * shares[1], rgba[2] * shares[2], rgba[3] * shares[3]])
    }

    /// A long segment's `lookup_lit` in equal pieces: piece k of n spans u in [k/n, (k+1)/n], so its
    /// far part is k/n of its whole plus 1/n of its own far part, behind the pieces before it.
    #[inline(never)]
    fn lookup_lit_split(&self, s_front: f32, s_back: f32, length: f32) -> ([f32; 4], [f32; 4]) {
        let n = (length / self.header.max_length).ceil();
        let piece = length / n;
        let (mut acc, mut far) = ([0f32; 4], [0f32; 4]);
        for k in 0..n as usize {
            let (a, b) = (k as f32 / n, (k + 1) as f32 / n);
            let (seg, seg_far) = self.lookup_lit(s_front + (s_back - s_front) * a, s_front + (s_back - s_front) * b, piece);
            let t = 1.0 - acc[3];
            for c in 0..4 {
                far[c] += t * (a * seg[c] + seg_far[c] / n);
                acc[c] += t * seg[c];
            }
        }
        (acc, far)
    }

    /// Trilinear lookup of the entry of a segment no longer than `max_length` (not yet decoded). Written for the per-fragment loop:
    /// multiplications instead of divisions, shape constants computed once, unchecked float-to-int
    /// casts on clamped values (Rust's saturating cast costs more than the interpolation), one bounds
    /// check for all eight entries.
    #[inline(always)]
    fn lookup_in_range(&self, s_front: f32, s_back: f32, length: f32) -> [f32; 4] {
        self.trilinear(&self.data, s_front, s_back, length)
    }

    /// The trilinear read of `entries` (the table's or its light weights', in the table's shape).
    #[inline(always)]
    fn trilinear(&self, entries: &[[f32; 4]], s_front: f32, s_back: f32, length: f32) -> [f32; 4] {
        let nl = self.header.n_length as usize;
        let ((i, fi), (j, fj)) = (self.axis.coordinate(s_front), self.axis.coordinate(s_back));
        // Clamped to [0, n - 1] (NaN too, through max: it returns the other operand).
        let z = self.length_coordinate(length).max(0.0).min(self.last_length);
        // SAFETY: z is finite and in [0, n - 1] (clamped above), so it fits a u32; truncation is
        // floor for non-negative values.
        let l = (unsafe { z.to_int_unchecked::<u32>() } as usize).min(self.last_length_cell);
        let fl = z - l as f32;
        // The two length neighbours are adjacent in memory (one (front, back) pair's row); glam's Vec4 is
        // one SSE/NEON register, so each pair blends in two instructions.
        let base = i * self.front_stride + j * nl + l;
        let next_front = self.front_stride;
        let quad = &entries[base..base + next_front + nl + 2];
        // SAFETY: r is one of 0, nl, next_front, next_front + nl, so r + 1 < quad.len() (checked once by
        // the slice above); unchecked, the eight reads skip eight more bounds checks.
        let at = |r: usize| Vec4::from_array(unsafe { *quad.get_unchecked(r) });
        let blend = |r: usize| at(r) + (at(r + 1) - at(r)) * fl;
        let front = blend(0) * (1.0 - fj) + blend(nl) * fj;
        let back = blend(next_front) * (1.0 - fj) + blend(next_front + nl) * fj;
        (front * (1.0 - fi) + back * fi).to_array()
    }

    /// RGBA (premultiplied, linear) of a segment; zero length gives zero, segments longer than the
    /// table's range are split into equal pieces along the linear scalar and composited front to back.
    #[inline(always)]
    pub fn lookup(&self, s_front: f32, s_back: f32, length: f32) -> [f32; 4] {
        // Zero, negative and NaN lengths contribute nothing.
        if length.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return [0.0; 4];
        }
        let max = self.header.max_length;
        if length <= max {
            return decode(self.lookup_in_range(s_front, s_back, length), length * self.header.depth_scale);
        }
        self.lookup_split(s_front, s_back, length)
    }

    /// A segment longer than the table's range, in equal pieces (out of line: rare).
    #[inline(never)]
    fn lookup_split(&self, s_front: f32, s_back: f32, length: f32) -> [f32; 4] {
        let n = (length / self.header.max_length).ceil();
        let piece = length / n;
        let mut acc = [0f32; 4];
        for k in 0..n as usize {
            let (a, b) = (k as f32 / n, (k + 1) as f32 / n);
            let seg = decode(self.lookup_in_range(s_front + (s_back - s_front) * a, s_front + (s_back - s_front) * b, piece), piece * self.header.depth_scale);
            let t = 1.0 - acc[3];
            for c in 0..4 {
                acc[c] += t * seg[c];
            }
        }
        acc
    }
}

/// The most scalar nodes a tolerance may ask for, and the most bytes its table may take: 512 nodes
/// is a spike of 0.2% of the range resolved ten times over, and 128 MiB the largest storage buffer
/// WebGPU promises to bind. A tolerance that needs more gets this much and its estimated miss says
/// what is left.
pub const MAX_FITTED_NODES: usize = 512;
pub const MAX_FITTED_BYTES: usize = 128 << 20;

/// The length steps `length_steps` chooses from: 8 to 128 steps (9 to 129 entries), each a
/// subsampling of one fine row of `FINE_STEPS`.
const FINE_STEPS: usize = 128;
const COARSEST_STEPS: usize = 8;

/// Scalar nodes sampled (evenly by index, so crowded where the fit put nodes) on each axis for the
/// length estimate: their pairs' rows are integrated at every fine step.
const LENGTH_PROBE_NODES: usize = 32;

/// The fewest length entries (9, 17, 33, 65 or 129, at most `max_entries`) and their spacing whose
/// interpolation between two entries misses the exact entry at the midpoint by at most `target`,
/// over the rows of pairs of sampled scalar nodes; and the worst midpoint miss there. Uniform
/// spacing wins a tie (its lookup needs no logarithm); the spacing by depth is tried where the
/// transfer function has any extinction. Depth is exact at any spacing (an entry stores the whole
/// range's, `fill_row`), so what is measured is the chromaticity's bend: from the
/// extinction-weighted mean colour of a thin segment to the front's colour of an opaque one.
pub fn length_steps(tf: &TransferFunction, axis: &ScalarAxis, max_length: f64, target: f64, max_entries: usize) -> (usize, LengthAxis, f64) {
    let n = axis.len();
    let picks: Vec<usize> = (0..LENGTH_PROBE_NODES.min(n)).map(|k| k * (n - 1) / (LENGTH_PROBE_NODES.min(n) - 1).max(1)).collect();
    let pairs: Vec<(usize, usize)> = picks.iter().flat_map(|&i| picks.iter().map(move |&j| (i, j))).collect();
    let mut candidates: Vec<usize> = std::iter::successors(Some(COARSEST_STEPS), |&s| (s < FINE_STEPS).then_some(s * 2)).collect();
    candidates.retain(|&s| s < max_entries.max(COARSEST_STEPS + 1));
    let mut spacings = vec![LengthAxis::Uniform];
    let warp = tf.max_extinction();
    if warp > 0.0 && warp.is_finite() {
        spacings.push(LengthAxis::ByDepth { warp });
    }
    // For each spacing, the worst midpoint miss at each candidate over the pairs.
    let worst: Vec<Vec<f64>> = spacings
        .iter()
        .map(|spacing| {
            let lengths = spacing.lengths(max_length, FINE_STEPS + 1);
            let misses: Vec<Vec<f64>> = pairs
                .par_iter()
                .map_init(
                    || (Vec::new(), Vec::new(), vec![[0f32; 4]; FINE_STEPS + 1]),
                    |(cuts, nodes, fine), &(i, j)| {
                        let (s0, s1) = (axis.node(i), axis.node(j));
                        let total_depth = pair_nodes(tf, s0, s1, max_length, lengths[1], cuts, nodes);
                        let clear = if total_depth > 0.0 { [0.0; 3] } else { mean_colour(tf, s0, s1) };
                        fill_row(nodes, total_depth, clear, &lengths, fine);
                        candidates.iter().map(|&steps| row_miss(fine, &lengths, FINE_STEPS / steps)).collect()
                    },
                )
                .collect();
            (0..candidates.len()).map(|c| misses.iter().map(|m| m[c]).fold(0.0, f64::max)).collect()
        })
        .collect();
    for (c, &steps) in candidates.iter().enumerate() {
        if let Some(k) = (0..spacings.len()).find(|&k| worst[k][c] <= target) {
            return (steps + 1, spacings[k], worst[k][c]);
        }
    }
    let last = candidates.len() - 1;
    let k = (0..spacings.len()).min_by(|&a, &b| worst[a][last].total_cmp(&worst[b][last])).expect("one spacing at least");
    (candidates[last] + 1, spacings[k], worst[k][last])
}

/// The worst midpoint miss of a row at `lengths` subsampled every `stride` entries, as `build_on`
/// would store it (its first entry takes the chromaticity of its second, `fill_row`).
fn row_miss(fine: &[[f32; 4]], lengths: &[f64], stride: usize) -> f64 {
    let max_length = lengths[lengths.len() - 1];
    let mut worst = 0.0f64;
    for a in (0..fine.len() - stride).step_by(stride) {
        let m = a + stride / 2;
        // The entries' stored forms at the midpoint's length: their depth over the range scaled.
        let at_midpoint = |e: [f32; 4]| {
            let [r, g, b, depth] = e.map(|v| v as f64);
            [r, g, b, depth * lengths[m] / max_length]
        };
        let mut ea = at_midpoint(fine[a]);
        if a == 0 {
            ea[..3].copy_from_slice(&at_midpoint(fine[stride])[..3]);
        }
        worst = worst.max(miss_between(decoded(at_midpoint(fine[m])), ea, at_midpoint(fine[a + stride])));
    }
    worst
}

/// Premultiplied RGBA of an entry (chromaticity, the optical depth over the whole length range) for a
/// segment `fraction` of that range long: opacity 1 - exp(-depth x fraction), by its Taylor series
/// where the exponential would round it away. `shaders/common/preintegration.wgsl` decodes alike.
#[inline(always)]
pub fn decode(entry: [f32; 4], fraction: f32) -> [f32; 4] {
    let alpha = opacity_of_depth(entry[3] * fraction);
    [entry[0] * alpha, entry[1] * alpha, entry[2] * alpha, alpha]
}

/// 1 - exp(-d) in f32: four Taylor terms below 1/16 (error below 1e-8), the exponential above.
#[inline(always)]
pub fn opacity_of_depth(d: f32) -> f32 {
    if d < 0.0625 {
        d * (1.0 - d * (0.5 - d * (1.0 / 6.0 - d * (1.0 / 24.0))))
    } else {
        1.0 - (-d).exp()
    }
}

/// Gauss nodes of segment s0 -> s1 for lengths up to `max_length`; returns the total depth per unit length.
/// Optical depth of one table piece at the longest length that sees it. Eight Gauss-Legendre nodes
/// integrate exp(-x) over a depth of 4 to about 1e-12 (the remainder h^17 (8!)^4 / (17 (16!)^3)), far
/// below the entries' f32; the reference's pieces of 1/2 (`segment::MAX_PIECE_DEPTH`) would cost the
/// table eight times the nodes wherever the medium is opaque (post.vtk at an opacity unit of 1e-6:
/// 1.26 s against 46 ms at the default unit).
const TABLE_PIECE_DEPTH: f64 = 4.0;

/// Nodes stop where the depth at the shortest table length `dl` passes `INVISIBLE_DEPTH`: no entry sees
/// past there (the total depth, which gives alpha, is still the whole segment's).
#[allow(clippy::too_many_arguments)]
fn pair_nodes(tf: &TransferFunction, s0: f64, s1: f64, max_length: f64, dl: f64, cuts: &mut Vec<f64>, nodes: &mut Vec<Node>) -> f64 {
    control_pieces(tf, s0, s1, cuts);
    nodes.clear();
    let s_at = |u: f64| s0 + (s1 - s0) * u;
    let mut depth = 0.0;
    for w in cuts.windows(2) {
        let (ua, ub) = (w[0], w[1]);
        if depth * dl > INVISIBLE_DEPTH {
            // Hidden at every table length: only the total depth is still needed.
            depth += 0.5 * (tf.extinction(s_at(ua)) + tf.extinction(s_at(ub))) * (ub - ua);
            continue;
        }
        // tau is linear in u on a control interval: tau(u) = tau_a + slope (u - ua).
        let (tau_a, tau_b) = (tf.extinction(s_at(ua)), tf.extinction(s_at(ub)));
        let slope = (tau_b - tau_a) / (ub - ua);
        let mut pa = ua;
        while pa < ub {
            let t0 = tau_a + slope * (pa - ua);
            if depth * dl > INVISIBLE_DEPTH {
                // The rest of this piece's depth, then no more nodes.
                depth += 0.5 * (t0 + tau_b) * (ub - pa);
                break;
            }
            // Each piece has optical depth TABLE_PIECE_DEPTH at the longest table length that still sees
            // this far: the full range while the segment is not yet opaque there, then ever shorter
            // lengths, so pieces grow geometrically through an opaque segment instead of staying small.
            let seen = if depth * max_length > INVISIBLE_DEPTH { INVISIBLE_DEPTH / depth } else { max_length };
            let target = TABLE_PIECE_DEPTH / seen;
            // The width over which the integral of the linear tau from pa reaches `target` (the root of
            // t0 h + slope h^2 / 2 = target, in the form without cancellation; a falling tau is bounded
            // by its value at pa).
            let h = if slope >= 0.0 {
                let denominator = t0 + (t0 * t0 + 2.0 * slope * target).sqrt();
                if denominator > 0.0 { 2.0 * target / denominator } else { f64::INFINITY }
            } else if t0 > 0.0 {
                target / t0
            } else {
                f64::INFINITY
            };
            // At least one representable step, so an absurd extinction cannot stall the loop.
            let pb = if h < ub - pa { (pa + h).max(pa.next_up()) } else { ub };
            let (ta, tb) = (tf.extinction(s_at(pa)), tf.extinction(s_at(pb)));
            let h = pb - pa;
            for &(x, wgt) in &GAUSS8 {
                let tau = ta + (tb - ta) * x;
                let c = tf.color(s_at(pa + h * x));
                let d = depth + h * (ta * x + (tb - ta) * x * x / 2.0);
                nodes.push(Node { weighted: c.map(|ci| wgt * h * tau * ci), depth: d, u: pa + h * x, extinction: wgt * h * tau });
            }
            depth += h * (ta + tb) / 2.0;
            pa = pb;
        }
    }
    depth
}

/// Entries at `lengths` (increasing, from 0): C(L) = L sum w c tau exp(-L d), alpha(L) = 1 - exp(-L D),
/// stored as chromaticity C / alpha and the depth over the whole range, D x `lengths`' last. Nodes are
/// in increasing depth: at each length only those not yet past `INVISIBLE_DEPTH` are summed. Each
/// node's transmittance steps from one length to the next by one factor, computed once for every
/// step of the same size (all of them on a uniform axis). `clear` is the chromaticity of a segment
/// with no extinction (`segment::mean_colour`).
fn fill_row(nodes: &[Node], total_depth: f64, clear: [f64; 3], lengths: &[f64], row: &mut [[f32; 4]]) {
    let mut steps: Vec<f64> = Vec::with_capacity(nodes.len());
    let mut step_of = f64::NAN;
    let mut transmit: Vec<f64> = vec![1.0; nodes.len()];
    // The extinction-weighted mean colour: the zero-length limit of colour / opacity, and the
    // chromaticity of a segment whose opacity rounds to zero.
    let mean: [f64; 3] = std::array::from_fn(|k| if total_depth > 0.0 { nodes.iter().map(|n| n.weighted[k]).sum::<f64>() / total_depth } else { clear[k] });
    let full_depth = (total_depth * lengths[lengths.len() - 1]) as f32;
    let mut live = nodes.len();
    for (l, entry) in row.iter_mut().enumerate() {
        let length = lengths[l];
        while live > 0 && nodes[live - 1].depth * length > INVISIBLE_DEPTH {
            live -= 1;
        }
        let mut rgb = [0.0f64; 3];
        for (n, t) in nodes[..live].iter().zip(&transmit) {
            for (acc, w) in rgb.iter_mut().zip(n.weighted) {
                *acc += w * *t;
            }
        }
        if let Some(&next) = lengths.get(l + 1) {
            let step = next - length;
            if (step - step_of).abs() > 1e-12 * step || step_of.is_nan() {
                steps.clear();
                steps.extend(nodes.iter().map(|n| (-step * n.depth).exp()));
                step_of = step;
            }
            for (t, s) in transmit[..live].iter_mut().zip(&steps) {
                *t *= s;
            }
        }
        let alpha = -(-total_depth * length).exp_m1();
        let chroma = if alpha > 1e-12 { rgb.map(|c| c * length / alpha) } else { mean };
        *entry = [chroma[0] as f32, chroma[1] as f32, chroma[2] as f32, full_depth];
    }
    // A zero-length segment has no colour to show, so the first column's chromaticity serves only the
    // segments shorter than one step: give it the first step's. Where a step is optically deep the
    // chromaticity leaves the mean for the front colour within a sliver of the step, and short segments
    // there are almost opaque (interpolating from the mean tinted them: specks of 0.3); where it is
    // thin the two agree to first order and the opacity is small.
    if row.len() > 1 {
        let first = row[1];
        row[0][..3].copy_from_slice(&first[..3]);
    }
}

/// The far end's shares of one entry (`with_light_weights`) at `length`, from its pair's nodes.
fn far_shares(nodes: &[Node], length: f64) -> [f32; 4] {
    let (mut rgb, mut rgb_u, mut a, mut a_u) = ([0.0f64; 3], [0.0f64; 3], 0.0f64, 0.0f64);
    for n in nodes {
        if n.depth * length > INVISIBLE_DEPTH {
            break;
        }
        let t = (-n.depth * length).exp();
        for k in 0..3 {
            rgb[k] += n.weighted[k] * t;
            rgb_u[k] += n.weighted[k] * n.u * t;
        }
        a += n.extinction * t;
        a_u += n.extinction * n.u * t;
    }
    let alpha_share = if a > 0.0 { a_u / a } else { 0.5 };
    let share = |k: usize| if rgb[k] > 0.0 { rgb_u[k] / rgb[k] } else { alpha_share };
    [share(0) as f32, share(1) as f32, share(2) as f32, alpha_share as f32]
}

/// How the length axis's entries are spaced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LengthAxis {
    /// 0, dl, 2 dl, ... up to the longest length.
    Uniform,
    /// Evenly in ln(1 + warp L), warp the transfer function's largest extinction: uniform in L
    /// while a segment is optically thin, then ever longer steps as the depth grows. Where the
    /// longest segments are hundreds of optical depths long and the common ones a fraction of one,
    /// the chromaticity turns from the mean colour to the front's within the first uniform step.
    ByDepth { warp: f64 },
}

impl LengthAxis {
    /// The `n` entries' lengths, from 0 to `max_length`.
    pub fn lengths(self, max_length: f64, n: usize) -> Vec<f64> {
        let last = (n - 1) as f64;
        match self {
            LengthAxis::Uniform => (0..n).map(|l| l as f64 * max_length / last).collect(),
            LengthAxis::ByDepth { warp } => {
                let span = (warp * max_length).ln_1p();
                let mut out: Vec<f64> = (0..n).map(|l| (l as f64 / last * span).exp_m1() / warp).collect();
                out[n - 1] = max_length;
                out
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optics::segment::{integrate_segment as exact, test_tf as tf, Rgba};

    fn max_err(a: [f32; 4], b: Rgba) -> f64 {
        (0..4).map(|k| (a[k] as f64 - b[k]).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn the_light_weights_give_the_exact_far_end_part_on_the_grid_and_through_splits() {
        let t = tf();
        let table = PreintegrationTable::build(&t, (0.0, 1.0), 0.5, TableSize { scalar: 17, length: 9 }).unwrap().with_light_weights(&t);
        for (i, j, l) in [(0, 16, 8), (16, 0, 3), (5, 5, 8), (3, 11, 1)] {
            let (s0, s1, len) = (table.axis.node(i), table.axis.node(j), l as f64 * 0.5 / 8.0);
            let (seg, far) = table.lookup_lit(s0 as f32, s1 as f32, len as f32);
            let (want, want_far) = crate::optics::segment::integrate_segment_far(&t, s0, s1, len);
            assert!(max_err(seg, want) < 2e-6 && max_err(far, want_far) < 2e-6, "({i},{j},{l}): {far:?} vs {want_far:?}");
        }
        // Three times the table's longest length, on a node: split into pieces, the far part composed.
        let s = table.axis.node(5);
        let (seg, far) = table.lookup_lit(s as f32, s as f32, 1.5);
        let (want, want_far) = crate::optics::segment::integrate_segment_far(&t, s, s, 1.5);
        assert!(max_err(seg, want) < 2e-6 && max_err(far, want_far) < 2e-6, "{far:?} vs {want_far:?}");
        // A homogeneous thin segment's far half carries half its light.
        let (seg, far) = table.lookup_lit(0.5, 0.5, 1e-3);
        assert!((far[3] / seg[3] - 0.5).abs() < 1e-3, "{seg:?} {far:?}");
    }

    #[test]
    fn grid_entries_equal_the_exact_integral_and_zero_length_is_zero() {
        let t = tf();
        let table = PreintegrationTable::build(&t, (0.0, 1.0), 0.5, TableSize { scalar: 17, length: 9 }).unwrap();
        for (i, j, l) in [(0, 16, 8), (16, 0, 3), (5, 5, 8), (3, 11, 1), (8, 8, 0)] {
            let (s0, s1, len) = (table.axis.node(i), table.axis.node(j), l as f64 * 0.5 / 8.0);
            let got = table.lookup(s0 as f32, s1 as f32, len as f32);
            assert!(max_err(got, exact(&t, s0, s1, len)) < 2e-6, "({i},{j},{l}): {got:?}");
        }
        assert_eq!(table.lookup(0.2, 0.7, 0.0), [0.0; 4]);
    }

    #[test]
    fn an_extreme_opacity_builds_in_bounded_work_and_matches_the_exact_integral() {
        // Opacity 0.6 per 1e-7 of a length range of 1: an optical depth of 9e6 over the longest segment,
        // which used to mean 18 million Gauss pieces for every (front, back) pair. Now the nodes stop
        // where even the shortest table length sees nothing further.
        let t = TransferFunction::new(&[(0.0, [0.2, 0.4, 0.9]), (1.0, [0.9, 0.3, 0.1])], &[(0.0, 0.0), (0.5, 0.6), (1.0, 0.1)], 1e-7).unwrap();
        let table = PreintegrationTable::build(&t, (0.0, 1.0), 1.0, TableSize { scalar: 17, length: 9 }).unwrap();
        for (i, j, l) in [(0, 16, 8), (16, 0, 1), (8, 8, 4), (3, 11, 1)] {
            let (s0, s1, len) = (i as f64 / 16.0, j as f64 / 16.0, l as f64 / 8.0);
            let got = table.lookup(s0 as f32, s1 as f32, len as f32);
            let want = exact(&t, s0, s1, len);
            assert!(max_err(got, want) < 1e-6, "({i},{j},{l}): {got:?} vs {want:?}");
            assert!(want[3] > 0.999, "opaque: {want:?}");
        }
        // A segment starting where the field is clear shows the colour where opacity begins (blue).
        let got = table.lookup(0.0, 1.0, 1.0);
        assert!(got[3] > 0.999 && got[2] > 0.5 && got[0] < 0.1, "{got:?}");
    }

    /// The largest channel error of `table` over segments that cross, start or end near the
    /// features at `near` (and a spread over the whole range), at lengths up to `max_length`.
    fn worst_near(t: &TransferFunction, table: &PreintegrationTable, near: &[f64], max_length: f64) -> f64 {
        let mut scalars: Vec<f64> = (0..40).map(|k| (k as f64 * 0.618).fract()).collect();
        for &c in near {
            scalars.extend((-20..=20).map(|k| c + k as f64 * 1.7e-4));
        }
        let mut worst = 0.0f64;
        for (i, &a) in scalars.iter().enumerate() {
            for &b in scalars.iter().skip(i % 7).step_by(7) {
                for l in [0.37, 1.0] {
                    let got = table.lookup(a as f32, b as f32, (l * max_length) as f32);
                    worst = worst.max(max_err(got, exact(t, a, b, l * max_length)));
                }
            }
        }
        worst
    }

    #[test]
    fn the_fitted_table_resolves_a_step_and_narrow_spikes_that_a_uniform_one_smears() {
        let colour = [(0.0, [0.2, 0.3, 0.9]), (0.5, [0.9, 0.9, 0.2]), (1.0, [0.9, 0.2, 0.1])];
        // Opacity 0 to 1 over 0.1% of the range; three spikes 0.5% wide.
        let step = TransferFunction::new(&colour, &[(0.0, 0.0), (0.5, 0.0), (0.501, 1.0), (1.0, 1.0)], 0.1).unwrap();
        let mut spiky = vec![(0.0, 0.0)];
        for c in [0.3, 0.5, 0.7] {
            spiky.extend([(c - 0.0025, 0.0), (c, 0.8), (c + 0.0025, 0.0)]);
        }
        spiky.push((1.0, 0.0));
        let spikes = TransferFunction::new(&colour, &spiky, 0.02).unwrap();
        // The worst single segments, not a picture's pixels: the spikes' are those that cross a
        // spike's foot from just outside to just inside it, where the entries have a corner (the
        // depth is (s_back - foot)^2 / (s_back - s_front) times a constant). Measured: step 6.5e-3
        // fitted against 1.0 uniform, spikes 0.15 against 1.0.
        for (name, t, near, bound) in [("step", &step, vec![0.5], 0.03), ("spikes", &spikes, vec![0.3, 0.5, 0.7], 0.2)] {
            let size = TableSize::default();
            let fitted = PreintegrationTable::build(t, (0.0, 1.0), 0.3, size).unwrap();
            let uniform = PreintegrationTable::build_uniform(t, (0.0, 1.0), 0.3, size).unwrap();
            let (f, u) = (worst_near(t, &fitted, &near, 0.3), worst_near(t, &uniform, &near, 0.3));
            assert!(f < bound && f < u / 5.0, "{name}: fitted {f:.2e}, uniform {u:.2e}");
            assert_eq!(fitted.header.n_scalar, 128, "{name}");
        }
    }

    #[test]
    fn a_paraview_colour_map_of_30_points_gets_a_node_on_each_and_the_fit_knows_its_error() {
        // 30 RGB points over [-1, 1] whose colour zigzags (a kink at each), the opacity a ramp, as
        // ParaView writes a preset. Its integrals bend far more than a two-colour ramp's: at 128
        // nodes the worst segment misses by 7.8e-3 (the ramp's by 1.2e-5), at 512 by 3.4e-4; the
        // fit's estimate follows (8.2e-3, 5.4e-4), which is what lets a tolerance choose the size.
        let rgb: Vec<String> = (0..30).map(|k| {
            let x = -1.0 + 2.0 * k as f64 / 29.0;
            let c = |p: f64| 0.5 + 0.45 * ((k as f64 * p).sin());
            format!("{x},{},{},{}", c(1.3), c(2.1), c(0.7))
        }).collect();
        let json = format!(r#"[{{"Name":"zigzag","RGBPoints":[{}],"Points":[-1,0,0.5,0, 1,0.8,0.5,0]}}]"#, rgb.join(","));
        let path = std::path::Path::new("zigzag.json");
        let zigzag = TransferFunction::from_paraview_json_bytes(path, json.as_bytes(), (0.0, 1.0), 1.0, 0.2).unwrap();
        let probes: Vec<(f64, f64, f64)> = (0..400).map(|k| {
            let x = k as f64;
            ((x * 0.618).fract(), (x * 0.414 + 0.3).fract(), 0.5 * (x * 0.732).fract())
        }).collect();
        let mut last = f64::INFINITY;
        for scalar in [128, 512] {
            let table = PreintegrationTable::build(&zigzag, (0.0, 1.0), 0.5, TableSize { scalar, length: 64 }).unwrap();
            for &b in zigzag.breaks() {
                assert!(table.axis.nodes().contains(&(b as f32)), "control point {b} is not a node");
            }
            let worst = probes.iter().map(|&(a, b, l)| max_err(table.lookup(a as f32, b as f32, l as f32), exact(&zigzag, a, b, l))).fold(0.0, f64::max);
            let estimate = table.axis.estimated_miss;
            assert!(worst < 2.0 * estimate && estimate < 4.0 * worst, "{scalar} nodes: worst {worst:.2e}, estimated {estimate:.2e}");
            assert!(worst < last / 8.0, "{scalar} nodes: {worst:.2e} after {last:.2e}");
            last = worst;
        }
    }

    #[test]
    fn off_grid_error_shrinks_with_resolution_and_long_segments_split() {
        let t = tf();
        let probes: Vec<(f64, f64, f64)> = (0..200).map(|k| {
            let x = k as f64;
            (((x * 0.618).fract()), ((x * 0.414 + 0.3).fract()), 0.5 * ((x * 0.732).fract()))
        }).collect();
        let mut last = f64::INFINITY;
        for n in [16, 64, 256] {
            let table = PreintegrationTable::build(&t, (0.0, 1.0), 0.5, TableSize { scalar: n, length: n / 2 }).unwrap();
            let err = probes.iter().map(|&(a, b, l)| max_err(table.lookup(a as f32, b as f32, l as f32), exact(&t, a, b, l))).fold(0.0, f64::max);
            assert!(err < last / 2.0, "{n}: {err} vs {last}");
            last = err;
        }
        assert!(last < 0.01, "{last}");
        // A segment three times the table's range: split into pieces and composited.
        let table = PreintegrationTable::build(&t, (0.0, 1.0), 0.5, TableSize { scalar: 256, length: 128 }).unwrap();
        let got = table.lookup(0.1, 0.9, 1.5);
        assert!(max_err(got, exact(&t, 0.1, 0.9, 1.5)) < 0.01, "{got:?}");
    }

    /// The largest channel error over probe segments `(s_front, s_back, fraction of max_length)`.
    fn worst_probe(t: &TransferFunction, table: &PreintegrationTable, max_length: f64, fractions: &[f64]) -> f64 {
        let mut worst = 0.0f64;
        for k in 0..300 {
            let x = k as f64;
            let (a, b) = ((x * 0.618).fract(), (x * 0.414 + 0.3).fract());
            for &f in fractions {
                let l = f * max_length * (0.5 + 0.5 * (x * 0.732).fract());
                worst = worst.max(max_err(table.lookup(a as f32, b as f32, l as f32), exact(t, a, b, l)));
            }
        }
        worst
    }

    #[test]
    fn a_table_within_a_target_is_small_for_a_ramp_and_keeps_the_target_where_it_bends() {
        // The ramp needs a few dozen nodes and the fewest length entries; a step needs more nodes,
        // all near it, and keeps the same target on segments away from its corner.
        let ramp = TransferFunction::new(&[(0.0, [0.2, 0.3, 0.9]), (1.0, [0.9, 0.2, 0.1])], &[(0.0, 0.0), (1.0, 0.8)], 0.1).unwrap();
        let table = PreintegrationTable::build_within(&ramp, (0.0, 1.0), 0.5, 5e-4, 5e-4).unwrap();
        let (ns, nl) = (table.header.n_scalar, table.header.n_length);
        let worst = worst_probe(&ramp, &table, 0.5, &[0.05, 0.5, 1.0]);
        assert!(ns <= 48 && nl <= 17, "{ns} x {nl}");
        assert!(worst <= 1e-3 && table.axis.estimated_miss <= 5e-4 && table.length_miss.unwrap() <= 5e-4, "worst {worst:.2e}, {:?} {:?}", table.axis.estimated_miss, table.length_miss);
        let step = TransferFunction::new(&[(0.0, [0.2, 0.3, 0.9]), (1.0, [0.9, 0.2, 0.1])], &[(0.0, 0.0), (0.5, 0.0), (0.501, 1.0), (1.0, 1.0)], 0.1).unwrap();
        let fine = PreintegrationTable::build_within(&step, (0.0, 1.0), 0.5, 5e-4, 5e-4).unwrap();
        assert!(fine.header.n_scalar > ns, "{} nodes for the step", fine.header.n_scalar);
        let near = fine.axis.nodes().iter().filter(|&&s| (s - 0.5).abs() < 0.05).count();
        assert!(near * 4 > fine.axis.len(), "{near} of {} nodes within 0.05 of the step", fine.axis.len());
    }

    #[test]
    fn a_length_axis_spaced_by_depth_holds_segments_a_thousand_times_shorter_than_the_longest() {
        // Opacity 0.5 per 1/1000 of the longest length: the longest segments are ~700 optical depths
        // deep, the common ones below one. A uniform axis's first step holds every segment up to a
        // depth of 10; spaced by depth, the fit keeps its target from the shortest to the longest.
        let t = TransferFunction::new(&[(0.0, [0.2, 0.3, 0.9]), (0.5, [0.9, 0.9, 0.2]), (1.0, [0.9, 0.2, 0.1])], &[(0.0, 0.05), (1.0, 0.5)], 1e-3).unwrap();
        let fitted = PreintegrationTable::build_within(&t, (0.0, 1.0), 1.0, 5e-4, 5e-4).unwrap();
        assert!(fitted.header.length_warp > 0.0, "spaced by depth: {:?}", fitted.header);
        let uniform = PreintegrationTable::build(&t, (0.0, 1.0), 1.0, TableSize { scalar: fitted.header.n_scalar as usize, length: 129 }).unwrap();
        let fractions = [1e-4, 1e-3, 1e-2, 0.1, 1.0];
        let (f, u) = (worst_probe(&t, &fitted, 1.0, &fractions), worst_probe(&t, &uniform, 1.0, &fractions));
        assert!(f <= 1e-3 && u > 10.0 * f, "by depth {f:.2e} ({} entries), uniform {u:.2e} (129)", fitted.header.n_length);
    }

}

//! How a segment's colour and opacity are computed: the choice every method (ray casting, projection)
//! makes the same way, so their pictures differ only in geometry and order, never in optics.

use super::segment::{composite, integrate_segment, integrate_segment_far, Rgba};
use super::{PreintegrationTable, TransferFunction};

/// How a segment's colour and opacity are computed.
#[derive(Clone, Copy)]
pub enum Integrator<'a> {
    /// Pre-integrated: one trilinear lookup per segment.
    Table(&'a PreintegrationTable),
    /// Post-classification sampling, the classical baseline: `n` midpoint samples per segment.
    Samples { n: u32, tf: &'a TransferFunction },
    /// The exact integral in f64 (the reference).
    Exact(&'a TransferFunction),
}

impl Integrator<'_> {
    /// `segment` in f32 for the per-fragment loops: the table path without a round trip through f64.
    #[inline]
    pub fn segment_f32(&self, s0: f32, s1: f32, length: f32) -> [f32; 4] {
        match *self {
            Integrator::Table(table) => table.lookup(s0, s1, length),
            _ => {
                let c = self.segment(s0 as f64, s1 as f64, length as f64);
                [c[0] as f32, c[1] as f32, c[2] as f32, c[3] as f32]
            }
        }
    }

    /// `segment` and its far end's part (C_u, A_u: the emission and opacity weighted by the position
    /// along it, 0 at the front, 1 at the back), for a light that varies along the segment.
    #[inline(always)]
    pub fn segment_lit(&self, s0: f64, s1: f64, length: f64) -> (Rgba, Rgba) {
        match *self {
            Integrator::Table(table) => {
                let (a, b) = table.lookup_lit(s0 as f32, s1 as f32, length as f32);
                (a.map(|v| v as f64), b.map(|v| v as f64))
            }
            Integrator::Exact(tf) => integrate_segment_far(tf, s0, s1, length),
            Integrator::Samples { n, tf } => sampled_far(tf, n, s0, s1, length),
        }
    }

    /// The table lookup is inlined into the walks; the other two are long and stay out of line.
    #[inline(always)]
    pub fn segment(&self, s0: f64, s1: f64, length: f64) -> Rgba {
        match *self {
            Integrator::Table(table) => table.lookup(s0 as f32, s1 as f32, length as f32).map(|v| v as f64),
            Integrator::Exact(tf) => integrate_segment(tf, s0, s1, length),
            Integrator::Samples { n, tf } => sampled(tf, n, s0, s1, length),
        }
    }
}

/// `n` midpoint samples, composited front to back.
#[inline(never)]
fn sampled(tf: &TransferFunction, n: u32, s0: f64, s1: f64, length: f64) -> Rgba {
    let mut acc = [0.0; 4];
    let h = length / n as f64;
    for k in 0..n {
        let s = s0 + (s1 - s0) * (k as f64 + 0.5) / n as f64;
        let a = 1.0 - (-tf.extinction(s) * h).exp();
        let c = tf.color(s);
        composite(&mut acc, [c[0] * a, c[1] * a, c[2] * a, a]);
    }
    acc
}

/// `sampled` and its far end's part: each sample weighted by its position along the segment.
#[inline(never)]
fn sampled_far(tf: &TransferFunction, n: u32, s0: f64, s1: f64, length: f64) -> (Rgba, Rgba) {
    let (mut acc, mut far) = ([0.0; 4], [0.0; 4]);
    let h = length / n as f64;
    for k in 0..n {
        let u = (k as f64 + 0.5) / n as f64;
        let s = s0 + (s1 - s0) * u;
        let a = 1.0 - (-tf.extinction(s) * h).exp();
        let c = tf.color(s);
        let seg = [c[0] * a, c[1] * a, c[2] * a, a];
        let t = 1.0 - acc[3];
        for i in 0..4 {
            far[i] += t * seg[i] * u;
        }
        composite(&mut acc, seg);
    }
    (acc, far)
}

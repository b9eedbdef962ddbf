//! How a segment's colour and opacity are computed: the choice every method (ray casting, projection)
//! makes the same way, so their pictures differ only in geometry and order, never in optics.

use super::segment::{composite, integrate_segment, Rgba};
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

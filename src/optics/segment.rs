//! The optical model, written down once. Every method and backend integrates it the same way.
//!
//! Emission-absorption (Max 1995): along a ray, with extinction tau(s) and linear-RGB colour c(s) from the
//! transfer function, a segment of length L over which the scalar runs linearly from s0 to s1 contributes
//!
//!   alpha = 1 - exp(-D(L)),          D(t) = integral_0^t tau(s(u)) du
//!   C     = integral_0^L c(s(t)) tau(s(t)) exp(-D(t)) dt          (colour premultiplied by alpha)
//!
//! and segments composite front to back: C += (1 - A) C_seg, A += (1 - A) alpha_seg.
//!
//! `integrate_segment` evaluates these in f64 to round-off: it splits the segment where s crosses a
//! transfer-function control point (tau and c are linear between them, so D is an exact quadratic),
//! subdivides each piece until its optical depth is at most 1/2, and integrates the colour on each with
//! 8-point Gauss-Legendre, which is exact for the polynomial part and leaves a remainder of the exponential
//! below 1e-15. It is the ground truth the reference renderer uses and the pre-integration table samples.

use super::transfer_function::TransferFunction;

/// Premultiplied linear RGB and alpha.
pub type Rgba = [f64; 4];

/// Gauss-Legendre nodes on [0, 1] and weights (summing to 1), 8 points.
pub const GAUSS8: [(f64, f64); 8] = {
    const X: [f64; 4] = [0.183_434_642_495_649_8, 0.525_532_409_916_329, 0.796_666_477_413_626_7, 0.960_289_856_497_536_3];
    const W: [f64; 4] = [0.362_683_783_378_362, 0.313_706_645_877_887_3, 0.222_381_034_453_374_5, 0.101_228_536_290_376_3];
    [
        ((1.0 - X[3]) / 2.0, W[3] / 2.0),
        ((1.0 - X[2]) / 2.0, W[2] / 2.0),
        ((1.0 - X[1]) / 2.0, W[1] / 2.0),
        ((1.0 - X[0]) / 2.0, W[0] / 2.0),
        ((1.0 + X[0]) / 2.0, W[0] / 2.0),
        ((1.0 + X[1]) / 2.0, W[1] / 2.0),
        ((1.0 + X[2]) / 2.0, W[2] / 2.0),
        ((1.0 + X[3]) / 2.0, W[3] / 2.0),
    ]
};

/// The largest optical depth one Gauss piece may span.
pub const MAX_PIECE_DEPTH: f64 = 0.5;

/// Optical depth past which the rest of a segment is invisible: transmittance exp(-30) = 9e-14, below
/// f32 and far below 8-bit output. Integrals stop there, so an extreme opacity (a unit of 1e-6 of the
/// mesh) costs no more than an opaque one instead of millions of pieces.
pub const INVISIBLE_DEPTH: f64 = 30.0;

/// The pieces of [0, 1] (in the segment's parameter u) between control-point crossings of s0 -> s1.
pub fn control_pieces(tf: &TransferFunction, s0: f64, s1: f64, out: &mut Vec<f64>) {
    out.clear();
    out.push(0.0);
    if s0 != s1 {
        let (lo, hi) = (s0.min(s1), s0.max(s1));
        let inner = tf.breaks().iter().filter(|&&b| b > lo && b < hi).map(|&b| (b - s0) / (s1 - s0));
        if s1 > s0 {
            out.extend(inner);
        } else {
            let mut v: Vec<f64> = inner.collect();
            v.reverse();
            out.extend(v);
        }
    }
    out.push(1.0);
}

/// The mean of `f` (linear between control points, as colour and extinction are) along s0 -> s1:
/// the trapezoid rule on each control piece, exact.
fn piecewise_linear_mean<const N: usize>(tf: &TransferFunction, s0: f64, s1: f64, f: impl Fn(f64) -> [f64; N]) -> [f64; N] {
    let mut cuts = Vec::with_capacity(8);
    control_pieces(tf, s0, s1, &mut cuts);
    let s_at = |u: f64| s0 + (s1 - s0) * u;
    let mut sum = [0.0; N];
    for w in cuts.windows(2) {
        let (a, b) = (f(s_at(w[0])), f(s_at(w[1])));
        for k in 0..N {
            sum[k] += 0.5 * (a[k] + b[k]) * (w[1] - w[0]);
        }
    }
    sum
}

/// The colour's mean along s0 -> s1. It stands for the chromaticity of a segment with no
/// extinction at all, whose colour / opacity has no limit of its own: it is what the nearby
/// segments' chromaticity tends to as their opacity fades (an opacity ramp rising from zero), so a
/// table interpolating towards it keeps their colour.
pub fn mean_colour(tf: &TransferFunction, s0: f64, s1: f64) -> [f64; 3] {
    piecewise_linear_mean(tf, s0, s1, |s| tf.color(s))
}

/// The extinction's mean along s0 -> s1: a segment's optical depth per unit length.
pub fn mean_extinction(tf: &TransferFunction, s0: f64, s1: f64) -> f64 {
    piecewise_linear_mean(tf, s0, s1, |s| [tf.extinction(s)])[0]
}

/// alpha and premultiplied colour of one segment, to f64 round-off.
pub fn integrate_segment(tf: &TransferFunction, s0: f64, s1: f64, length: f64) -> Rgba {
    integrate_segment_with(tf, s0, s1, length, MAX_PIECE_DEPTH)
}

/// `integrate_segment` with Gauss pieces of optical depth at most `max_piece_depth` (for the
/// convergence test: the default is converged to round-off).
pub fn integrate_segment_with(tf: &TransferFunction, s0: f64, s1: f64, length: f64, max_piece_depth: f64) -> Rgba {
    let (rgb, _, alpha) = integrate_weighted(tf, s0, s1, length, max_piece_depth, |_| (1.0, 0.0));
    [rgb[0], rgb[1], rgb[2], alpha]
}

/// A segment's emission weighted along it: `weight(u)` (u from 0 at the front to 1 at the back)
/// gives (a, b); returns the integral of c tau exp(-D) a (premultiplied RGB), of tau exp(-D) b, and
/// the opacity. With a light that varies along the segment, a and b are the light its colour and
/// its highlight see (`optics::shading`).
pub fn integrate_weighted(tf: &TransferFunction, s0: f64, s1: f64, length: f64, max_piece_depth: f64, mut weight: impl FnMut(f64) -> (f64, f64)) -> ([f64; 3], f64, f64) {
    if length <= 0.0 {
        return ([0.0; 3], 0.0, 0.0);
    }
    let mut cuts = Vec::with_capacity(8);
    control_pieces(tf, s0, s1, &mut cuts);
    let s_at = |u: f64| s0 + (s1 - s0) * u;
    let mut rgb = [0.0f64; 3];
    let mut weighted_alpha = 0.0f64;
    let mut transmittance = 1.0f64;
    let invisible = (-INVISIBLE_DEPTH).exp();
    for w in cuts.windows(2) {
        let (ua, ub) = (w[0], w[1]);
        let (ta, tb) = (tf.extinction(s_at(ua)), tf.extinction(s_at(ub)));
        let depth = 0.5 * (ta + tb) * (ub - ua) * length;
        let n = (depth / max_piece_depth).ceil().max(1.0) as usize;
        for k in 0..n {
            if transmittance < invisible {
                // Everything behind is hidden: alpha is 1 to 1e-13, the colour complete to as much.
                return (rgb, weighted_alpha, 1.0 - transmittance);
            }
            let (pa, pb) = (ua + (ub - ua) * k as f64 / n as f64, ua + (ub - ua) * (k + 1) as f64 / n as f64);
            let (tau_a, tau_b) = (tf.extinction(s_at(pa)), tf.extinction(s_at(pb)));
            let h = (pb - pa) * length;
            // Optical depth from the sub-piece start, exact for linear tau: tau_a x + (tau_b - tau_a) x^2 / 2h.
            let depth_at = |x: f64| tau_a * x + (tau_b - tau_a) * x * x / (2.0 * h);
            for &(x, wgt) in &GAUSS8 {
                let u = pa + (pb - pa) * x;
                let tau = tau_a + (tau_b - tau_a) * x;
                let c = tf.color(s_at(u));
                let f = wgt * h * tau * (-depth_at(x * h)).exp() * transmittance;
                let (a, b) = weight(u);
                for i in 0..3 {
                    rgb[i] += c[i] * f * a;
                }
                weighted_alpha += f * b;
            }
            transmittance *= (-depth_at(h)).exp();
        }
    }
    (rgb, weighted_alpha, 1.0 - transmittance)
}

/// The segment and its far end's part (`PreintegrationTable::with_light_weights`), exactly:
/// premultiplied RGBA and (C_u, A_u).
pub fn integrate_segment_far(tf: &TransferFunction, s0: f64, s1: f64, length: f64) -> (Rgba, Rgba) {
    let (rgb, _, alpha) = integrate_weighted(tf, s0, s1, length, MAX_PIECE_DEPTH, |_| (1.0, 0.0));
    let (rgb_u, alpha_u, _) = integrate_weighted(tf, s0, s1, length, MAX_PIECE_DEPTH, |u| (u, u));
    ([rgb[0], rgb[1], rgb[2], alpha], [rgb_u[0], rgb_u[1], rgb_u[2], alpha_u])
}

/// Front-to-back "over": `acc` is in front of `seg`.
pub fn composite(acc: &mut Rgba, seg: Rgba) {
    let t = 1.0 - acc[3];
    for i in 0..4 {
        acc[i] += t * seg[i];
    }
}

/// A transfer function with structure (an opacity spike, a colour kink) for the optics tests.
#[cfg(test)]
pub(crate) fn test_tf() -> TransferFunction {
    TransferFunction::new(
        &[(0.0, [0.0, 0.2, 1.0]), (0.5, [1.0, 1.0, 1.0]), (1.0, [1.0, 0.1, 0.0])],
        &[(0.0, 0.0), (0.3, 0.9), (0.6, 0.1), (1.0, 0.7)],
        0.1,
    )
    .unwrap()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tf() -> TransferFunction {
        test_tf()
    }

    /// A plain midpoint Riemann sum with n steps: independent of the pieces and Gauss rule.
    fn riemann(tf: &TransferFunction, s0: f64, s1: f64, len: f64, n: usize) -> Rgba {
        let mut acc = [0.0; 4];
        for k in 0..n {
            let s = s0 + (s1 - s0) * (k as f64 + 0.5) / n as f64;
            let a = 1.0 - (-tf.extinction(s) * len / n as f64).exp();
            let c = tf.color(s);
            composite(&mut acc, [c[0] * a, c[1] * a, c[2] * a, a]);
        }
        acc
    }

    #[test]
    fn a_homogeneous_segment_matches_beer_lambert() {
        let t = TransferFunction::new(&[(0.0, [0.5, 0.5, 0.5])], &[(0.0, 0.4)], 1.0).unwrap();
        let tau = -(0.6f64).ln();
        for len in [0.0, 0.1, 1.0, 7.5] {
            let r = integrate_segment(&t, 0.3, 0.3, len);
            let alpha = 1.0 - (-tau * len).exp();
            assert!((r[3] - alpha).abs() < 1e-14, "{len}");
            assert!((r[0] - srgb(0.5) * alpha).abs() < 1e-14, "{len}");
        }
    }

    fn srgb(c: f64) -> f64 {
        super::super::transfer_function::srgb_to_linear(c)
    }

    #[test]
    fn riemann_sums_converge_to_the_exact_integral() {
        let t = tf();
        for (s0, s1, len) in [(0.0, 1.0, 0.3), (0.9, 0.05, 2.0), (0.31, 0.32, 0.01), (0.2, 0.8, 40.0)] {
            let exact = integrate_segment(&t, s0, s1, len);
            let mut last = f64::INFINITY;
            for n in [100, 1000, 10_000, 100_000] {
                let r = riemann(&t, s0, s1, len, n);
                let err = (0..4).map(|i| (r[i] - exact[i]).abs()).fold(0.0, f64::max);
                assert!(err < last || err < 1e-12, "({s0}, {s1}, {len}) n={n}: {err} after {last}");
                last = err;
            }
            assert!(last < 1e-6, "({s0}, {s1}, {len}): {last}");
        }
    }

    #[test]
    fn the_reference_integral_converges_as_its_pieces_shrink() {
        // An optically thick segment: coarse pieces are visibly off, then the error falls to round-off.
        let t = tf();
        let (s0, s1, len) = (0.05, 0.95, 30.0);
        let converged = integrate_segment_with(&t, s0, s1, len, 0.01);
        let errors: Vec<f64> = [256.0, 64.0, 16.0, 4.0, MAX_PIECE_DEPTH]
            .iter()
            .map(|&d| {
                let r = integrate_segment_with(&t, s0, s1, len, d);
                (0..4).map(|i| (r[i] - converged[i]).abs()).fold(0.0, f64::max)
            })
            .collect();
        assert!(errors[0] > 1e-4, "{errors:?}");
        // Down to round-off (about 1e-13 here, accumulated over the reference's thousands of pieces).
        assert!(errors.windows(2).all(|w| w[1] <= w[0] || w[1] < 1e-12), "{errors:?}");
        assert!(*errors.last().unwrap() < 1e-12, "the default piece depth is converged: {errors:?}");
    }

    #[test]
    fn splitting_a_segment_and_compositing_is_exact() {
        let t = tf();
        let whole = integrate_segment(&t, 0.1, 0.9, 1.7);
        let mut acc = integrate_segment(&t, 0.1, 0.4, 1.7 * 3.0 / 8.0);
        composite(&mut acc, integrate_segment(&t, 0.4, 0.9, 1.7 * 5.0 / 8.0));
        for i in 0..4 {
            assert!((acc[i] - whole[i]).abs() < 1e-14, "{i}: {acc:?} vs {whole:?}");
        }
    }
}

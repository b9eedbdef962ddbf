//! `ErrorBudget`: how a tolerance E (`--tolerance`: the largest per-channel error of a pixel's linear
//! premultiplied RGBA against the f64 reference) is shared between the two things a renderer
//! approximates:
//!
//! - **early termination** stops a ray at opacity 1 - E_stop. Everything behind is premultiplied by
//!   the transmittance left, so it leaves at most E_stop in any channel;
//! - **the pre-integration table** interpolates each segment's integral. Its scalar axes are fitted
//!   until no interval's midpoint misses by more than their share (`scalar_axis::refine`), its length
//!   axis has the fewest steps whose midpoints miss by no more than theirs
//!   (`preintegration::length_steps`).
//!
//! A pixel sums its segments' errors weighted by the transmittance in front of each, and a table's
//! misses scale with a segment's opacity, so the sum stays near the worst single segment's rather than
//! growing with the segment count; the table's shares are small against early termination's to leave
//! room for that sum. Measured on every fixture (`tests/tolerance.rs`): the largest pixel error is
//! below the tolerance at the default and at 1e-4.

use crate::{Error, Result};

/// One display level of 8-bit output: `tetvr render`'s default tolerance.
pub const DEFAULT_TOLERANCE: f64 = 1.0 / 255.0;

/// The early termination of the default tolerance: the low-level renderers' default
/// (`RaycastSettings`, `ProjectSettings`), as `tetvr render`'s.
pub const DEFAULT_EARLY_TERMINATION: f64 = 1.0 - EARLY_TERMINATION_SHARE * DEFAULT_TOLERANCE;

/// The smallest tolerance accepted: below it f32 arithmetic (about 1e-7 per operation over hundreds of
/// segments) is the larger error and no table could keep it.
pub const MIN_TOLERANCE: f64 = 1e-6;

/// The shares of the tolerance, in its units.
const EARLY_TERMINATION_SHARE: f64 = 0.75;
const SCALAR_SHARE: f64 = 0.125;
const LENGTH_SHARE: f64 = 0.125;

/// What a tolerance asks of each approximation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorBudget {
    pub tolerance: f64,
    /// The opacity at which a ray stops.
    pub early_termination: f64,
    /// The largest miss of one segment's RGBA the scalar axes may leave, and the length axis.
    pub scalar_miss: f64,
    pub length_miss: f64,
}

impl ErrorBudget {
    /// The budget of `tolerance`, or an error naming the accepted range.
    pub fn of(tolerance: f64) -> Result<ErrorBudget> {
        if !(MIN_TOLERANCE..=0.5).contains(&tolerance) {
            return Err(Error::Usage(format!("tolerance {tolerance}: give an error per channel from {MIN_TOLERANCE:e} to 0.5 (the default is 1/255 = {DEFAULT_TOLERANCE:.2e}, one 8-bit level)")));
        }
        Ok(ErrorBudget { tolerance, early_termination: 1.0 - EARLY_TERMINATION_SHARE * tolerance, scalar_miss: SCALAR_SHARE * tolerance, length_miss: LENGTH_SHARE * tolerance })
    }

    /// The budget's bound with the table's estimated misses and the threshold in use: what the
    /// colour left behind the threshold and the table's two misses add to.
    pub fn estimate(early_termination: f64, scalar_miss: f64, length_miss: f64) -> f64 {
        (1.0 - early_termination) + scalar_miss + length_miss
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shares_add_to_the_tolerance_and_absurd_ones_are_refused() {
        let b = ErrorBudget::of(DEFAULT_TOLERANCE).unwrap();
        let total = ErrorBudget::estimate(b.early_termination, b.scalar_miss, b.length_miss);
        assert!((total - DEFAULT_TOLERANCE).abs() < 1e-15, "{total}");
        assert!(b.early_termination > 0.99 && b.early_termination < 1.0);
        assert_eq!(b.early_termination, DEFAULT_EARLY_TERMINATION);
        for bad in [0.0, -1.0, 1e-9, 0.9, f64::NAN] {
            let e = ErrorBudget::of(bad).unwrap_err().to_string();
            assert!(e.contains("tolerance"), "{e}");
        }
    }
}

//! Run outputs that stream: the trajectory CSV ([`trajectory`]) and the
//! recording of sampled frames ([`recording`], JSON Lines), each written row
//! by row or frame by frame as the run produces them, so that nothing grows
//! in memory with the length of a run.
//!
//! Numbers are written at a fixed precision that means something for these
//! robots (a 5.5 cm body moving under 0.12 m/s) and no finer, with trailing
//! zeros dropped: see [`Precision`]. The summaries (`summary.json`,
//! `events.json`, a comparison's tables) are rounded by the unit of each
//! key: [`numbers`]. The group colours of every output: [`palette`].

pub mod numbers;
pub mod palette;
pub mod recording;
pub mod trajectory;

use crate::math::Real;
use std::fmt::Write as _;

/// Decimal places of each kind of value in the streamed outputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Precision {
    /// Positions and lengths, m: 4 (0.1 mm).
    pub position: usize,
    /// Angles (headings), rad: 3 (1 mrad).
    pub angle: usize,
    /// Forward speeds, m/s: 4 (0.1 mm/s).
    pub speed: usize,
    /// Turn rates, rad/s: 3 (1 mrad/s).
    pub turn_rate: usize,
    /// Times, s: 6 (1 µs; Δt is a multiple of it in every scenario).
    pub time: usize,
    /// Dimensionless ratios (order parameter, spacing CV, area ratio): 4.
    pub ratio: usize,
}

/// The precision of `trajectory.csv`, `recording.jsonl` and `timeseries.csv`.
pub const PRECISION: Precision = Precision {
    position: 4,
    angle: 3,
    speed: 4,
    turn_rate: 3,
    time: 6,
    ratio: 4,
};

/// Appends `x` with at most `decimals` decimal places (trailing zeros and a
/// bare point dropped, `-0` written `0`); a non-finite `x` appends `none`.
pub fn push_fixed(out: &mut String, x: Real, decimals: usize, none: &str) {
    if !x.is_finite() {
        out.push_str(none);
        return;
    }
    let start = out.len();
    let _ = write!(out, "{x:.decimals$}");
    if decimals > 0 {
        let kept = out[start..]
            .trim_end_matches('0')
            .trim_end_matches('.')
            .len();
        out.truncate(start + kept);
    }
    if &out[start..] == "-0" {
        out.truncate(start);
        out.push('0');
    }
}

/// `x` rounded to `decimals` decimal places (what [`push_fixed`] writes).
pub fn round_to(x: Real, decimals: usize) -> Real {
    let s = 10f64.powi(decimals as i32);
    (x * s).round() / s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixed(x: Real, d: usize) -> String {
        let mut s = String::new();
        push_fixed(&mut s, x, d, "null");
        s
    }

    #[test]
    fn fixed_numbers_are_short_and_exact() {
        assert_eq!(fixed(1.23456789, 4), "1.2346");
        assert_eq!(fixed(0.1, 4), "0.1");
        assert_eq!(fixed(100.0, 4), "100");
        assert_eq!(fixed(-0.00001, 4), "0");
        assert_eq!(fixed(-2.6, 0), "-3");
        assert_eq!(fixed(12.0, 0), "12");
        assert_eq!(fixed(Real::NAN, 3), "null");
        assert_eq!(fixed(Real::INFINITY, 3), "null");
        for x in [0.72247162, -1.23456789, 9.73260001, 1e-5, 123.456789] {
            let back: Real = fixed(x, 4).parse().unwrap();
            assert_eq!(back, round_to(x, 4), "{x}");
            assert!((back - x).abs() <= 0.5e-4 + 1e-12);
        }
    }
}

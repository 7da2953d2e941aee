//! Binomial proportions: the Wilson score interval, and how a proportion is printed.

use serde::Serialize;

/// Two-sided 95% normal quantile, `Phi^-1(0.975)`.
pub const Z_95: f64 = 1.959_963_984_540_054;

/// A closed interval `[lo, hi]` of a proportion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Interval {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

impl Default for Interval {
    /// Nothing is known: [0, 1].
    fn default() -> Self {
        Interval { lo: 0.0, hi: 1.0 }
    }
}

/// Wilson score interval for `successes` out of `trials` at normal quantile `z`.
///
/// Chosen over the Wald interval because it stays inside [0, 1] and keeps its coverage near 0%
/// and 100% accuracy, where most of our cells are. With no trials the interval is [0, 1]
/// (nothing is known).
pub fn wilson_interval_z(successes: usize, trials: usize, z: f64) -> Interval {
    if trials == 0 {
        return Interval::default();
    }
    let n = trials as f64;
    let p = successes.min(trials) as f64 / n;
    let z2 = z * z;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / denom;
    // At 0 or all successes the bound is exactly 0 or 1; rounding must not move it inside.
    let lo = if successes == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if successes >= trials {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    Interval { lo, hi }
}

/// Wilson 95% interval (see [`wilson_interval_z`]).
pub fn wilson_interval(successes: usize, trials: usize) -> Interval {
    wilson_interval_z(successes, trials, Z_95)
}

/// `num / den`, 0 for no trials (a proportion of nothing prints as 0, never NaN).
pub fn ratio(num: usize, den: usize) -> f64 {
    if den == 0 {
        0.0
    } else {
        num as f64 / den as f64
    }
}

/// A proportion printed as a percentage: `format!("{:5.1}", Pct(0.9731))` is `" 97.3"`. Width
/// and precision apply to the percentage, so every table formats a proportion one way.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pct(pub f64);

impl std::fmt::Display for Pct {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Display::fmt(&(100.0 * self.0), f)
    }
}

/// An interval printed as percentages, `[lo, hi]`, each with the formatter's precision
/// (`format!("{:.1}", PctInterval(ci))` is `"[95.7, 97.9]"`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PctInterval(pub Interval);

impl std::fmt::Display for PctInterval {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let p = f.precision().unwrap_or(1);
        write!(f, "[{:.p$}, {:.p$}]", Pct(self.0.lo), Pct(self.0.hi))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The helpers print what the hand-written `100.0 *` formats printed.
    #[test]
    fn percentages_keep_width_and_precision() {
        assert_eq!(format!("{:5.1}", Pct(0.9731)), format!("{:5.1}", 97.31));
        assert_eq!(format!("{:.0}", Pct(0.68)), "68");
        let ci = Interval {
            lo: 0.957,
            hi: 0.979,
        };
        assert_eq!(format!("{:.1}", PctInterval(ci)), "[95.7, 97.9]");
        assert_eq!(format!("{}", PctInterval(ci)), "[95.7, 97.9]");
        assert_eq!(ratio(1, 0), 0.0);
    }
}

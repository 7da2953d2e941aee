//! A continuous estimate from the neighbours that voted the answer: their median, with an
//! interval of their range about it scaled by the library's widening factor (calibrated on
//! validation wakes so that the nominal 90% interval covers the truth 90% of the time).

use crate::config::K_MAX;

/// A value with its nominal 90% interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Median of the neighbours.
    pub value: f32,
    /// Lower end.
    pub lo: f32,
    /// Upper end.
    pub hi: f32,
}

impl Estimate {
    /// Whether `truth` is inside the interval.
    pub fn covers(&self, truth: f32) -> bool {
        self.lo <= truth && truth <= self.hi
    }
}

/// The median of `values` (at most [`K_MAX`] used) and the interval
/// `[median - widen (median - min), median + widen (max - median)]`.
pub fn estimate(values: &[f32], widen: f32) -> Estimate {
    let mut sorted = [0.0f32; K_MAX];
    let n = values.len().min(K_MAX);
    // Insertion sort through `get`, so that no index can panic.
    for (i, &v) in values.iter().take(n).enumerate() {
        let mut p = i;
        while let Some(&prev) = p.checked_sub(1).and_then(|q| sorted.get(q)) {
            if prev.partial_cmp(&v) != Some(core::cmp::Ordering::Greater) {
                break;
            }
            if let Some(slot) = sorted.get_mut(p) {
                *slot = prev;
            }
            p -= 1;
        }
        if let Some(slot) = sorted.get_mut(p) {
            *slot = v;
        }
    }
    if n == 0 {
        return Estimate {
            value: 0.0,
            lo: 0.0,
            hi: 0.0,
        };
    }
    let value = if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    };
    Estimate {
        value,
        lo: value - widen * (value - sorted[0]),
        hi: value + widen * (sorted[n - 1] - value),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_and_widened_range() {
        let e = estimate(&[3.0, 1.0, 2.0, 10.0, 4.0], 1.5);
        assert_eq!(e.value, 3.0);
        assert_eq!((e.lo, e.hi), (3.0 - 1.5 * 2.0, 3.0 + 1.5 * 7.0));
        let e = estimate(&[2.0, 1.0], 1.0);
        assert_eq!((e.value, e.lo, e.hi), (1.5, 1.0, 2.0));
        assert!(e.covers(1.0) && !e.covers(2.5));
        assert_eq!(estimate(&[], 1.0).value, 0.0);
    }
}

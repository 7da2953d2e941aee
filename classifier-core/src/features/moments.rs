//! Order-independent statistics of a window's samples: mean, standard deviation, skewness,
//! kurtosis, min and max, in a fixed summation order so that every target gets the same bits.

use crate::config::WINDOW_LEN;

/// Order-independent statistics of a window's samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Moments {
    /// Mean.
    pub mean: f32,
    /// Standard deviation (population, 1/N).
    pub std: f32,
    /// Third standardized moment; 0 for a constant window.
    pub skewness: f32,
    /// Fourth standardized moment (3 for a Gaussian signal); 0 for a constant window.
    pub kurtosis: f32,
    /// Smallest sample.
    pub min: f32,
    /// Largest sample.
    pub max: f32,
}

/// Mean, standard deviation, skewness, kurtosis, min and max of `window`. Sample `i` always goes
/// to partial sum `i % LANES` (a fixed order, so every target gets the same bits; independent
/// partial sums also vectorize on the host and cut rounding error).
pub fn moments(window: &[f32]) -> Moments {
    moments_about(window, crate::spectrum::mean(window))
}

/// [`moments`] with the mean already known (the spectrum computes it first; same bits).
pub(crate) fn moments_about(window: &[f32], mean: f32) -> Moments {
    const L: usize = crate::spectrum::LANES;
    let Lanes { a2, a3, a4, lo, hi } = lane_sums(window, mean);
    let (min, max) = fold_extremes(&lo, &hi);
    if window.is_empty() {
        return Moments::default();
    }
    let sum = |a: [f32; L]| a.iter().fold(0.0f32, |s, &x| s + x);
    let n = window.len() as f32;
    let (m2, m3, m4) = (sum(a2) / n, sum(a3) / n, sum(a4) / n);
    let base = Moments {
        mean,
        min,
        max,
        ..Moments::default()
    };
    if m2.is_nan() || m2 <= 0.0 || m2.is_infinite() {
        return base;
    }
    let std = crate::math::sqrtf(m2);
    let (skewness, kurtosis) = (m3 / (m2 * std), m4 / (m2 * m2));
    if skewness.is_finite() && kurtosis.is_finite() {
        return Moments {
            std,
            skewness,
            kurtosis,
            ..base
        };
    }
    // The raw third and fourth moments under- or overflowed in f32 (|U'| below ~1e-10 or above
    // ~1e9): redo the shape statistics on deviations scaled by the largest one, which cannot.
    // Only this rare path pays the second pass, so ordinary windows keep their exact bits (the
    // committed libraries and golden files depend on them).
    let (skewness, kurtosis) = scaled_shape(window, mean, (max - mean).max(mean - min));
    Moments {
        std,
        skewness,
        kurtosis,
        ..base
    }
}

/// Per-lane partial sums of `d^2, d^3, d^4` (`d = x - mean`) and per-lane min and max, sample
/// `i` in lane `i % LANES`, each lane accumulated in sample order.
struct Lanes {
    a2: [f32; crate::spectrum::LANES],
    a3: [f32; crate::spectrum::LANES],
    a4: [f32; crate::spectrum::LANES],
    lo: [f32; crate::spectrum::LANES],
    hi: [f32; crate::spectrum::LANES],
}

/// The host walks the window once with all lanes side by side (they vectorize), then once more
/// for min and max (folded into one loop, the 40 accumulators spill).
#[cfg(not(target_arch = "arm"))]
fn lane_sums(window: &[f32], mean: f32) -> Lanes {
    lane_sums_side_by_side(window, mean)
}

#[cfg(target_arch = "arm")]
fn lane_sums(window: &[f32], mean: f32) -> Lanes {
    lane_sums_strided(window, mean)
}

#[cfg(any(test, not(target_arch = "arm")))]
fn lane_sums_side_by_side(window: &[f32], mean: f32) -> Lanes {
    const L: usize = crate::spectrum::LANES;
    let (mut a2, mut a3, mut a4) = ([0.0f32; L], [0.0f32; L], [0.0f32; L]);
    let (chunks, tail) = window.as_chunks::<L>();
    for c in chunks {
        for l in 0..L {
            let d = c[l] - mean;
            let d2 = d * d;
            a2[l] += d2;
            a3[l] += d2 * d;
            a4[l] += d2 * d2;
        }
    }
    for (l, &x) in tail.iter().enumerate() {
        let l = l % L; // a no-op (the remainder is shorter than a chunk) that drops bounds checks
        let d = x - mean;
        let d2 = d * d;
        a2[l] += d2;
        a3[l] += d2 * d;
        a4[l] += d2 * d2;
    }
    let (lo, hi) = lane_extremes(window);
    Lanes { a2, a3, a4, lo, hi }
}

/// Per-lane min and max, each lane compared in sample order.
#[cfg(any(test, not(target_arch = "arm")))]
fn lane_extremes(window: &[f32]) -> ([f32; crate::spectrum::LANES], [f32; crate::spectrum::LANES]) {
    const L: usize = crate::spectrum::LANES;
    let (chunks, tail) = window.as_chunks::<L>();
    let (mut lo, mut hi) = ([f32::INFINITY; L], [f32::NEG_INFINITY; L]);
    for c in chunks {
        for l in 0..L {
            lo[l] = crate::math::min(lo[l], c[l]);
            hi[l] = crate::math::max(hi[l], c[l]);
        }
    }
    for (l, &x) in tail.iter().enumerate() {
        let l = l % L;
        lo[l] = crate::math::min(lo[l], x);
        hi[l] = crate::math::max(hi[l], x);
    }
    (lo, hi)
}

/// The window's min and max from the lanes' (the first lane's on a tie).
fn fold_extremes(lo: &[f32], hi: &[f32]) -> (f32, f32) {
    let min = lo
        .iter()
        .fold(f32::INFINITY, |m, &x| if x < m { x } else { m });
    let max = hi
        .iter()
        .fold(f32::NEG_INFINITY, |m, &x| if x > m { x } else { m });
    (min, max)
}

/// The Cortex-M4F has no vectors and 32 single-precision registers: eight lanes side by side
/// (40 accumulators) spill on every sample. Two lanes at a time (a strided walk that loads two
/// adjacent samples at once) do the same additions in the same order per lane, so the bits are
/// those of the host form above (the host/MCU parity test compares them).
///
/// A float comparison costs four instructions here (no `VMINNM`: compare, move the flags,
/// conditional move), so comparing every sample with the lane's min and max would cost more
/// than its sums. Instead the walk keeps the window's range so far (over all lanes: only the
/// window's min and max are used, so a lane need not start from nothing), the centre `c` of
/// `[lo - mean, hi - mean]` and a
/// radius `r` no larger than the distance from `c` to either end, and a sample goes to the exact
/// min/max update only if `|d - c| >= r` (`d = x - mean`, computed for the sums anyway). Rounding
/// is monotone, so a sample above `hi` has `d >= hi - mean` and `d - c >= (hi - mean) - c >= r`
/// (and symmetrically below `lo`): every sample that would change `lo` or `hi` takes the exact
/// path, and the others would leave them unchanged, so `lo` and `hi` are bit for bit those of
/// comparing every sample. Only new extremes (a few dozen per window) pay for the update. The
/// result goes to lane 0 (the others keep no range), so the fold gives the host's min and max
/// (a zero extreme is resolved below). A first,
/// free filter on `d^2` (computed for the sums) lets samples nearer the mean than both ends
/// skip even that test.
/// (The tests compare this form with the host's on the host.)
#[cfg(any(test, target_arch = "arm"))]
/// One lane's partial sums of the strided walk.
#[derive(Clone, Copy)]
struct Lane {
    a2: f32,
    a3: f32,
    a4: f32,
}
#[cfg(any(test, target_arch = "arm"))]
/// The window's range so far (all lanes), with the filter derived from it.
#[derive(Clone, Copy)]
struct Range {
    lo: f32,
    hi: f32,
    /// Centre and radius of the window of deviations that cannot change `lo` or `hi`.
    c: f32,
    r: f32,
    /// The squared deviation below which a sample is nearer the mean than either end.
    r2: f32,
}
#[cfg(any(test, target_arch = "arm"))]
impl Lane {
    #[inline(always)]
    fn add(&mut self, range: &mut Range, x: f32, mean: f32) {
        let d = x - mean;
        let d2 = d * d;
        self.a2 += d2;
        self.a3 += d2 * d;
        self.a4 += d2 * d2;
        // Two filters, the first free (d2 is needed anyway): a sample nearer the mean than
        // the nearer end of the range cannot be outside it. Not `>=`: a NaN (from a NaN
        // mean) takes the exact path.
        let near = d2 < range.r2;
        if !near {
            let inside = libm::fabsf(d - range.c) < range.r;
            if !inside {
                *range = range.extremes(x, mean);
            }
        }
    }
}
#[cfg(any(test, target_arch = "arm"))]
impl Range {
    /// Out of line: a few dozen samples per window get here, and its eight inlined copies
    /// cost ~150 B of flash.
    #[inline(never)]
    fn extremes(mut self, x: f32, mean: f32) -> Self {
        self.lo = crate::math::min(self.lo, x);
        self.hi = crate::math::max(self.hi, x);
        let (dlo, dhi) = (self.lo - mean, self.hi - mean);
        // In [dlo, dhi] (doubling and halving are exact) unless dlo + dhi overflows.
        let c = (dlo + dhi) * 0.5;
        let (el, eh) = (dlo - c, dhi - c);
        self.c = c;
        // -inf (every sample takes the exact path) when c is not between the ends (an
        // overflow) or they are not both numbers yet.
        self.r = if el <= 0.0 && eh >= 0.0 {
            crate::math::min(eh, -el)
        } else {
            f32::NEG_INFINITY
        };
        // With dlo <= 0 <= dhi, a sample above hi has d >= dhi >= 0 and d^2 >= dhi^2
        // (below lo: |d| >= |dlo|), squares being monotone in |d| after rounding too.
        self.r2 = if dlo <= 0.0 && dhi >= 0.0 {
            crate::math::min(dhi * dhi, dlo * dlo)
        } else {
            f32::NEG_INFINITY
        };
        self
    }
}

#[cfg(any(test, target_arch = "arm"))]
fn lane_sums_strided(window: &[f32], mean: f32) -> Lanes {
    const L: usize = crate::spectrum::LANES;
    let mut lanes = Lanes {
        a2: [0.0; L],
        a3: [0.0; L],
        a4: [0.0; L],
        lo: [f32::INFINITY; L],
        hi: [f32::NEG_INFINITY; L],
    };
    let mut range = Range {
        lo: f32::INFINITY,
        hi: f32::NEG_INFINITY,
        c: 0.0,
        r: f32::NEG_INFINITY,
        r2: f32::NEG_INFINITY,
    };
    let (chunks, tail) = window.as_chunks::<L>();
    for l in (0..L).step_by(2) {
        let start = Lane {
            a2: 0.0,
            a3: 0.0,
            a4: 0.0,
        };
        let (mut even, mut odd) = (start, start);
        let range = &mut range;
        // Two chunks per step: half the loop overhead.
        let (pairs, rest) = chunks.as_chunks::<2>();
        for [c0, c1] in pairs {
            // `& (L - 1)`: no-ops (l + 1 < L) that drop the bounds checks.
            even.add(range, c0[l & (L - 1)], mean);
            odd.add(range, c0[(l + 1) & (L - 1)], mean);
            even.add(range, c1[l & (L - 1)], mean);
            odd.add(range, c1[(l + 1) & (L - 1)], mean);
        }
        for c in rest {
            even.add(range, c[l & (L - 1)], mean);
            odd.add(range, c[(l + 1) & (L - 1)], mean);
        }
        if let Some(&x) = tail.get(l) {
            even.add(range, x, mean);
        }
        if let Some(&x) = tail.get(l + 1) {
            odd.add(range, x, mean);
        }
        for (i, lane) in [(l, even), (l + 1, odd)] {
            let i = i & (L - 1);
            lanes.a2[i] = lane.a2;
            lanes.a3[i] = lane.a3;
            lanes.a4[i] = lane.a4;
        }
    }
    (lanes.lo[0], lanes.hi[0]) = (range.lo, range.hi);
    if range.lo == 0.0 || range.hi == 0.0 {
        let zero = first_zero_in_lane_order(window).unwrap_or(0.0);
        if range.lo == 0.0 {
            lanes.lo[0] = zero;
        }
        if range.hi == 0.0 {
            lanes.hi[0] = zero;
        }
    }
    lanes
}

/// The first zero sample in lane order (lane 0's samples, then lane 1's, ...). Any extreme but
/// zero has one bit pattern, which the fold of the lanes also finds. A zero extreme has two (+0,
/// -0): the lanes' compares keep the first zero of a lane and the fold the first such lane, so
/// the strided walk's zero extreme is this one; only a window whose extreme is exactly zero pays
/// the search.
#[cfg(any(test, target_arch = "arm"))]
fn first_zero_in_lane_order(window: &[f32]) -> Option<f32> {
    const L: usize = crate::spectrum::LANES;
    for l in 0..L {
        let mut i = l;
        while let Some(&x) = window.get(i) {
            if x == 0.0 {
                return Some(x);
            }
            i += L;
        }
    }
    None
}

/// Skewness and kurtosis from deviations divided by `spread` (the largest |x - mean|), so the
/// moments lie in [0, 1] whatever the signal's magnitude. `(0, 0)` if `spread` is not usable.
fn scaled_shape(window: &[f32], mean: f32, spread: f32) -> (f32, f32) {
    if !(spread.is_finite() && spread > 0.0) {
        return (0.0, 0.0);
    }
    let inv = 1.0 / spread;
    let (mut s2, mut s3, mut s4) = (0.0f32, 0.0f32, 0.0f32);
    for &x in window {
        let e = (x - mean) * inv;
        let e2 = e * e;
        s2 += e2;
        s3 += e2 * e;
        s4 += e2 * e2;
    }
    let n = window.len() as f32;
    let (m2, m3, m4) = (s2 / n, s3 / n, s4 / n);
    if m2.is_nan() || m2 <= 0.0 {
        return (0.0, 0.0);
    }
    (m3 / (m2 * crate::math::sqrtf(m2)), m4 / (m2 * m2))
}

/// The statistic of the vK/rvK sign rule: the skewness of U' over the window.
pub fn sign_statistic(window: &[f32; WINDOW_LEN]) -> f32 {
    moments(window).skewness
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The MCU's strided lane sums (with the skipped min/max comparisons) against the host's,
    /// bit for bit: every lane's sums, and the window's min and max, including zero signs and
    /// ties.
    #[test]
    fn strided_lane_sums_equal_the_host_form() {
        fn same(a: f32, b: f32) -> bool {
            a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
        }
        let check = |w: &[f32], mean: f32, what: &str| {
            let (a, b) = (lane_sums_side_by_side(w, mean), lane_sums_strided(w, mean));
            for (name, x, y) in [("a2", a.a2, b.a2), ("a3", a.a3, b.a3), ("a4", a.a4, b.a4)] {
                for l in 0..x.len() {
                    assert!(same(x[l], y[l]), "{what}: {name}[{l}] {} vs {}", x[l], y[l]);
                }
            }
            let (x, y) = (fold_extremes(&a.lo, &a.hi), fold_extremes(&b.lo, &b.hi));
            assert!(same(x.0, y.0), "{what}: min {} vs {}", x.0, y.0);
            assert!(same(x.1, y.1), "{what}: max {} vs {}", x.1, y.1);
        };
        let mut rng = ChaCha8Rng::seed_from_u64(77);
        for round in 0..300 {
            let len = match round % 4 {
                0 => 4096,
                1 => rng.random_range(0..64),
                _ => rng.random_range(0..600),
            };
            let scale = 10f32.powi(rng.random_range(-40..38));
            let offset = scale * rng.random_range(-3.0..3.0f32);
            let kind = rng.random_range(0..7);
            let w: Vec<f32> = (0..len)
                .map(|i| match kind {
                    // Few distinct values: ties everywhere, zeros of both signs.
                    0 => [0.0, -0.0, 1.0, -1.0][rng.random_range(0..4)] * scale,
                    // A drifting signal: new extremes all along.
                    1 => offset + scale * (i as f32 * 0.01 + rng.random_range(-0.5..0.5)),
                    2 => offset + scale * ((i as f32 * 0.37).sin() + rng.random_range(-0.1..0.1)),
                    3 => [f32::MAX, -f32::MAX, 0.0][rng.random_range(0..3)],
                    // Zero extremes of both signs: which zero is the min (max) depends on
                    // where they lie.
                    5 => [0.0, -0.0, 1.0, 2.0][rng.random_range(0..4)] * scale,
                    6 => [0.0, -0.0, -1.0, -0.5][rng.random_range(0..4)] * scale,
                    _ => offset + scale * rng.random_range(-1.0..1.0f32),
                })
                .collect();
            let mean = crate::spectrum::mean(&w);
            check(&w, mean, &format!("round {round} (kind {kind}, n {len})"));
            // Means that are not the samples' own (the function takes any), and a NaN mean.
            check(&w, offset, &format!("round {round}, offset mean"));
            check(&w, f32::NAN, &format!("round {round}, NaN mean"));
        }
        // Non-finite samples.
        let mut w = vec![1.0f32; 100];
        w[7] = f32::INFINITY;
        w[50] = f32::NAN;
        w[60] = f32::NEG_INFINITY;
        check(&w, 0.5, "non-finite samples");
    }

    #[test]
    fn moments_of_known_signals() {
        // Two-level signal with P(high) = 1/4: skewness (1 - 2p)/sqrt(p(1-p)) = 2/sqrt(3).
        let mut w = [0.0f32; 4096];
        for (i, x) in w.iter_mut().enumerate() {
            *x = if i % 4 == 0 { 1.0 } else { 0.0 };
        }
        let m = moments(&w);
        assert!((m.mean - 0.25).abs() < 1e-6);
        assert!((m.std - (0.1875f32).sqrt()).abs() < 1e-6);
        assert!((m.skewness - 2.0 / 3f32.sqrt()).abs() < 1e-5);
        // kurtosis of a Bernoulli(p): (1 - 6p(1-p)) / (p(1-p)) + 3
        assert!((m.kurtosis - ((1.0 - 6.0 * 0.1875) / 0.1875 + 3.0)).abs() < 1e-4);
        let neg: [f32; 4096] = core::array::from_fn(|i| -w[i]);
        assert_eq!(moments(&neg).skewness, -m.skewness);
        assert_eq!(
            moments(&[2.0; 64]),
            Moments {
                mean: 2.0,
                min: 2.0,
                max: 2.0,
                ..Moments::default()
            }
        );
    }

    #[test]
    fn shape_statistics_do_not_depend_on_magnitude() {
        // Found by fuzzing: at 1e-12 the raw m2^2 and m4 underflow to 0 in f32, at 1e12 they
        // overflow; both gave NaN kurtosis, which the kNN then turned into a label.
        let mut w = [0.0f32; 4096];
        for (i, x) in w.iter_mut().enumerate() {
            *x = if i % 4 == 0 { 1.0 } else { 0.0 };
        }
        let unit = moments(&w);
        for scale in [1e-12f32, 1e-9, 1e9, 1e12] {
            let scaled: [f32; 4096] = core::array::from_fn(|i| w[i] * scale);
            let m = moments(&scaled);
            assert!(
                (m.skewness - unit.skewness).abs() < 1e-3,
                "skewness {} at scale {scale}",
                m.skewness
            );
            assert!(
                (m.kurtosis - unit.kurtosis).abs() < 1e-2,
                "kurtosis {} at scale {scale}",
                m.kurtosis
            );
        }
    }
}

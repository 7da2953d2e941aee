//! Least-squares Gaussian fit of the amplitude spectrum (conventions §9).
//!
//! Model `F(f) = a exp(-(f - mu)^2 / (2 sigma^2))` over the bins `0 < f_k <= f_max`.
//!
//! - **Start**: the log of a Gaussian is a parabola, so a parabola through the log-amplitudes of
//!   the peak bin and its two neighbours gives (mu, a, sigma) exactly for a clean Gaussian and a
//!   good guess otherwise. If the three points are not concave (a plateau) the start falls back
//!   to the peak bin and its half-maximum width.
//! - **Refinement**: Levenberg–Marquardt on the 3x3 normal equations (nalgebra `Matrix3`,
//!   Cholesky), with Marquardt's diagonal scaling and projection onto the bounds
//!   `df/4 <= mu <= f_max`, `a > 0`, `df/4 <= sigma <= f_max`. Bins more than
//!   `sqrt(2 * TAIL)` sigmas from mu contribute their squared amplitude to the cost without an
//!   `exp` call: there the model is below 1e-26 a, far under f32 resolution, and skipping them
//!   makes a narrow peak cost a few dozen `exp`s per iteration instead of 204. Those tail bins
//!   form a prefix and a suffix of the band, found by bisection, so a pass adds their squares
//!   in a plain loop (same sums, same order) instead of testing each one.
//! - **Termination**: relative parameter step below 1e-6, relative cost decrease below 1e-9, or
//!   no damping up to 1e8 finds a decrease (a minimum at f32 resolution). A failed trial raises
//!   the damping 4x; a success lowers it 3x.
//!
//! All arithmetic is f32 in a fixed order with libm functions, so host and Cortex-M4F agree bit
//! for bit.

use nalgebra::{Matrix3, Vector3};

use crate::config::FIT_MAX_ITER;

/// `exp(-TAIL)` is treated as zero.
const TAIL: f32 = 60.0;
/// Fewest bins a fit is attempted on (three parameters).
const MIN_BINS: usize = 4;
/// The band is "flat" when its amplitudes vary by less than this fraction of the peak.
const FLAT_VARIATION: f32 = 1e-3;

/// Fitted Gaussian `a exp(-(f - mu)^2 / (2 sigma^2))`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GaussianFit {
    /// Centre frequency.
    pub mu: f32,
    /// Peak amplitude.
    pub a: f32,
    /// Width (standard deviation), in frequency units.
    pub sigma: f32,
    /// Root-mean-square residual over the fitted bins.
    pub rms_residual: f32,
    /// Levenberg–Marquardt iterations used.
    pub iterations: u8,
}

impl GaussianFit {
    /// The fitted curve at frequency `f` (for plots and residuals).
    pub fn eval(&self, f: f32) -> f32 {
        let z = (f - self.mu) / self.sigma;
        self.a * libm::expf(-0.5 * z * z)
    }
}

/// Why no Gaussian could be fitted. The fit never returns NaN and never panics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FitError {
    /// An amplitude in the band (or `df`, `f_max`) is NaN or infinite.
    NonFinite,
    /// Every amplitude in the band is zero: the window carries no signal.
    Silent,
    /// The band has no shape (amplitudes within 0.1 % of each other, e.g. a single-sample spike
    /// in the window, whose spectrum is white).
    Flat,
    /// The data do not determine a Gaussian; `reason` says how.
    Degenerate {
        /// Short human-readable reason.
        reason: &'static str,
    },
    /// The iteration limit was reached while the cost was still decreasing.
    NotConverged,
}

impl core::fmt::Display for FitError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            FitError::NonFinite => f.write_str("spectrum contains NaN or infinity"),
            FitError::Silent => f.write_str("spectrum is zero in the fit band (no signal)"),
            FitError::Flat => f.write_str("spectrum is flat in the fit band (no peak to fit)"),
            FitError::Degenerate { reason } => write!(f, "Gaussian fit is degenerate: {reason}"),
            FitError::NotConverged => f.write_str("Gaussian fit did not converge"),
        }
    }
}

impl core::error::Error for FitError {}

#[derive(Clone, Copy)]
struct Bounds {
    lo: [f32; 3],
    hi: [f32; 3],
}

impl Bounds {
    fn clamp(&self, p: [f32; 3]) -> [f32; 3] {
        let mut out = p;
        for i in 0..3 {
            // Not f32::clamp, which panics on an inverted range; NaN stays NaN (and the trial is
            // then rejected as non-finite).
            out[i] = if p[i].is_nan() {
                p[i]
            } else {
                p[i].max(self.lo[i]).min(self.hi[i])
            };
        }
        out
    }
}

/// Fits bins `1..=floor(f_max / df)` of `amplitudes`, where `amplitudes[k]` is the amplitude at
/// `f_k = k df` (index 0, DC, is never used). The band is clamped to the slice.
pub fn fit_gaussian(amplitudes: &[f32], df: f32, f_max: f32) -> Result<GaussianFit, FitError> {
    if !(df.is_finite() && df > 0.0 && f_max.is_finite()) {
        return Err(FitError::NonFinite);
    }
    let last = crate::spectrum::last_bin_at(f_max / df).min(amplitudes.len().saturating_sub(1));
    if last < MIN_BINS {
        return Err(FitError::Degenerate {
            reason: "fewer than 4 bins in the fit band",
        });
    }
    let Some(band) = amplitudes.get(1..=last) else {
        return Err(FitError::Degenerate {
            reason: "fewer than 4 bins in the fit band",
        });
    };
    // First maximum: deterministic when two bins tie. One pass also screens the band: `0 a`
    // is NaN exactly for a NaN or infinite `a`, and a negative amplitude makes `min` negative.
    let (mut peak, mut max, mut min, mut screen) = (0usize, band[0], band[0], 0.0f32);
    for (i, &a) in band.iter().enumerate() {
        if a > max {
            max = a;
            peak = i;
        }
        min = crate::math::min(min, a);
        screen += 0.0 * a;
    }
    if screen.is_nan() {
        return Err(FitError::NonFinite);
    }
    if min < 0.0 {
        return Err(FitError::Degenerate {
            reason: "negative amplitude",
        });
    }
    if max == 0.0 {
        return Err(FitError::Silent);
    }
    if max - min <= FLAT_VARIATION * max {
        return Err(FitError::Flat);
    }
    let bounds = Bounds {
        lo: [0.25 * df, max * 1e-6, 0.25 * df],
        hi: [f_max, max * 1e3, f_max],
    };
    let start = bounds.clamp(start_guess(band, peak, df));
    let (params, cost, iterations) = levenberg_marquardt(band, df, start, bounds)?;
    let [mu, a, sigma] = params;
    if sigma <= bounds.lo[2] * (1.0 + 1e-3) {
        return Err(FitError::Degenerate {
            reason: "peak narrower than a quarter bin (a single spectral line)",
        });
    }
    if sigma >= bounds.hi[2] * (1.0 - 1e-3) {
        return Err(FitError::Degenerate {
            reason: "peak wider than the fit band",
        });
    }
    if mu <= bounds.lo[0] * (1.0 + 1e-3) || mu >= bounds.hi[0] * (1.0 - 1e-6) {
        return Err(FitError::Degenerate {
            reason: "peak centre at the edge of the fit band",
        });
    }
    if a <= bounds.lo[1] * (1.0 + 1e-3) || a >= bounds.hi[1] * (1.0 - 1e-3) {
        return Err(FitError::Degenerate {
            reason: "peak amplitude at its bound",
        });
    }
    let rms_residual = crate::math::sqrtf(cost / band.len() as f32);
    Ok(GaussianFit {
        mu,
        a,
        sigma,
        rms_residual,
        iterations,
    })
}

/// Log-parabola through the peak (band index `peak`) and its neighbours; half-maximum width if
/// that parabola is not a concave peak.
fn start_guess(band: &[f32], peak: usize, df: f32) -> [f32; 3] {
    // `get` with a zero fallback instead of indexing: the caller guarantees
    // `peak < band.len()` and `band.len() >= 4`, this keeps panic paths out of firmware anyway.
    let at = |i: usize| band.get(i).copied().unwrap_or(0.0);
    let centre = peak.max(1).min(band.len().saturating_sub(2));
    let peak_amp = at(peak);
    let floor = peak_amp * 1e-12;
    let ln = |i: usize| libm::logf(at(i).max(floor));
    let (ym, y0, yp) = (ln(centre - 1), ln(centre), ln(centre + 1));
    let c = 0.5 * (yp + ym) - y0;
    let b = 0.5 * (yp - ym);
    // Band index i is bin i + 1.
    let bin = |i: f32| (i + 1.0) * df;
    if c < 0.0 {
        let offset = -b / (2.0 * c);
        if offset.abs() <= 1.0 {
            let sigma_bins = crate::math::sqrtf(-0.5 / c);
            let ln_a = y0 - 0.25 * b * b / c;
            return [
                bin(centre as f32 + offset),
                libm::expf(ln_a),
                sigma_bins * df,
            ];
        }
    }
    // Half-maximum walk: HWHM = sigma sqrt(2 ln 2).
    let half = 0.5 * peak_amp;
    let (before, after) = band.split_at(peak.min(band.len()));
    let right = after.iter().position(|&a| a < half).unwrap_or(after.len());
    // `before` excludes the peak itself, which is never below half of itself.
    let left = before
        .iter()
        .rev()
        .position(|&a| a < half)
        .map_or(peak + 1, |i| i + 1);
    let hwhm_bins = (0.5 * (left + right) as f32).max(0.5);
    [bin(peak as f32), peak_amp, hwhm_bins / 1.177_41 * df]
}

/// `h = d^2 / 2` with `d = (f_i - mu) / sigma` at band index `i`, as every cost pass computes it.
#[inline(always)]
fn half_square(i: usize, df: f32, mu: f32, inv_s: f32) -> f32 {
    let f = (i + 1) as f32 * df;
    let d = (f - mu) * inv_s;
    0.5 * d * d
}

/// A range of band indices outside which every bin is in the tail (`h > TAIL`), so a pass adds
/// only `y^2` there and skips the model. `d` is monotone in `i` (each rounding is monotone) and
/// `h` grows with `|d|`, so the tail is a prefix and a suffix of the band: both ends are found
/// by bisection on the bins' own `h`. The bins inside still test `h > TAIL` themselves, so a
/// wider range only costs time; with a non-finite `mu` or `1/sigma` (no monotone `d`) it is the
/// whole band.
#[inline(never)]
fn model_range(n: usize, df: f32, mu: f32, inv_s: f32) -> (usize, usize) {
    if !(mu.is_finite() && inv_s.is_finite() && inv_s > 0.0) {
        return (0, n);
    }
    // Below some index, f - mu < 0 (d <= 0 and h falls with i); from it on, d >= 0 and h
    // rises (d is never NaN here). So "left of it and in the tail" holds on a prefix of the
    // band, as does "left of it or not in the tail".
    let tail = |i: usize| half_square(i, df, mu, inv_s) > TAIL;
    let left = |i: usize| (i + 1) as f32 * df - mu < 0.0;
    let start = first_false(0, n, |i| left(i) && tail(i));
    let end = first_false(start, n, |i| left(i) || !tail(i));
    (start, end)
}

/// The first index of `lo..hi` where `pred` is false, for a `pred` that is true on a prefix of
/// the range and false on the rest (`hi` when it is true everywhere).
fn first_false(mut lo: usize, mut hi: usize, pred: impl Fn(usize) -> bool) -> usize {
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if pred(mid) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

/// `band` as the bins before [`model_range`], in it (with the index of its first bin) and after.
fn split_band(band: &[f32], df: f32, mu: f32, inv_s: f32) -> (&[f32], usize, &[f32], &[f32]) {
    let (start, end) = model_range(band.len(), df, mu, inv_s);
    let split = band
        .split_at_checked(start)
        .and_then(|(head, rest)| Some((head, rest.split_at_checked(end.checked_sub(start)?)?)));
    match split {
        Some((head, (model, tail))) => (head, start, model, tail),
        None => (&[], 0, band, &[]),
    }
}

/// Cost at `p`, and `J^T J`, `J^T r` of the residuals `r = y - F` written to `jtj`, `jtr`.
fn evaluate(
    band: &[f32],
    df: f32,
    p: [f32; 3],
    jtj: &mut Matrix3<f32>,
    jtr: &mut Vector3<f32>,
) -> f32 {
    let [mu, a, sigma] = p;
    let inv_s = 1.0 / sigma;
    let mut cost = 0.0f32;
    *jtj = Matrix3::zeros();
    *jtr = Vector3::zeros();
    let (head, start, model, tail) = split_band(band, df, mu, inv_s);
    for &y in head {
        cost += y * y;
    }
    for (i, &y) in model.iter().enumerate() {
        let f = (start + i + 1) as f32 * df;
        let d = (f - mu) * inv_s;
        let h = 0.5 * d * d;
        if h > TAIL {
            cost += y * y;
            continue;
        }
        let e = libm::expf(-h);
        let g = a * e;
        let r = y - g;
        cost += r * r;
        // dg/dmu = g d / sigma, dg/da = e, dg/dsigma = g d^2 / sigma
        let j = Vector3::new(g * d * inv_s, e, g * d * d * inv_s);
        *jtj += j * j.transpose();
        *jtr += j * r;
    }
    for &y in tail {
        cost += y * y;
    }
    cost
}

fn cost_only(band: &[f32], df: f32, p: [f32; 3]) -> f32 {
    #[cfg(test)]
    PASSES.with(|c| c.set(c.get() + 1));
    let [mu, a, sigma] = p;
    let inv_s = 1.0 / sigma;
    let mut cost = 0.0f32;
    let (head, start, model, tail) = split_band(band, df, mu, inv_s);
    for &y in head {
        cost += y * y;
    }
    for (i, &y) in model.iter().enumerate() {
        let h = half_square(start + i, df, mu, inv_s);
        let r = if h > TAIL { y } else { y - a * libm::expf(-h) };
        cost += r * r;
    }
    for &y in tail {
        cost += y * y;
    }
    cost
}

/// `a x = b` for a symmetric positive definite `a` (its lower triangle is read) by Cholesky:
/// nalgebra's `a.cholesky()?.solve(b)` operation for operation (the same products, sums and
/// quotients in the same order, so the same bits; the oracle test below checks it), with the
/// crate's square root, the FPU's instruction on the Cortex-M4F, where nalgebra's would link
/// libm's software square root and its table (0.5 KiB of flash). `None` where nalgebra's
/// decomposition fails: a pivot that is zero, negative or NaN.
fn solve_positive_definite(a: &Matrix3<f32>, b: &Vector3<f32>) -> Option<Vector3<f32>> {
    // nalgebra refuses a zero pivot, then one its `try_sqrt` refuses (negative or NaN).
    let pivot = |v: f32| (v > 0.0).then(|| crate::math::sqrtf(v));
    // Column by column: the pivot, then the column below it divided by it.
    let l00 = pivot(a[(0, 0)])?;
    let (l10, l20) = (a[(1, 0)] / l00, a[(2, 0)] / l00);
    let l11 = pivot(-l10 * l10 + a[(1, 1)])?;
    let l21 = (-l10 * l20 + a[(2, 1)]) / l11;
    let l22 = pivot(-l21 * l21 + (-l20 * l20 + a[(2, 2)]))?;
    // L y = b, forward.
    let y0 = b[0] / l00;
    let y1 = (-y0 * l10 + b[1]) / l11;
    let y2 = (-y1 * l21 + (-y0 * l20 + b[2])) / l22;
    // L^T x = y, backward; nalgebra's dot products start from zero.
    let x2 = (y2 - 0.0) / l22;
    let x1 = (y1 - (0.0 + l21 * x2)) / l11;
    let x0 = (y0 - (0.0 + l10 * x1 + l20 * x2)) / l00;
    Some(Vector3::new(x0, x1, x2))
}

fn levenberg_marquardt(
    band: &[f32],
    df: f32,
    start: [f32; 3],
    bounds: Bounds,
) -> Result<([f32; 3], f32, u8), FitError> {
    let mut p = start;
    let mut jtj = Matrix3::zeros();
    let mut jtr = Vector3::zeros();
    let mut cost = evaluate(band, df, p, &mut jtj, &mut jtr);
    let mut lambda = 1e-3f32;
    for iter in 1..=FIT_MAX_ITER {
        let mut improved = false;
        while lambda <= 1e8 {
            let mut a = jtj;
            for i in 0..3 {
                // Marquardt scaling, with a floor so a parameter with no gradient stays put.
                a[(i, i)] += lambda * jtj[(i, i)].max(1e-30);
            }
            let Some(step) = solve_positive_definite(&a, &jtr) else {
                lambda *= 4.0;
                continue;
            };
            let trial = bounds.clamp([p[0] + step[0], p[1] + step[1], p[2] + step[2]]);
            let small_step = (0..3).all(|i| (trial[i] - p[i]).abs() <= 1e-6 * p[i].abs());
            if small_step {
                // The (possibly damped) step is below the parameters' f32 resolution: p is the
                // minimum. Without this, a converged fit spends ~20 rejected trials raising
                // lambda to 1e8.
                return Ok((p, cost, iter as u8));
            }
            let trial_cost = cost_only(band, df, trial);
            // The linearised model's predicted decrease for this step (<= the Gauss–Newton
            // decrease). Once it is below the f32 rounding of the cost itself (~1e-6 relative
            // for a 204-term sum), a rejected trial says nothing: p is the minimum.
            let predicted = step.dot(&jtr);
            if trial_cost.is_finite() && trial_cost < cost {
                let small_gain = cost - trial_cost <= 1e-9 * cost;
                p = trial;
                cost = evaluate(band, df, p, &mut jtj, &mut jtr);
                lambda = (lambda / 3.0).max(1e-7);
                if small_gain {
                    return Ok((p, cost, iter as u8));
                }
                improved = true;
                break;
            }
            if predicted <= 1e-5 * cost {
                return Ok((p, cost, iter as u8));
            }
            lambda *= 4.0;
        }
        if !improved {
            // No damping gives a decrease: p is a minimum at f32 resolution.
            return Ok((p, cost, iter as u8));
        }
    }
    Err(FitError::NotConverged)
}

#[cfg(test)]
thread_local!(static PASSES: core::cell::Cell<usize> = const { core::cell::Cell::new(0) });

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{F_MAX, SPECTRUM_LEN};
    use crate::spectrum::bin_width;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn gaussian_spectrum(mu: f32, a: f32, sigma: f32) -> [f32; SPECTRUM_LEN] {
        let df = bin_width() as f64;
        let mut amp = [0.0f32; SPECTRUM_LEN];
        for (k, x) in amp.iter_mut().enumerate().skip(1) {
            let z = (k as f64 * df - mu as f64) / sigma as f64;
            *x = (a as f64 * (-0.5 * z * z).exp()) as f32;
        }
        amp
    }

    fn rel(got: f32, want: f32) -> f32 {
        (got - want).abs() / want.abs()
    }

    /// The oracle is nalgebra's Cholesky solve itself: the same bits, or both fail, on seeded
    /// normal-equation matrices `J^T J + lambda diag` over twelve decades of scale, on singular
    /// and indefinite ones, and on NaN.
    #[test]
    fn the_cholesky_solve_is_nalgebras_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(23);
        let nalgebra = |a: &Matrix3<f32>, b: &Vector3<f32>| a.cholesky().map(|c| c.solve(b));
        let mut cases: Vec<(Matrix3<f32>, Vector3<f32>)> = Vec::new();
        for _ in 0..20_000 {
            let scale = 10f32.powf(rng.random_range(-6.0f32..6.0));
            let mut a = Matrix3::zeros();
            for _ in 0..rng.random_range(1..6) {
                let j = Vector3::from_fn(|_, _| scale * rng.random_range(-1.0f32..1.0));
                a += j * j.transpose();
            }
            for i in 0..3 {
                a[(i, i)] += rng.random_range(0.0f32..1e-2) * a[(i, i)];
            }
            let b = Vector3::from_fn(|_, _| rng.random_range(-1.0f32..1.0));
            cases.push((a, b));
        }
        let b = Vector3::new(1.0, -2.0, 0.5);
        let singular = Matrix3::new(1.0, 2.0, 0.0, 2.0, 4.0, 0.0, 0.0, 0.0, 1.0);
        let indefinite = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0);
        let nan = Matrix3::new(f32::NAN, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        cases.extend([
            (singular, b),
            (indefinite, b),
            (nan, b),
            (Matrix3::zeros(), b),
        ]);
        let mut solved = 0;
        for (a, b) in &cases {
            let (ours, theirs) = (solve_positive_definite(a, b), nalgebra(a, b));
            let bits = |x: Option<Vector3<f32>>| x.map(|v| v.map(f32::to_bits));
            assert_eq!(bits(ours), bits(theirs), "{a} {b}");
            solved += usize::from(ours.is_some());
        }
        assert!(solved > 19_000, "{solved} of {} solved", cases.len());
        assert!(solve_positive_definite(&singular, &b).is_none());
        assert!(solve_positive_definite(&indefinite, &b).is_none());
    }

    #[test]
    fn recovers_clean_gaussians_to_1e4() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..200 {
            let mu = rng.random_range(0.3f32..4.0);
            let a = 10f32.powf(rng.random_range(-3.0f32..0.5));
            let sigma = rng.random_range(0.02f32..0.8);
            let fit = fit_gaussian(&gaussian_spectrum(mu, a, sigma), bin_width(), F_MAX).unwrap();
            assert!(
                rel(fit.mu, mu) < 1e-4,
                "mu {mu} a {a} sigma {sigma}: {fit:?}"
            );
            assert!(rel(fit.a, a) < 1e-4, "mu {mu} a {a} sigma {sigma}: {fit:?}");
            assert!(
                rel(fit.sigma, sigma) < 1e-4,
                "mu {mu} a {a} sigma {sigma}: {fit:?}"
            );
        }
    }

    #[test]
    fn noisy_gaussians_stay_within_stated_bounds() {
        // Multiplicative noise of +-10 % on every bin plus an additive floor of up to 1 % of the
        // peak (amplitude spectra are never negative): mu within 5 % of sigma, a and sigma
        // within 5 %, rms residual below 5 % of a.
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        for _ in 0..100 {
            let mu = rng.random_range(0.5f32..4.0);
            let a = rng.random_range(0.05f32..1.0);
            let sigma = rng.random_range(0.1f32..0.5);
            let mut amp = gaussian_spectrum(mu, a, sigma);
            for x in amp.iter_mut().skip(1) {
                *x = *x * (1.0 + rng.random_range(-0.1f32..0.1))
                    + rng.random_range(0.0f32..0.01) * a;
            }
            let fit = fit_gaussian(&amp, bin_width(), F_MAX).unwrap();
            assert!(
                (fit.mu - mu).abs() < 0.05 * sigma,
                "{mu} {a} {sigma}: {fit:?}"
            );
            assert!(rel(fit.a, a) < 0.05, "{mu} {a} {sigma}: {fit:?}");
            assert!(rel(fit.sigma, sigma) < 0.05, "{mu} {a} {sigma}: {fit:?}");
            assert!(fit.rms_residual < 0.05 * a);
        }
    }

    #[test]
    fn bad_spectra_are_errors_not_nan() {
        let df = bin_width();
        let zero = [0.0f32; SPECTRUM_LEN];
        assert_eq!(fit_gaussian(&zero, df, F_MAX), Err(FitError::Silent));
        let flat = [0.3f32; SPECTRUM_LEN];
        assert_eq!(fit_gaussian(&flat, df, F_MAX), Err(FitError::Flat));
        let mut line = [0.0f32; SPECTRUM_LEN];
        line[40] = 1.0;
        assert!(matches!(
            fit_gaussian(&line, df, F_MAX),
            Err(FitError::Degenerate { .. })
        ));
        let mut nan = gaussian_spectrum(1.0, 1.0, 0.1);
        nan[100] = f32::NAN;
        assert_eq!(fit_gaussian(&nan, df, F_MAX), Err(FitError::NonFinite));
        assert_eq!(
            fit_gaussian(&flat, f32::NAN, F_MAX),
            Err(FitError::NonFinite)
        );
        assert!(matches!(
            fit_gaussian(&flat[..3], df, F_MAX),
            Err(FitError::Degenerate { .. })
        ));
        // A ramp has its maximum at the band edge: no interior peak.
        let mut ramp = [0.0f32; SPECTRUM_LEN];
        for (k, x) in ramp.iter_mut().enumerate() {
            *x = k as f32;
        }
        assert!(fit_gaussian(&ramp, df, F_MAX).is_err());
    }

    /// Work, not time: a converged fit of a realistic line spectrum must not spend its budget on
    /// rejected trials (it once took ~25 cost passes to notice convergence).
    #[test]
    fn converged_fit_stops_early() {
        let w: [f32; crate::config::WINDOW_LEN] = core::array::from_fn(|n| {
            let ph = 2.0 * core::f32::consts::PI * 0.87 * n as f32 * crate::config::DT;
            0.2 * libm::powf(0.5 + 0.5 * libm::cosf(ph), 6.0) - 0.05 * libm::cosf(ph)
        });
        let s =
            crate::spectrum::Spectrum::compute(&w, crate::spectrum::Taper::Rectangular).unwrap();
        super::PASSES.with(|c| c.set(0));
        let fit = fit_gaussian(s.amplitudes(), s.df(), F_MAX).unwrap();
        let passes = super::PASSES.with(|c| c.get());
        assert!(
            passes <= 2 * fit.iterations as usize + 2,
            "{passes} trial passes: {fit:?}"
        );
    }

    /// The passes as they were before the tails were split off: every bin tests `h > TAIL`.
    fn plain_passes(band: &[f32], df: f32, p: [f32; 3]) -> (f32, f32, Matrix3<f32>, Vector3<f32>) {
        let [mu, a, sigma] = p;
        let inv_s = 1.0 / sigma;
        let (mut cost, mut trial) = (0.0f32, 0.0f32);
        let (mut jtj, mut jtr) = (Matrix3::zeros(), Vector3::zeros());
        for (i, &y) in band.iter().enumerate() {
            let d = ((i + 1) as f32 * df - mu) * inv_s;
            let h = 0.5 * d * d;
            if h > TAIL {
                cost += y * y;
                trial += y * y;
                continue;
            }
            let e = libm::expf(-h);
            let g = a * e;
            let r = y - g;
            cost += r * r;
            trial += (y - a * libm::expf(-h)) * (y - a * libm::expf(-h));
            let j = Vector3::new(g * d * inv_s, e, g * d * d * inv_s);
            jtj += j * j.transpose();
            jtr += j * r;
        }
        (cost, trial, jtj, jtr)
    }

    fn same(x: f32, y: f32) -> bool {
        x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan())
    }

    #[test]
    fn split_tails_give_the_plain_passes_bits() {
        let mut rng = ChaCha8Rng::seed_from_u64(41);
        let df = bin_width();
        let specials = [f32::NAN, f32::INFINITY, -1.0, 0.0, 1e-30, 1e30, 1e-38];
        for round in 0..3000 {
            let n = rng.random_range(0..260usize);
            let band: Vec<f32> = (0..n).map(|_| rng.random_range(0.0f32..1.0)).collect();
            let mut p = [
                rng.random_range(-1.0f32..6.0),
                rng.random_range(0.01f32..2.0),
                10f32.powf(rng.random_range(-3.0f32..1.5)),
            ];
            if round % 10 == 0 {
                p[rng.random_range(0..3)] = specials[rng.random_range(0..specials.len())];
            }
            let (cost, trial, jtj, jtr) = plain_passes(&band, df, p);
            let (mut got_jtj, mut got_jtr) = (Matrix3::zeros(), Vector3::zeros());
            let got = evaluate(&band, df, p, &mut got_jtj, &mut got_jtr);
            assert!(same(got, cost), "round {round} {p:?}: {got} vs {cost}");
            assert!(same(cost_only(&band, df, p), trial), "round {round} {p:?}");
            for (x, y) in got_jtj
                .iter()
                .chain(got_jtr.iter())
                .zip(jtj.iter().chain(jtr.iter()))
            {
                assert!(same(*x, *y), "round {round} {p:?}: {x} vs {y}");
            }
        }
    }

    /// The tails really are skipped: a narrow peak leaves most bins outside the model range.
    #[test]
    fn model_range_of_a_narrow_peak_is_narrow() {
        let df = bin_width();
        let (start, end) = model_range(204, df, 2.0, 1.0 / 0.05);
        assert!(start > 50 && end < 110 && start < end, "{start}..{end}");
        for i in (0..start).chain(end..204) {
            assert!(half_square(i, df, 2.0, 1.0 / 0.05) > TAIL, "bin {i}");
        }
        assert_eq!(model_range(204, df, f32::NAN, 1.0), (0, 204));
    }

    #[test]
    fn eval_reproduces_the_model() {
        let fit = GaussianFit {
            mu: 1.0,
            a: 2.0,
            sigma: 0.5,
            rms_residual: 0.0,
            iterations: 0,
        };
        assert_eq!(fit.eval(1.0), 2.0);
        assert!((fit.eval(1.5) - 2.0 * (-0.5f32).exp()).abs() < 1e-6);
    }
}

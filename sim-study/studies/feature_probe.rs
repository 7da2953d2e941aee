//! **Question:** Would an eleventh field feature (time asymmetry, bispectrum, sidebands, envelope shape, periodicity) help?
//! **Result:** docs/results.md, Field mode, "The field features" and "Tried before the entries were learned".
//!
//! Probes candidate eleventh field features on validation seeds (library seed 2017, 400 wakes
//! per regime; field 555, field at 5 dB 557, protocol 556; none is a reported test seed): f64
//! kNN (k = 3, no rejection) with the ten stored features and their weights plus one candidate
//! at weight 1 and 2, also in place of `fundamental_fraction`. The candidates are computed here from the window, as prototypes:
//!
//! - `asymL`: time asymmetry `E[(x(t+L) - x(t))^3] / E[(x(t+L) - x(t))^2]^1.5` (noise-corrected
//!   denominator) for lags of 4..32 samples and a quarter period of `mu`, signed and absolute:
//!   the shift-invariant sine part of the harmonic phase relation `phi2 - 2 phi1`;
//! - `bispectral`: the sine of the phase of `X(k1)^2 conj X(2 k1)` at the fundamental's bin;
//! - `sideband`: log power within 40% of the fundamental, outside its 5 bins, over the 5 bins;
//! - `env32`, `env_ac1`, `env_slope`, `env_detrended`: the coarse envelope's neighbours (32
//!   segments; lag-1 autocorrelation, linear trend and detrended spread of the 16 segments);
//! - `crest_neg`: the feature the fine envelope variation replaced;
//! - `periodicity1/2/4/8`: the normalized autocorrelation `E[x(t) x(t + L)] / (var - noise)` at
//!   the lag within 3% of 1, 2, 4 or 8 passing periods (`1 / mu`) where it is largest (a rigid
//!   street repeats itself, moving pairs do not), and `ln_aperiodic1/4`: `ln(1 - r)` at 1 and 4.
//!
//! `cargo run --release -p sim-study --example feature_probe [-- NAME_PREFIX]`
use classifier_core::WakeLabel;
use classifier_core::config::{DT, WINDOW_LEN};
use classifier_core::features::field::{
    NAMES as STORED_NAMES, WEIGHTS, candidates, noise_estimate,
};
use classifier_core::features::{FeatureSet, extract, moments};
use classifier_core::spectrum::{Spectrum, Taper};
use rayon::prelude::*;
use sim_physics::dataset::{Draw, Envelope, envelope_draws};
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::f64_knn;
use sim_study::samples::sample::to_window;
use sim_study::seeds::{self, VALIDATION};

const NAMES: [&str; 21] = [
    "periodicity1",
    "periodicity2",
    "periodicity4",
    "periodicity8",
    "ln_aperiodic1",
    "ln_aperiodic4",
    "asym4",
    "asym8",
    "asym16",
    "asym32",
    "asym_quarter",
    "|asym8|",
    "|asym16|",
    "|asym_quarter|",
    "bispectral",
    "sideband",
    "env32",
    "env_ac1",
    "env_slope",
    "env_detrended",
    "crest_neg",
];

struct Row {
    label: WakeLabel,
    base: Vec<f64>,
    cand: [f64; NAMES.len()],
}

fn finite(x: f64) -> f64 {
    if x.is_finite() { x } else { 0.0 }
}

fn asym(w: &[f32], noise: f32, lag: usize) -> f64 {
    let n = w.len() - lag;
    let (mut s2, mut s3) = (0.0f64, 0.0f64);
    for i in 0..n {
        let d = (w[i + lag] - w[i]) as f64;
        s2 += d * d;
        s3 += d * d * d;
    }
    let v = (s2 / n as f64 - 2.0 * noise as f64).max(1e-30);
    finite(s3 / n as f64 / v.powf(1.5))
}

/// Noise-corrected standard deviations of `n` equal segments about `mean`.
fn segments(w: &[f32], mean: f32, noise: f32, n: usize) -> Vec<f64> {
    let len = w.len() / n;
    w.chunks_exact(len)
        .map(|c| {
            let v = c.iter().map(|&x| ((x - mean) as f64).powi(2)).sum::<f64>() / len as f64;
            (v - noise as f64).max(0.0).sqrt()
        })
        .collect()
}

fn ln_cv(s: &[f64]) -> f64 {
    let n = s.len() as f64;
    let a = s.iter().sum::<f64>() / n;
    let v = s.iter().map(|x| (x - a).powi(2)).sum::<f64>() / n;
    finite((v.sqrt() / a).max(1e-6).ln())
}

/// Lag-1 autocorrelation, relative linear trend over the window and ln detrended spread.
fn envelope_shape(s: &[f64]) -> (f64, f64, f64) {
    let n = s.len() as f64;
    let xm = (n - 1.0) / 2.0;
    let ym = s.iter().sum::<f64>() / n;
    let var: f64 = s.iter().map(|y| (y - ym).powi(2)).sum();
    let cov: f64 = s.windows(2).map(|p| (p[0] - ym) * (p[1] - ym)).sum();
    let sxx: f64 = (0..s.len()).map(|i| (i as f64 - xm).powi(2)).sum();
    let sxy: f64 = s
        .iter()
        .enumerate()
        .map(|(i, y)| (i as f64 - xm) * (y - ym))
        .sum();
    let b = sxy / sxx;
    let res = s
        .iter()
        .enumerate()
        .map(|(i, y)| (y - ym - b * (i as f64 - xm)).powi(2))
        .sum::<f64>()
        / n;
    (
        finite(cov / var),
        finite(b * n / ym),
        finite((res.sqrt() / ym).max(1e-6).ln()),
    )
}

fn bispectral(w: &[f32], mean: f32, k1: usize) -> f64 {
    let dft = |k: usize| {
        w.iter()
            .enumerate()
            .fold((0.0f64, 0.0f64), |(re, im), (n, &x)| {
                let ph = -2.0 * std::f64::consts::PI * (k * n) as f64 / WINDOW_LEN as f64;
                let x = (x - mean) as f64;
                (re + x * ph.cos(), im + x * ph.sin())
            })
    };
    let (r1, i1) = dft(k1);
    let (r2, i2) = dft(2 * k1);
    let (sr, si) = (r1 * r1 - i1 * i1, 2.0 * r1 * i1);
    let (br, bi) = (sr * r2 + si * i2, si * r2 - sr * i2);
    finite(bi / (br * br + bi * bi).sqrt())
}

fn sideband(sp: &Spectrum, k1: usize, noise: f32) -> f64 {
    let floor = 4.0 * noise / WINDOW_LEN as f32;
    let amp = sp.amplitudes();
    let p = |k: usize| amp.get(k).map_or(0.0, |&a| (a * a - floor).max(0.0) as f64);
    let span = ((0.4 * k1 as f32).round() as usize).max(5);
    let (mut near, mut side) = (0.0, 0.0);
    for k in k1.saturating_sub(span).max(1)..=k1 + span {
        if k.abs_diff(k1) <= 2 {
            near += p(k);
        } else {
            side += p(k);
        }
    }
    finite(((side + 1e-12) / (near + 1e-12)).ln())
}

/// Normalized autocorrelation `E[x(t) x(t + L)] / signal_var` of the centred window `x` at the
/// lag within 3% of `lag` (samples, fractional lags by linear interpolation) where it is
/// largest.
fn periodicity(x: &[f64], signal_var: f64, lag: f64) -> f64 {
    let at = |l: f64| {
        let (i, f) = (l.floor() as usize, l - l.floor());
        if i + 2 >= x.len() {
            return 0.0;
        }
        let n = x.len() - i - 1;
        (0..n)
            .map(|t| x[t] * ((1.0 - f) * x[t + i] + f * x[t + i + 1]))
            .sum::<f64>()
            / n as f64
    };
    let mut best = f64::NEG_INFINITY;
    let steps = ((0.03 * lag) / 0.25).ceil() as i64;
    for s in -steps..=steps {
        let l = lag + 0.25 * s as f64;
        if l >= 1.0 {
            best = best.max(at(l));
        }
    }
    finite(best / signal_var.max(1e-30))
}

fn row(model: &SensorModel, d: &Draw) -> Option<Row> {
    let s = d.simulate(model).ok()?;
    let w = to_window(&s.samples).ok()?;
    let e = extract(&w, FeatureSet::Field).ok()?;
    let sp = Spectrum::compute(&w, Taper::Rectangular).ok()?;
    let m = moments(&w[..]);
    let noise = noise_estimate(&m, &sp);
    let quarter = ((0.25 / (e.fit.mu.max(0.05) * DT)).round() as usize).clamp(1, 400);
    let k1 = ((e.fundamental / sp.df()).round() as usize).max(1);
    let (ac1, slope, detrended) = envelope_shape(&segments(&w[..], m.mean, noise, 16));
    let period = 1.0 / (e.fit.mu.max(0.05) as f64 * DT as f64);
    let centred: Vec<f64> = w.iter().map(|&v| (v - m.mean) as f64).collect();
    let signal_var =
        centred.iter().map(|v| v * v).sum::<f64>() / centred.len() as f64 - noise as f64;
    let per = |times: f64| {
        if times * period < 0.6 * WINDOW_LEN as f64 {
            periodicity(&centred, signal_var, times * period)
        } else {
            0.0
        }
    };
    let (p1, p2, p4, p8) = (per(1.0), per(2.0), per(4.0), per(8.0));
    let cand = [
        p1,
        p2,
        p4,
        p8,
        finite((1.0 - p1).max(1e-4).ln()),
        finite((1.0 - p4).max(1e-4).ln()),
        asym(&w[..], noise, 4),
        asym(&w[..], noise, 8),
        asym(&w[..], noise, 16),
        asym(&w[..], noise, 32),
        asym(&w[..], noise, quarter),
        asym(&w[..], noise, 8).abs(),
        asym(&w[..], noise, 16).abs(),
        asym(&w[..], noise, quarter).abs(),
        bispectral(&w[..], m.mean, k1),
        sideband(&sp, k1, noise),
        ln_cv(&segments(&w[..], m.mean, noise, 32)),
        ac1,
        slope,
        detrended,
        candidates(&m, &sp, &e.fit, noise)[6] as f64,
    ];
    Some(Row {
        label: d.label,
        base: e.features.as_slice().iter().map(|&x| x as f64).collect(),
        cand,
    })
}

fn rows(model: &SensorModel, draws: &[Draw]) -> Vec<Row> {
    draws.par_iter().filter_map(|d| row(model, d)).collect()
}

fn features(r: &Row, c: Option<usize>) -> Vec<f64> {
    let mut v = r.base.clone();
    v.extend(c.map(|c| r.cand[c]));
    v
}

/// Share of 1000 validation wakes whose k-nearest vote (ties to the nearest tied class) is their
/// class, with candidate `c` (if any) after the stored features; wakes without features count
/// wrong.
fn accuracy(lib: &[Row], val: &[Row], c: Option<usize>, w: &[f64], k: usize) -> f64 {
    let with = |rows: &[Row]| -> Vec<f64_knn::Row> {
        rows.iter().map(|r| (r.label, features(r, c))).collect()
    };
    f64_knn::vote_accuracy(&with(lib), &with(val), w, k, 1000)
}

fn main() {
    let model = SensorModel::new(&SensorConfig::default()).expect("sensor model");
    let lib = rows(
        &model,
        &envelope_draws(Envelope::Field, 400, seeds::LIBRARY),
    );
    let val = rows(
        &model,
        &envelope_draws(Envelope::Field, 200, VALIDATION.field),
    );
    let noisy: Vec<_> = envelope_draws(Envelope::Field, 200, VALIDATION.field_second)
        .iter()
        .map(|d| d.with_snr(5.0))
        .collect();
    let v5 = rows(&model, &noisy);
    let vp = rows(
        &model,
        &envelope_draws(Envelope::Paper, 200, VALIDATION.protocol),
    );
    let base: Vec<f64> = WEIGHTS.iter().map(|&x| x as f64).collect();
    let line = |name: &str, c: Option<usize>, w: &[f64]| {
        println!(
            "{name:<24} field {:.3} 5 dB {:.3} protocol {:.3}",
            accuracy(&lib, &val, c, w, 3),
            accuracy(&lib, &v5, c, w, 3),
            accuracy(&lib, &vp, c, w, 3)
        );
    };
    line("the ten stored", None, &base);
    let fundamental_fraction = STORED_NAMES
        .iter()
        .position(|&n| n == "fundamental_fraction")
        .expect("fundamental_fraction is stored");
    let only = std::env::args().nth(1).unwrap_or_default();
    for (c, name) in NAMES
        .iter()
        .enumerate()
        .filter(|(_, n)| n.starts_with(&only))
    {
        for wc in [1.0, 2.0] {
            let mut w = base.clone();
            w.push(wc);
            line(&format!("+ {name} (w {wc})"), Some(c), &w);
            // In place of the lightest stored feature, the fundamental's share of the variance.
            w[fundamental_fraction] = 0.0;
            line("  for fundamental_fraction", Some(c), &w);
        }
    }
}

//! Inputs of a lateral line that are no wake, for the array's rejection (issue 22, item 6):
//! what the channels record when no street passes. Every channel's amplitude is in units of
//! its reference scale (conventions §10), so velocity and canal channels compare, over three
//! decades.
//!
//! - the sensors' own noise, independent per channel;
//! - the body's own vibration (or a pump's): a tone or a harmonic series with random phases in
//!   the wake band, the *same* signal on every channel (common mode, no travel along the body)
//!   with a gain of its own per channel, plus floor noise;
//! - drifting baselines, independent per channel;
//! - one channel live (it hears a tone or a harmonic series), the rest only noise: a lateral
//!   line whose other sensors have come loose.

use classifier_core::array::{
    ArrayChannel, ArrayClassification, ArrayTable, HostArrayScratch, classify_array,
};
use classifier_core::config::WINDOW_LEN;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::Serialize;

/// What an array non-wake input is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum ArrayNonWakeKind {
    /// White Gaussian noise alone, independent per channel.
    Noise,
    /// One tone at 0.3-3 U/c, common to every channel with a gain per channel.
    CommonTone,
    /// A fundamental at 0.3-3 U/c with its 2nd and 3rd harmonics (3-100% of it, random
    /// phases), common to every channel with a gain per channel.
    CommonHarmonics,
    /// A low-order polynomial baseline per channel, independent, with noise.
    Drift,
    /// One channel hears a tone or a harmonic series, the others noise only.
    OneLive,
}

impl ArrayNonWakeKind {
    /// Every kind, in report order (a kind's inputs are drawn from a stream numbered by its
    /// discriminant, so a new kind goes last).
    pub const ALL: [ArrayNonWakeKind; 5] = [
        ArrayNonWakeKind::Noise,
        ArrayNonWakeKind::CommonTone,
        ArrayNonWakeKind::CommonHarmonics,
        ArrayNonWakeKind::Drift,
        ArrayNonWakeKind::OneLive,
    ];

    /// Short name for tables.
    pub const fn name(self) -> &'static str {
        match self {
            ArrayNonWakeKind::Noise => "noise",
            ArrayNonWakeKind::CommonTone => "common tone",
            ArrayNonWakeKind::CommonHarmonics => "common harmonics",
            ArrayNonWakeKind::Drift => "drift",
            ArrayNonWakeKind::OneLive => "one live",
        }
    }
}

/// One input: its kind and its channels (the library's order).
#[derive(Clone, Debug)]
pub struct ArrayNonWake {
    /// What it is.
    pub kind: ArrayNonWakeKind,
    /// The channels.
    pub windows: Vec<[f32; WINDOW_LEN]>,
}

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// A unit periodic signal: a tone, or (`series`) a fundamental with its 2nd and 3rd
/// harmonics of log-uniform amplitudes of 3-100% and random phases.
fn periodic(series: bool, dt: f64, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let tau = std::f64::consts::TAU;
    let f = rng.random_range(0.3..3.0);
    let orders = if series { 3 } else { 1 };
    let parts: Vec<(f64, f64)> = (0..orders)
        .map(|h| {
            let a = if h == 0 {
                1.0
            } else {
                10f64.powf(rng.random_range(-1.5..0.0))
            };
            (a, rng.random_range(0.0..tau))
        })
        .collect();
    (0..WINDOW_LEN)
        .map(|i| {
            let w = tau * f * i as f64 * dt;
            parts
                .iter()
                .enumerate()
                .map(|(h, &(a, ph))| a * ((h + 1) as f64 * w + ph).sin())
                .sum()
        })
        .collect()
}

/// The channels of one input of `kind` for `channels` (their reference scales set the units).
fn channels_of(
    kind: ArrayNonWakeKind,
    channels: &[ArrayChannel],
    dt: f64,
    rng: &mut ChaCha8Rng,
) -> Vec<Vec<f64>> {
    let c = channels.len();
    let amp = 10f64.powf(rng.random_range(-3.0..0.0));
    // The floor under a signal: 15-30 dB below it, per channel.
    let snr_db: f64 = rng.random_range(15.0..30.0);
    let floor = 10f64.powf(-snr_db / 20.0);
    let mut out: Vec<Vec<f64>> = match kind {
        ArrayNonWakeKind::Noise => vec![vec![0.0; WINDOW_LEN]; c],
        ArrayNonWakeKind::CommonTone | ArrayNonWakeKind::CommonHarmonics => {
            let s = periodic(kind == ArrayNonWakeKind::CommonHarmonics, dt, rng);
            (0..c)
                .map(|_| {
                    let g = 10f64.powf(rng.random_range(-0.7..0.0));
                    s.iter().map(|x| g * x).collect()
                })
                .collect()
        }
        ArrayNonWakeKind::Drift => (0..c)
            .map(|_| {
                let (c1, c2) = (gauss(rng), gauss(rng));
                (0..WINDOW_LEN)
                    .map(|i| {
                        let s = i as f64 / WINDOW_LEN as f64;
                        c1 * s + c2 * s * s
                    })
                    .collect()
            })
            .collect(),
        ArrayNonWakeKind::OneLive => {
            let live = rng.random_range(0..c.max(1));
            let series = rng.random::<bool>();
            let s = periodic(series, dt, rng);
            (0..c)
                .map(|i| {
                    if i == live {
                        s.clone()
                    } else {
                        vec![0.0; WINDOW_LEN]
                    }
                })
                .collect()
        }
    };
    let sigma = if kind == ArrayNonWakeKind::Noise {
        1.0
    } else {
        floor
    };
    for (x, ch) in out.iter_mut().zip(channels) {
        let scale = f64::from(ch.scale) * amp;
        for v in x.iter_mut() {
            *v = scale * (*v + sigma * gauss(rng));
        }
    }
    out
}

/// Input `i` of `kind` for `channels`, seeded by `seed`, `kind` and `i`.
pub fn array_non_wake(
    kind: ArrayNonWakeKind,
    i: usize,
    seed: u64,
    channels: &[ArrayChannel],
    dt: f64,
) -> ArrayNonWake {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(1000 * kind as u64 + i as u64);
    let windows = channels_of(kind, channels, dt, &mut rng)
        .into_iter()
        .map(|x| {
            let mut w = [0.0f32; WINDOW_LEN];
            for (d, s) in w.iter_mut().zip(x) {
                *d = s as f32;
            }
            w
        })
        .collect();
    ArrayNonWake { kind, windows }
}

/// `per_kind` inputs of every kind for `channels`.
pub fn array_non_wakes(
    channels: &[ArrayChannel],
    per_kind: usize,
    seed: u64,
    dt: f64,
) -> Vec<ArrayNonWake> {
    ArrayNonWakeKind::ALL
        .into_iter()
        .flat_map(|k| (0..per_kind).map(move |i| (k, i)))
        .map(|(k, i)| array_non_wake(k, i, seed, channels, dt))
        .collect()
}

/// How one kind of input fared.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KindRejection {
    /// The kind.
    pub kind: ArrayNonWakeKind,
    /// Inputs.
    pub inputs: usize,
    /// Answered `unknown` (by any rule, or without features).
    pub unknown: usize,
    /// Answered `unknown` by the no-wake rule ([`classifier_core::array::reject`]), whatever
    /// the library's own rule said.
    pub by_rule: usize,
}

/// The seed of the array non-wake inputs of a test run: the study's own test seed, or one
/// derived from a `--seed` given, so other test wakes bring other non-wakes.
pub fn non_wake_seed(test_seed: Option<u64>) -> u64 {
    test_seed
        .filter(|&s| s != super::seeds::TEST)
        .map_or(super::seeds::NON_WAKE_TEST, crate::seeds::non_wake_seed)
}

/// `per_kind` inputs of every kind of `seed`, classified by `table`.
pub fn rejection(table: &ArrayTable<'_>, per_kind: usize, seed: u64) -> Vec<KindRejection> {
    let channels = &table.header().channels;
    let dt = sim_physics::signal::SensorConfig::default().dt;
    let jobs: Vec<(ArrayNonWakeKind, usize)> = ArrayNonWakeKind::ALL
        .into_iter()
        .flat_map(|k| (0..per_kind).map(move |i| (k, i)))
        .collect();
    let answers: Vec<(ArrayNonWakeKind, Option<ArrayClassification>)> = jobs
        .par_iter()
        .map_init(HostArrayScratch::new, |scratch, &(kind, i)| {
            let input = array_non_wake(kind, i, seed, channels, dt);
            (kind, classify_array(table, &input.windows, scratch).ok())
        })
        .collect();
    ArrayNonWakeKind::ALL
        .into_iter()
        .map(|kind| {
            let of: Vec<_> = answers.iter().filter(|(k, _)| *k == kind).collect();
            KindRejection {
                kind,
                inputs: of.len(),
                unknown: of
                    .iter()
                    .filter(|(_, a)| a.is_none_or(|a| a.label.is_none()))
                    .count(),
                by_rule: of
                    .iter()
                    .filter(|(_, a)| a.is_none_or(|a| a.no_wake))
                    .count(),
            }
        })
        .collect()
}

/// The rejection as text: per kind, `unknown` of all rules and of the no-wake rule alone,
/// with Wilson 95% intervals.
pub fn render_rejection(r: &[KindRejection]) -> String {
    use std::fmt::Write as _;
    let pct = super::evaluate::pct;
    let mut out = String::from("\narray no-wake inputs\n");
    let _ = writeln!(
        out,
        "{:<18} {:>6}  {:<20} {:<20}",
        "kind", "inputs", "unknown %", "by no-wake rule %"
    );
    let (mut n, mut u, mut b) = (0, 0, 0);
    for k in r {
        let _ = writeln!(
            out,
            "{:<18} {:>6}  {:<20} {:<20}",
            k.kind.name(),
            k.inputs,
            pct(k.unknown, k.inputs),
            pct(k.by_rule, k.inputs)
        );
        (n, u, b) = (n + k.inputs, u + k.unknown, b + k.by_rule);
    }
    let _ = writeln!(
        out,
        "{:<18} {n:>6}  {:<20} {:<20}",
        "all",
        pct(u, n),
        pct(b, n)
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn channels() -> Vec<ArrayChannel> {
        ["u:0.2:lower", "u:0.5:lower", "u:0.5:upper"]
            .iter()
            .enumerate()
            .map(|(i, n)| ArrayChannel {
                name: heapless::String::try_from(*n).unwrap(),
                velocity: true,
                scale: 0.1 * (i + 1) as f32,
            })
            .collect()
    }

    /// A common-mode input is the same signal on every channel up to a gain: the channels
    /// are nearly perfectly correlated (floor noise at most 15 dB below).
    #[test]
    fn common_mode_channels_are_correlated_and_seeded() {
        let ch = channels();
        let a = array_non_wake(ArrayNonWakeKind::CommonTone, 3, 7, &ch, 0.01);
        let b = array_non_wake(ArrayNonWakeKind::CommonTone, 3, 7, &ch, 0.01);
        assert_eq!(a.windows, b.windows);
        let corr = |x: &[f32], y: &[f32]| {
            let n = x.len() as f64;
            let mx = x.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
            let my = y.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
            let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
            for (&p, &q) in x.iter().zip(y) {
                let (p, q) = (f64::from(p) - mx, f64::from(q) - my);
                sxy += p * q;
                sxx += p * p;
                syy += q * q;
            }
            sxy / (sxx * syy).sqrt()
        };
        assert!(corr(&a.windows[0], &a.windows[2]) > 0.9);
        let n = array_non_wake(ArrayNonWakeKind::Noise, 0, 7, &ch, 0.01);
        assert!(corr(&n.windows[0], &n.windows[2]).abs() < 0.1);
        let live = array_non_wake(ArrayNonWakeKind::OneLive, 1, 7, &ch, 0.01);
        assert_eq!(live.windows.len(), 3);
    }
}

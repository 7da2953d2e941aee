//! Inputs that are no wake of the library, for the rejection study: what a sensor records when
//! no street passes (its own noise, a drifting baseline), interference (tones, harmonic series
//! as from a pump or the body's own vibration, chirps, steps),
//! faults (a gain a thousand times too high), and 2P wakes of the `other` regime, which are
//! wakes but of none of the five regimes the library holds; the classifier answers all of them
//! `unknown` when it can.

use classifier_core::features::{Extraction, FeatureSet, extract};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::Serialize;

use crate::samples::sample::{Failure, to_window};
use sim_physics::dataset::{Draw, Envelope, FIELD_H_RANGE, FIELD_SNR_RANGE, Noise, envelope_draws};
use sim_physics::signal::{SensorModel, add_sensor_noise};
use sim_physics::wake::pair::{GAMMA_RATIO, IMPULSE_SET};
use sim_physics::wake::regime::Regime;
use sim_physics::wake::{WakeSpec, cached_classifier};

/// What a non-wake input is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum NonWakeKind {
    /// White Gaussian sensor noise alone.
    Noise,
    /// A pure tone at a wake-like frequency, with a little noise.
    Tone,
    /// A linear chirp sweeping the wake band.
    Chirp,
    /// A slowly drifting baseline (low-order polynomial) with noise.
    Drift,
    /// A Gaussian random walk.
    RandomWalk,
    /// A field wake multiplied by 1000 (a gain fault).
    Scaled,
    /// A square wave (a digital line coupling into the sensor).
    Square,
    /// Rare isolated spikes on noise (impacts, debris).
    Spikes,
    /// A 2P wake of the `other` regime (conventions §6), field envelope.
    Other2P,
    /// A fundamental at a wake-like frequency with its 2nd and 3rd harmonics, each of a random
    /// amplitude and phase, with a little noise: periodic like a street, but its harmonics
    /// keep no phase relation to the fundamental. Declared last so that the other kinds keep
    /// their seeds (a kind's inputs are drawn from a stream numbered by its discriminant).
    Harmonics,
}

impl NonWakeKind {
    /// Every kind, in report order.
    pub const ALL: [NonWakeKind; 10] = [
        NonWakeKind::Noise,
        NonWakeKind::Tone,
        NonWakeKind::Harmonics,
        NonWakeKind::Chirp,
        NonWakeKind::Drift,
        NonWakeKind::RandomWalk,
        NonWakeKind::Scaled,
        NonWakeKind::Square,
        NonWakeKind::Spikes,
        NonWakeKind::Other2P,
    ];

    /// Short name for tables.
    pub const fn name(self) -> &'static str {
        match self {
            NonWakeKind::Noise => "noise",
            NonWakeKind::Tone => "tone",
            NonWakeKind::Chirp => "chirp",
            NonWakeKind::Drift => "drift",
            NonWakeKind::RandomWalk => "random walk",
            NonWakeKind::Scaled => "wake x1000",
            NonWakeKind::Square => "square wave",
            NonWakeKind::Spikes => "spikes",
            NonWakeKind::Other2P => "2P other",
            NonWakeKind::Harmonics => "harmonics",
        }
    }
}

/// One non-wake input with what classifier-core extracts from it.
#[derive(Clone, Debug)]
pub struct NonWake {
    /// What it is.
    pub kind: NonWakeKind,
    /// The features, or why there are none (no fit: also an `unknown` answer).
    pub extraction: Result<Extraction, Failure>,
}

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// The samples of one synthetic input (not `Scaled` or `Other2P`, which need the simulator).
fn synthetic(kind: NonWakeKind, n: usize, dt: f64, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let amp = 10f64.powf(rng.random_range(-3.0..0.0));
    let t = |i: usize| i as f64 * dt;
    let tau = std::f64::consts::TAU;
    let mut x: Vec<f64> = match kind {
        NonWakeKind::Noise => (0..n).map(|_| amp * gauss(rng)).collect(),
        NonWakeKind::Tone => {
            let (f, ph) = (rng.random_range(0.3..3.0), rng.random_range(0.0..tau));
            (0..n).map(|i| amp * (tau * f * t(i) + ph).sin()).collect()
        }
        NonWakeKind::Harmonics => {
            let f = rng.random_range(0.3..3.0);
            // Harmonic amplitudes log-uniform from 3% to 100% of the fundamental's.
            let parts: [(f64, f64); 3] = core::array::from_fn(|h| {
                let a = if h == 0 {
                    1.0
                } else {
                    10f64.powf(rng.random_range(-1.5..0.0))
                };
                (a, rng.random_range(0.0..tau))
            });
            (0..n)
                .map(|i| {
                    let w = tau * f * t(i);
                    let x: f64 = parts
                        .iter()
                        .enumerate()
                        .map(|(h, &(a, ph))| a * ((h + 1) as f64 * w + ph).sin())
                        .sum();
                    amp * x
                })
                .collect()
        }
        NonWakeKind::Chirp => {
            let (f0, f1) = (rng.random_range(0.2..1.0), rng.random_range(1.5..4.0));
            let span = n as f64 * dt;
            (0..n)
                .map(|i| amp * (tau * (f0 * t(i) + 0.5 * (f1 - f0) / span * t(i) * t(i))).sin())
                .collect()
        }
        NonWakeKind::Drift => {
            let (c1, c2) = (gauss(rng), gauss(rng));
            let span = n as f64 * dt;
            (0..n)
                .map(|i| {
                    let s = t(i) / span;
                    amp * (c1 * s + c2 * s * s)
                })
                .collect()
        }
        NonWakeKind::RandomWalk => {
            let mut acc = 0.0;
            (0..n)
                .map(|_| {
                    acc += amp * gauss(rng);
                    acc
                })
                .collect()
        }
        NonWakeKind::Square => {
            let f = rng.random_range(0.3..3.0);
            (0..n)
                .map(|i| amp * (tau * f * t(i)).sin().signum())
                .collect()
        }
        NonWakeKind::Spikes => {
            let mut v: Vec<f64> = (0..n).map(|_| 0.01 * amp * gauss(rng)).collect();
            for _ in 0..rng.random_range(1..6) {
                let i = rng.random_range(0..n);
                v[i] += amp * gauss(rng).signum();
            }
            v
        }
        NonWakeKind::Scaled | NonWakeKind::Other2P => vec![0.0; n],
    };
    if !matches!(kind, NonWakeKind::Noise | NonWakeKind::Spikes) {
        let snr = rng.random_range(15.0..30.0);
        add_sensor_noise(&mut x, snr, rng.random());
    }
    x
}

/// A field-envelope 2P draw of the `other` regime (rejection sampling as for the five labels).
fn other_draw(rng: &mut ChaCha8Rng) -> Option<Draw> {
    let (s_lo, s_hi) = Envelope::Field.strength_range();
    for _ in 0..100_000 {
        let impulse_p = IMPULSE_SET[rng.random_range(0..IMPULSE_SET.len())];
        let x0 = std::f64::consts::FRAC_PI_2 - std::f64::consts::PI * rng.random::<f64>();
        let y0 = -6.0 + 12.0 * rng.random::<f64>();
        let regime = cached_classifier(GAMMA_RATIO, impulse_p)
            .ok()?
            .classify(x0, y0)
            .regime;
        if regime == Regime::Other {
            let s = rng.random_range(s_lo..s_hi);
            let (h_lo, h_hi) = FIELD_H_RANGE;
            let (n_lo, n_hi) = FIELD_SNR_RANGE;
            return Some(Draw {
                id: 0,
                // Not one of the five: the label is never read (simulated with `None`).
                label: classifier_core::WakeLabel::E1,
                spec: WakeSpec::two_p(impulse_p, x0, y0, s),
                warmup: rng.random_range(0.0..20.0),
                h_over_l: Some(rng.random_range(h_lo..h_hi)),
                noise: Some(Noise {
                    snr_db: rng.random_range(n_lo..n_hi),
                    seed: rng.random(),
                }),
            });
        }
    }
    None
}

/// The samples of input `i` of `kind` (seeded by `seed`, `kind` and `i`), as [`non_wakes`]
/// extracts them.
pub fn samples_of(
    model: &SensorModel,
    kind: NonWakeKind,
    i: usize,
    seed: u64,
) -> Result<Vec<f64>, Failure> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(1000 * kind as u64 + i as u64);
    let sim = |d: &Draw| {
        model
            .simulate_placed(&d.spec, d.warmup, None, d.h_over_l.unwrap_or(0.2))
            .map_err(|e| Failure::Simulation(e.to_string()))
    };
    match kind {
        NonWakeKind::Scaled => {
            let d = envelope_draws(Envelope::Field, 1, rng.random())[i % 5];
            let s = d
                .simulate(model)
                .map_err(|e| Failure::Simulation(e.to_string()))?;
            Ok(s.samples.iter().map(|x| 1000.0 * x).collect())
        }
        NonWakeKind::Other2P => {
            let d = other_draw(&mut rng)
                .ok_or_else(|| Failure::Simulation("no other-regime draw found".into()))?;
            let mut s = sim(&d)?.samples;
            if let Some(n) = d.noise {
                add_sensor_noise(&mut s, n.snr_db, n.seed);
            }
            Ok(s)
        }
        _ => Ok(synthetic(
            kind,
            model.config().samples,
            model.config().dt,
            &mut rng,
        )),
    }
}

/// `per_kind` inputs of every kind, features of `set` extracted by classifier-core.
pub fn non_wakes(model: &SensorModel, per_kind: usize, seed: u64, set: FeatureSet) -> Vec<NonWake> {
    let jobs: Vec<(NonWakeKind, usize)> = NonWakeKind::ALL
        .into_iter()
        .flat_map(|k| (0..per_kind).map(move |i| (k, i)))
        .collect();
    jobs.par_iter()
        .map(|&(kind, i)| {
            let extraction = samples_of(model, kind, i, seed).and_then(|s| {
                let w = to_window(&s).map_err(|e| Failure::Simulation(e.to_string()))?;
                extract(&w, set).map_err(Failure::Features)
            });
            NonWake { kind, extraction }
        })
        .collect()
}

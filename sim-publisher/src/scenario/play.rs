//! Playing a [`Scenario`]: each segment simulated as one stretch of U' (the wake's own time
//! running through it), cross-faded into the next, with the sensor noise of docs/scenarios.md.

use anyhow::Context;
use classifier_core::WakeLabel;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use sim_physics::dataset::{Envelope, FIELD_H_RANGE, FIELD_SNR_RANGE, draw_wake_in};
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_physics::wake::WakeSpec;

use super::format::{Scenario, Segment, SegmentWake};

/// One played segment, ready to send.
pub struct Played {
    /// The segment's true label (`None`: no wake, or a 2P wake of no library regime).
    pub truth: Option<WakeLabel>,
    pub samples: Vec<f32>,
    pub description: String,
}

/// Plays a scenario's segments in order, `repeat` times.
pub struct Player {
    scenario: Scenario,
    rng: ChaCha8Rng,
    noise_free: bool,
    position: u64,
    /// The previous segment simulated past its end (noise-free), faded out over this one.
    tail: Vec<f64>,
    /// Noise standard deviation of the last wake: the sensor's floor in a no-wake segment.
    sigma: f64,
}

/// A segment's wake, resolved for this play.
struct Resolved {
    spec: Option<(WakeSpec, f64)>,
    truth: Option<WakeLabel>,
    h_over_l: f64,
    snr_db: Option<f64>,
}

fn uniform(rng: &mut ChaCha8Rng, (lo, hi): (f64, f64)) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

impl Player {
    /// A player whose field draws and noise follow `seed`.
    pub fn new(scenario: Scenario, seed: u64, noise_free: bool) -> Self {
        Self {
            scenario,
            rng: ChaCha8Rng::seed_from_u64(seed),
            noise_free,
            position: 0,
            tail: Vec::new(),
            sigma: 0.0,
        }
    }

    /// Segments played in all (segments x repeat).
    pub fn total(&self) -> u64 {
        self.scenario.segments.len() as u64 * u64::from(self.scenario.repeat)
    }

    fn segment(&self, position: u64) -> &Segment {
        let n = self.scenario.segments.len() as u64;
        &self.scenario.segments[(position % n) as usize]
    }

    fn resolve(&mut self, segment: &Segment) -> Resolved {
        let default_h = SensorConfig::default().h_over_l;
        match segment.wake {
            SegmentWake::Fixed { spec, warmup } => Resolved {
                spec: Some((spec, warmup)),
                truth: spec.truth_label(),
                h_over_l: segment.h_over_l.unwrap_or(default_h),
                snr_db: segment.snr_db.or(self.scenario.snr_db),
            },
            SegmentWake::Field(label) => {
                let label = label.unwrap_or_else(|| {
                    WakeLabel::ALL[self.rng.random_range(0..WakeLabel::ALL.len())]
                });
                let (spec, warmup) = draw_wake_in(Envelope::Field, label, &mut self.rng);
                let h = uniform(&mut self.rng, FIELD_H_RANGE);
                let snr = uniform(&mut self.rng, FIELD_SNR_RANGE);
                Resolved {
                    spec: Some((spec, warmup)),
                    truth: Some(label),
                    h_over_l: segment.h_over_l.unwrap_or(h),
                    snr_db: Some(segment.snr_db.unwrap_or(snr)),
                }
            }
            SegmentWake::None => Resolved {
                spec: None,
                truth: None,
                h_over_l: default_h,
                snr_db: None,
            },
        }
    }

    /// The next segment; `None` after the last.
    pub fn next_segment(&mut self) -> Option<anyhow::Result<Played>> {
        if self.position >= self.total() {
            return None;
        }
        let segment = self.segment(self.position).clone();
        let next_fade = if self.position + 1 < self.total() {
            self.segment(self.position + 1).fade
        } else {
            0
        };
        self.position += 1;
        Some(self.play(&segment, next_fade))
    }

    fn play(&mut self, segment: &Segment, next_fade: usize) -> anyhow::Result<Played> {
        let resolved = self.resolve(segment);
        let length = segment.samples + next_fade;
        let mut clean = match &resolved.spec {
            Some((spec, warmup)) => {
                let config = SensorConfig {
                    samples: length,
                    ..SensorConfig::default()
                };
                let model = SensorModel::new(&config).context("building the sensor model")?;
                model
                    .simulate_placed(spec, *warmup, resolved.truth, resolved.h_over_l)
                    .with_context(|| format!("simulating {spec:?}"))?
                    .samples
            }
            None => vec![0.0; length],
        };
        anyhow::ensure!(
            clean.len() == length,
            "the simulator returned {} samples, the segment needs {length}",
            clean.len()
        );
        let tail = clean.split_off(segment.samples);
        let own = clean;
        if resolved.spec.is_some() {
            self.sigma = match resolved.snr_db {
                Some(snr) if !self.noise_free => std_dev(&own) / 10f64.powf(snr / 20.0),
                _ => 0.0,
            };
        }
        let mut mixed = own;
        // The very first segment has nothing to fade from (a repeated timeline's first segment
        // fades from the last one from the second play on).
        if self.position > 1 {
            cross_fade(&mut mixed, &self.tail, segment.fade);
        }
        self.tail = tail;
        let mut samples: Vec<f32> = mixed.iter().map(|&u| u as f32).collect();
        if self.sigma > 0.0 && !self.noise_free {
            let noise = Normal::new(0.0, self.sigma).context("noise level")?;
            for u in &mut samples {
                *u = (f64::from(*u) + noise.sample(&mut self.rng)) as f32;
            }
        }
        Ok(Played {
            truth: resolved.truth,
            description: describe(&resolved, segment),
            samples,
        })
    }
}

/// Blends the first `fade` samples from `previous` (the last segment, continued) into `own`,
/// linearly: all previous at the segment's start, all own at the fade's end.
fn cross_fade(own: &mut [f64], previous: &[f64], fade: usize) {
    for (i, u) in own.iter_mut().take(fade).enumerate() {
        let w = (i as f64 + 0.5) / fade as f64;
        *u = (1.0 - w) * previous.get(i).copied().unwrap_or(0.0) + w * *u;
    }
}

fn std_dev(samples: &[f64]) -> f64 {
    let n = samples.len().max(1) as f64;
    let mean = samples.iter().sum::<f64>() / n;
    (samples.iter().map(|u| (u - mean).powi(2)).sum::<f64>() / n).sqrt()
}

fn describe(resolved: &Resolved, segment: &Segment) -> String {
    let wake = match resolved.spec {
        None => "no wake".to_string(),
        Some((WakeSpec::TwoS { gamma_abs, .. }, _)) => format!("2S |Gamma|={gamma_abs:.3}"),
        Some((
            WakeSpec::TwoP {
                impulse_p,
                x0,
                y0,
                strength_s,
                ..
            },
            warmup,
        )) => {
            format!("2P P={impulse_p} X0={x0:.3} Y0={y0:.3} S={strength_s:.3} warm-up={warmup:.2}")
        }
    };
    let noise = match resolved.snr_db {
        Some(snr) if resolved.spec.is_some() => {
            format!(" h={:.3} SNR={snr:.1} dB", resolved.h_over_l)
        }
        _ => String::new(),
    };
    let fade = if segment.fade > 0 {
        format!(" fade={} samples", segment.fade)
    } else {
        String::new()
    };
    format!("{wake}{noise}{fade}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cross_fade_runs_from_the_previous_signal_to_the_new_one() {
        let mut own = vec![1.0; 6];
        cross_fade(&mut own, &[-1.0; 4], 4);
        // Weights (i + 0.5) / 4 of the new signal: -0.75, -0.25, 0.25, 0.75, then the new one.
        assert_eq!(own, [-0.75, -0.25, 0.25, 0.75, 1.0, 1.0]);
    }

    #[test]
    fn segments_join_where_the_previous_one_would_have_gone_on() {
        // Two plays of one vK segment with a fade: the second segment's faded samples mix the
        // first one's continuation, which is the same street one segment later.
        let text =
            "repeat = 2\n[[segment]]\nwake = \"vk\"\ngamma = 0.4\nduration = 1.28\nfade = 0.64";
        let scenario = super::super::format::parse(text).unwrap();
        let mut player = Player::new(scenario, 1, true);
        let first = player.next_segment().unwrap().unwrap();
        let second = player.next_segment().unwrap().unwrap();
        assert!(player.next_segment().is_none());
        assert_eq!(first.samples.len(), 128);
        assert_eq!(first.truth, Some(WakeLabel::Vk));
        // The street translates rigidly and periodically: simulated alone for 128 + 64 samples
        // its samples 128.. are the continuation the fade mixes in.
        let config = SensorConfig {
            samples: 192,
            ..SensorConfig::default()
        };
        let model = SensorModel::new(&config).unwrap();
        let spec = WakeSpec::two_s(sim_physics::wake::StreetKind::Vk, 0.4, 0.0);
        let long = model
            .simulate_placed(&spec, 0.0, None, 0.2)
            .unwrap()
            .samples;
        assert_eq!(
            first.samples[..],
            long[..128].iter().map(|&u| u as f32).collect::<Vec<_>>()[..]
        );
        for i in 0..64 {
            let w = (i as f64 + 0.5) / 64.0;
            let want = ((1.0 - w) * long[128 + i] + w * long[i]) as f32;
            assert_eq!(second.samples[i], want, "sample {i}");
        }
    }
}

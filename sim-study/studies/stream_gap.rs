//! Why the streamed windows of `scenarios/field-random.toml` score below `evaluate` on field
//! wakes (issue 25, steady accuracy; docs/results.md, "Tracking").
//!
//! Replays the scenario player of `sim-publisher stream --scenario` for the tracker's
//! validation seeds (its draws and noise, sample for sample: three field wakes of three
//! windows and two windows of no wake, ten times), classifies every window the tracker's
//! steady accuracy scored (hop 64, wholly inside a truth segment of at least two windows, from
//! one window after its start, two wakes of one label in a row one segment) with the embedded
//! field library, marks those inside one wake (how it is scored now), and sets beside each
//! wake the windows `evaluate` would have drawn of it:
//! - `evaluate`: the wake's first window simulated alone (placed so that its closest vortex
//!   over that window is at h, noise at the SNR of that window);
//! - `aged`: the same, but starting where the stream's steady window starts (one and two
//!   windows into the segment): the wake as old as in the stream, placed and noised per
//!   window;
//! - `stream`: the stream's own windows (placed over the whole segment, noise at the SNR of
//!   the whole segment).
//!
//! Prints per-label accuracy (unknown counted wrong) of each, the confusions, the one-wake
//! windows' accuracy against their own SNR and the majority vote of each wake's windows; with
//! `envelope`, the field library on `evaluate`'s own draws of four seeds.
//! `cargo run --release -p sim-study --example stream_gap -- [SEED_BASE [SEEDS]] [envelope]`
//! (default 7001 10: the tracker's validation seeds; never the reported 9001-9010).

use classifier_core::WakeLabel;
use classifier_core::classify::classify_window;
use classifier_core::config::WINDOW_LEN;
use classifier_core::default_library;
use classifier_core::library::Table;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;
use sim_physics::dataset::{Envelope, FIELD_H_RANGE, FIELD_SNR_RANGE, draw_wake_in};
use sim_physics::signal::{SensorConfig, SensorModel, add_sensor_noise};
use sim_physics::wake::WakeSpec;

/// The scenario's segments: three field wakes of 122.88 time units, no wake for 81.92.
const WAKE_SAMPLES: usize = 3 * WINDOW_LEN;
const GAP_SAMPLES: usize = 2 * WINDOW_LEN;
const REPEAT: usize = 10;
/// `classifier run --hop` of `inspector track`.
const HOP: usize = 64;

/// One played segment.
struct Played {
    truth: Option<WakeLabel>,
    start: usize,
    len: usize,
    wake: Option<(WakeSpec, f64, f64, f64)>,
    /// Noise standard deviation added to the segment.
    sigma: f64,
    /// The noise-free samples.
    clean: Vec<f64>,
}

fn uniform(rng: &mut ChaCha8Rng, (lo, hi): (f64, f64)) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

fn std_dev(samples: &[f64]) -> f64 {
    let n = samples.len().max(1) as f64;
    let mean = samples.iter().sum::<f64>() / n;
    (samples.iter().map(|u| (u - mean).powi(2)).sum::<f64>() / n).sqrt()
}

/// The scenario player's stream of `seed` (sim-publisher `scenario/play.rs`, without fades).
fn play(seed: u64, model: &SensorModel) -> (Vec<Played>, Vec<f32>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut sigma = 0.0;
    let mut out = Vec::new();
    let mut stream = Vec::new();
    for position in 0..4 * REPEAT {
        let is_wake = position % 4 < 3;
        let len = if is_wake { WAKE_SAMPLES } else { GAP_SAMPLES };
        let (truth, wake, clean) = if is_wake {
            let label = WakeLabel::ALL[rng.random_range(0..WakeLabel::ALL.len())];
            let (spec, warmup) = draw_wake_in(Envelope::Field, label, &mut rng);
            let h = uniform(&mut rng, FIELD_H_RANGE);
            let snr = uniform(&mut rng, FIELD_SNR_RANGE);
            let clean = model
                .simulate_placed(&spec, warmup, Some(label), h)
                .expect("a field draw simulates")
                .samples;
            sigma = std_dev(&clean) / 10f64.powf(snr / 20.0);
            (Some(label), Some((spec, warmup, h, snr)), clean)
        } else {
            (None, None, vec![0.0; len])
        };
        let noise = Normal::new(0.0, sigma).expect("finite sigma");
        let start = stream.len();
        for &u in &clean {
            stream.push((f64::from(u as f32) + noise.sample(&mut rng)) as f32);
        }
        out.push(Played {
            truth,
            start,
            len,
            wake,
            sigma,
            clean,
        });
    }
    (out, stream)
}

/// A window the tracker's steady accuracy scores.
struct Scored {
    truth: Option<WakeLabel>,
    answer: Option<WakeLabel>,
    /// Index of the played segment the window starts in, and its start's offset in it.
    segment: usize,
    offset: usize,
    /// The window's own SNR, dB (clean std over the noise's), for wakes.
    snr_db: f64,
    /// Steady had every wake been a segment of its own: wholly inside one played segment,
    /// from one window after its start.
    one_wake: bool,
}

fn answer(table: &Table<'_>, window: &[f32]) -> Option<WakeLabel> {
    let w: &[f32; WINDOW_LEN] = window.try_into().ok()?;
    classify_window(table, w, 0).ok()?.answer()
}

/// Steady windows as `inspector track` scores them (truth segments merge equal labels).
fn steady_windows(table: &Table<'_>, played: &[Played], stream: &[f32]) -> Vec<Scored> {
    let mut truth: Vec<(usize, usize, Option<WakeLabel>)> = Vec::new();
    for p in played {
        match truth.last_mut() {
            Some(t) if t.2 == p.truth => t.1 = p.start + p.len,
            _ => truth.push((p.start, p.start + p.len, p.truth)),
        }
    }
    let mut out = Vec::new();
    for (i, &(start, end, label)) in truth.iter().enumerate() {
        if end - start < 2 * WINDOW_LEN {
            continue;
        }
        let first = start + if i == 0 { 0 } else { WINDOW_LEN };
        for a in (first..=end - WINDOW_LEN).step_by(HOP) {
            let segment = played
                .iter()
                .rposition(|p| p.start <= a)
                .expect("a segment starts at 0");
            let p = &played[segment];
            let offset = a - p.start;
            let snr_db = if p.sigma > 0.0 && offset + WINDOW_LEN <= p.len {
                20.0 * (std_dev(&p.clean[offset..offset + WINDOW_LEN]) / p.sigma).log10()
            } else {
                f64::NAN
            };
            let one_wake = (segment == 0 || offset >= WINDOW_LEN) && offset + WINDOW_LEN <= p.len;
            out.push(Scored {
                truth: label,
                answer: answer(table, &stream[a..a + WINDOW_LEN]),
                segment,
                offset,
                snr_db,
                one_wake,
            });
        }
    }
    out
}

/// `evaluate`'s window of a wake `age` samples into it: placed and noised over that window.
fn window_of(
    model: &SensorModel,
    wake: (WakeSpec, f64, f64, f64),
    label: WakeLabel,
    age: usize,
    noise_seed: u64,
) -> Vec<f32> {
    let (spec, warmup, h, snr) = wake;
    let dt = model.config().dt;
    let mut s = model
        .simulate_placed(&spec, warmup + age as f64 * dt, Some(label), h)
        .expect("a field draw simulates")
        .samples;
    add_sensor_noise(&mut s, snr, noise_seed);
    s.iter().map(|&u| u as f32).collect()
}

#[derive(Default, Clone, Copy)]
struct Tally {
    n: usize,
    right: usize,
}

impl Tally {
    fn add(&mut self, right: bool) {
        self.n += 1;
        self.right += usize::from(right);
    }
    fn pct(self) -> String {
        if self.n == 0 {
            return "-".into();
        }
        format!(
            "{:.1}% of {}",
            100.0 * self.right as f64 / self.n as f64,
            self.n
        )
    }
}

fn label_index(l: Option<WakeLabel>) -> usize {
    l.map_or(WakeLabel::ALL.len(), |l| l.to_u8() as usize)
}

const NAMES: [&str; 6] = ["vK", "rvK", "E1", "O1", "O2", "unknown"];

fn main() {
    let args: Vec<u64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let base = args.first().copied().unwrap_or(7001);
    let seeds = args.get(1).copied().unwrap_or(10);
    let table = default_library::field().expect("the embedded field library");
    let long = SensorModel::new(&SensorConfig {
        samples: WAKE_SAMPLES,
        ..SensorConfig::default()
    })
    .expect("sensor model");
    let one = SensorModel::new(&SensorConfig::default()).expect("sensor model");
    struct SeedOut {
        scored: Vec<Scored>,
        played: Vec<Played>,
        /// Per wake segment: evaluate's answer, and the aged windows' at one and two windows.
        reference: Vec<Option<[Option<WakeLabel>; 3]>>,
    }
    let outs: Vec<SeedOut> = (base..base + seeds)
        .into_par_iter()
        .map(|seed| {
            let (played, stream) = play(seed, &long);
            let scored = steady_windows(&table, &played, &stream);
            let reference = played
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    let (wake, label) = (p.wake?, p.truth?);
                    let noise = seed * 1000 + i as u64;
                    Some([0, WINDOW_LEN, 2 * WINDOW_LEN].map(|age| {
                        answer(
                            &table,
                            &window_of(&one, wake, label, age, noise + age as u64),
                        )
                    }))
                })
                .collect();
            SeedOut {
                scored,
                played,
                reference,
            }
        })
        .collect();
    report(
        &outs
            .iter()
            .map(|o| (&o.scored[..], &o.played[..], &o.reference[..]))
            .collect::<Vec<_>>(),
    );
    if std::env::args().any(|a| a == "envelope") {
        envelope_check(&table, &one);
    }
}

/// `evaluate`'s own draws (`envelope_draws`) of the field validation seeds and of two seeds
/// used for nothing else, per label (right, and `unknown`): the population the field library's
/// figures are of.
fn envelope_check(table: &Table<'_>, model: &SensorModel) {
    for seed in [555, 557, 7777, 8888] {
        let draws = sim_physics::dataset::envelope_draws(Envelope::Field, 300, seed);
        let answers: Vec<(WakeLabel, Option<WakeLabel>)> = draws
            .par_iter()
            .map(|d| {
                let s = d.simulate(model).expect("a field draw simulates").samples;
                let w: Vec<f32> = s.iter().map(|&u| u as f32).collect();
                (d.label, answer(table, &w))
            })
            .collect();
        let right = answers.iter().filter(|a| Some(a.0) == a.1).count();
        print!(
            "evaluate's field draws, seed {seed}, 300 per label: {:.1}%;",
            100.0 * right as f64 / answers.len() as f64
        );
        for label in WakeLabel::ALL {
            let mut t = Tally::default();
            let mut unknown = 0;
            for a in answers.iter().filter(|a| a.0 == label) {
                t.add(a.1 == Some(label));
                unknown += usize::from(a.1.is_none());
            }
            print!(" {} {} ({unknown} unknown);", label.name(), t.pct());
        }
        println!();
    }
}

type SeedView<'a> = (
    &'a [Scored],
    &'a [Played],
    &'a [Option<[Option<WakeLabel>; 3]>],
);

fn report(outs: &[SeedView<'_>]) {
    let mut steady = [Tally::default(); 6];
    let mut one_wake = [Tally::default(); 6];
    let mut straddling = [Tally::default(); 6];
    let mut ref_confusion = [[0usize; 6]; 6];
    let mut confusion = [[0usize; 6]; 6];
    let mut by_offset = [[Tally::default(); 3]; 6];
    let mut by_snr = [Tally::default(); 5];
    let mut references = [[Tally::default(); 3]; 5];
    let mut vote = Tally::default();
    let mut vote_windows = Tally::default();
    for &(scored, played, reference) in outs {
        for s in scored {
            let t = label_index(s.truth);
            let right = s.answer == s.truth;
            steady[t].add(right);
            if s.one_wake {
                one_wake[t].add(right);
            } else {
                straddling[t].add(right);
            }
            confusion[t][label_index(s.answer)] += 1;
            if s.truth.is_some() {
                by_offset[t][(s.offset * 3 / WAKE_SAMPLES).min(2)].add(right);
                let bin = match s.snr_db {
                    x if x < 10.0 => 0,
                    x if x < 15.0 => 1,
                    x if x < 20.0 => 2,
                    x if x < 30.0 => 3,
                    _ => 4,
                };
                if s.snr_db.is_finite() && s.one_wake {
                    by_snr[bin].add(right);
                }
            }
        }
        for (i, r) in reference.iter().enumerate() {
            let (Some(r), Some(label)) = (r, played[i].truth) else {
                continue;
            };
            for (k, a) in r.iter().enumerate() {
                references[label.to_u8() as usize][k].add(*a == Some(label));
                ref_confusion[label.to_u8() as usize][label_index(*a)] += 1;
            }
            // The majority of the wake's own steady windows (one wake per segment).
            let own: Vec<Option<WakeLabel>> = scored
                .iter()
                .filter(|s| s.segment == i && s.one_wake)
                .map(|s| s.answer)
                .collect();
            if own.is_empty() {
                continue;
            }
            let mut counts = [0usize; 6];
            own.iter().for_each(|a| counts[label_index(*a)] += 1);
            let best = (0..6).max_by_key(|&k| counts[k]).unwrap_or(5);
            vote.add(best == label.to_u8() as usize);
            for _ in 0..own.len() {
                vote_windows.add(best == label.to_u8() as usize);
            }
        }
    }
    let all = |t: &[Tally]| {
        t.iter().fold(Tally::default(), |a, b| Tally {
            n: a.n + b.n,
            right: a.right + b.right,
        })
    };
    println!("steady windows as scored with same-label wakes merged, per-window answers:");
    println!(
        "  all {}, wakes {}",
        all(&steady).pct(),
        all(&steady[..5]).pct()
    );
    println!(
        "label    stream steady      evaluate (1st window)  aged 1 window      aged 2 windows     stream 1st/2nd/3rd third of the segment"
    );
    for (i, name) in NAMES.iter().enumerate() {
        let r = references.get(i);
        let col = |k: usize| r.map_or("-".into(), |r| r[k].pct());
        println!(
            "{name:8} {:18} {:22} {:18} {:18} {}",
            steady[i].pct(),
            col(0),
            col(1),
            col(2),
            by_offset[i].map(|t| t.pct()).join(" / ")
        );
    }
    let sum = |k: usize| all(&references.map(|r| r[k]));
    println!(
        "wakes    {:18} {:22} {:18} {:18}",
        all(&steady[..5]).pct(),
        sum(0).pct(),
        sum(1).pct(),
        sum(2).pct()
    );
    println!(
        "one wake per segment (same-label wakes apart): all {}, wakes {}; windows across two \
         wakes of one label (or in the first window of the second): {}",
        all(&one_wake).pct(),
        all(&one_wake[..5]).pct(),
        all(&straddling).pct()
    );
    for (i, name) in NAMES.iter().enumerate() {
        println!(
            "  {name:8} one wake {:18} across {}",
            one_wake[i].pct(),
            straddling[i].pct()
        );
    }
    for (title, m) in [
        ("stream steady windows (merged)", &confusion),
        (
            "evaluate's windows, first and aged (3 per wake)",
            &ref_confusion,
        ),
    ] {
        println!("{title}, confusion (rows truth, columns answer):");
        println!("         {}", NAMES.map(|n| format!("{n:>8}")).join(""));
        for (i, row) in m.iter().enumerate() {
            println!("{:8} {}", NAMES[i], row.map(|c| format!("{c:>8}")).join(""));
        }
    }
    println!("one-wake stream windows by their own SNR (clean std of the window over the noise):");
    for (name, t) in ["< 10 dB", "10-15 dB", "15-20 dB", "20-30 dB", ">= 30 dB"]
        .iter()
        .zip(by_snr)
    {
        println!("  {name:9} {}", t.pct());
    }
    println!(
        "majority of each wake's one-wake windows: {} of wakes, {} of their windows",
        vote.pct(),
        vote_windows.pct()
    );
}

//! **Question:** Which window statistic tells a street from a pure tone or a harmonic series
//! whose harmonics have random phases, and at which thresholds?
//! **Result:** docs/results.md, Answering `unknown`, "Periodic inputs".
//!
//! On the validation seeds (field wakes 555, field wakes 557 re-noised at 5 dB, protocol wakes
//! 556, non-wake inputs 556; 200 tones and 200 harmonic series): writes every input's
//! [`classifier_core::features::periodicity::Harmonics`], what the shipped field library votes
//! and whether it rejects it, to `periodic.csv` (argument 1, default `/tmp/periodic.csv`), for
//! plots; prints what the shipped rule rejects of each set, then what each candidate rule
//! rejects on top of the library's own rules (the table of docs/results.md).
//!
//! `cargo run --release -p sim-study --example periodic_reject [-- OUT.csv]`

use classifier_core::classify::classify;
use classifier_core::default_library;
use classifier_core::features::periodicity::{PeriodicRule, SHIPPED};
use classifier_core::features::{Extraction, FeatureSet, extract};
use rayon::prelude::*;
use sim_physics::dataset::{Envelope, envelope_draws, protocol_draws};
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::nonwake::{NonWakeKind, samples_of};
use sim_study::progress::Progress;
use sim_study::samples::sample::to_window;
use sim_study::samples::simulate::simulate_windows;
use sim_study::seeds::VALIDATION;
use sim_study::validation::{LOW_SNR_DB, PER_REGIME};

/// Periodic inputs of each kind.
const PER_KIND: usize = 200;

/// One input: its set, what it truly is, and its extraction (`None`: no features).
struct Input {
    set: &'static str,
    truth: String,
    extraction: Option<Extraction>,
}

fn wakes(model: &SensorModel, set: &'static str, envelope: Envelope, seed: u64) -> Vec<Input> {
    let mut draws = match envelope {
        Envelope::Paper => protocol_draws(PER_REGIME, seed),
        Envelope::Field => envelope_draws(envelope, PER_REGIME, seed),
    };
    if set.contains("5 dB") {
        draws = draws.iter().map(|d| d.with_snr(LOW_SNR_DB)).collect();
    }
    let windows = simulate_windows(model, &draws, &Progress::shown(true)).expect("windows");
    draws
        .iter()
        .zip(&windows)
        .map(|(d, w)| Input {
            set,
            truth: d.label.name().into(),
            extraction: w
                .as_ref()
                .ok()
                .and_then(|w| extract(w, FeatureSet::Field).ok()),
        })
        .collect()
}

fn periodic(model: &SensorModel, kind: NonWakeKind) -> Vec<Input> {
    (0..PER_KIND)
        .into_par_iter()
        .map(|i| Input {
            set: kind.name(),
            truth: kind.name().into(),
            extraction: samples_of(model, kind, i, VALIDATION.non_wakes)
                .ok()
                .and_then(|x| to_window(&x).ok())
                .and_then(|w| extract(&w, FeatureSet::Field).ok()),
        })
        .collect()
}

fn main() {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "/tmp/periodic.csv".into());
    let model = SensorModel::new(&SensorConfig::default()).expect("sensor model");
    let table = default_library::field().expect("field library");
    let mut inputs = wakes(&model, "field 555", Envelope::Field, VALIDATION.field);
    inputs.extend(wakes(
        &model,
        "field 557 5 dB",
        Envelope::Field,
        VALIDATION.field_second,
    ));
    inputs.extend(wakes(
        &model,
        "protocol 556",
        Envelope::Paper,
        VALIDATION.protocol,
    ));
    inputs.extend(periodic(&model, NonWakeKind::Tone));
    inputs.extend(periodic(&model, NonWakeKind::Harmonics));
    let mut csv = String::from(
        "set,truth,class,answer,library_rejects,nearest,line_fraction,fundamental_fraction,snr2,snr3,psi2,psi3\n",
    );
    let mut tally: Vec<(&str, usize, usize)> = vec![];
    for i in &inputs {
        let c = i
            .extraction
            .as_ref()
            .and_then(|e| classify(&table, e, 0).ok());
        let rejected = c.is_none_or(|c| c.rejected);
        match tally.iter_mut().find(|t| t.0 == i.set) {
            Some(t) => (t.1, t.2) = (t.1 + rejected as usize, t.2 + 1),
            None => tally.push((i.set, rejected as usize, 1)),
        }
        let Some((c, e)) = c.zip(i.extraction.as_ref()) else {
            continue;
        };
        let h = e.harmonics;
        // Rejected by the library's own rules (distance, envelope), whatever the periodic rule
        // says: the thresholds below are chosen for what those let through.
        let header = table.header();
        let by_library = c.nearest_distance > header.reject_distance
            || e.envelope_variation < header.min_envelope_variation[c.class as usize];
        let angle = |p: [f32; 2]| libm::atan2f(p[1], p[0]);
        csv += &format!(
            "{},{},{:?},{},{},{},{},{},{},{},{},{}\n",
            i.set,
            i.truth,
            c.class,
            c.answer_name(),
            by_library,
            c.nearest_distance,
            h.line_fraction,
            h.fundamental_fraction,
            h.snr[0],
            h.snr[1],
            angle(h.phase[0]),
            angle(h.phase[1])
        );
    }
    std::fs::write(&out, csv).expect("write the csv");
    for (set, rejected, total) in tally {
        println!("{set}: {rejected}/{total} unknown");
    }
    candidates(&table, &inputs);
}

/// The candidates of docs/results.md's table: for each, periodic inputs rejected (by any rule)
/// and wakes the candidate rejects that the library's own rules answer.
fn candidates(table: &classifier_core::Table<'_>, inputs: &[Input]) {
    let header = table.header();
    let verdicts: Vec<(
        &Input,
        Option<(bool, classifier_core::features::periodicity::Harmonics)>,
    )> = inputs
        .iter()
        .map(|i| {
            let v = i.extraction.as_ref().and_then(|e| {
                let c = classify(table, e, 0).ok()?;
                let by_library = c.nearest_distance > header.reject_distance
                    || e.envelope_variation < header.min_envelope_variation[c.class as usize];
                Some((by_library, e.harmonics))
            });
            (i, v)
        })
        .collect();
    let rules: [(&str, PeriodicRule); 4] = [
        ("shipped", SHIPPED),
        (
            "tone fraction 0.99",
            PeriodicRule {
                tone_fraction: 0.99,
                ..SHIPPED
            },
        ),
        (
            "series fraction 0.98",
            PeriodicRule {
                series_fraction: 0.98,
                ..SHIPPED
            },
        ),
        (
            "phase tolerance 0.25 (psi_2)",
            PeriodicRule {
                phase_tolerance: [0.25, SHIPPED.phase_tolerance[1]],
                ..SHIPPED
            },
        ),
    ];
    let sets = [
        "tone",
        "harmonics",
        "field 555",
        "field 557 5 dB",
        "protocol 556",
    ];
    for (name, rule) in rules {
        let cells: Vec<String> = sets
            .iter()
            .map(|&set| {
                let of: Vec<_> = verdicts.iter().filter(|(i, _)| i.set == set).collect();
                let periodic = set == "tone" || set == "harmonics";
                let n = of
                    .iter()
                    .filter(|(_, v)| match v {
                        None => periodic,
                        Some((library, h)) => {
                            let by_rule = rule.rejects(h, true);
                            if periodic {
                                *library || by_rule
                            } else {
                                !*library && by_rule
                            }
                        }
                    })
                    .count();
                format!("{set} {n}/{}", of.len())
            })
            .collect();
        println!("{name}: {}", cells.join(", "));
    }
}

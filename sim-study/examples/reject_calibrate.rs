//! Chooses the field library's rejection rule on validation seeds (field wakes seed 555,
//! non-wake inputs seed 556, field wakes re-noised at 5 dB seed 557; none is a reported test
//! seed or a gate seed): builds the field library as `build-library` does, then prints what
//! each candidate rule rejects.
//!
//! - the rejection distance: quantiles of the library's leave-one-out distances, times margins;
//! - the per-class envelope thresholds (`library_build::envelope_thresholds`): quantiles of the
//!   envelope variation of the class's library entries, times margins.
//!
//! `cargo run --release -p sim-study --example reject_calibrate`

use classifier_core::classify::classify;
use classifier_core::features::FeatureSet;
use classifier_core::library::{LibraryHeader, Table};
use sim_physics::dataset::{Envelope, envelope_draws};
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::library_build::{
    DEFAULT_SEED, ENVELOPE_CLASSES, ENVELOPE_MARGIN, ENVELOPE_QUANTILE, Sample, build,
    envelope_thresholds, leave_one_out_distances, simulate_and_extract,
};
use sim_study::nonwake::{NonWakeKind, non_wakes};

/// Fraction of `inputs` (extractions, `None` = no features) that `header` rejects.
fn rejected(
    header: &LibraryHeader,
    features: &[f32],
    labels: &[classifier_core::WakeLabel],
    inputs: &[Option<&classifier_core::features::Extraction>],
) -> f64 {
    let table = Table::from_slices(header, features, labels).expect("library table");
    let n = inputs
        .iter()
        .filter(|e| {
            e.and_then(|e| classify(&table, e, 0).ok())
                .is_none_or(|c| c.rejected)
        })
        .count();
    n as f64 / inputs.len().max(1) as f64
}

fn extractions(samples: &[Sample]) -> Vec<Option<&classifier_core::features::Extraction>> {
    samples.iter().map(|s| s.extraction.as_ref().ok()).collect()
}

fn main() {
    let model = SensorModel::new(&SensorConfig::default()).expect("sensor model");
    let built = build(
        &model,
        Envelope::Field,
        400,
        DEFAULT_SEED,
        FeatureSet::Field,
        true,
    )
    .expect("library");
    let lib = &built.library;
    let wakes = simulate_and_extract(
        &model,
        &envelope_draws(Envelope::Field, 200, 555),
        0,
        FeatureSet::Field,
        true,
    )
    .expect("validation wakes");
    let noisy: Vec<_> = envelope_draws(Envelope::Field, 200, 557)
        .iter()
        .map(|d| d.with_snr(5.0))
        .collect();
    let wakes_5db =
        simulate_and_extract(&model, &noisy, 0, FeatureSet::Field, true).expect("5 dB wakes");
    let nw = non_wakes(&model, 50, 556, FeatureSet::Field);
    let nw: Vec<_> = nw
        .iter()
        .filter(|n| n.kind != NonWakeKind::Other2P)
        .map(|n| n.extraction.as_ref().ok())
        .collect();
    let (w, w5) = (extractions(&wakes), extractions(&wakes_5db));
    let report = |name: &str, h: &LibraryHeader| {
        println!(
            "{name}: field wakes rejected {:.3}, 5 dB wakes {:.3}, non-wakes {:.3}",
            rejected(h, &lib.features, &lib.labels, &w),
            rejected(h, &lib.features, &lib.labels, &w5),
            rejected(h, &lib.features, &lib.labels, &nw)
        );
    };
    report("shipped rule", &lib.header);
    let mut distance_only = lib.header.clone();
    distance_only.min_envelope_variation = [0.0; 4];
    report("distance only", &distance_only);
    // What the envelope gate costs in accuracy: wakes it rejects that were labelled right.
    let table = Table::from_slices(&distance_only, &lib.features, &lib.labels).expect("table");
    let steadiest = lib.header.min_envelope_variation;
    for (name, set) in [("field", &wakes), ("5 dB", &wakes_5db)] {
        let (mut right, mut wrong) = (0, 0);
        for s in set.iter() {
            let Some(c) = s
                .extraction
                .as_ref()
                .ok()
                .and_then(|e| classify(&table, e, 0).ok())
            else {
                continue;
            };
            if !c.rejected && c.extraction.envelope_variation < steadiest[c.class as usize] {
                if c.label == s.label {
                    right += 1;
                } else {
                    wrong += 1;
                }
            }
        }
        println!(
            "{name}: the envelope gate rejects {right} wakes labelled right, {wrong} labelled wrong"
        );
    }

    let every = envelope_thresholds(&built.samples, ENVELOPE_QUANTILE, ENVELOPE_MARGIN);
    for (c, &t) in every.iter().enumerate() {
        let mut h = distance_only.clone();
        h.min_envelope_variation[c] = t;
        report(&format!("envelope gate of class {c} alone"), &h);
    }
    let mut loo = leave_one_out_distances(&lib.header, &lib.features, &lib.labels);
    loo.sort_by(f32::total_cmp);
    for q in [0.98] {
        let t = loo[((loo.len() - 1) as f64 * q).round() as usize];
        for m in [1.1f32, 1.2] {
            let mut h = lib.header.clone();
            h.reject_distance = t * m;
            report(&format!("distance q {q} x{m} = {:.3}", t * m), &h);
        }
    }
    for q in [0.005, 0.01, 0.02, 0.03] {
        for m in [0.6f32, 0.7, 0.8, 0.9] {
            let mut h = lib.header.clone();
            let all = envelope_thresholds(&built.samples, q, m);
            h.min_envelope_variation = [0.0; 4];
            for c in ENVELOPE_CLASSES {
                h.min_envelope_variation[c as usize] = all[c as usize];
            }
            let t = h.min_envelope_variation.map(|x| (x * 1e4).round() / 1e4);
            report(&format!("envelope q {q} x{m} = {t:?}"), &h);
        }
    }
}

//! **Question:** Which rejection distance and envelope thresholds should the field library answer `unknown` with?
//! **Result:** docs/results.md, Answering `unknown`.
//!
//! Chooses the field library's rejection rule on validation seeds (field wakes seed 555,
//! non-wake inputs seed 556, field wakes re-noised at 5 dB seed 557; none is a reported test
//! seed or a gate seed): builds the field library as `build-library` does, then prints what
//! each candidate rule rejects.
//!
//! - the rejection distance: quantiles of the library's leave-one-out distances, times margins;
//! - the per-class envelope thresholds (`library::calibration::envelope_thresholds`): quantiles of the
//!   envelope variation of the class's library entries, times margins.
//!
//! `cargo run --release -p sim-study --example reject_calibrate`

use classifier_core::classify::classify;
use classifier_core::features::{Extraction, FeatureSet};
use classifier_core::library::{LibraryHeader, Table};
use sim_physics::dataset::Envelope;
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::library::assembly::AssembledLibrary;
use sim_study::library::build::{BuildSpec, BuiltLibrary, build};
use sim_study::library::calibration::{
    ENVELOPE_QUANTILE, envelope_thresholds, gated_envelope_thresholds, leave_one_out_distances,
};
use sim_study::library::entries::Entries;
use sim_study::progress::Progress;
use sim_study::samples::sample::Sample;
use sim_study::seeds;
use sim_study::validation::ValidationSets;

/// Fraction of `inputs` (extractions, `None` = no features) that `header` rejects.
fn rejected(
    header: &LibraryHeader,
    features: &[f32],
    labels: &[classifier_core::WakeLabel],
    inputs: &[Option<&Extraction>],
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

fn extractions(samples: &[Sample]) -> Vec<Option<&Extraction>> {
    samples.iter().map(|s| s.extraction.as_ref().ok()).collect()
}

/// The field library as `build-library` makes it, and the inputs its rules are judged on.
struct Calibration<'a> {
    built: &'a BuiltLibrary,
    validation: &'a ValidationSets,
}

impl Calibration<'_> {
    fn library(&self) -> &AssembledLibrary {
        &self.built.library
    }

    /// One line: what a rule (`header`) rejects of each validation set.
    fn report(&self, name: &str, header: &LibraryHeader) {
        let lib = self.library();
        let v = self.validation;
        let nw: Vec<_> = v
            .non_wakes
            .iter()
            .map(|n| n.extraction.as_ref().ok())
            .collect();
        println!(
            "{name}: field wakes rejected {:.3}, 5 dB wakes {:.3}, non-wakes {:.3}",
            rejected(header, &lib.features, &lib.labels, &extractions(&v.field)),
            rejected(
                header,
                &lib.features,
                &lib.labels,
                &extractions(&v.field_low_snr)
            ),
            rejected(header, &lib.features, &lib.labels, &nw)
        );
    }

    /// The shipped header without its envelope thresholds.
    fn distance_only(&self) -> LibraryHeader {
        let mut h = self.library().header.clone();
        h.min_envelope_variation = [0.0; 4];
        h
    }

    /// What the envelope gate costs in accuracy: wakes it rejects that were labelled right.
    fn gate_cost(&self) {
        let lib = self.library();
        let distance_only = self.distance_only();
        let table = Table::from_slices(&distance_only, &lib.features, &lib.labels).expect("table");
        let steadiest = lib.header.min_envelope_variation;
        let v = self.validation;
        for (name, set) in [("field", &v.field), ("5 dB", &v.field_low_snr)] {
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
    }

    /// Each class's envelope gate alone, on top of the distance rule.
    fn per_class_gates(&self) {
        let every = envelope_thresholds(
            &self.built.samples,
            ENVELOPE_QUANTILE,
            Entries::Drawn.envelope_margin(),
        );
        for (c, &t) in every.iter().enumerate() {
            let mut h = self.distance_only();
            h.min_envelope_variation[c] = t;
            self.report(&format!("envelope gate of class {c} alone"), &h);
        }
    }

    /// Rejection distances: a quantile of the leave-one-out distances times a margin.
    fn distance_sweep(&self) {
        let lib = self.library();
        let mut loo = leave_one_out_distances(&lib.header, &lib.features, &lib.labels);
        loo.sort_by(f32::total_cmp);
        for q in [0.98] {
            let t = loo[((loo.len() - 1) as f64 * q).round() as usize];
            for m in [1.1f32, 1.2] {
                let mut h = lib.header.clone();
                h.reject_distance = t * m;
                self.report(&format!("distance q {q} x{m} = {:.3}", t * m), &h);
            }
        }
    }

    /// Envelope thresholds of the gated classes: quantiles of their entries times margins.
    fn envelope_sweep(&self) {
        for q in [0.005, 0.01, 0.02, 0.03] {
            for m in [0.6f32, 0.7, 0.8, 0.9] {
                let mut h = self.distance_only();
                h.min_envelope_variation = gated_envelope_thresholds(&self.built.samples, q, m);
                let t = h.min_envelope_variation.map(|x| (x * 1e4).round() / 1e4);
                self.report(&format!("envelope q {q} x{m} = {t:?}"), &h);
            }
        }
    }
}

fn main() {
    let model = SensorModel::new(&SensorConfig::default()).expect("sensor model");
    let built = build(
        &model,
        &BuildSpec::new(Envelope::Field, 400, seeds::LIBRARY, FeatureSet::Field).drawn(),
        &Progress::shown(true),
    )
    .expect("library");
    let validation =
        ValidationSets::simulate(&model, &Progress::shown(true)).expect("validation sets");
    let calibration = Calibration {
        built: &built,
        validation: &validation,
    };
    calibration.report("shipped rule", &built.library.header);
    calibration.report("distance only", &calibration.distance_only());
    calibration.gate_cost();
    calibration.per_class_gates();
    calibration.distance_sweep();
    calibration.envelope_sweep();
}

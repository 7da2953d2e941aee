//! **Question:** What weight should the envelope variation have in the field distance?
//! **Result:** docs/results.md, Field mode, "The field features".
//!
//! Chooses the weight of the field set's last feature, `ln_envelope_variation`, on validation
//! seeds (field wakes 555, field wakes at 5 dB 557, protocol wakes 556; library seed 2017 with
//! 400 wakes per regime): kNN accuracy (f64, unquantized rows, no rejection) for each weight,
//! the other weights as shipped. Weight 0 is the nine features without it.
//!
//! `cargo run --release -p sim-study --example envelope_weight`
use classifier_core::features::FeatureSet;
use classifier_core::features::field::WEIGHTS;
use sim_physics::dataset::{Envelope, envelope_draws};
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::progress::Progress;
use sim_study::samples::simulate::simulate_and_extract;
use sim_study::seeds::{self, VALIDATION};

use sim_study::f64_knn::{rows, vote_accuracy as acc};

fn main() {
    let model = SensorModel::new(&SensorConfig::default()).unwrap();
    let lib = simulate_and_extract(
        &model,
        &envelope_draws(Envelope::Field, 400, seeds::LIBRARY),
        0,
        FeatureSet::Field,
        &Progress::HIDDEN,
    )
    .unwrap();
    let val = simulate_and_extract(
        &model,
        &envelope_draws(Envelope::Field, 200, VALIDATION.field),
        0,
        FeatureSet::Field,
        &Progress::HIDDEN,
    )
    .unwrap();
    let noisy: Vec<_> = envelope_draws(Envelope::Field, 200, VALIDATION.field_second)
        .iter()
        .map(|d| d.with_snr(5.0))
        .collect();
    let v5 = simulate_and_extract(&model, &noisy, 0, FeatureSet::Field, &Progress::HIDDEN).unwrap();
    let vp = simulate_and_extract(
        &model,
        &envelope_draws(Envelope::Paper, 200, VALIDATION.protocol),
        0,
        FeatureSet::Field,
        &Progress::HIDDEN,
    )
    .unwrap();
    let (lib, val, v5, vp) = (rows(&lib), rows(&val), rows(&v5), rows(&vp));
    for we in [0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0] {
        let mut w: Vec<f64> = WEIGHTS.iter().map(|&x| x as f64).collect();
        if let Some(last) = w.last_mut() {
            *last = we;
        }
        for k in [3usize, 5] {
            println!(
                "env weight {we} k {k}: field {:.3} 5dB {:.3} paper {:.3}",
                acc(&lib, &val, &w, k, 1000),
                acc(&lib, &v5, &w, k, 1000),
                acc(&lib, &vp, &w, k, 1000)
            );
        }
    }
}

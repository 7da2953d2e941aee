//! **Question:** How far does sensor noise move the stored field features?
//! **Result:** docs/results.md, Field mode, "The shipped field library on protocol wakes".
//!
//! Compares the stored field features of the same field wakes with and without their sensor
//! noise (validation seed 555): per regime and feature, the mean and spread of the shift the
//! noise causes, in units of the feature's spread over all these noisy wakes times its weight
//! (what the kNN distance sees); also the protocol wakes' (556) mean offset from the field
//! wakes' in the same units.
//!
//! `cargo run --release -p sim-study --example noise_shift`
use classifier_core::WakeLabel;
use classifier_core::features::field::{NAMES, WEIGHTS};
use classifier_core::features::{FeatureSet, extract};
use rayon::prelude::*;
use sim_physics::dataset::{Draw, Envelope, envelope_draws};
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::samples::sample::to_window;
use sim_study::seeds::VALIDATION;

fn features(model: &SensorModel, d: &Draw) -> Option<Vec<f64>> {
    let s = d.simulate(model).ok()?;
    let w = to_window(&s.samples).ok()?;
    let e = extract(&w, FeatureSet::Field).ok()?;
    Some(e.features.as_slice().iter().map(|&x| x as f64).collect())
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let m = v.iter().sum::<f64>() / n;
    (
        m,
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt(),
    )
}

type Row = (WakeLabel, Option<Vec<f64>>, Option<Vec<f64>>);

fn main() {
    let model = SensorModel::new(&SensorConfig::default()).expect("sensor model");
    let field = envelope_draws(Envelope::Field, 200, VALIDATION.field);
    let protocol = envelope_draws(Envelope::Paper, 200, VALIDATION.protocol);
    let rows: Vec<Row> = field
        .par_iter()
        .map(|d| {
            let clean = Draw { noise: None, ..*d };
            (d.label, features(&model, d), features(&model, &clean))
        })
        .collect();
    let prot: Vec<(WakeLabel, Option<Vec<f64>>)> = protocol
        .par_iter()
        .map(|d| (d.label, features(&model, d)))
        .collect();
    let dim = NAMES.len();
    let scale: Vec<f64> = (0..dim)
        .map(|j| {
            let v: Vec<f64> = rows.iter().filter_map(|r| Some(r.1.as_ref()?[j])).collect();
            WEIGHTS[j] as f64 / mean_sd(&v).1.max(1e-12)
        })
        .collect();
    for label in WakeLabel::ALL {
        println!(
            "{label:?}: feature  noise shift mean (sd)  protocol - field mean  [field sd, protocol sd]"
        );
        for j in 0..dim {
            let shift: Vec<f64> = rows
                .iter()
                .filter(|r| r.0 == label)
                .filter_map(|r| Some((r.1.as_ref()?[j] - r.2.as_ref()?[j]) * scale[j]))
                .collect();
            let f: Vec<f64> = rows
                .iter()
                .filter(|r| r.0 == label)
                .filter_map(|r| Some(r.1.as_ref()?[j] * scale[j]))
                .collect();
            let p: Vec<f64> = prot
                .iter()
                .filter(|r| r.0 == label)
                .filter_map(|r| Some(r.1.as_ref()?[j] * scale[j]))
                .collect();
            let (s, f, p) = (mean_sd(&shift), mean_sd(&f), mean_sd(&p));
            println!(
                "  {:<28} {:7.3} ({:5.3})   {:7.3}  [{:5.3}, {:5.3}]",
                NAMES[j],
                s.0,
                s.1,
                p.0 - f.0,
                f.1,
                p.1
            );
        }
    }
}

//! Chooses the weight of the field set's last feature, `ln_envelope_variation`, on validation
//! seeds (field wakes 555, field wakes at 5 dB 557, protocol wakes 556; library seed 2017 with
//! 400 wakes per regime): kNN accuracy (f64, unquantized rows, no rejection) for each weight,
//! the other weights as shipped. Weight 0 is the nine features without it.
//!
//! `cargo run --release -p sim-study --example envelope_weight`
use classifier_core::WakeLabel;
use classifier_core::features::FeatureSet;
use classifier_core::features::field::WEIGHTS;
use rayon::prelude::*;
use sim_physics::dataset::{Envelope, envelope_draws};
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::library_build::{Sample, simulate_and_extract};

fn rows(s: &[Sample]) -> Vec<(WakeLabel, Vec<f64>)> {
    s.iter()
        .filter_map(|x| {
            let e = x.extraction.as_ref().ok()?;
            let v: Vec<f64> = e.features.as_slice().iter().map(|&f| f as f64).collect();
            Some((x.label, v))
        })
        .collect()
}

/// Share of `total` validation wakes whose k-nearest vote (ties to the nearest tied class) is
/// their class; wakes without features count wrong.
fn acc(
    lib: &[(WakeLabel, Vec<f64>)],
    val: &[(WakeLabel, Vec<f64>)],
    w: &[f64],
    k: usize,
    total: usize,
) -> f64 {
    let d = w.len();
    let n = lib.len() as f64;
    let mut scale = vec![0.0; d];
    for j in 0..d {
        let m = lib.iter().map(|r| r.1[j]).sum::<f64>() / n;
        let v = lib.iter().map(|r| (r.1[j] - m).powi(2)).sum::<f64>() / n;
        scale[j] = w[j] / v.sqrt().max(1e-12);
    }
    let correct: usize = val
        .par_iter()
        .map(|q| {
            let mut ds: Vec<(f64, usize)> = lib
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    (
                        (0..d)
                            .map(|j| ((q.1[j] - r.1[j]) * scale[j]).powi(2))
                            .sum::<f64>(),
                        i,
                    )
                })
                .collect();
            ds.select_nth_unstable_by(k, |a, b| a.0.total_cmp(&b.0));
            let mut top: Vec<_> = ds[..k].to_vec();
            top.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut counts = [0usize; 4];
            for &(_, i) in &top {
                counts[lib[i].0.vote_class() as usize] += 1;
            }
            let max = *counts.iter().max().unwrap();
            let cls = top
                .iter()
                .map(|&(_, i)| lib[i].0.vote_class())
                .find(|c| counts[*c as usize] == max)
                .unwrap();
            usize::from(cls == q.0.vote_class())
        })
        .sum();
    correct as f64 / total as f64
}

fn main() {
    let model = SensorModel::new(&SensorConfig::default()).unwrap();
    let lib = simulate_and_extract(
        &model,
        &envelope_draws(Envelope::Field, 400, 2017),
        0,
        FeatureSet::Field,
        false,
    )
    .unwrap();
    let val = simulate_and_extract(
        &model,
        &envelope_draws(Envelope::Field, 200, 555),
        0,
        FeatureSet::Field,
        false,
    )
    .unwrap();
    let noisy: Vec<_> = envelope_draws(Envelope::Field, 200, 557)
        .iter()
        .map(|d| d.with_snr(5.0))
        .collect();
    let v5 = simulate_and_extract(&model, &noisy, 0, FeatureSet::Field, false).unwrap();
    let vp = simulate_and_extract(
        &model,
        &envelope_draws(Envelope::Paper, 200, 556),
        0,
        FeatureSet::Field,
        false,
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

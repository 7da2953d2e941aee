//! Chooses the field library's rejection rule on validation seeds (field wakes seed 555,
//! non-wake inputs seed 556; neither is a reported test seed nor a gate seed): prints the
//! library's leave-one-out distance quantiles and, for each, what it rejects.
//!
//! `cargo run --release -p sim-study --example reject_calibrate`

use classifier_core::classify::classify;
use classifier_core::default_library;
use classifier_core::features::FeatureSet;
use sim_physics::dataset::{Envelope, envelope_draws};
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::library_build::{leave_one_out_distances, simulate_and_extract};
use sim_study::nonwake::{NonWakeKind, non_wakes};

fn main() {
    let table = default_library::field().unwrap();
    let dim = table.dim();
    let mut features = Vec::new();
    let mut labels = Vec::new();
    for i in 0..table.len() {
        let (v, l) = table.entry(i).unwrap();
        features.extend_from_slice(v.as_slice());
        labels.push(l);
    }
    assert_eq!(features.len(), dim * labels.len());
    let mut loo = leave_one_out_distances(table.header(), &features, &labels);
    loo.sort_by(f32::total_cmp);
    let model = SensorModel::new(&SensorConfig::default()).unwrap();
    let wakes = simulate_and_extract(
        &model,
        &envelope_draws(Envelope::Field, 100, 555),
        0,
        FeatureSet::Field,
        false,
    )
    .unwrap();
    let wake_d: Vec<f32> = wakes
        .iter()
        .map(|s| {
            s.extraction
                .as_ref()
                .ok()
                .and_then(|e| classify(&table, e, 0).ok())
                .map_or(f32::INFINITY, |c| c.nearest_distance)
        })
        .collect();
    let nw = non_wakes(&model, 30, 556, FeatureSet::Field);
    let nw_d: Vec<f32> = nw
        .iter()
        .filter(|n| n.kind != NonWakeKind::Other2P)
        .map(|n| {
            n.extraction
                .as_ref()
                .ok()
                .and_then(|e| classify(&table, e, 0).ok())
                .map_or(f32::INFINITY, |c| c.nearest_distance)
        })
        .collect();
    let frac = |v: &[f32], t: f32| v.iter().filter(|&&d| d > t).count() as f64 / v.len() as f64;
    for q in [0.9, 0.95, 0.97, 0.98, 0.99, 0.995] {
        let t = loo[((loo.len() - 1) as f64 * q).round() as usize];
        for m in [1.0f32, 1.1, 1.2] {
            println!(
                "q {q} x{m}: threshold {:.3}: wakes rejected {:.3}, non-wakes rejected {:.3}",
                t * m,
                frac(&wake_d, t * m),
                frac(&nw_d, t * m)
            );
        }
    }
}

//! **Question:** How far could a larger table of the same features go?
//! **Result:** docs/results.md, Field mode, "Learned entries".
//!
//! How far a larger library of the same features could go: the f64 kNN (shipped weights, no
//! rejection) with field libraries of 2000 to `MAX` entries in the shipped shares (library seed
//! 2017, as `build-library` draws them), with and without protocol wakes of each 2P regime on
//! top (library seed 2017 + 500 000), scored on the validation seeds (field wakes 555 and 557,
//! protocol wakes 556). If even the largest table does not reach a goal, no choice of 2000
//! entries from that pool (editing, prototypes) can be expected to.
//!
//! `cargo run --release -p sim-study --example pool_bound [-- MAX]`
use classifier_core::features::FeatureSet;
use classifier_core::features::field::WEIGHTS;
use sim_physics::dataset::Envelope;
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::f64_knn::{Row, rows, simulated_rows, vote_accuracy};
use sim_study::progress::Progress;
use sim_study::samples::counts::{max_count, regime_counts, take_counts};
use sim_study::samples::simulate::extract_protocol;
use sim_study::seeds::{self, VALIDATION};

fn main() {
    let max: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(16_000);
    let model = SensorModel::new(&SensorConfig::default()).expect("sensor model");
    let field_pool = extract_protocol(
        &model,
        Envelope::Field,
        max_count(FeatureSet::Field, max),
        seeds::LIBRARY,
        FeatureSet::Field,
        &Progress::shown(true),
    )
    .expect("field pool");
    let protocol_pool = extract_protocol(
        &model,
        Envelope::Paper,
        max / 10,
        seeds::LIBRARY + 500_000,
        FeatureSet::Field,
        &Progress::shown(true),
    )
    .expect("protocol pool");
    let sim = |env, seed| simulated_rows(&model, env, 200, seed, None);
    let sets: [(&str, Vec<Row>); 3] = [
        ("field 555", sim(Envelope::Field, VALIDATION.field)),
        ("field 557", sim(Envelope::Field, VALIDATION.field_second)),
        ("protocol 556", sim(Envelope::Paper, VALIDATION.protocol)),
    ];
    let weights: Vec<f64> = WEIGHTS.iter().map(|&w| f64::from(w)).collect();
    let mut size = 2000;
    while size <= max {
        let field = take_counts(&field_pool, regime_counts(FeatureSet::Field, size));
        for protocol_share in [0, 10] {
            let n = size * protocol_share / 100;
            let mut lib = rows(&field);
            lib.extend(rows(&take_counts(&protocol_pool, [0, 0, n, n, n])));
            for k in [3, 5, 9] {
                let line: Vec<String> = sets
                    .iter()
                    .map(|(name, v)| {
                        let acc = vote_accuracy(&lib, v, &weights, k, 1000);
                        format!("{name} {:.1}%", 100.0 * acc)
                    })
                    .collect();
                println!(
                    "field {size:>6} + protocol {n:>5} per 2P, k {k}: {}",
                    line.join(", ")
                );
            }
        }
        size *= 2;
    }
}

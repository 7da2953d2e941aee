//! How the array classifier's choices do on validation wakes (never the test seed): kNN
//! accuracy without rejection for a few k and feature-group weights.
//! `cargo run --release -p sim-study --example array_probe -- PER_REGIME VALIDATION_PER_REGIME`

use classifier_core::array::{ArrayTable, decide};
use sim_study::array::build::{ArrayLibraryConfig, FeatureWeights};
use sim_study::array::probe::{ProbeWakes, sizes_from_args};
use sim_study::array::wakes::features;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (per, vper) = sizes_from_args((200, 60));
    let probe = ProbeWakes::simulate(per, vper)?;
    let val = &probe.validation;
    let vf: Vec<_> = features(&probe.channels, val)
        .into_iter()
        .zip(val)
        .collect();
    let failed = vf.iter().filter(|(f, _)| f.is_err()).count();
    println!(
        "library {} of {}, validation failures {failed} of {}",
        probe.targets.len(),
        probe.drawn,
        val.len()
    );
    let shipped = ArrayLibraryConfig::default();
    for k in [7u8, 9, 11, 13, 15] {
        let table_bytes = probe.library(k, &shipped.weights)?;
        let table = ArrayTable::decode(&table_bytes)?;
        let decided: Vec<_> = vf
            .iter()
            .filter_map(|(f, w)| {
                f.as_ref()
                    .ok()
                    .map(|f| (decide(&table, *f), w.target.label))
            })
            .collect();
        let right = decided.iter().filter(|(r, l)| r.voted == *l).count();
        // The most answers at >= 98% right over the vote thresholds alone (no distance).
        let answered = (k.div_ceil(2)..=k)
            .filter_map(|v| {
                let (a, r) = decided
                    .iter()
                    .filter(|(d, _)| d.votes >= v)
                    .fold((0usize, 0usize), |(a, r), (d, l)| {
                        (a + 1, r + usize::from(d.voted == *l))
                    });
                (a > 0 && r as f64 >= 0.98 * a as f64).then_some(a)
            })
            .max()
            .unwrap_or(0);
        println!(
            "shipped weights, k {k}: right {:.1}%, answered at 98% by votes {:.1}%",
            100.0 * right as f64 / vf.len() as f64,
            100.0 * answered as f64 / vf.len() as f64
        );
    }
    for weights in [
        [1.0f32, 1.0, 1.0],
        [2.0, 1.0, 1.0],
        [1.0, 2.0, 1.0],
        [1.0, 1.0, 0.5],
        [3.0, 1.0, 0.5],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ] {
        for k in [11u8, 15] {
            let weights = FeatureWeights::groups(weights[0], weights[1], weights[2]);
            let bytes = probe.library(k, &weights)?;
            let table = ArrayTable::decode(&bytes)?;
            let (mut right, mut tot, mut side, mut herr) = (0, 0, 0, Vec::new());
            let mut conf = [[0usize; 5]; 5];
            for (f, w) in &vf {
                tot += 1;
                let Ok(f) = f else { continue };
                let r = decide(&table, *f);
                conf[w.target.label as usize][r.voted as usize] += 1;
                if r.voted == w.target.label {
                    right += 1;
                    side += usize::from(r.side == w.target.side);
                    herr.push((r.h.value - w.target.h).abs());
                }
            }
            herr.sort_by(f32::total_cmp);
            println!(
                "w {weights:?} k {k:2}: right {:.1}% side {:.1}% h med {:.3} conf {conf:?}",
                100.0 * right as f64 / tot as f64,
                100.0 * side as f64 / right.max(1) as f64,
                herr.get(herr.len() / 2).copied().unwrap_or(0.0)
            );
        }
    }
    Ok(())
}

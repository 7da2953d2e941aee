//! How the array classifier's choices do on validation wakes (never the test seed): kNN
//! accuracy without rejection for a few k and feature-group weights.
//! `cargo run --release -p sim-study --example array_probe -- PER_REGIME VALIDATION_PER_REGIME`

use classifier_core::array::{ArrayTable, decide};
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
            let bytes = probe.library(k, weights)?;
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

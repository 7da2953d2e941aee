//! How the array classifier's choices do on validation wakes (never the test seed): kNN
//! accuracy without rejection for a few k and feature-group weights.
//! `cargo run --release -p sim-study --example array_probe -- PER_REGIME VALIDATION_PER_REGIME`

use classifier_core::array::{ArrayHeader, ArrayTable, decide, encode_array};
use sim_physics::array::ChannelList;
use sim_physics::signal::SensorConfig;
use sim_study::array::build::{ArrayLibraryConfig, entries, standardize};
use sim_study::array::wakes::{features, library_channels, simulate};
use sim_study::progress::Progress;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let (per, vper) = (
        args.first().copied().unwrap_or(200),
        args.get(1).copied().unwrap_or(60),
    );
    let config = SensorConfig::default();
    let list = ChannelList::lateral_line();
    let channels = library_channels(&config, &list)?;
    let progress = Progress::shown(false);
    let lib = simulate(
        &config,
        &list,
        per,
        sim_study::array::seeds::LIBRARY,
        &progress,
    )?;
    let val = simulate(
        &config,
        &list,
        vper,
        sim_study::array::seeds::VALIDATION,
        &progress,
    )?;
    let (feats, targets) = entries(&channels, &lib);
    let vf: Vec<_> = features(&channels, &val).into_iter().zip(&val).collect();
    let failed = vf.iter().filter(|(f, _)| f.is_err()).count();
    println!(
        "library {} of {}, validation failures {failed} of {}",
        targets.len(),
        lib.len(),
        val.len()
    );
    let dim = classifier_core::array::array_dim(channels.len());
    let n = targets.len();
    let shipped = ArrayLibraryConfig::default();
    let mut header = ArrayHeader::new(channels.clone(), shipped.k);
    standardize(&mut header, &feats, &shipped.weights);
    for k in [7u8, 9, 11, 13, 15] {
        header.k = k;
        header.min_votes = 1;
        let table_bytes = encode_array(&header, &feats, &targets)?;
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
            let mut header = ArrayHeader::new(channels.clone(), k);
            for j in 0..dim {
                let col: Vec<f64> = feats.chunks_exact(dim).map(|r| r[j] as f64).collect();
                let mean = col.iter().sum::<f64>() / n as f64;
                let sd = (col.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
                let w = if j < 10 {
                    weights[0]
                } else if j < 30 {
                    weights[1]
                } else {
                    weights[2]
                };
                // The centre moves no f32 distance, but the i8 codes are about it.
                header.center[j] = mean as f32;
                header.scale[j] = if sd > 1e-12 {
                    ((w as f64).max(1e-6) / sd) as f32
                } else {
                    1.0
                };
            }
            let bytes = encode_array(&header, &feats, &targets)?;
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

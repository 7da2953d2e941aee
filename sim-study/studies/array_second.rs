//! **Question:** does a second channel's field features (besides the lead's) help the array
//! kNN tell the regimes apart? Validation wakes only (never the test seed).
//!
//! Host-only trial: the shipped array features plus the field features (computed as the
//! lead's, from the decimated series) of one more channel of the lead's flank: the next
//! loudest velocity channel, or the loudest canal. Brute-force kNN (k = 11, majority vote, ties
//! to the nearest), standardized with the shipped weights and one weight for the new group.
//! `cargo run --release -p sim-study --example array_second -- PER_REGIME VALIDATION_PER_REGIME`

use classifier_core::array::lead::lead_features;
use classifier_core::array::spectrum::BlockSpectrum;
use classifier_core::array::{ArrayChannel, ArrayHeader, ArrayWindow};
use classifier_core::config::ARRAY_BLOCKS;
use classifier_core::features::field::FIELD_DIM;
use rayon::prelude::*;
use sim_physics::array::ChannelList;
use sim_physics::signal::SensorConfig;
use sim_study::array::build::{SELECTED_WEIGHTS, standardize};
use sim_study::array::probe::{sizes_from_args, validation_wakes};
use sim_study::array::wakes::{ArrayWake, features, library_channels, simulate};
use sim_study::progress::Progress;

/// Features (shipped + second velocity + canal) and label of each wake with every feature.
fn rows(channels: &[ArrayChannel], wakes: &[ArrayWake]) -> Vec<(Vec<f32>, usize)> {
    let base = features(channels, wakes);
    wakes
        .par_iter()
        .zip(base)
        .filter_map(|(w, f)| {
            let f = f.ok()?;
            if !f.valid[..f.dim].iter().all(|v| *v) {
                return None;
            }
            let mut window = Box::new(ArrayWindow::new());
            window.reset(channels.len()).ok()?;
            window.extend_channels(&w.windows).ok()?;
            let flank = channels[f.lead].flank().map(|(s, _)| s);
            let mut series = [0.0f32; ARRAY_BLOCKS];
            let mut best_u: Option<(usize, f32)> = None;
            let mut best_p: Option<(usize, f32)> = None;
            for (i, ch) in channels.iter().enumerate() {
                if i == f.lead || ch.flank().map(|(s, _)| s) != flank {
                    continue;
                }
                let _ = window.channel(i, &mut series);
                let m = series.iter().sum::<f32>() / ARRAY_BLOCKS as f32;
                let sd = (series.iter().map(|x| (x - m) * (x - m)).sum::<f32>()
                    / ARRAY_BLOCKS as f32)
                    .sqrt()
                    / ch.scale;
                let slot = if ch.velocity {
                    &mut best_u
                } else {
                    &mut best_p
                };
                if slot.is_none_or(|(_, b)| sd > b) {
                    *slot = Some((i, sd));
                }
            }
            let mut spectrum = Box::new(BlockSpectrum::new());
            let mut extra = |best: Option<(usize, f32)>| -> Option<[f32; FIELD_DIM]> {
                let (i, _) = best?;
                let _ = window.channel(i, &mut series);
                lead_features(&series, &mut spectrum).features
            };
            let u = extra(best_u)?;
            let p = extra(best_p)?;
            let mut row = f.as_slice().to_vec();
            row.extend_from_slice(&u);
            row.extend_from_slice(&p);
            Some((row, w.target.label as usize))
        })
        .collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (per, vper) = sizes_from_args((400, 200));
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
    let val = validation_wakes(vper)?;
    let lib = rows(&channels, &lib);
    let val = rows(&channels, &val);
    let dim = classifier_core::array::array_dim(channels.len());
    let total = dim + 2 * FIELD_DIM;
    // The shipped scales for the shipped features; unit scales for the new ones.
    let flat: Vec<f32> = lib.iter().flat_map(|(r, _)| r[..dim].to_vec()).collect();
    let mut header = ArrayHeader::new(channels.clone(), 11);
    standardize(&mut header, &flat, &SELECTED_WEIGHTS);
    let n = lib.len() as f64;
    let mut unit = vec![1.0f64; total];
    for j in 0..total {
        let m = lib.iter().map(|(r, _)| f64::from(r[j])).sum::<f64>() / n;
        let v = lib
            .iter()
            .map(|(r, _)| (f64::from(r[j]) - m).powi(2))
            .sum::<f64>()
            / n;
        unit[j] = if j < dim {
            f64::from(header.scale[j])
        } else if v > 1e-24 {
            1.0 / v.sqrt()
        } else {
            1.0
        };
    }
    println!("library {}, validation {}", lib.len(), val.len());
    for (wu, wp) in [
        (0.0, 0.0),
        (1.0, 0.0),
        (3.0, 0.0),
        (0.0, 1.0),
        (0.0, 3.0),
        (1.0, 1.0),
        (2.0, 2.0),
        (3.0, 3.0),
    ] {
        let scale: Vec<f64> = (0..total)
            .map(|j| {
                if j < dim {
                    unit[j]
                } else if j < dim + FIELD_DIM {
                    unit[j] * wu
                } else {
                    unit[j] * wp
                }
            })
            .collect();
        let right = val
            .par_iter()
            .filter(|(q, label)| {
                let mut d: Vec<(f64, usize)> = lib
                    .iter()
                    .map(|(r, l)| {
                        let s: f64 = (0..total)
                            .map(|j| ((f64::from(q[j]) - f64::from(r[j])) * scale[j]).powi(2))
                            .sum();
                        (s, *l)
                    })
                    .collect();
                d.sort_by(|a, b| a.0.total_cmp(&b.0));
                let mut counts = [0usize; 5];
                for (_, l) in &d[..11] {
                    counts[*l] += 1;
                }
                let mut voted = d[0].1;
                for l in 0..5 {
                    if counts[l] > counts[voted] {
                        voted = l;
                    }
                }
                voted == *label
            })
            .count();
        println!(
            "second velocity weight {wu}, canal weight {wp}: right {:.1}%",
            100.0 * right as f64 / val.len() as f64
        );
    }
    Ok(())
}

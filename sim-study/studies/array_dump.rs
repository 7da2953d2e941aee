//! How much do the array features know, and what would a trained model gain from the raw
//! harmonics? This writes the inputs of that probe (`studies/array_models.py`): array-envelope
//! wakes of the default lateral line from seeds of their own (`seeds::DUMP_TRAIN`,
//! `seeds::DUMP_VALIDATION`, never the test seeds), one CSV row per wake. Result: docs/results.md,
//! Array classifier, "What the features know".
//!
//! `cargo run --release -p sim-study --example array_dump -- TRAIN_PER_LABEL VALIDATION_PER_LABEL [DIR]`
//! writes `DIR/train.csv` and `DIR/validation.csv` (default DIR `target/array_dump`; a count of
//! 0 writes no file).
//!
//! A row: the truth (label, h, yaw, side, strength), the matched-filter and floor SNRs, the
//! lead's slot, the passing frequency, the 48 shipped features and their valid flags, then
//! the candidate inputs: per slot (the mirror frame of the shipped features) and harmonic
//! n = 1..3, the complex amplitude `A_n / scale` of the block averages at `n f0` with its phase
//! referred to the lead's fundamental, `A_n conj(A1_lead)^n / |A1_lead|^n` (so a shift in time
//! changes nothing). Last, the lead's noise-free amplitudes `|A_n| / scale` and those of the
//! floor noise alone, which say how far each harmonic stands above the floor; and two views of
//! the lead's whole signal: `ln` of its amplitude at `m f0 / 4` (m = 1..16) relative to its
//! fundamental's, and `ln` of its block spectrum (the core's, bins of the fit band) over its
//! scale.

use std::io::Write;

use classifier_core::array::spectrum::{BlockSpectrum, fit_band_end};
use classifier_core::array::{
    ArrayChannel, ArrayFeatures, HostArrayScratch, WakeSide, array_features, mirror_map,
};
use classifier_core::config::{ARRAY_BLOCKS, ARRAY_DECIMATION, DT, WINDOW_LEN};
use classifier_core::features::field::NAMES;
use rayon::prelude::*;
use sim_physics::array::envelope::{ArrayDraw, array_draws};
use sim_physics::array::{ArrayModel, ChannelList, Geometry};
use sim_physics::signal::SensorConfig;
use sim_study::array::build::{SELECTED_WEIGHTS, feature_kind};
use sim_study::array::seeds;
use sim_study::array::wakes::{library_channels, simulate_one};
use sim_study::progress::Progress;

/// Harmonics of the candidate inputs.
const HARMONICS: usize = 3;
/// Lines of the lead's grid `m f0 / 4`, m = 1..GRID (sub-harmonics, harmonics and between).
const GRID: usize = 16;
/// Wakes simulated and written at a time (bounds the memory: ~0.5 MiB a wake).
const CHUNK: usize = 400;

type Complex = [f64; 2];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let count = |i: usize, default: usize| -> Result<usize, String> {
        args.get(i).map_or(Ok(default), |a| {
            a.parse()
                .ok()
                .filter(|&n| n <= 100_000)
                .ok_or_else(|| format!("per-label count {a} is not in 0..=100000"))
        })
    };
    let (train, validation) = match (count(0, 2000), count(1, 500)) {
        (Ok(t), Ok(v)) => (t, v),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("array_dump: {e}");
            std::process::exit(2);
        }
    };
    let dir = std::path::PathBuf::from(args.get(2).map_or("target/array_dump", String::as_str));
    std::fs::create_dir_all(&dir)?;
    let config = SensorConfig::default();
    let list = ChannelList::lateral_line();
    let channels = library_channels(&config, &list)?;
    let progress = Progress::shown(true);
    write_weights(&dir.join("weights.csv"), &channels)?;
    // Validation first: it is the smaller, and a partial training file is already of use.
    for (name, per, seed) in [
        ("validation.csv", validation, seeds::DUMP_VALIDATION),
        ("train.csv", train, seeds::DUMP_TRAIN),
    ] {
        if per == 0 {
            continue;
        }
        let path = dir.join(name);
        let (written, refused) = dump(&config, &list, &channels, per, seed, &path, &progress)?;
        println!(
            "{}: {written} rows of {per} draws per label, seed {seed}; {refused} draws the \
             simulator refused",
            path.display()
        );
    }
    Ok(())
}

/// The shipped distance weight of every feature (`SELECTED_WEIGHTS` by kind), so the probe's
/// kNN standardizes as the builder does.
fn write_weights(path: &std::path::Path, channels: &[ArrayChannel]) -> std::io::Result<()> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(out, "feature,weight")?;
    for (j, name) in feature_names(channels).iter().enumerate() {
        writeln!(
            out,
            "{name},{}",
            SELECTED_WEIGHTS.of(feature_kind(j, channels))
        )?;
    }
    out.flush()
}

/// Slot names in the mirror frame: slot s holds the wake's view from channel s's place as if
/// the wake passed below.
fn slot_names(channels: &[ArrayChannel]) -> Vec<String> {
    channels
        .iter()
        .map(|c| c.name.as_str().to_string())
        .collect()
}

fn feature_names(channels: &[ArrayChannel]) -> Vec<String> {
    let slots = slot_names(channels);
    let mut names: Vec<String> = NAMES.iter().map(|n| format!("field_{n}")).collect();
    for h in 1..=2 {
        names.extend(slots.iter().map(|s| format!("ln_a{h}_{s}")));
    }
    for pair in slots.windows(2) {
        names.push(format!("lag_re_{}_{}", pair[0], pair[1]));
        names.push(format!("lag_im_{}_{}", pair[0], pair[1]));
    }
    names
}

fn header(channels: &[ArrayChannel]) -> String {
    let features = feature_names(channels);
    let mut cols: Vec<String> = [
        "label",
        "h",
        "yaw_deg",
        "side",
        "strength",
        "mf_snr_db",
        "floor_snr_db",
        "lead_slot",
        "fundamental",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    cols.extend(features.iter().cloned());
    cols.extend(features.iter().map(|n| format!("valid_{n}")));
    for s in slot_names(channels) {
        for n in 1..=HARMONICS {
            cols.push(format!("z{n}_re_{s}"));
            cols.push(format!("z{n}_im_{s}"));
        }
    }
    for n in 1..=HARMONICS {
        cols.push(format!("lead_clean_a{n}"));
    }
    for n in 1..=HARMONICS {
        cols.push(format!("lead_noise_a{n}"));
    }
    for m in 1..=GRID {
        cols.push(format!("grid_{m}"));
    }
    for k in 1..=fit_band_end() {
        cols.push(format!("spec_{k}"));
    }
    cols.join(",")
}

fn dump(
    config: &SensorConfig,
    list: &ChannelList,
    channels: &[ArrayChannel],
    per_label: usize,
    seed: u64,
    path: &std::path::Path,
    progress: &Progress,
) -> Result<(usize, usize), Box<dyn std::error::Error>> {
    let reference = ArrayModel::new(config, Geometry::paper(), list)?.reference_std()?;
    // Labels interleaved (the i-th draw of every label, then the (i+1)-th): any prefix of the
    // file is balanced and is the first draws of each label, so a partial file, or its first
    // N rows per label, is of use.
    let by_label = array_draws(per_label, seed, config.strip_period);
    let draws: Vec<ArrayDraw> = (0..per_label)
        .flat_map(|i| by_label.iter().skip(i).step_by(per_label).copied())
        .collect();
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(out, "{}", header(channels))?;
    let bar = progress.bar(draws.len(), "simulating array wakes");
    let (mut written, mut refused) = (0, 0);
    for chunk in draws.chunks(CHUNK) {
        let rows: Vec<_> = chunk
            .par_iter()
            .map_init(HostArrayScratch::new, |scratch, d| {
                let row = row(config, list, channels, d, &reference, scratch);
                bar.inc(1);
                row
            })
            .collect();
        for r in rows {
            // A draw the simulator refuses (its step budget) is left out and counted.
            match r {
                Ok(Some(r)) => {
                    writeln!(out, "{r}")?;
                    written += 1;
                }
                Ok(None) => {}
                Err(_) => refused += 1,
            }
        }
    }
    bar.finish_and_clear();
    out.flush()?;
    Ok((written, refused))
}

/// One wake's row, or `None` when it has no features at all (no healthy channel).
fn row(
    config: &SensorConfig,
    list: &ChannelList,
    channels: &[ArrayChannel],
    d: &ArrayDraw,
    reference: &[f64],
    scratch: &mut HostArrayScratch,
) -> Result<Option<String>, sim_physics::array::ArrayError> {
    let (wake, clean) = simulate_one(config, list, d, reference)?;
    let Ok(f) = array_features(channels, &wake.windows, scratch) else {
        return Ok(None);
    };
    let t = wake.target;
    let c = channels.len();
    let order = slot_order(channels, &f);
    let lead_slot = order.iter().position(|&i| i == f.lead).unwrap_or(0);
    let f0 = f64::from(f.fundamental);
    let amps: Vec<[Complex; HARMONICS]> = wake
        .windows
        .iter()
        .map(|w| harmonics(&blocks_f32(w), f0))
        .collect();
    let mut cols = vec![
        t.label.name().to_string(),
        format!("{}", t.h),
        format!("{}", t.yaw_deg),
        t.side.name().to_string(),
        format!("{}", t.strength),
        format!("{:.3}", wake.snr_db),
        format!("{:.3}", d.draw.noise.map_or(f64::INFINITY, |n| n.snr_db)),
        lead_slot.to_string(),
        format!("{}", f.fundamental),
    ];
    cols.extend(f.values[..f.dim].iter().map(|x| format!("{x}")));
    cols.extend(f.valid[..f.dim].iter().map(|v| u8::from(*v).to_string()));
    let lead = amps[f.lead][0];
    let lead_mod = modulus(lead);
    let unit = if lead_mod > 0.0 {
        [lead[0] / lead_mod, -lead[1] / lead_mod]
    } else {
        [0.0, 0.0]
    };
    for &i in order.iter().take(c) {
        let scale = f64::from(channels[i].scale);
        let mut turn = [1.0, 0.0];
        for a in amps[i] {
            turn = mul(turn, unit);
            let z = mul(a, turn);
            cols.push(format!("{:.6e}", z[0] / scale));
            cols.push(format!("{:.6e}", z[1] / scale));
        }
    }
    let scale = f64::from(channels[f.lead].scale);
    let clean_lead = harmonics(&blocks_f64(&clean[f.lead]), f0);
    let noise: Vec<f64> = wake.windows[f.lead]
        .iter()
        .zip(&clean[f.lead])
        .map(|(&n, &s)| f64::from(n) - s)
        .collect();
    let noise_lead = harmonics(&blocks_f64(&noise), f0);
    cols.extend(
        clean_lead
            .iter()
            .map(|a| format!("{:.6e}", modulus(*a) / scale)),
    );
    cols.extend(
        noise_lead
            .iter()
            .map(|a| format!("{:.6e}", modulus(*a) / scale)),
    );
    let lead_blocks = blocks_f32(&wake.windows[f.lead]);
    let reference = modulus(lead).max(1e-30);
    for m in 1..=GRID {
        let a = demodulate(&lead_blocks, f0 * m as f64 / 4.0);
        cols.push(format!("{:.5}", (modulus(a) / reference).max(1e-9).ln()));
    }
    let mut spectrum = BlockSpectrum::new();
    let blocks: [f32; ARRAY_BLOCKS] = core::array::from_fn(|b| lead_blocks[b] as f32);
    spectrum.recompute(&blocks);
    let amp = spectrum.amplitudes();
    for k in 1..=fit_band_end() {
        let a = f64::from(amp.get(k).copied().unwrap_or(0.0)) / scale;
        cols.push(format!("{:.5}", a.max(1e-9).ln()));
    }
    Ok(Some(cols.join(",")))
}

/// The channel each slot holds: itself, or its mirror for a wake above (as the features).
fn slot_order(channels: &[ArrayChannel], f: &ArrayFeatures) -> Vec<usize> {
    match (mirror_map(channels), f.side) {
        (Some(m), Some(WakeSide::Above)) => m[..channels.len()].to_vec(),
        _ => (0..channels.len()).collect(),
    }
}

fn blocks_f32(w: &[f32; WINDOW_LEN]) -> Vec<f64> {
    w.chunks_exact(ARRAY_DECIMATION)
        .map(|b| b.iter().map(|&x| f64::from(x)).sum::<f64>() / ARRAY_DECIMATION as f64)
        .collect()
}

fn blocks_f64(w: &[f64]) -> Vec<f64> {
    w.chunks_exact(ARRAY_DECIMATION)
        .take(ARRAY_BLOCKS)
        .map(|b| b.iter().sum::<f64>() / ARRAY_DECIMATION as f64)
        .collect()
}

/// Hann-weighted complex amplitudes of `blocks` (mean removed) at `n f0`, n = 1..3.
fn harmonics(blocks: &[f64], f0: f64) -> [Complex; HARMONICS] {
    core::array::from_fn(|n| demodulate(blocks, (n + 1) as f64 * f0))
}

/// The Hann-weighted complex amplitude of `blocks` (mean removed) at `f`, with the block
/// centres' times and the normalization of the core's demodulator.
fn demodulate(blocks: &[f64], f: f64) -> Complex {
    let nb = blocks.len().max(1) as f64;
    let mean = blocks.iter().sum::<f64>() / nb;
    let tau = std::f64::consts::TAU;
    let mut a = [0.0; 2];
    for (b, &x) in blocks.iter().enumerate() {
        let w = 0.5 - 0.5 * (tau * (b as f64 + 0.5) / nb).cos();
        let t =
            ((b * ARRAY_DECIMATION) as f64 + 0.5 * (ARRAY_DECIMATION - 1) as f64) * f64::from(DT);
        let angle = -tau * f * t;
        a[0] += (x - mean) * w * angle.cos();
        a[1] += (x - mean) * w * angle.sin();
    }
    [4.0 * a[0] / nb, 4.0 * a[1] / nb]
}

fn mul(a: Complex, b: Complex) -> Complex {
    [a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0]]
}

fn modulus(a: Complex) -> f64 {
    a[0].hypot(a[1])
}

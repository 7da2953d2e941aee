//! A trained regime model against the kNN on validation wakes (never the test seed): softmax
//! regression and one-hidden-layer networks trained on draws of their own seed
//! (`seeds::MODEL_TRAINING`), each draw as read and with one channel dead; the fraction of
//! validation wakes answered at >= 98% right when answering above a confidence threshold.
//! The training features are cached in `target/array_model_train_<PER>.bin`.
//! `cargo run --release -p sim-study --example array_model -- PER_REGIME VALIDATION_PER_REGIME [HIDDEN...]`

use std::io::{Read, Write};

use classifier_core::array::default::lateral_line;
use classifier_core::array::reject::is_no_wake;
use classifier_core::array::{ArrayFeatures, decide};
use sim_physics::array::ChannelList;
use sim_physics::signal::SensorConfig;
use sim_study::array::model::{
    CLASSES, Input, Net, Standardizer, TrainConfig, calibrate_threshold, top, train,
};
use sim_study::array::probe::sizes_from_args;
use sim_study::array::seeds;
use sim_study::array::wakes::{library_channels, simulate_features};
use sim_study::progress::Progress;

type Sample = (usize, Option<Input>, Option<Input>);

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (per, vper) = sizes_from_args((2000, 300));
    let hidden: Vec<usize> = std::env::args()
        .skip(3)
        .filter_map(|a| a.parse().ok())
        .collect();
    let hidden = if hidden.is_empty() {
        vec![0, 32, 64]
    } else {
        hidden
    };
    let config = SensorConfig::default();
    let list = ChannelList::lateral_line();
    let channels = library_channels(&config, &list)?;
    let progress = Progress::shown(true);
    let cache = format!("target/array_model_train_{per}.bin");
    let train_set = match load(&cache) {
        Ok(s) => s,
        Err(_) => {
            let drawn = simulate_features(
                &config,
                &list,
                &channels,
                per,
                seeds::MODEL_TRAINING,
                &progress,
            )?;
            let s: Vec<Sample> = drawn
                .iter()
                .map(|d| {
                    let ok = |f: &Result<ArrayFeatures, _>| f.as_ref().ok().map(Input::of);
                    (d.target.label as usize, ok(&d.features), ok(&d.dead))
                })
                .collect();
            save(&cache, &s)?;
            s
        }
    };
    let val = simulate_features(
        &config,
        &list,
        &channels,
        vper,
        seeds::VALIDATION,
        &progress,
    )?;
    println!(
        "training draws {}, validation wakes {}",
        train_set.len(),
        val.len()
    );
    // The kNN of the committed library on the same wakes.
    let table = lateral_line()?;
    let (mut voted, mut answered, mut right, mut dead_right) = (0, 0, 0, 0);
    for d in &val {
        if let Ok(f) = &d.features {
            let r = decide(&table, *f);
            voted += usize::from(r.voted == d.target.label);
            if r.label.is_some() {
                answered += 1;
                right += usize::from(r.label == Some(d.target.label));
            }
        }
        if let Ok(f) = &d.dead {
            dead_right += usize::from(decide(&table, *f).label == Some(d.target.label));
        }
    }
    let n = val.len() as f64;
    println!(
        "kNN (committed): right before unknown {:.1}%, answered {:.1}% ({:.1}% right), dead channel right {:.1}%",
        100.0 * voted as f64 / n,
        100.0 * answered as f64 / n,
        100.0 * right as f64 / answered.max(1) as f64,
        100.0 * dead_right as f64 / n
    );
    let dim = table.header().dim();
    let clean: Vec<Input> = train_set.iter().filter_map(|s| s.1.clone()).collect();
    let standardizer = Standardizer::fit(&clean, dim);
    let (mut z, mut y) = (Vec::new(), Vec::new());
    for (label, a, b) in &train_set {
        for i in [a, b].into_iter().flatten() {
            z.push(standardizer.apply(i));
            y.push(*label);
        }
    }
    for &h in &hidden {
        let cfg = TrainConfig {
            hidden: h,
            ..TrainConfig::default()
        };
        let t0 = std::time::Instant::now();
        let net = train(&z, &y, dim, &cfg, |e, loss| {
            if e % 10 == 9 {
                eprintln!("  hidden {h} epoch {} loss {loss:.4}", e + 1);
            }
        });
        report(
            &net,
            &standardizer,
            &channels,
            &val,
            t0.elapsed().as_secs_f64(),
        );
    }
    Ok(())
}

fn report(
    net: &Net,
    s: &Standardizer,
    channels: &[classifier_core::array::ArrayChannel],
    val: &[sim_study::array::wakes::DrawFeatures],
    seconds: f64,
) {
    let n = val.len() as f64;
    let classify = |f: &ArrayFeatures| {
        let (label, conf) = top(&net.probabilities(&s.apply(&Input::of(f))));
        (label, conf, is_no_wake(channels, f))
    };
    let mut conf = [[0usize; CLASSES]; CLASSES];
    let mut scored = Vec::new();
    let mut right = 0;
    for d in val {
        let t = d.target.label as usize;
        if let Ok(f) = &d.features {
            let (l, c, no_wake) = classify(f);
            conf[t][l] += 1;
            right += usize::from(l == t);
            if !no_wake {
                scored.push((c, l == t));
            }
        }
    }
    let threshold = calibrate_threshold(&scored, 0.98);
    let (thr, answered) = threshold.unwrap_or((f64::INFINITY, 0));
    let mut dead = 0;
    for d in val {
        if let Ok(f) = &d.dead {
            let (l, c, no_wake) = classify(f);
            dead += usize::from(l == d.target.label as usize && c >= thr && !no_wake);
        }
    }
    println!(
        "hidden {:2} ({} params, {seconds:.0} s): right before unknown {:.1}%, answered at 98% {:.1}% (threshold {thr:.3}), dead channel right {:.1}%, confusion {conf:?}",
        net.hidden,
        net.len(),
        100.0 * right as f64 / n,
        100.0 * answered as f64 / n,
        100.0 * dead as f64 / n
    );
}

fn save(path: &str, s: &[Sample]) -> std::io::Result<()> {
    let mut out = Vec::new();
    out.extend_from_slice(&(s.len() as u32).to_le_bytes());
    for (label, a, b) in s {
        out.push(*label as u8);
        for i in [a, b] {
            match i {
                None => out.push(0),
                Some(i) => {
                    out.push(1);
                    out.extend_from_slice(&(i.values.len() as u32).to_le_bytes());
                    for (x, v) in i.values.iter().zip(&i.valid) {
                        out.extend_from_slice(&x.to_le_bytes());
                        out.push(u8::from(*v));
                    }
                }
            }
        }
    }
    std::fs::File::create(path)?.write_all(&out)
}

fn load(path: &str) -> std::io::Result<Vec<Sample>> {
    let mut bytes = Vec::new();
    std::fs::File::open(path)?.read_to_end(&mut bytes)?;
    let bad = || std::io::Error::other("truncated cache");
    let mut at = 0usize;
    let mut take = |n: usize| -> std::io::Result<&[u8]> {
        let s = bytes.get(at..at + n).ok_or_else(bad)?;
        at += n;
        Ok(s)
    };
    let u32_of = |b: &[u8]| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize;
    let count = u32_of(take(4)?);
    let mut out = Vec::with_capacity(count);
    for _ in 0..count {
        let label = take(1)?[0] as usize;
        let mut pair = [None, None];
        for slot in &mut pair {
            if take(1)?[0] == 1 {
                let dim = u32_of(take(4)?);
                let (mut values, mut valid) = (Vec::new(), Vec::new());
                for _ in 0..dim {
                    let b = take(5)?;
                    values.push(f32::from_le_bytes([b[0], b[1], b[2], b[3]]));
                    valid.push(b[4] == 1);
                }
                *slot = Some(Input { values, valid });
            }
        }
        let [a, b] = pair;
        out.push((label, a, b));
    }
    Ok(out)
}

//! **Question:** Which of the candidate descriptors make the field feature set?
//! **Result:** docs/results.md, Field mode, "The field features".
//!
//! Greedy forward selection of the field feature set over classifier-core's candidate
//! descriptors (`features::field::candidates`). Library: field envelope, seed 2017; validation:
//! field seed 555, paper seed 556 and field at 5 dB seed 557 (none is a reported test seed).
//!
//! `cargo run --release -p sim-study --example field_select [-- PER_REGIME VAL_PER_REGIME]`

use classifier_core::config::F_MAX;
use classifier_core::features::field::{CANDIDATE_NAMES, CANDIDATES, candidates, noise_estimate};
use classifier_core::features::moments;
use classifier_core::fit::fit_gaussian;
use classifier_core::spectrum::{Spectrum, Taper};
use classifier_core::{VoteClass, WakeLabel};
use rayon::prelude::*;
use sim_physics::dataset::{Draw, Envelope, envelope_draws};
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::samples::sample::to_window;
use sim_study::seeds::{self, VALIDATION};

struct Row {
    label: WakeLabel,
    c: [f32; CANDIDATES],
    skew: f32,
}

fn rows(model: &SensorModel, draws: &[Draw]) -> Vec<Row> {
    draws
        .par_iter()
        .filter_map(|d| {
            let s = d.simulate(model).ok()?;
            let w = to_window(&s.samples).ok()?;
            let sp = Spectrum::compute(&w, Taper::Rectangular).ok()?;
            let m = moments(&w[..]);
            let fit = fit_gaussian(sp.amplitudes(), sp.df(), F_MAX).ok()?;
            Some(Row {
                label: d.label,
                c: candidates(&m, &sp, &fit, noise_estimate(&m, &sp)),
                skew: m.skewness,
            })
        })
        .collect()
}

fn accuracy(lib: &[Row], val: &[Row], cols: &[usize], k: usize) -> (f64, f64) {
    accuracy_w(lib, val, cols, &[1.0; CANDIDATES], k)
}

fn accuracy_w(
    lib: &[Row],
    val: &[Row],
    cols: &[usize],
    w: &[f64; CANDIDATES],
    k: usize,
) -> (f64, f64) {
    let n = lib.len() as f64;
    let (mut mean, mut scale) = (vec![0.0f64; CANDIDATES], vec![1.0f64; CANDIDATES]);
    for &j in cols {
        let m = lib.iter().map(|r| r.c[j] as f64).sum::<f64>() / n;
        let v = lib.iter().map(|r| (r.c[j] as f64 - m).powi(2)).sum::<f64>() / n;
        mean[j] = m;
        scale[j] = w[j] * if v > 0.0 { 1.0 / v.sqrt() } else { 1.0 };
    }
    let correct: usize = val
        .par_iter()
        .map(|q| {
            let mut d: Vec<(f64, usize)> = lib
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    let d2: f64 = cols
                        .iter()
                        .map(|&j| ((q.c[j] as f64 - r.c[j] as f64) * scale[j]).powi(2))
                        .sum();
                    (d2, i)
                })
                .collect();
            d.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut counts = [0usize; 4];
            for &(_, i) in &d[..k] {
                counts[lib[i].label.vote_class() as usize] += 1;
            }
            let max = *counts.iter().max().unwrap();
            let class = d[..k]
                .iter()
                .map(|&(_, i)| lib[i].label.vote_class())
                .find(|c| counts[*c as usize] == max)
                .unwrap();
            let label = match class {
                VoteClass::TwoS => {
                    if q.c[0] < 1.0 {
                        WakeLabel::Vk
                    } else {
                        WakeLabel::Rvk
                    }
                }
                VoteClass::E1 => WakeLabel::E1,
                VoteClass::O1 => WakeLabel::O1,
                VoteClass::O2 => WakeLabel::O2,
            };
            usize::from(label == q.label)
        })
        .sum();
    let _ = mean;
    let sign_ok = val
        .iter()
        .filter(|q| matches!(q.label, WakeLabel::Vk | WakeLabel::Rvk))
        .filter(|q| (q.skew > 0.0) == (q.label == WakeLabel::Vk))
        .count();
    (correct as f64 / val.len() as f64, sign_ok as f64)
}

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let per = args.first().copied().unwrap_or(200);
    let vper = args.get(1).copied().unwrap_or(100);
    let model = SensorModel::new(&SensorConfig::default()).unwrap();
    let lib = rows(
        &model,
        &envelope_draws(Envelope::Field, per, seeds::LIBRARY),
    );
    let field = rows(
        &model,
        &envelope_draws(Envelope::Field, vper, VALIDATION.field),
    );
    let paper = rows(
        &model,
        &envelope_draws(Envelope::Paper, vper, VALIDATION.protocol),
    );
    let db5: Vec<Draw> = envelope_draws(Envelope::Field, vper, VALIDATION.field_second)
        .iter()
        .map(|d| d.with_snr(5.0))
        .collect();
    let db5 = rows(&model, &db5);
    eprintln!(
        "rows: lib {} field {} paper {} 5dB {}",
        lib.len(),
        field.len(),
        paper.len(),
        db5.len()
    );
    let k = 5;
    let score = |cols: &[usize]| {
        let f = accuracy(&lib, &field, cols, k).0;
        let p = accuracy(&lib, &paper, cols, k).0;
        let n = accuracy(&lib, &db5, cols, k).0;
        (f, p, n)
    };
    if let Ok(cols) = std::env::var("WEIGHTS") {
        let cols: Vec<usize> = cols.split(',').filter_map(|c| c.parse().ok()).collect();
        let mut w = [1.0f64; CANDIDATES];
        let sc = |w: &[f64; CANDIDATES]| {
            let f = accuracy_w(&lib, &field, &cols, w, k).0;
            let p = accuracy_w(&lib, &paper, &cols, w, k).0;
            let n = accuracy_w(&lib, &db5, &cols, w, k).0;
            (2.0 * f + p + n, f, p, n)
        };
        let mut best = sc(&w);
        for _pass in 0..2 {
            for &j in &cols {
                for f in [0.5, 0.7, 1.4, 2.0] {
                    let mut t = w;
                    t[j] = w[j] * f;
                    let s = sc(&t);
                    if s.0 > best.0 {
                        best = s;
                        w = t;
                    }
                }
            }
            println!(
                "weights {:?} -> field {:.3} paper {:.3} 5dB {:.3}",
                cols.iter().map(|&j| w[j]).collect::<Vec<_>>(),
                best.1,
                best.2,
                best.3
            );
        }
        return;
    }
    if let Ok(cols) = std::env::var("COLS") {
        let cols: Vec<usize> = cols.split(',').filter_map(|c| c.parse().ok()).collect();
        for per_lib in [per / 2, per] {
            let sub: Vec<&Row> = WakeLabel::ALL
                .iter()
                .flat_map(|l| lib.iter().filter(move |r| r.label == *l).take(per_lib))
                .collect();
            let sub: Vec<Row> = sub
                .into_iter()
                .map(|r| Row {
                    label: r.label,
                    c: r.c,
                    skew: r.skew,
                })
                .collect();
            for k in [1, 3, 5, 7] {
                let f = accuracy(&sub, &field, &cols, k).0;
                let p = accuracy(&sub, &paper, &cols, k).0;
                let n = accuracy(&sub, &db5, &cols, k).0;
                println!(
                    "lib {} k {k}: field {f:.3} paper {p:.3} 5dB {n:.3}",
                    sub.len()
                );
            }
        }
        return;
    }
    let mut chosen: Vec<usize> = Vec::new();
    let mut best_total = 0.0;
    loop {
        let mut best: Option<(f64, usize, (f64, f64, f64))> = None;
        for j in 0..CANDIDATES {
            if chosen.contains(&j) {
                continue;
            }
            let mut cols = chosen.clone();
            cols.push(j);
            let s = score(&cols);
            let total = 2.0 * s.0 + s.1 + s.2;
            if best.is_none_or(|b| total > b.0) {
                best = Some((total, j, s));
            }
        }
        let Some((total, j, s)) = best else { break };
        chosen.push(j);
        println!(
            "+{:<22} field {:.3} paper {:.3} 5dB {:.3}  {:?}",
            CANDIDATE_NAMES[j], s.0, s.1, s.2, chosen
        );
        if total <= best_total && chosen.len() > 8 {
            break;
        }
        best_total = best_total.max(total);
    }
    let all: Vec<usize> = (0..CANDIDATES).collect();
    let s = score(&all);
    println!("all: field {:.3} paper {:.3} 5dB {:.3}", s.0, s.1, s.2);
}

//! Probes candidate 11th field features on validation seeds (library seed 2017, 400 per regime;
//! field 555, field at 5 dB 557, protocol 556): f64 kNN (k = 3, no rejection) with the ten
//! shipped features plus one candidate at several weights.
//!
//! `cargo run --release -p sim-study --example feature_probe`
use classifier_core::WakeLabel;
use classifier_core::config::{DT, WINDOW_LEN};
use classifier_core::features::field::{WEIGHTS, noise_estimate};
use classifier_core::features::{FeatureSet, extract, moments};
use classifier_core::spectrum::{Spectrum, Taper};
use rayon::prelude::*;
use sim_physics::dataset::{Draw, Envelope, envelope_draws};
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::library_build::to_window;

const NAMES: [&str; 6] = ["env64", "env32", "slope", "|slope|", "detrended", "envac1"];

struct Row {
    label: WakeLabel,
    base: Vec<f64>,
    cand: [f64; 6],
}

fn asym(w: &[f32], mean: f32, noise: f32, lag: usize) -> f64 {
    let (mut s2, mut s3) = (0.0f64, 0.0f64);
    let n = w.len() - lag;
    for i in 0..n {
        let d = (w[i + lag] - w[i]) as f64;
        s2 += d * d;
        s3 += d * d * d;
    }
    let _ = mean;
    let v = (s2 / n as f64 - 2.0 * noise as f64).max(1e-30);
    let r = s3 / n as f64 / v.powf(1.5);
    if r.is_finite() { r } else { 0.0 }
}

fn row(model: &SensorModel, d: &Draw) -> Option<Row> {
    let s = d.simulate(model).ok()?;
    let w = to_window(&s.samples).ok()?;
    let e = extract(&w, FeatureSet::Field).ok()?;
    let sp = Spectrum::compute(&w, Taper::Rectangular).ok()?;
    let m = moments(&w[..]);
    let noise = noise_estimate(&m, &sp);
    let mu = e.fit.mu.max(0.05);
    let lq = ((0.25 / (mu * DT as f32)).round() as usize).clamp(1, 400);
    let amp = sp.amplitudes();
    let df = sp.df();
    let k1 = (e.fundamental / df).round() as usize;
    let floor = 4.0 * noise / WINDOW_LEN as f32;
    let p = |k: usize| {
        amp.get(k)
            .map_or(0.0, |&a| ((a * a - floor).max(0.0)) as f64)
    };
    let (mut near, mut side) = (0.0, 0.0);
    let span = ((0.4 * k1 as f32).round() as usize).max(5);
    for k in k1.saturating_sub(span).max(1)..=k1 + span {
        let dk = k.abs_diff(k1);
        if dk <= 2 {
            near += p(k);
        } else {
            side += p(k);
        }
    }
    let sideband = ((side + 1e-12) / (near + 1e-12)).ln();
    // envelope 64 segments and 16-segment lag-1 autocorrelation
    let seg = |nseg: usize| -> Vec<f64> {
        let len = WINDOW_LEN / nseg;
        w.chunks_exact(len)
            .map(|c| {
                let v = c.iter().map(|&x| ((x - m.mean) as f64).powi(2)).sum::<f64>()
                    / len as f64;
                (v - noise as f64).max(0.0).sqrt()
            })
            .collect()
    };
    let cv = |s: &[f64]| {
        let n = s.len() as f64;
        let a = s.iter().sum::<f64>() / n;
        let v = s.iter().map(|x| (x - a).powi(2)).sum::<f64>() / n;
        (v.sqrt() / a).max(1e-6).ln()
    };
    let s16 = seg(16);
    let a16 = s16.iter().sum::<f64>() / 16.0;
    let v16: f64 = s16.iter().map(|x| (x - a16).powi(2)).sum::<f64>();
    let c16: f64 = s16.windows(2).map(|p| (p[0] - a16) * (p[1] - a16)).sum::<f64>();
    let envac1 = if v16 > 0.0 { c16 / v16 } else { 0.0 };
    // bispectral phase: X(k1)^2 conj X(2 k1)
    let dft = |k: usize| {
        let (mut re, mut im) = (0.0f64, 0.0f64);
        for (n, &x) in w.iter().enumerate() {
            let ph = -2.0 * std::f64::consts::PI * (k * n) as f64 / WINDOW_LEN as f64;
            re += (x - m.mean) as f64 * ph.cos();
            im += (x - m.mean) as f64 * ph.sin();
        }
        (re, im)
    };
    let (r1, i1) = dft(k1.max(1));
    let (r2, i2) = dft(2 * k1.max(1));
    let (sr, si) = (r1 * r1 - i1 * i1, 2.0 * r1 * i1);
    let (br, bi) = (sr * r2 + si * i2, si * r2 - sr * i2);
    let bisin = bi / (br * br + bi * bi).sqrt().max(1e-30);
    let lin = |s: &[f64]| {
        let n = s.len() as f64;
        let xm = (n - 1.0) / 2.0;
        let ym = s.iter().sum::<f64>() / n;
        let sxx: f64 = (0..s.len()).map(|i| (i as f64 - xm).powi(2)).sum();
        let sxy: f64 = s.iter().enumerate().map(|(i, y)| (i as f64 - xm) * (y - ym)).sum();
        let b = sxy / sxx;
        let res: f64 = s.iter().enumerate().map(|(i, y)| (y - ym - b * (i as f64 - xm)).powi(2)).sum::<f64>() / n;
        let slope = b * n / ym.max(1e-30);
        let det = (res.sqrt() / ym.max(1e-30)).max(1e-6).ln();
        (if slope.is_finite() { slope } else { 0.0 }, if det.is_finite() { det } else { 0.0 })
    };
    let (slope, det) = lin(&s16);
    let _ = (sideband, bisin, lq);
    let cand = [cv(&seg(64)), cv(&seg(32)), slope, slope.abs(), det, envac1];

    Some(Row {
        label: d.label,
        base: e.features.as_slice().iter().map(|&x| x as f64).collect(),
        cand,
    })
}

fn rows(model: &SensorModel, draws: &[Draw]) -> Vec<Row> {
    draws.par_iter().filter_map(|d| row(model, d)).collect()
}

fn vec_of(r: &Row, c: Option<usize>) -> Vec<f64> {
    let mut v = r.base.clone();
    if let Some(c) = c {
        v.push(r.cand[c]);
    }
    v
}

fn acc(lib: &[Row], val: &[Row], c: Option<usize>, w: &[f64], k: usize) -> f64 {
    let libv: Vec<Vec<f64>> = lib.iter().map(|r| vec_of(r, c)).collect();
    let d = w.len();
    let n = lib.len() as f64;
    let mut scale = vec![0.0; d];
    for j in 0..d {
        let m = libv.iter().map(|r| r[j]).sum::<f64>() / n;
        let v = libv.iter().map(|r| (r[j] - m).powi(2)).sum::<f64>() / n;
        scale[j] = w[j] / v.sqrt().max(1e-12);
    }
    let correct: usize = val
        .par_iter()
        .map(|q| {
            let qv = vec_of(q, c);
            let mut ds: Vec<(f64, usize)> = libv
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    (
                        (0..d).map(|j| ((qv[j] - r[j]) * scale[j]).powi(2)).sum::<f64>(),
                        i,
                    )
                })
                .collect();
            ds.select_nth_unstable_by(k, |a, b| a.0.total_cmp(&b.0));
            let mut top: Vec<_> = ds[..k].to_vec();
            top.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut counts = [0usize; 4];
            for &(_, i) in &top {
                counts[lib[i].label.vote_class() as usize] += 1;
            }
            let max = *counts.iter().max().unwrap();
            let cls = top
                .iter()
                .map(|&(_, i)| lib[i].label.vote_class())
                .find(|c| counts[*c as usize] == max)
                .unwrap();
            usize::from(cls == q.label.vote_class())
        })
        .sum();
    correct as f64 / 1000.0
}

fn main() {
    let model = SensorModel::new(&SensorConfig::default()).unwrap();
    let lib = rows(&model, &envelope_draws(Envelope::Field, 400, 2017));
    let val = rows(&model, &envelope_draws(Envelope::Field, 200, 555));
    let noisy: Vec<_> = envelope_draws(Envelope::Field, 200, 557)
        .iter()
        .map(|d| d.with_snr(5.0))
        .collect();
    let v5 = rows(&model, &noisy);
    let vp = rows(&model, &envelope_draws(Envelope::Paper, 200, 556));
    let base: Vec<f64> = WEIGHTS.iter().map(|&x| x as f64).collect();
    println!(
        "base: field {:.3} 5dB {:.3} protocol {:.3}",
        acc(&lib, &val, None, &base, 3),
        acc(&lib, &v5, None, &base, 3),
        acc(&lib, &vp, None, &base, 3)
    );
    for drop in [None, Some(8usize), Some(4), Some(6), Some(5)] {
        for we in [0.75, 0.5] {
            for wc in [2.0, 3.0, 4.0] {
                let mut w = base.clone();
                w[9] = we;
                if let Some(d) = drop {
                    w[d] = 0.0;
                }
                w.push(wc);
                println!(
                    "env64 w {wc} env16 {we} drop {drop:?}: field {:.3} 5dB {:.3} protocol {:.3}",
                    acc(&lib, &val, Some(0), &w, 3),
                    acc(&lib, &v5, Some(0), &w, 3),
                    acc(&lib, &vp, Some(0), &w, 3)
                );
            }
        }
    }
}

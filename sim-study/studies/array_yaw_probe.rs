//! Whether a linear model of the array features estimates h and the yaw better than the kNN's
//! neighbour median (validation wakes only, never the test seed): least squares (ridge 1e-2)
//! of h and of the yaw in the mirror frame on every feature, fitted on the library draws,
//! scored on validation wakes of 30 dB or more that the kNN (k = 11, no rejection) votes right.
//! The kNN's yaw here comes from the header without models, so it is the neighbours' median.
//! `cargo run --release -p sim-study --example array_yaw_probe -- PER_REGIME VALIDATION_PER_REGIME`

use classifier_core::array::{ArrayTable, WakeSide, decide};
use sim_study::array::build::FeatureWeights;
use sim_study::array::probe::{ProbeWakes, sizes_from_args};
use sim_study::array::wakes::features;

/// Solves the normal equations `(X'X + ridge I) b = X'y` by Gaussian elimination.
fn least_squares(rows: &[Vec<f64>], y: &[f64], ridge: f64) -> Vec<f64> {
    let p = rows.first().map_or(0, Vec::len);
    let mut a = vec![vec![0.0; p + 1]; p];
    for (r, &t) in rows.iter().zip(y) {
        for i in 0..p {
            for j in 0..p {
                a[i][j] += r[i] * r[j];
            }
            a[i][p] += r[i] * t;
        }
    }
    for (i, row) in a.iter_mut().enumerate() {
        row[i] += ridge;
    }
    for c in 0..p {
        let piv = (c..p)
            .max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))
            .unwrap_or(c);
        a.swap(c, piv);
        let d = a[c][c];
        if d.abs() < 1e-300 {
            continue;
        }
        for v in &mut a[c][c..=p] {
            *v /= d;
        }
        let pivot = a[c].clone();
        for (r, row) in a.iter_mut().enumerate() {
            if r != c {
                let f = row[c];
                for (x, y) in row[c..=p].iter_mut().zip(&pivot[c..=p]) {
                    *x -= f * y;
                }
            }
        }
    }
    a.iter().map(|r| r[p]).collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (per, vper) = sizes_from_args((400, 100));
    let probe = ProbeWakes::simulate(per, vper)?;
    let (channels, val) = (&probe.channels, &probe.validation);
    let (feats, targets) = (&probe.feats, &probe.targets);
    let dim = probe.dim();
    let canonical =
        |side: WakeSide, yaw: f32| f64::from(if side == WakeSide::Above { -yaw } else { yaw });
    let row = |f: &[f32]| {
        let mut r: Vec<f64> = f.iter().map(|&x| f64::from(x)).collect();
        r.push(1.0);
        r
    };
    let rows: Vec<Vec<f64>> = feats.chunks_exact(dim).map(row).collect();
    let y: Vec<f64> = targets
        .iter()
        .map(|t| canonical(t.side, t.yaw_deg))
        .collect();
    let table_bytes = probe.library(11, &FeatureWeights::groups(3.0, 0.5, 0.25))?;
    let table = ArrayTable::decode(&table_bytes)?;
    let yh: Vec<f64> = targets.iter().map(|t| f64::from(t.h)).collect();
    let bh = least_squares(&rows, &yh, 1e-2);
    let (mut lin, mut knn) = (Vec::new(), Vec::new());
    for (f, w) in features(channels, val).into_iter().zip(val) {
        let Ok(f) = f else { continue };
        if w.snr_db < 30.0 || !f.valid[..dim].iter().all(|v| *v) {
            continue;
        }
        let r = decide(&table, f);
        if r.voted != w.target.label {
            continue;
        }
        let pred: f64 = row(f.as_slice()).iter().zip(&bh).map(|(x, c)| x * c).sum();
        lin.push((pred - f64::from(w.target.h)).abs());
        knn.push((f64::from(r.h.value) - f64::from(w.target.h)).abs());
    }
    println!(
        "h: |error| / L median linear {:.4}, kNN {:.4}",
        median(lin),
        median(knn)
    );
    let b = least_squares(&rows, &y, 1e-2);
    let (mut lin, mut knn) = (Vec::new(), Vec::new());
    for (f, w) in features(channels, val).into_iter().zip(val) {
        let Ok(f) = f else { continue };
        if w.snr_db < 30.0 || !f.valid[..dim].iter().all(|v| *v) {
            continue;
        }
        let r = decide(&table, f);
        if r.voted != w.target.label {
            continue;
        }
        let pred: f64 = row(f.as_slice()).iter().zip(&b).map(|(x, c)| x * c).sum();
        let truth = canonical(w.target.side, w.target.yaw_deg);
        lin.push((pred - truth).abs());
        knn.push((f64::from(r.yaw.value) - f64::from(w.target.yaw_deg)).abs());
    }
    println!(
        "yaw: {} right-voted validation wakes >= 30 dB: |error| median linear {:.2} deg, kNN {:.2} deg",
        lin.len(),
        median(lin),
        median(knn)
    );
    Ok(())
}

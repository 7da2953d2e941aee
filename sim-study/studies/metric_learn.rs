//! **Question:** Does a full linear metric beat the diagonal feature weights?
//! **Result:** docs/results.md, Field mode, "Tried before the entries were learned".
//!
//! Whether a full linear metric beats the field set's diagonal weights: neighbourhood
//! components analysis (Goldberger et al. 2004) learns a matrix `A` on the library's own
//! z-scored rows (leave-one-out soft nearest neighbour over the vote classes), starting from
//! `diag(WEIGHTS)`; every fifth iterate is scored on the validation seeds (field wakes 555 and
//! 557, field wakes at 5 dB 557, protocol wakes 556; library seed 2017 as `build-library`
//! builds it) with the f64 kNN at k = 3, without rejection.
//!
//! With `PROTOCOL_PER_2P`, the library also holds that many protocol wakes of each 2P regime.
//! At the end, the last `A` is scored again with its off-diagonal terms dropped (all of them,
//! or those below 0.1 or 0.2 of the smaller of their two diagonal terms).
//!
//! `cargo run --release -p sim-study --example metric_learn [-- ITERATIONS STEP [PROTOCOL_PER_2P]]`
use classifier_core::features::FeatureSet;
use classifier_core::features::field::WEIGHTS;
use rayon::prelude::*;
use sim_physics::dataset::Envelope;
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::f64_knn::{Row, VoteWeight, rows, scaled_vote_accuracy, simulated_rows};
use sim_study::library::build::{BuildSpec, build};
use sim_study::progress::Progress;
use sim_study::samples::counts::take_counts;
use sim_study::samples::sample::Sample;
use sim_study::samples::simulate::extract_protocol;
use sim_study::seeds::{self, VALIDATION};

const D: usize = WEIGHTS.len();
type Matrix = [[f64; D]; D];

fn z_scored(lib: &[Row], set: &[Row]) -> Vec<Row> {
    let n = lib.len() as f64;
    let (mut m, mut s) = ([0.0; D], [0.0; D]);
    for j in 0..D {
        m[j] = lib.iter().map(|r| r.1[j]).sum::<f64>() / n;
        s[j] = (lib.iter().map(|r| (r.1[j] - m[j]).powi(2)).sum::<f64>() / n)
            .sqrt()
            .max(1e-12);
    }
    set.iter()
        .map(|r| (r.0, (0..D).map(|j| (r.1[j] - m[j]) / s[j]).collect()))
        .collect()
}

fn apply(a: &Matrix, set: &[Row]) -> Vec<Row> {
    set.iter()
        .map(|r| {
            let v = (0..D)
                .map(|i| (0..D).map(|j| a[i][j] * r.1[j]).sum::<f64>())
                .collect();
            (r.0, v)
        })
        .collect()
}

/// NCA objective (expected leave-one-out hits) and its gradient with respect to `a`.
fn objective(a: &Matrix, z: &[Row]) -> (f64, Matrix) {
    let t = apply(a, z);
    let (f, outer) = (0..z.len())
        .into_par_iter()
        .map(|i| leave_one_out_term(i, &t, z))
        .reduce(
            || (0.0, [[0.0; D]; D]),
            |(fa, ga), (fb, gb)| (fa + fb, sum(&ga, &gb)),
        );
    // d f / d A = 2 A sum_i (p_i sum_k p_ik x x' - sum_{k in C_i} p_ik x x')
    let mut grad = [[0.0; D]; D];
    for r in 0..D {
        for s in 0..D {
            grad[r][s] = 2.0 * (0..D).map(|m| a[r][m] * outer[m][s]).sum::<f64>();
        }
    }
    (f, grad)
}

/// Row `i`'s soft leave-one-out hit probability `p_i` (neighbours weighted by
/// `exp(-|A x_i - A x_k|^2)` over the transformed rows `t`) and its outer-product term
/// `sum_k (p_i p_ik - [k in C_i] p_ik) x_ik x_ik'` in the original rows `z`.
fn leave_one_out_term(i: usize, t: &[Row], z: &[Row]) -> (f64, Matrix) {
    let d2: Vec<f64> = t
        .iter()
        .map(|r| (0..D).map(|j| (r.1[j] - t[i].1[j]).powi(2)).sum::<f64>())
        .collect();
    // Softmax shifted by the nearest other row, so the largest weight is exp(0).
    let min = d2
        .iter()
        .enumerate()
        .filter(|&(k, _)| k != i)
        .map(|(_, &d)| d)
        .fold(f64::INFINITY, f64::min);
    let mut p: Vec<f64> = d2.iter().map(|&d| (min - d).exp()).collect();
    p[i] = 0.0;
    let total: f64 = p.iter().sum();
    p.iter_mut().for_each(|x| *x /= total);
    let class = z[i].0.vote_class();
    let same = |k: usize| z[k].0.vote_class() == class;
    let p_i: f64 = (0..z.len()).filter(|&k| same(k)).map(|k| p[k]).sum();
    let mut g = [[0.0; D]; D];
    for k in (0..z.len()).filter(|&k| p[k] >= 1e-12) {
        let c = if same(k) {
            p_i * p[k] - p[k]
        } else {
            p_i * p[k]
        };
        let x: Vec<f64> = (0..D).map(|j| z[i].1[j] - z[k].1[j]).collect();
        for r in 0..D {
            for s in 0..D {
                g[r][s] += c * x[r] * x[s];
            }
        }
    }
    (p_i, g)
}

fn sum(a: &Matrix, b: &Matrix) -> Matrix {
    let mut out = *a;
    for (row, other) in out.iter_mut().zip(b) {
        for (x, y) in row.iter_mut().zip(other) {
            *x += y;
        }
    }
    out
}

/// Each validation set's f64 kNN accuracy (k = 3) in `A`'s coordinates, where the distance is
/// plain Euclidean.
fn score(a: &Matrix, lib: &[Row], sets: &[(&str, &[Row])]) -> String {
    let tl = apply(a, lib);
    let unscaled = [1.0; D];
    sets.iter()
        .map(|(name, v)| {
            let tv = apply(a, v);
            let acc = scaled_vote_accuracy(&tl, &tv, &unscaled, 3, 1000, VoteWeight::Count);
            format!("{name} {acc:.3}")
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// The shipped library's entries, plus `protocol_per_2p` protocol wakes of each 2P regime
/// (library seed 2017 + 500 000, as `library_select mix`).
fn library_samples(model: &SensorModel, protocol_per_2p: usize) -> Vec<Sample> {
    let mut entries = build(
        model,
        &BuildSpec::new(Envelope::Field, 400, seeds::LIBRARY, FeatureSet::Field).drawn(),
        &Progress::HIDDEN,
    )
    .expect("library")
    .samples;
    if protocol_per_2p > 0 {
        let protocol = extract_protocol(
            model,
            Envelope::Paper,
            protocol_per_2p,
            seeds::LIBRARY + 500_000,
            FeatureSet::Field,
            &Progress::HIDDEN,
        )
        .expect("protocol entries");
        let n = protocol_per_2p;
        entries.extend(take_counts(&protocol, [0, 0, n, n, n]));
    }
    entries
}

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let iterations = args.first().map_or(60, |&x| x as usize);
    let step = args.get(1).copied().unwrap_or(0.002);
    let model = SensorModel::new(&SensorConfig::default()).expect("sensor model");
    let protocol_per_2p = args.get(2).map_or(0, |&x| x as usize);
    let library = rows(&library_samples(&model, protocol_per_2p));
    println!("library {} rows", library.len());
    let sim = |env, seed, snr| simulated_rows(&model, env, 200, seed, snr);
    let z = z_scored(&library, &library);
    let field = z_scored(&library, &sim(Envelope::Field, VALIDATION.field, None));
    let field_557 = z_scored(
        &library,
        &sim(Envelope::Field, VALIDATION.field_second, None),
    );
    let field_5db = z_scored(
        &library,
        &sim(Envelope::Field, VALIDATION.field_second, Some(5.0)),
    );
    let protocol = z_scored(&library, &sim(Envelope::Paper, VALIDATION.protocol, None));
    let sets: [(&str, &[Row]); 4] = [
        ("field", &field),
        ("field 557", &field_557),
        ("5dB", &field_5db),
        ("protocol", &protocol),
    ];
    let mut a = [[0.0; D]; D];
    for (i, row) in a.iter_mut().enumerate() {
        row[i] = f64::from(WEIGHTS[i]);
    }
    for it in 0..=iterations {
        let (f, g) = objective(&a, &z);
        if it % 5 == 0 {
            println!(
                "iter {it:>3} loo {:.4} {}",
                f / z.len() as f64,
                score(&a, &z, &sets)
            );
        }
        for r in 0..D {
            for s in 0..D {
                a[r][s] += step * g[r][s];
            }
        }
    }
    let mut diag = [[0.0; D]; D];
    for i in 0..D {
        diag[i][i] = a[i][i];
    }
    println!("diagonal only: {}", score(&diag, &z, &sets));
    for cut in [0.1, 0.2] {
        let mut sparse = a;
        let mut kept = 0;
        for (i, row) in sparse.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                if i != j && x.abs() < cut * a[i][i].abs().min(a[j][j].abs()) {
                    *x = 0.0;
                } else if i != j {
                    kept += 1;
                }
            }
        }
        println!(
            "off-diagonals above {cut} ({kept} kept): {}",
            score(&sparse, &z, &sets)
        );
    }
    println!("A = {a:?}");
}

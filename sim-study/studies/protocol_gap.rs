//! **Question:** Where is the field library's accuracy on protocol wakes lost?
//! **Result:** docs/results.md, Field mode, "The shipped field library on protocol wakes" and "Tried before the entries were learned".
//!
//! Where the field library's protocol accuracy is lost, on validation seeds (field wakes 555,
//! field wakes at 5 dB 557, protocol wakes 556; library seed 2017 as `build-library` builds
//! it; none is a reported test seed). Every accuracy is the f64 kNN (unquantized rows, no
//! rejection, the library's k = 3 unless scanned) over 1000 wakes; at 1000 wakes a
//! difference below ~1% is within the draw's noise. One study per run:
//!
//! - `weights [FACTOR...]`: each stored feature's weight times each factor (default 0.7, 1.4);
//! - `k`: other k;
//! - `votes`: neighbours' votes weighted by distance or rank, for several k;
//! - `shares`: other splits of the 2000 entries over the regimes;
//! - `clean-copies`: the library plus noise-free copies of its own wakes (all, E1, O2);
//! - `distance`: the field validation wakes by distance h (the protocol's is 0.2 L);
//! - `density [LIBRARY_SEED]`: libraries denser at close distances (draws beyond a distance
//!   thinned), for several library seeds.
//!
//! `cargo run --release -p sim-study --example protocol_gap -- STUDY [ARGS]`
use classifier_core::WakeLabel;
use classifier_core::features::FeatureSet;
use classifier_core::features::field::{NAMES, WEIGHTS};
use sim_physics::dataset::{Draw, Envelope, envelope_draws};
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::library::build::{BuildSpec, build};
use sim_study::progress::Progress;
use sim_study::samples::counts::take_counts;
use sim_study::samples::sample::Sample;
use sim_study::samples::simulate::{extract_protocol, simulate_and_extract};
use sim_study::seeds::{self, VALIDATION};

type Rows = Vec<(WakeLabel, Vec<f64>)>;

use sim_study::f64_knn::{
    VoteWeight, rows, simulated_rows, vote_accuracy as acc, weighted_vote_accuracy,
};

/// The library and the three validation sets.
struct Sets {
    model: SensorModel,
    library: Vec<Sample>,
    field: Rows,
    field_5db: Rows,
    protocol: Rows,
}

impl Sets {
    fn simulate() -> Self {
        let model = SensorModel::new(&SensorConfig::default()).expect("sensor model");
        let library = build(
            &model,
            &BuildSpec::new(Envelope::Field, 400, seeds::LIBRARY, FeatureSet::Field).drawn(),
            &Progress::HIDDEN,
        )
        .expect("library")
        .samples;
        let sim = |env, seed, snr| simulated_rows(&model, env, 200, seed, snr);
        Sets {
            field: sim(Envelope::Field, VALIDATION.field, None),
            field_5db: sim(Envelope::Field, VALIDATION.field_second, Some(5.0)),
            protocol: sim(Envelope::Paper, VALIDATION.protocol, None),
            model,
            library,
        }
    }

    /// One line: the three validation accuracies of library `lib` with weights `w` and `k`.
    fn line(&self, name: &str, lib: &Rows, w: &[f64], k: usize) {
        println!(
            "{name:<36} field {:.3} 5dB {:.3} protocol {:.3}",
            acc(lib, &self.field, w, k, 1000),
            acc(lib, &self.field_5db, w, k, 1000),
            acc(lib, &self.protocol, w, k, 1000)
        );
    }
}

fn shipped() -> Vec<f64> {
    WEIGHTS.iter().map(|&x| f64::from(x)).collect()
}

fn weights(s: &Sets, factors: &[f64]) {
    let lib = rows(&s.library);
    for j in 0..WEIGHTS.len() {
        for &f in factors {
            let mut w = shipped();
            w[j] *= f;
            s.line(&format!("{} x {f}", NAMES[j]), &lib, &w, 3);
        }
    }
}

fn k_scan(s: &Sets) {
    let lib = rows(&s.library);
    for k in [1usize, 2, 4, 5, 7] {
        s.line(&format!("k {k}"), &lib, &shipped(), k);
    }
}

fn votes(s: &Sets) {
    let lib = rows(&s.library);
    let mut rules = vec![(3, VoteWeight::Count), (5, VoteWeight::Count)];
    for k in [4, 5, 7, 9] {
        rules.extend([1.0, 2.0].map(|p| (k, VoteWeight::InverseDistance(p))));
    }
    for k in [4, 5, 7] {
        rules.push((k, VoteWeight::Rank(1.0)));
    }
    for (k, rule) in rules {
        let a = |v: &Rows| weighted_vote_accuracy(&lib, v, &shipped(), k, 1000, rule);
        println!(
            "{:<36} field {:.3} 5dB {:.3} protocol {:.3}",
            format!("k {k} {rule:?}"),
            a(&s.field),
            a(&s.field_5db),
            a(&s.protocol)
        );
    }
}

fn shares(s: &Sets) {
    let pool = extract_protocol(
        &s.model,
        Envelope::Field,
        600,
        seeds::LIBRARY,
        FeatureSet::Field,
        &Progress::HIDDEN,
    )
    .expect("pool");
    for counts in [
        [350, 350, 450, 400, 450],
        [350, 350, 450, 350, 500],
        [300, 300, 450, 450, 500],
        [350, 350, 400, 350, 550],
        [300, 300, 500, 400, 500],
        [400, 400, 400, 400, 400],
    ] {
        let lib = rows(&take_counts(&pool, counts));
        s.line(&format!("{counts:?}"), &lib, &shipped(), 3);
    }
}

fn clean_copies(s: &Sets) {
    for class in [None, Some(WakeLabel::E1), Some(WakeLabel::O2)] {
        let draws: Vec<Draw> = s
            .library
            .iter()
            .filter(|x| class.is_none_or(|c| x.label == c))
            .map(|x| Draw {
                id: x.id,
                label: x.label,
                spec: x.spec,
                warmup: x.warmup,
                h_over_l: x.h_over_l,
                noise: None,
            })
            .collect();
        let mut lib = rows(&s.library);
        let copies =
            simulate_and_extract(&s.model, &draws, 0, FeatureSet::Field, &Progress::HIDDEN);
        lib.extend(rows(&copies.expect("copies")));
        s.line(&format!("+ clean copies of {class:?}"), &lib, &shipped(), 3);
    }
}

fn distance(s: &Sets) {
    let draws = envelope_draws(Envelope::Field, 200, VALIDATION.field);
    let samples = simulate_and_extract(&s.model, &draws, 0, FeatureSet::Field, &Progress::HIDDEN);
    let samples = samples.expect("wakes");
    let lib = rows(&s.library);
    for (lo, hi) in [(0.1, 0.15), (0.15, 0.25), (0.25, 0.35), (0.35, 0.5)] {
        let within = |x: &&Sample| x.h_over_l.is_some_and(|h| h >= lo && h < hi);
        let sub: Vec<Sample> = samples.iter().filter(within).cloned().collect();
        let e1: Vec<Sample> = sub
            .iter()
            .filter(|x| x.label == WakeLabel::E1)
            .cloned()
            .collect();
        println!(
            "h in [{lo}, {hi}): {} wakes, field {:.3}, E1 {:.3} of {}",
            sub.len(),
            acc(&lib, &rows(&sub), &shipped(), 3, sub.len()),
            acc(&lib, &rows(&e1), &shipped(), 3, e1.len()),
            e1.len()
        );
    }
}

/// Of each label's draws beyond `far` (h / L), the ranks divisible by `drop_of` are left
/// out, in rank order, until the shipped counts are filled.
fn density(s: &Sets, library_seed: u64) {
    let pool = extract_protocol(
        &s.model,
        Envelope::Field,
        900,
        library_seed,
        FeatureSet::Field,
        &Progress::HIDDEN,
    )
    .expect("pool");
    let counts = [350usize, 350, 400, 400, 500];
    for (far, drop_of) in [(0.5, 1usize), (0.3, 2), (0.35, 2), (0.3, 3), (0.25, 3)] {
        let mut lib: Vec<Sample> = Vec::new();
        for (label, &n) in WakeLabel::ALL.iter().zip(&counts) {
            let kept = pool
                .iter()
                .filter(|x| x.label == *label)
                .filter(|x| x.h_over_l.is_none_or(|h| h < far) || x.rank % drop_of != 0);
            lib.extend(kept.take(n).cloned());
        }
        let name = format!("seed {library_seed}: beyond {far} drop 1 of {drop_of}");
        s.line(&name, &rows(&lib), &shipped(), 3);
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let numbers: Vec<f64> = args.iter().skip(1).filter_map(|a| a.parse().ok()).collect();
    let s = Sets::simulate();
    s.line("shipped", &rows(&s.library), &shipped(), 3);
    match args.first().map(String::as_str) {
        Some("weights") if numbers.is_empty() => weights(&s, &[0.7, 1.4]),
        Some("weights") => weights(&s, &numbers),
        Some("k") => k_scan(&s),
        Some("votes") => votes(&s),
        Some("shares") => shares(&s),
        Some("clean-copies") => clean_copies(&s),
        Some("distance") => distance(&s),
        Some("density") => density(&s, numbers.first().map_or(seeds::LIBRARY, |&x| x as u64)),
        _ => eprintln!(
            "study: weights [FACTOR...] | k | votes | shares | clean-copies | distance | density [SEED]"
        ),
    }
}

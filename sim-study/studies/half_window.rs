//! **Question:** Does a library of half windows name a new wake sooner after a change than the
//! whole-window library?
//! **Result:** docs/results.md, Tracking.
//!
//! Builds a half-window library (the field library's draw, each entry the features of its
//! window's mirrored newest half, `classifier_core::half_window`, entries as drawn) and, from the same windows, the whole-window library as drawn, then scores them and
//! the committed (learned) field library on the field validation wakes (seed 555):
//! - pure wakes: the whole window, and its newest half for the half-window library;
//! - windows that straddle a change: the newest fraction `q` of the window from wake B, the rest
//!   the end of wake A (pairs of validation wakes of different regimes); how often each library
//!   already names B, names A, or something else.
//!
//! `cargo run --release -p sim-study --example half_window`

use classifier_core::WakeLabel;
use classifier_core::classify::classify;
use classifier_core::config::WINDOW_LEN;
use classifier_core::default_library;
use classifier_core::features::{FeatureSet, extract};
use classifier_core::half_window::mirror_newest_half;
use classifier_core::library::Table;
use rayon::prelude::*;
use sim_physics::dataset::{Draw, Envelope, envelope_draws};
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::library::assembly::assemble;
use sim_study::library::entries::Entries;
use sim_study::progress::Progress;
use sim_study::samples::counts::{regime_counts, take_counts};
use sim_study::samples::sample::{Failure, Sample};
use sim_study::samples::simulate::{SimulatedWindow, extract_windows, simulate_windows};
use sim_study::seeds;
use sim_study::validation::PER_REGIME;

/// Newest fractions of the straddling windows that hold the new wake.
const FRACTIONS: [f64; 7] = [0.3, 0.4, 0.45, 0.5, 0.55, 0.6, 0.75];

/// Draws of each label beyond its count, for those whose simulation or fit fails (about 1% of
/// field wakes).
const SPARE_DRAWS: usize = 16;

/// The samples of `draws` with the features of their windows' newest halves: what
/// [`extract_windows`] gives for the whole windows, the extraction replaced.
pub fn half_samples(draws: &[Draw], windows: &[SimulatedWindow]) -> Vec<Sample> {
    let mut samples = extract_windows(draws, windows, 0, FeatureSet::Field);
    samples.par_iter_mut().zip(windows).for_each(|(s, window)| {
        s.extraction = window.as_ref().map_err(Clone::clone).and_then(|w| {
            let mut half = Box::new([0.0f32; WINDOW_LEN]);
            mirror_newest_half(w, &mut half);
            extract(&half, FeatureSet::Field).map_err(Failure::Features)
        });
    });
    samples
}

/// The first `counts[i]` draws of each label `WakeLabel::ALL[i]` of `envelope_draws(Field, ..,
/// seed)` and [`SPARE_DRAWS`] more, in draw order.
pub fn field_draws(counts: [usize; 5], seed: u64) -> Vec<Draw> {
    let most = counts.into_iter().max().unwrap_or(0) + SPARE_DRAWS;
    let mut rank = [0usize; 5];
    envelope_draws(Envelope::Field, most, seed)
        .into_iter()
        .filter(|d| {
            let i = usize::from(d.label.to_u8());
            rank[i] += 1;
            rank[i] <= counts[i] + SPARE_DRAWS
        })
        .collect()
}

/// The answer of `table` to `window` (`half`: its mirrored newest half); `None` = unknown or
/// no features.
fn answer(table: &Table<'_>, window: &[f32; WINDOW_LEN], half: bool) -> Option<WakeLabel> {
    let mut view = Box::new(*window);
    if half {
        mirror_newest_half(window, &mut view);
    }
    let e = extract(&view, FeatureSet::Field).ok()?;
    classify(table, &e, 0).ok()?.answer()
}

fn main() {
    let model = SensorModel::new(&SensorConfig::default()).expect("sensor model");
    let progress = Progress::shown(true);
    let counts = regime_counts(FeatureSet::Field, 2000);
    let draws = field_draws(counts, seeds::LIBRARY);
    let windows = simulate_windows(&model, &draws, &progress).expect("library wakes");
    let x = model.config().sensor_x;
    let half_lib = assemble(
        &take_counts(&half_samples(&draws, &windows), counts),
        FeatureSet::Field,
        x,
        Entries::Drawn,
    );
    let whole_lib = assemble(
        &take_counts(
            &extract_windows(&draws, &windows, 0, FeatureSet::Field),
            counts,
        ),
        FeatureSet::Field,
        x,
        Entries::Drawn,
    );
    let half_t = Table::from_slices(&half_lib.header, &half_lib.features, &half_lib.labels)
        .expect("half table");
    let whole_t = Table::from_slices(&whole_lib.header, &whole_lib.features, &whole_lib.labels)
        .expect("whole table");
    let committed = default_library::field().expect("field library");
    println!(
        "half library: {} entries, reject distance {:.2}; whole drawn: {} entries",
        half_lib.len(),
        half_lib.header.reject_distance,
        whole_lib.len()
    );
    let vdraws = envelope_draws(Envelope::Field, PER_REGIME, seeds::VALIDATION.field);
    let vwindows: Vec<_> = simulate_windows(&model, &vdraws, &progress)
        .expect("validation wakes")
        .into_iter()
        .zip(&vdraws)
        .filter_map(|(w, d)| w.ok().map(|w| (d.label, w)))
        .collect();
    let libraries: [(&str, &Table<'_>, bool); 4] = [
        ("committed, whole", &committed, false),
        ("drawn, whole", &whole_t, false),
        ("half library, newest half", &half_t, true),
        ("committed, newest half", &committed, true),
    ];
    println!("pure wakes ({}):", vwindows.len());
    for (name, table, half) in libraries {
        let (mut right, mut answered) = (0, 0);
        for (label, w) in &vwindows {
            if let Some(a) = answer(table, w, half) {
                answered += 1;
                right += usize::from(a == *label);
            }
        }
        let n = vwindows.len() as f64;
        println!(
            "  {name}: right {:.1}%, answered {:.1}%, right of answered {:.1}%",
            100.0 * right as f64 / n,
            100.0 * answered as f64 / n,
            100.0 * right as f64 / answered.max(1) as f64
        );
    }
    // Pairs A -> B of different regimes: B a fixed stride through the label-ordered list.
    let n = vwindows.len();
    let pairs: Vec<(usize, usize)> = (0..n)
        .map(|i| (i, (i * 7 + 211) % n))
        .filter(|&(a, b)| vwindows[a].0 != vwindows[b].0)
        .collect();
    println!(
        "straddling windows ({} pairs): names B / names A / other",
        pairs.len()
    );
    for q in FRACTIONS {
        let new = (q * WINDOW_LEN as f64).round() as usize;
        print!("  q = {q:.2}:");
        for (name, table, half) in libraries.iter().filter(|l| l.0 != "drawn, whole") {
            let (mut b_named, mut a_named) = (0, 0);
            for &(a, b) in &pairs {
                let (la, wa) = &vwindows[a];
                let (lb, wb) = &vwindows[b];
                let mut w = [0.0f32; WINDOW_LEN];
                w[..WINDOW_LEN - new].copy_from_slice(&wa[new..]);
                w[WINDOW_LEN - new..].copy_from_slice(&wb[..new]);
                match answer(table, &w, *half) {
                    Some(l) if l == *lb => b_named += 1,
                    Some(l) if l == *la => a_named += 1,
                    _ => {}
                }
            }
            let p = pairs.len() as f64;
            print!(
                "  [{name}] {:.1} / {:.1} / {:.1}",
                100.0 * b_named as f64 / p,
                100.0 * a_named as f64 / p,
                100.0 * (p - (b_named + a_named) as f64) / p
            );
        }
        println!();
    }
}

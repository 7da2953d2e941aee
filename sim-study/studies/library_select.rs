//! **Question:** How should the field library's entries be split, edited, stored and learned, and when should it answer `unknown`?
//! **Result:** docs/results.md, Field mode, "Which entries" and "Learned entries"; Answering `unknown`, "The margin 1.6".
//!
//! Chooses how the field library's entries are drawn and when it answers `unknown`, on
//! validation seeds (field wakes 555, protocol wakes 556, field wakes at 5 dB 557, non-wake
//! inputs 556; library seed 2017; none is a reported test seed or a gate seed). Every candidate
//! is assembled as `build-library` does (i8 rows, rejection distance, envelope thresholds) and
//! classified with the library's k; unknown answers count wrong.
//!
//! - the split of 2000 entries over the regimes (`samples::counts::FIELD_SHARES`), and larger
//!   libraries for reference;
//! - Wilson editing of a larger pool (`library::editing::edit_pool`);
//! - the rejection margin and the i8 step quantile (`library::assembly::assemble_with`);
//! - with `reject`, only: the shipped entries with the rejection distance and the O1/O2
//!   envelope margin loosened (how many `unknown` answers were right answers lost);
//! - with `mix`, only: libraries with protocol wakes (library seed 2017 + 500 000, so no field
//!   draw is repeated) in place of some 2P or 2S field wakes, or on top of the shipped entries;
//! - with `learn`, only (POOL_PER_REGIME 2000): the drawn entries learned
//!   (`sim_study::library::prototypes`) on the shipped training wakes and on parts of them, with other
//!   step sizes and lengths, at k = 1 and 3; with `learn 2000 --rejection`, the shipped learned
//!   library with the rejection distance and the O1/O2 envelope margin loosened.
//!
//! Every mode but `learn` studies drawn entries (`Entries::Drawn`: k = 3, envelope margin 0.8),
//! as its figures in
//! docs/results.md were measured.
//!
//! `cargo run --release -p sim-study --example library_select [-- [mix|reject|learn] POOL_PER_REGIME [--rejection]]`
use classifier_core::WakeLabel;
use classifier_core::classify::classify;
use classifier_core::features::FeatureSet;
use classifier_core::library::Table;
use sim_physics::dataset::Envelope;
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::library::assembly::{AssembledLibrary, assemble_with};
use sim_study::library::calibration::{ENVELOPE_QUANTILE, gated_envelope_thresholds};
use sim_study::library::editing::edit_pool;
use sim_study::library::entries::Entries;
use sim_study::library::prototypes::{
    self, FIELD_EPOCHS, FIELD_RATE, Learning, TrainingExtras, field_learning, learned_entries,
};
use sim_study::progress::Progress;
use sim_study::samples::counts::{regime_counts, take_counts, take_per_regime};
use sim_study::samples::sample::Sample;
use sim_study::samples::simulate::extract_protocol;
use sim_study::seeds;
use sim_study::validation::ValidationSets;

/// Accuracy, unknown answers and the confusion (rows truth, columns answer, 5 = unknown).
fn score(table: &Table<'_>, set: &[Sample]) -> (f64, usize, [[usize; 6]; 5]) {
    let (mut right, mut unknown) = (0usize, 0usize);
    let mut confusion = [[0usize; 6]; 5];
    for s in set {
        let answer = s
            .extraction
            .as_ref()
            .ok()
            .and_then(|e| classify(table, e, 0).ok())
            .and_then(|c| c.answer());
        unknown += usize::from(answer.is_none());
        right += usize::from(answer == Some(s.label));
        let col = answer.map_or(5, |a| a.to_u8() as usize);
        confusion[s.label.to_u8() as usize][col] += 1;
    }
    (right as f64 / set.len() as f64, unknown, confusion)
}

/// One line per candidate library.
fn report(name: &str, lib: &AssembledLibrary, v: &ValidationSets) {
    let bytes = lib.encode().expect("encode");
    let table = Table::decode(&bytes).expect("decode");
    let (f, fu, fc) = score(&table, &v.field);
    let (f7, f7u, _) = score(&table, &v.field_second);
    let (p, pu, _) = score(&table, &v.protocol);
    let (f5, f5u, _) = score(&table, &v.field_low_snr);
    let rejected = v
        .non_wakes
        .iter()
        .filter(|n| {
            n.extraction
                .as_ref()
                .ok()
                .and_then(|e| classify(&table, e, 0).ok())
                .is_none_or(|c| c.rejected)
        })
        .count() as f64
        / v.non_wakes.len() as f64;
    let (o2, e1, o1) = (
        WakeLabel::O2.to_u8() as usize,
        WakeLabel::E1.to_u8() as usize,
        WakeLabel::O1.to_u8() as usize,
    );
    println!(
        "{name:<66} n {:>4}: field {f:.3} ({fu} unknown) field 557 {f7:.3} ({f7u}) protocol {p:.3} ({pu}) 5 dB {f5:.3} ({f5u}) non-wakes rejected {rejected:.3}; O2->vK {} O2->E1 {} E1->O1 {} O1->E1 {}",
        lib.labels.len(),
        fc[o2][0],
        fc[o2][e1],
        fc[e1][o1],
        fc[o1][e1]
    );
}

/// Entries per regime of the shipped 2000-entry field library.
fn shipped_counts() -> [usize; 5] {
    regime_counts(FeatureSet::Field, 2000)
}

/// A field library of drawn `entries` (every mode but `learn`
/// studies drawn entries, as its recorded figures were measured).
fn field(entries: &[Sample]) -> AssembledLibrary {
    assemble_with(entries, FeatureSet::Field, 0.5, 1.0, Entries::Drawn)
}

/// Libraries of the shipped size whose E1, O1 and O2 entries are partly protocol wakes.
fn mix(model: &SensorModel, pool: &[Sample], v: &ValidationSets) {
    let protocol = extract_protocol(
        model,
        Envelope::Paper,
        200,
        seeds::LIBRARY + 500_000,
        FeatureSet::Field,
        &Progress::HIDDEN,
    )
    .expect("protocol pool");
    // (field entries, protocol entries) per regime: protocol wakes in place of 2P field wakes,
    // in place of 2S field wakes (same 2000 entries), and on top of the shipped entries.
    for (from_field, from_protocol) in [
        ([350, 350, 350, 350, 450], [0, 0, 50, 50, 50]),
        ([350, 350, 300, 300, 400], [0, 0, 100, 100, 100]),
        ([350, 350, 200, 200, 300], [0, 0, 200, 200, 200]),
        ([250, 250, 400, 400, 500], [0, 0, 67, 67, 66]),
        ([350, 350, 400, 400, 500], [0, 0, 67, 67, 67]),
        ([350, 350, 400, 400, 500], [0, 0, 133, 133, 133]),
        ([350, 350, 400, 400, 500], [0, 0, 200, 200, 200]),
    ] {
        let mut entries = take_counts(pool, from_field);
        entries.extend(take_counts(&protocol, from_protocol));
        let name = format!("field {from_field:?} + protocol {from_protocol:?}");
        report(&name, &field(&entries), v);
    }
}

/// The shipped entries with looser or tighter rejection: the distance times a factor, the
/// O1/O2 envelope thresholds at another margin.
/// A field library of learned `entries`.
fn learned_field(entries: &[Sample]) -> AssembledLibrary {
    assemble_with(entries, FeatureSet::Field, 0.5, 1.0, Entries::Learned)
}

fn reject(pool: &[Sample], v: &ValidationSets) {
    let entries = take_counts(pool, shipped_counts());
    let lib = field(&entries);
    let factors = [1.0f32, 1.25, 1.5, f32::INFINITY];
    let margins = [Entries::Drawn.envelope_margin(), 0.6, 0.4, 0.0];
    loosened("", &lib, &entries, &factors, &margins, v);
}

/// `lib` with its rejection distance times each of `factors` and the O1/O2 envelope thresholds
/// of `entries` at each of `margins`, one line each.
fn loosened(
    name: &str,
    lib: &AssembledLibrary,
    entries: &[Sample],
    factors: &[f32],
    margins: &[f32],
    v: &ValidationSets,
) {
    for factor in factors {
        for &margin in margins {
            let mut l = lib.clone();
            l.header.reject_distance *= factor;
            l.header.min_envelope_variation =
                gated_envelope_thresholds(entries, ENVELOPE_QUANTILE, margin);
            let line = format!("{name}distance x{factor}, envelope margin {margin}");
            report(&line, &l, v);
        }
    }
}

/// The shipped entries learned (`sim_study::library::prototypes`) on the shipped training wakes and on
/// parts of them, at other step sizes and lengths, answered with k = 1 (shipped) and 3. `pool`
/// must hold 2000 wakes per regime (the field pool of a 2000-entry library).
fn learn(model: &SensorModel, pool: &[Sample], v: &ValidationSets) {
    let entries = take_counts(pool, shipped_counts());
    let all = prototypes::simulate_extras(model, 2000, seeds::LIBRARY, &Progress::HIDDEN)
        .expect("extras");
    let parts = [
        (
            "field pool only",
            TrainingExtras {
                protocol: Vec::new(),
                noisy: Vec::new(),
            },
        ),
        (
            "field + protocol",
            TrainingExtras {
                noisy: Vec::new(),
                ..all.clone()
            },
        ),
        (
            "field + low SNR",
            TrainingExtras {
                protocol: Vec::new(),
                ..all.clone()
            },
        ),
        ("field + protocol + low SNR (shipped)", all),
    ];
    if std::env::args().any(|a| a == "--rejection") {
        let shipped = &parts[3].1;
        let training = shipped.for_size(pool, 2000);
        let learned = learned_entries(
            &entries,
            &training,
            field_learning(seeds::LIBRARY),
            &Progress::HIDDEN,
        );
        let lib = learned_field(&learned);
        let margins = [Entries::Drawn, Entries::Learned].map(Entries::envelope_margin);
        return loosened("shipped, ", &lib, &entries, &[1.0, 1.1, 1.2], &margins, v);
    }
    for (name, extras) in &parts {
        let training = extras.for_size(pool, 2000);
        for (epochs, rate) in [(FIELD_EPOCHS, FIELD_RATE), (20, 0.1), (40, 0.1)] {
            let learning = Learning {
                epochs,
                rate,
                ..field_learning(seeds::LIBRARY)
            };
            let lib = learned_field(&learned_entries(
                &entries,
                &training,
                learning,
                &Progress::HIDDEN,
            ));
            for k in [1u8, 3] {
                let mut l = lib.clone();
                l.header.default_k = k;
                report(&format!("{name}, {epochs} x {rate}, k {k}"), &l, v);
            }
        }
    }
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let study = args
        .first()
        .filter(|a| ["mix", "reject", "learn"].contains(&a.as_str()))
        .cloned();
    if study.is_some() {
        args.remove(0);
    }
    let pool_per_regime: usize = args.first().and_then(|a| a.parse().ok()).unwrap_or(800);
    let model = SensorModel::new(&SensorConfig::default()).expect("sensor model");
    let pool = extract_protocol(
        &model,
        Envelope::Field,
        pool_per_regime,
        seeds::LIBRARY,
        FeatureSet::Field,
        &Progress::HIDDEN,
    )
    .expect("library pool");
    let v = ValidationSets::simulate(&model, &Progress::shown(true)).expect("validation sets");
    match study.as_deref() {
        Some("mix") => {
            report("shipped", &field(&take_counts(&pool, shipped_counts())), &v);
            return mix(&model, &pool, &v);
        }
        Some("reject") => return reject(&pool, &v),
        Some("learn") => return learn(&model, &pool, &v),
        _ => {}
    }
    for per in [400, 600, 800]
        .into_iter()
        .filter(|&p| p <= pool_per_regime)
    {
        report(
            &format!("equal split, {per} per regime"),
            &field(&take_per_regime(&pool, per)),
            &v,
        );
    }
    for counts in [
        [350, 350, 400, 400, 500],
        [375, 375, 400, 400, 450],
        [350, 350, 425, 375, 500],
        [300, 300, 400, 400, 600],
        [350, 350, 375, 375, 550],
        [325, 325, 425, 425, 500],
    ] {
        report(
            &format!("split {counts:?}"),
            &field(&take_counts(&pool, counts)),
            &v,
        );
    }
    for k in [3, 5] {
        let edited = edit_pool(&pool, FeatureSet::Field, 0.5, k);
        report(
            &format!("pool {pool_per_regime} edited (k {k}), 400 each"),
            &field(&take_per_regime(&edited, 400)),
            &v,
        );
    }
    let shipped = shipped_counts();
    for q in [1.0, 0.999, 0.995] {
        let lib = assemble_with(
            &take_counts(&pool, shipped),
            FeatureSet::Field,
            0.5,
            q,
            Entries::Drawn,
        );
        for margin in [1.0f32, 1.25] {
            let mut l = lib.clone();
            l.header.reject_distance *= margin;
            report(&format!("steps at q {q}, distance x{margin}"), &l, &v);
        }
        let mut free = lib.clone();
        free.header.reject_distance = f32::INFINITY;
        free.header.min_envelope_variation = [0.0; 4];
        report(&format!("steps at q {q}, no rejection"), &free, &v);
    }
}

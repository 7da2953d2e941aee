//! Chooses how the field library's entries are drawn, on validation seeds (field wakes 555,
//! protocol wakes 556, field wakes at 5 dB 557, non-wake inputs 556; library seed 2017): each
//! candidate selection is assembled exactly as `build-library` does (i8 rows, rejection
//! distance, envelope thresholds) and classified with the library's k, unknown answers wrong.
//!
//! `cargo run --release -p sim-study --example library_select [-- POOL_PER_REGIME]`
use classifier_core::WakeLabel;
use classifier_core::classify::classify;
use classifier_core::features::FeatureSet;
use classifier_core::library::Table;
use sim_physics::dataset::{Envelope, envelope_draws};
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::library_build::{
    AssembledLibrary, DEFAULT_SEED, Sample, assemble, assemble_with, edit_pool, extract_protocol, simulate_and_extract,
    take_per_regime,
};
use sim_study::nonwake::{NonWake, NonWakeKind, non_wakes};

struct Validation {
    field: Vec<Sample>,
    protocol: Vec<Sample>,
    field_5db: Vec<Sample>,
    non_wakes: Vec<NonWake>,
}

fn validation(model: &SensorModel) -> Validation {
    let sim = |draws: &[sim_physics::dataset::Draw]| {
        simulate_and_extract(model, draws, 0, FeatureSet::Field, false).expect("validation")
    };
    let noisy: Vec<_> = envelope_draws(Envelope::Field, 200, 557)
        .iter()
        .map(|d| d.with_snr(5.0))
        .collect();
    Validation {
        field: sim(&envelope_draws(Envelope::Field, 200, 555)),
        protocol: sim(&envelope_draws(Envelope::Paper, 200, 556)),
        field_5db: sim(&noisy),
        non_wakes: non_wakes(model, 50, 556, FeatureSet::Field)
            .into_iter()
            .filter(|n| n.kind != NonWakeKind::Other2P)
            .collect(),
    }
}

/// The first `counts[l]` usable samples of each label `l` (in `WakeLabel::ALL` order).
fn take_counts(samples: &[Sample], counts: [usize; 5]) -> Vec<Sample> {
    let mut out = Vec::new();
    for (label, n) in WakeLabel::ALL.into_iter().zip(counts) {
        let one = take_per_regime(
            &samples
                .iter()
                .filter(|s| s.label == label)
                .cloned()
                .collect::<Vec<_>>(),
            n,
        );
        out.extend(one);
    }
    out
}

fn report(name: &str, entries: &[Sample], v: &Validation) {
    report_lib(name, &assemble(entries, FeatureSet::Field, 0.5), v);
}

fn report_lib(name: &str, lib: &AssembledLibrary, v: &Validation) {
    let entries = &lib.labels;
    let bytes = lib.encode().expect("encode");
    let table = Table::decode(&bytes).expect("decode");
    let score = |set: &[Sample]| {
        let (mut right, mut unknown) = (0usize, 0usize);
        let mut confusion = [[0usize; 6]; 5];
        for s in set {
            let c = s
                .extraction
                .as_ref()
                .ok()
                .and_then(|e| classify(&table, e, 0).ok());
            let answer = c.as_ref().and_then(|c| c.answer());
            if answer.is_none() {
                unknown += 1;
            }
            right += usize::from(answer == Some(s.label));
            let col = answer.map_or(5, |a| a.to_u8() as usize);
            confusion[s.label.to_u8() as usize][col] += 1;
        }
        (right as f64 / set.len() as f64, unknown, confusion)
    };
    let (f, fu, fc) = score(&v.field);
    let (p, pu, _) = score(&v.protocol);
    let (f5, f5u, _) = score(&v.field_5db);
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
    println!(
        "{name:<34} n {:>4} bytes {:>5}: field {:.3} ({fu} unk) protocol {:.3} ({pu}) 5dB {:.3} ({f5u}) non-wakes {:.3} O2->vK {} O2->E1 {} E1->O1 {} O1->E1 {}",
        entries.len(),
        bytes.len(),
        f,
        p,
        f5,
        rejected,
        fc[4][0],
        fc[4][2],
        fc[2][3],
        fc[3][2]
    );
}

fn main() {
    let pool_per_regime: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(1200);
    let model = SensorModel::new(&SensorConfig::default()).expect("sensor model");
    let t = std::time::Instant::now();
    let pool = extract_protocol(
        &model,
        Envelope::Field,
        pool_per_regime,
        DEFAULT_SEED,
        FeatureSet::Field,
        false,
    )
    .expect("pool");
    let v = validation(&model);
    eprintln!("simulated in {:.0} s", t.elapsed().as_secs_f64());
    let base = assemble(&take_per_regime(&pool, 400), FeatureSet::Field, 0.5);
    eprintln!("reject {} envelope {:?}", base.header.reject_distance, base.header.min_envelope_variation);
    if std::env::args().nth(4).is_some() {
        rules(&base, &v);
        return;
    }
    let quant: Vec<f64> = std::env::args()
        .nth(3)
        .map(|a| a.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_default();
    for q in quant {
        let lib = assemble_with(&take_per_regime(&pool, 400), FeatureSet::Field, 0.5, q);
        eprintln!("q {q} reject {}", lib.header.reject_distance);
        report_lib(&format!("step quantile {q}"), &lib, &v);
        let mut free = lib.clone();
        free.header.reject_distance = f32::INFINITY;
        free.header.min_envelope_variation = [0.0; 4];
        report_lib(&format!("step quantile {q} no reject"), &free, &v);
    }
    for df in [1.0f32, 1.35] {
        for ef in [1.0f32] {
            let mut lib = base.clone();
            lib.header.reject_distance *= df;
            lib.header.min_envelope_variation.iter_mut().for_each(|x| *x *= ef);
            report_lib(&format!("distance x{df} envelope x{ef}"), &lib, &v);
        }
    }
    if std::env::args().nth(2).is_some() {
        return;
    }
    for per in [400, 600, 800] {
        if per <= pool_per_regime {
            report(
                &format!("prefix {per}/regime"),
                &take_per_regime(&pool, per),
                &v,
            );
        }
    }
    for counts in [
        [300, 300, 450, 450, 500],
        [350, 250, 450, 400, 550],
        [300, 200, 500, 450, 550],
    ] {
        report(
            &format!("prefix counts {counts:?}"),
            &take_counts(&pool, counts),
            &v,
        );
    }
    for pool_size in [600, 800, 1200] {
        if pool_size > pool_per_regime {
            continue;
        }
        let sub = take_per_regime(&pool, pool_size);
        for k in [3, 5] {
            let edited = edit_pool(&sub, FeatureSet::Field, 0.5, k);
            report(
                &format!("edit pool {pool_size} k {k}"),
                &take_per_regime(&edited, 400),
                &v,
            );
        }
    }
}

/// The validation wakes the shipped rule rejects and the non-wakes a looser distance lets in.
fn diagnose(lib: &AssembledLibrary, v: &Validation) {
    let bytes = lib.encode().expect("encode");
    let table = Table::decode(&bytes).expect("decode");
    let r = lib.header.reject_distance;
    for (name, set) in [("field", &v.field), ("protocol", &v.protocol), ("5dB", &v.field_5db)] {
        for s in set.iter() {
            let Some(c) = s.extraction.as_ref().ok().and_then(|e| classify(&table, e, 0).ok()) else {
                continue;
            };
            if c.rejected {
                println!(
                    "{name} {} voted {:?} label {} dist {:.2} ({:.2} r) env {:.4} votes {}",
                    s.label, c.class, c.label, c.nearest_distance, c.nearest_distance / r,
                    c.extraction.envelope_variation, c.votes
                );
            }
        }
    }
    for n in &v.non_wakes {
        let Some(c) = n.extraction.as_ref().ok().and_then(|e| classify(&table, e, 0).ok()) else {
            continue;
        };
        if c.nearest_distance < 2.0 * r {
            println!(
                "non-wake {:?} voted {:?} dist {:.2} ({:.2} r) env {:.4} votes {} rejected {}",
                n.kind, c.class, c.nearest_distance, c.nearest_distance / r,
                c.extraction.envelope_variation, c.votes, c.rejected
            );
        }
    }
}

/// (nearest distance, vote class, envelope variation, answer right) of every input.
fn tuples(table: &Table<'_>, set: &[Option<(&classifier_core::features::Extraction, Option<WakeLabel>)>]) -> Vec<Option<(f32, usize, f32, bool)>> {
    set.iter()
        .map(|x| {
            let (e, truth) = (*x)?;
            let c = classify(table, e, 0).ok()?;
            Some((c.nearest_distance, c.class as usize, c.extraction.envelope_variation, Some(c.label) == truth))
        })
        .collect()
}

fn rules(lib: &AssembledLibrary, v: &Validation) {
    let bytes = lib.encode().expect("encode");
    let table = Table::decode(&bytes).expect("decode");
    let r = lib.header.reject_distance;
    let thr = lib.header.min_envelope_variation;
    fn wk(set: &[Sample]) -> Vec<Option<(&classifier_core::features::Extraction, Option<WakeLabel>)>> {
        set.iter().map(|s| s.extraction.as_ref().ok().map(|e| (e, Some(s.label)))).collect()
    }
    let f = tuples(&table, &wk(&v.field));
    let p = tuples(&table, &wk(&v.protocol));
    let f5 = tuples(&table, &wk(&v.field_5db));
    let nw: Vec<_> = v.non_wakes.iter().map(|n| n.extraction.as_ref().ok().map(|e| (e, None))).collect();
    let nw = tuples(&table, &nw);
    // per-class LOO distances
    let loo = sim_study::library_build::leave_one_out_distances(&lib.header, &lib.features, &lib.labels);
    let mut per = [0f32; 4];
    for c in 0..4 {
        let mut d: Vec<f32> = loo.iter().zip(&lib.labels).filter(|(_, l)| l.vote_class() as usize == c).map(|(d, _)| *d).collect();
        d.sort_by(f32::total_cmp);
        per[c] = d[((d.len() - 1) as f64 * 0.98).round() as usize] * 1.2;
    }
    println!("global r {r} per-class {per:?}");
    let eval = |name: &str, rej: &dyn Fn(f32, usize, f32) -> bool| {
        let acc = |t: &[Option<(f32, usize, f32, bool)>]| {
            let (mut right, mut unk) = (0, 0);
            for x in t {
                match x {
                    Some((d, c, e, ok)) => {
                        if rej(*d, *c, *e) { unk += 1 } else if *ok { right += 1 }
                    }
                    None => unk += 1,
                }
            }
            (right as f64 / t.len() as f64, unk)
        };
        let ((a, ua), (b, ub), (c, uc)) = (acc(&f), acc(&p), acc(&f5));
        let rejn = nw.iter().filter(|x| x.is_none_or(|(d, c, e, _)| rej(d, c, e))).count() as f64 / nw.len() as f64;
        println!("{name:<40} field {a:.3} ({ua}) protocol {b:.3} ({ub}) 5dB {c:.3} ({uc}) non-wakes {rejn:.3}");
    };
    for m in [1.0f32, 1.1, 1.15, 1.25, 1.35] {
        eval(&format!("global x{m}"), &|d, c, e| d > m * r || e < thr[c]);
    }
    for m in [1.0f32, 1.1, 1.2] {
        eval(&format!("per-class x{m}"), &|d, c, e| d > m * per[c] || e < thr[c]);
    }
    for (fe, fd) in [(4.0f32, 1.3f32), (4.0, 1.5), (2.0, 1.3), (8.0, 1.5), (4.0, 2.0)] {
        eval(&format!("env >= {fe} thr: x{fd}"), &|d, c, e| {
            let allow = if thr[c] > 0.0 && e >= fe * thr[c] { fd } else { 1.0 };
            d > allow * r || e < thr[c]
        });
    }
}

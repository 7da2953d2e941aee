//! **Question:** which distance weight per array feature kind, and which k, make the kNN vote
//! right most often on validation wakes (never the test seed)?
//!
//! Coordinate descent over one weight per [`FeatureKind`] (each of the lead's field features;
//! the lower and upper flank's fundamental and second-harmonic levels; the lags along the lower
//! flank, across the flanks and along the upper flank), then over k, from the group weights
//! 3 : 0.5 : 0.25 (or, with `selected`, from the shipped weights). A change is kept only when
//! it adds at least 3 right validation wakes.
//! `cargo run --release -p sim-study --example array_select -- PER_REGIME VALIDATION_PER_REGIME [SWEEPS] [selected]`

use classifier_core::array::{
    ArrayFeatures, ArrayHeader, ArrayTable, ArrayTarget, decide, encode_array,
};
use classifier_core::features::field::{FIELD_DIM, NAMES};
use rayon::prelude::*;
use sim_physics::array::ChannelList;
use sim_physics::signal::SensorConfig;
use sim_study::array::build::{
    FeatureKind, FeatureWeights, SELECTED_WEIGHTS, entries, standardize,
};
use sim_study::array::wakes::{features, library_channels, simulate};
use sim_study::progress::Progress;

const CHOICES: [f32; 8] = [0.0, 0.1, 0.25, 0.5, 1.0, 2.0, 3.0, 4.0];

fn kinds() -> Vec<FeatureKind> {
    let mut k: Vec<FeatureKind> = (0..FIELD_DIM).map(FeatureKind::Field).collect();
    for harmonic in 0..2 {
        for near in [true, false] {
            k.push(FeatureKind::Level { harmonic, near });
        }
    }
    k.extend((0..3).map(FeatureKind::Lag));
    k
}

fn kind_name(k: FeatureKind) -> String {
    match k {
        FeatureKind::Field(j) => NAMES[j].to_string(),
        FeatureKind::Level { harmonic, near } => {
            format!("A{} {}", harmonic + 1, if near { "lower" } else { "upper" })
        }
        FeatureKind::Lag(k) => format!("lag {}", ["lower", "across", "upper"][k]),
    }
}

struct Data {
    feats: Vec<f32>,
    targets: Vec<ArrayTarget>,
    val: Vec<(ArrayFeatures, ArrayTarget)>,
    header: ArrayHeader,
}

impl Data {
    fn right(&self, w: &FeatureWeights, k: u8) -> usize {
        let mut header = self.header.clone();
        header.k = k;
        header.min_votes = 1;
        standardize(&mut header, &self.feats, w);
        let bytes = encode_array(&header, &self.feats, &self.targets).expect("encodes");
        let table = ArrayTable::decode(&bytes).expect("decodes");
        self.val
            .par_iter()
            .filter(|(f, t)| decide(&table, *f).voted == t.label)
            .count()
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let raw: Vec<String> = std::env::args().skip(1).collect();
    let args: Vec<usize> = raw.iter().filter_map(|a| a.parse().ok()).collect();
    let (per, vper, sweeps) = (
        args.first().copied().unwrap_or(400),
        args.get(1).copied().unwrap_or(200),
        args.get(2).copied().unwrap_or(2),
    );
    let config = SensorConfig::default();
    let list = ChannelList::lateral_line();
    let channels = library_channels(&config, &list)?;
    let progress = Progress::shown(false);
    let seeds = (
        sim_study::array::seeds::LIBRARY,
        sim_study::array::seeds::VALIDATION,
    );
    let lib = simulate(&config, &list, per, seeds.0, &progress)?;
    let val = simulate(&config, &list, vper, seeds.1, &progress)?;
    let (feats, targets) = entries(&channels, &lib);
    let val: Vec<_> = features(&channels, &val)
        .into_iter()
        .zip(&val)
        .filter_map(|(f, w)| f.ok().map(|f| (f, w.target)))
        .collect();
    let data = Data {
        header: ArrayHeader::new(channels.clone(), 11),
        feats,
        targets,
        val,
    };
    let n = data.val.len();
    let pct = |r: usize| 100.0 * r as f64 / n as f64;
    let mut w = if raw.iter().any(|a| a == "selected") {
        SELECTED_WEIGHTS
    } else {
        FeatureWeights::groups(3.0, 0.5, 0.25)
    };
    let mut k = 11u8;
    let mut best = data.right(&w, k);
    println!("entries {}, validation {n}", data.targets.len());
    println!("start: {:.1}%", pct(best));
    for sweep in 0..sweeps {
        for kind in kinds() {
            let now = w.of(kind);
            let mut chosen = now;
            for &x in CHOICES.iter().filter(|&&x| x != now) {
                let mut t = w;
                if let Some(slot) = t.get_mut(kind) {
                    *slot = x;
                }
                let r = data.right(&t, k);
                if r >= best + 3 {
                    best = r;
                    chosen = x;
                }
            }
            if chosen != now {
                println!(
                    "sweep {sweep}: {} {now} -> {chosen}: {:.1}%",
                    kind_name(kind),
                    pct(best)
                );
                if let Some(slot) = w.get_mut(kind) {
                    *slot = chosen;
                }
            }
        }
        for kk in [5u8, 7, 9, 11, 13, 15] {
            let r = data.right(&w, kk);
            if r >= best + 3 {
                best = r;
                k = kk;
                println!("sweep {sweep}: k -> {k}: {:.1}%", pct(best));
            }
        }
    }
    println!("final k {k}: {:.1}%", pct(best));
    for kind in kinds() {
        println!("  {:28} {}", kind_name(kind), w.of(kind));
    }
    Ok(())
}

//! How an array library does on test wakes it never saw: regime (answered, right of the
//! answered, right of all with `unknown` counted wrong), side, h, yaw and strength errors,
//! the coverage of the nominal 90% intervals, accuracy with one channel dead, and the
//! single-sensor field library on the same wakes as the baseline; binned by h, |yaw|, side,
//! matched-filter SNR and strength, with Wilson 95% intervals.

use std::fmt::Write as _;

use classifier_core::WakeLabel;
use classifier_core::array::{
    ArrayClassification, ArrayTable, ArrayTarget, HostArrayScratch, classify_array, decide,
};
use classifier_core::classify::classify_window;
use classifier_core::config::WINDOW_LEN;
use classifier_core::library::Table;
use rayon::prelude::*;

use super::build::sure;
use super::wakes::{ArrayWake, features, is_street};
use crate::statistics::{ratio, wilson_interval};

/// One test wake's outcome.
#[derive(Clone, Copy, Debug)]
pub struct WakeOutcome {
    /// Truth.
    pub target: ArrayTarget,
    /// Matched-filter SNR, dB.
    pub snr_db: f64,
    /// The array's answer (`None`: no features, counted unknown).
    pub array: Option<ArrayClassification>,
    /// The array's answer with one channel dead (channel `id mod C`).
    pub dead: Option<Option<WakeLabel>>,
    /// The single-sensor baseline's answer (`None`: unknown or no features).
    pub baseline: Option<WakeLabel>,
    /// The library's own rule (votes, distance) answered, the no-wake rule made it `unknown`.
    pub newly_unknown: bool,
}

impl WakeOutcome {
    /// The array's answer.
    pub fn answer(&self) -> Option<WakeLabel> {
        self.array.and_then(|a| a.label)
    }

    /// Answered and right.
    pub fn right(&self) -> bool {
        self.answer() == Some(self.target.label)
    }
}

/// Classifies every wake with `table`; the baseline with `baseline` on channel
/// `baseline_channel`; with `dead`, again with one channel dead per wake.
pub fn evaluate(
    table: &ArrayTable<'_>,
    wakes: &[ArrayWake],
    baseline: Option<(&Table<'_>, usize)>,
    dead: bool,
) -> Vec<WakeOutcome> {
    let channels = &table.header().channels;
    let feats = features(channels, wakes);
    wakes
        .par_iter()
        .zip(feats)
        .map_init(HostArrayScratch::new, |scratch, (w, f)| {
            let array = f.ok().map(|f| decide(table, f));
            let h = table.header();
            let newly_unknown = array.is_some_and(|a| a.no_wake && sure(h, table, &a));
            let dead = dead.then(|| {
                let mut windows = w.windows.clone();
                let c = w.draw.draw.id as usize % windows.len().max(1);
                windows[c] = [0.0; WINDOW_LEN];
                classify_array(table, &windows, scratch)
                    .ok()
                    .and_then(|r| r.label)
            });
            let baseline = baseline.and_then(|(t, c)| {
                let window = w.windows.get(c)?;
                classify_window(t, window, 0).ok()?.answer()
            });
            WakeOutcome {
                target: w.target,
                snr_db: w.snr_db,
                array,
                dead,
                baseline,
                newly_unknown,
            }
        })
        .collect()
}

/// The headline figures of a set of outcomes (the goals).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ArraySummary {
    /// Wakes.
    pub wakes: usize,
    /// Answered (not `unknown`).
    pub answered: usize,
    /// Right among the answered.
    pub right: usize,
    /// Wakes with h in [0.7, 1.0] L, and answered of them.
    pub far: (usize, usize),
    /// Wakes of matched-filter SNR >= 30 dB, and right of them (unknown counted wrong).
    pub loud: (usize, usize),
    /// Side right among the answered right.
    pub side_right: usize,
    /// Median and 90th percentile of |h error| / L (answered right).
    pub h_error: (f64, f64),
    /// Median |yaw error|, degrees.
    pub yaw_error: f64,
    /// Median relative strength error.
    pub strength_error: f64,
    /// Coverage of the h, yaw and strength intervals (answered right).
    pub coverage: [f64; 3],
    /// Right of all with one channel dead (and wakes tried).
    pub dead: (usize, usize),
    /// Baseline right of all.
    pub baseline_right: usize,
    /// Made `unknown` by the no-wake rule alone.
    pub newly_unknown: usize,
}

fn median(v: &mut [f64]) -> f64 {
    quantile(v, 0.5)
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// The summary of `outcomes`.
pub fn summarize(outcomes: &[WakeOutcome]) -> ArraySummary {
    let mut s = ArraySummary {
        wakes: outcomes.len(),
        ..ArraySummary::default()
    };
    let (mut h, mut yaw, mut strength) = (Vec::new(), Vec::new(), Vec::new());
    let mut covered = [0usize; 3];
    for o in outcomes {
        let t = o.target;
        let answered = o.answer().is_some();
        s.answered += usize::from(answered);
        s.right += usize::from(o.right());
        if (0.7..=1.0).contains(&t.h) {
            s.far.0 += 1;
            s.far.1 += usize::from(answered);
        }
        if o.snr_db >= 30.0 {
            s.loud.0 += 1;
            s.loud.1 += usize::from(o.right());
        }
        if let Some(d) = o.dead {
            s.dead.0 += 1;
            s.dead.1 += usize::from(d == Some(t.label));
        }
        s.baseline_right += usize::from(o.baseline == Some(t.label));
        s.newly_unknown += usize::from(o.newly_unknown);
        let Some(a) = o.array.filter(|_| o.right()) else {
            continue;
        };
        s.side_right += usize::from(a.side == t.side);
        h.push((a.h.value - t.h).abs() as f64);
        yaw.push((a.yaw.value - t.yaw_deg).abs() as f64);
        strength.push(((a.strength.value - t.strength) / t.strength).abs() as f64);
        for (c, (e, truth)) in
            covered
                .iter_mut()
                .zip([(a.h, t.h), (a.yaw, t.yaw_deg), (a.strength, t.strength)])
        {
            *c += usize::from(e.covers(truth));
        }
    }
    s.h_error = (median(&mut h.clone()), quantile(&mut h, 0.9));
    s.yaw_error = median(&mut yaw);
    s.strength_error = median(&mut strength);
    s.coverage = covered.map(|c| ratio(c, s.right));
    s
}

/// `num / den` in percent with its Wilson 95% interval (`-` for none).
pub fn pct(num: usize, den: usize) -> String {
    if den == 0 {
        return "-".into();
    }
    let i = wilson_interval(num, den);
    format!(
        "{:.1} [{:.1}, {:.1}]",
        100.0 * ratio(num, den),
        100.0 * i.lo,
        100.0 * i.hi
    )
}

type Bin = (&'static str, fn(&WakeOutcome) -> bool);

const BINS: [Bin; 16] = [
    ("all", |_| true),
    ("h 0.1-0.4", |o| o.target.h < 0.4),
    ("h 0.4-0.7", |o| (0.4..0.7).contains(&o.target.h)),
    ("h 0.7-1.0", |o| o.target.h >= 0.7),
    ("|yaw| 0-7", |o| o.target.yaw_deg.abs() < 7.0),
    ("|yaw| 7-14", |o| {
        (7.0..14.0).contains(&o.target.yaw_deg.abs())
    }),
    ("|yaw| 14-20", |o| o.target.yaw_deg.abs() >= 14.0),
    ("below", |o| {
        o.target.side == classifier_core::array::WakeSide::Below
    }),
    ("above", |o| {
        o.target.side == classifier_core::array::WakeSide::Above
    }),
    ("SNR < 20 dB", |o| o.snr_db < 20.0),
    ("SNR 20-30 dB", |o| (20.0..30.0).contains(&o.snr_db)),
    ("SNR 30-40 dB", |o| (30.0..40.0).contains(&o.snr_db)),
    ("SNR >= 40 dB", |o| o.snr_db >= 40.0),
    ("weak", |o| !strong(&o.target)),
    ("strong", |o| strong(&o.target)),
    ("2S", |o| is_street(o.target.label)),
];

/// The upper half of the envelope's strength range (2S |Gamma| >= 0.525, 2P S >= 0.8).
fn strong(t: &ArrayTarget) -> bool {
    if is_street(t.label) {
        t.strength >= 0.525
    } else {
        t.strength >= 0.8
    }
}

/// The evaluation as text: the goals' figures, then the bins.
pub fn render(outcomes: &[WakeOutcome], baseline_name: &str) -> String {
    let s = summarize(outcomes);
    let mut out = String::new();
    let _ = writeln!(out, "array envelope, {} test wakes", s.wakes);
    let _ = writeln!(out, "answered:               {}", pct(s.answered, s.wakes));
    let _ = writeln!(out, "right of answered:      {}", pct(s.right, s.answered));
    let _ = writeln!(out, "right of all:           {}", pct(s.right, s.wakes));
    let _ = writeln!(out, "answered, h 0.7-1.0:    {}", pct(s.far.1, s.far.0));
    let _ = writeln!(out, "right, SNR >= 30 dB:    {}", pct(s.loud.1, s.loud.0));
    let _ = writeln!(
        out,
        "side right (answered):  {}",
        pct(s.side_right, s.right)
    );
    let _ = writeln!(
        out,
        "h |error| / L:          median {:.4}, p90 {:.4}",
        s.h_error.0, s.h_error.1
    );
    let _ = writeln!(out, "yaw |error|:            median {:.2} deg", s.yaw_error);
    let _ = writeln!(
        out,
        "strength |rel error|:   median {:.1}%",
        100.0 * s.strength_error
    );
    let _ = writeln!(
        out,
        "90% interval coverage:  h {:.1}%, yaw {:.1}%, strength {:.1}%",
        100.0 * s.coverage[0],
        100.0 * s.coverage[1],
        100.0 * s.coverage[2]
    );
    if s.dead.0 > 0 {
        let _ = writeln!(out, "right, one channel dead: {}", pct(s.dead.1, s.dead.0));
    }
    let _ = writeln!(
        out,
        "newly unknown (no-wake rule): {}",
        pct(s.newly_unknown, s.wakes)
    );
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "{:<14} {:>5}  {:<20} {:<20} {:<20} {:<20}",
        "bin", "wakes", "answered %", "right of answered %", "right of all %", baseline_name
    );
    for (name, keep) in BINS {
        let sel: Vec<&WakeOutcome> = outcomes.iter().filter(|o| keep(o)).collect();
        let n = sel.len();
        let answered = sel.iter().filter(|o| o.answer().is_some()).count();
        let right = sel.iter().filter(|o| o.right()).count();
        let base = sel
            .iter()
            .filter(|o| o.baseline == Some(o.target.label))
            .count();
        let _ = writeln!(
            out,
            "{name:<14} {n:>5}  {:<20} {:<20} {:<20} {:<20}",
            pct(answered, n),
            pct(right, answered),
            pct(right, n),
            pct(base, n)
        );
    }
    out
}

/// `table` on `per_regime` wakes per label of `seed`, simulated for its own channels, with
/// the committed field library on `u:0.5:lower` as the baseline when the list has it, and one
/// channel dead per wake.
pub fn on_test_wakes(
    table: &ArrayTable<'_>,
    per_regime: usize,
    seed: u64,
    progress: &crate::progress::Progress,
) -> Result<Vec<WakeOutcome>, super::wakes::ArrayStudyError> {
    let names: Vec<&str> = table
        .header()
        .channels
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    let list = sim_physics::array::ChannelList::parse(&names.join(","))
        .map_err(|e| super::wakes::ArrayStudyError::Channels(e.to_string()))?;
    let config = sim_physics::signal::SensorConfig::default();
    let wakes = super::wakes::simulate(&config, &list, per_regime, seed, progress)?;
    let field = classifier_core::default_library::field()
        .map_err(|e| super::wakes::ArrayStudyError::Channels(e.to_string()))?;
    let baseline = list.names.iter().position(|n| n == "u:0.5:lower");
    Ok(evaluate(table, &wakes, baseline.map(|c| (&field, c)), true))
}

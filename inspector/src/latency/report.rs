//! What a latency run found, the goal verdicts, and how both are printed (table or JSON).

use anyhow::Context;
use pipeline::{WaitArgs, WaitKind};
use serde_json::{Value, json};

use super::Placement;
use super::stages::{CLASSIFICATION, STAGES};
use super::warm::WarmPeer;
use pipeline::Percentiles;

/// Process names in the order of [`RunReport::cpu`].
const PROCESSES: [&str; 3] = ["classifier", "sim-publisher", "inspector"];

/// The results of one run (one wait strategy).
#[derive(Debug)]
pub struct RunReport {
    /// The lateral line's channels (`None`: the single sensor).
    pub channels: Option<String>,
    pub wait: WaitArgs,
    /// `None` when running unpinned.
    pub placement: Option<Placement>,
    pub hop: u64,
    pub rate: f64,
    /// End-to-end latency of the windows with a full breakdown.
    pub window: Percentiles,
    /// Percentiles and mean (ns) of each stage, in [`STAGES`] order.
    pub stages: Vec<(Percentiles, f64)>,
    /// Windows whose stages did not add up to their end-to-end latency.
    pub stage_sum_mismatches: u64,
    /// Results without a full set of timestamps.
    pub incomplete: u64,
    pub window_mean_ns: f64,
    /// Publisher to classifier wake-up, batches that closed no window.
    pub one_way: Percentiles,
    /// Classifier: batch taken to result published (includes assembly and filling the result).
    pub compute: Percentiles,
    /// CPU seconds per wall second, [`PROCESSES`] order.
    pub cpu: Vec<Option<f64>>,
    pub lost_samples: u64,
    pub lost_results: u64,
    /// The classifier's back-to-back classifications of its latest window after the stop.
    pub warm: Option<WarmPeer>,
    /// Whether the classifier's and the inspector's polls yield their core (shared core).
    pub yield_polls: [bool; 2],
}

fn us(ns: u64) -> f64 {
    ns as f64 / 1e3
}

/// The in-pipeline classification may take this many times its warm peer's median.
const WARM_FACTOR: f64 = 1.3;

/// One goal and whether the run met it (`None`: the limit could not be measured; not met).
struct Goal {
    name: String,
    value_us: f64,
    limit_us: Option<f64>,
    met: bool,
}

impl RunReport {
    fn lost(&self) -> u64 {
        self.lost_samples + self.lost_results
    }

    fn stage_p50(&self, index: usize) -> u64 {
        self.stages.get(index).map_or(0, |s| s.0.p50)
    }

    /// The goals that apply to this run's strategy.
    fn goals(&self) -> Vec<Goal> {
        let mut goals = Vec::new();
        let p50 = us(self.window.p50);
        match self.wait.kind {
            WaitKind::Spin => {
                goals.push(Goal::at_most("spin: window p50 <= 40 us", p50, 40.0));
                let p99 = us(self.window.p99);
                goals.push(Goal::at_most("spin: window p99 <= 100 us", p99, 100.0));
                let lost = self.lost() as f64;
                goals.push(Goal::at_most("spin: nothing lost", lost, 0.0));
            }
            WaitKind::Event => {
                let explained = 2.0 * us(self.one_way.p50) + us(self.stage_p50(CLASSIFICATION));
                goals.push(Goal::at_most(
                    "event: window p50 <= 1.1 x (2 x one-way hop p50 + classification p50)",
                    p50,
                    1.1 * explained,
                ));
            }
            WaitKind::Hybrid => {}
        }
        let classification = us(self.stage_p50(CLASSIFICATION));
        let name = "classification p50 <= 1.3 x warm classification p50 (same run, same node)";
        goals.push(match self.warm {
            Some(w) => Goal::at_most(name, classification, WARM_FACTOR * us(w.p50_ns)),
            None => Goal::unmeasured(name, classification),
        });
        goals
    }

    /// The in-pipeline classification median over the warm peer's.
    fn warm_ratio(&self) -> Option<f64> {
        let warm = self.warm.filter(|w| w.p50_ns > 0)?;
        Some(self.stage_p50(CLASSIFICATION) as f64 / warm.p50_ns as f64)
    }

    fn to_json(&self) -> Value {
        let stages: serde_json::Map<String, Value> = STAGES
            .iter()
            .zip(&self.stages)
            .map(|(name, (p, mean))| {
                let mut v = percentiles_json(p);
                v["mean_us"] = json!(mean / 1e3);
                (name.to_string(), v)
            })
            .collect();
        let stage_mean_sum: f64 = self.stages.iter().map(|s| s.1).sum();
        let cpu: serde_json::Map<String, Value> = PROCESSES
            .iter()
            .zip(&self.cpu)
            .map(|(name, c)| (name.to_string(), json!(c)))
            .collect();
        let goals: Vec<Value> = self
            .goals()
            .into_iter()
            .map(
                |g| json!({"goal": g.name, "value": g.value_us, "limit": g.limit_us, "met": g.met}),
            )
            .collect();
        let placement = self.placement.map(|p| {
            json!({"sim-publisher": p.publisher, "classifier": p.classifier,
                   "inspector": p.inspector})
        });
        let mut window = percentiles_json(&self.window);
        window["mean_us"] = json!(self.window_mean_ns / 1e3);
        let spin_us = (self.wait.kind == WaitKind::Hybrid).then_some(self.wait.spin_us);
        json!({
            "channels": self.channels,
            "wait": self.wait.kind.name(),
            "spin_us": spin_us,
            "placement": placement,
            "polls_yield": (self.wait.kind != WaitKind::Event).then(|| json!({
                "classifier": self.yield_polls[0], "inspector": self.yield_polls[1]})),
            "results_measured": self.window.count as u64 + self.incomplete,
            "hop": self.hop,
            "rate": self.rate,
            "windows": self.window.count,
            "window_latency": window,
            "stages": stages,
            "stage_means_sum_us": stage_mean_sum / 1e3,
            "stages_add_up": self.stage_sum_mismatches == 0,
            "windows_without_breakdown": self.incomplete,
            "iceoryx2_one_way": percentiles_json(&self.one_way),
            "classifier_compute": percentiles_json(&self.compute),
            "cpu_seconds_per_wall_second": cpu,
            "lost_samples": self.lost_samples,
            "lost_results": self.lost_results,
            "classification_warm": self.warm.map(|w| json!({
                "runs": w.runs, "p50_us": us(w.p50_ns), "p99_us": us(w.p99_ns),
                "min_us": us(w.min_ns)})),
            "classification_warm_us": self.warm.map(|w| us(w.p50_ns)),
            "classification_over_warm": self.warm_ratio(),
            "goals": goals,
        })
    }
}

impl Goal {
    fn at_most(name: &str, value_us: f64, limit_us: f64) -> Self {
        Self {
            name: name.to_string(),
            value_us,
            limit_us: Some(limit_us),
            met: value_us <= limit_us,
        }
    }

    fn unmeasured(name: &str, value_us: f64) -> Self {
        Self {
            name: name.to_string(),
            value_us,
            limit_us: None,
            met: false,
        }
    }
}

fn percentiles_json(p: &Percentiles) -> Value {
    json!({"count": p.count, "p50_us": us(p.p50), "p99_us": us(p.p99),
           "p99_9_us": us(p.p999), "max_us": us(p.max)})
}

/// Prints one run as JSON (an object) or several (`{"runs": [...]}`), or as tables.
pub fn print(reports: &[RunReport], as_json: bool) -> anyhow::Result<()> {
    if as_json {
        let value = match reports {
            [one] => one.to_json(),
            many => json!({
                "runs": many.iter().map(RunReport::to_json).collect::<Vec<_>>(),
                "array_vs_single": array_vs_single(many)
                    .iter()
                    .map(|(wait, array, single)| json!({
                        "wait": wait,
                        "array_classification_p50_us": us(array.stage_p50(CLASSIFICATION)),
                        "single_classification_p50_us": us(single.stage_p50(CLASSIFICATION)),
                        "ratio": stage_ratio(array, single),
                        "array_warm_p50_us": array.warm.map(|w| us(w.p50_ns)),
                        "single_warm_p50_us": single.warm.map(|w| us(w.p50_ns)),
                        "warm_ratio": warm_ratio(array, single),
                    }))
                    .collect::<Vec<_>>(),
            }),
        };
        println!("{}", serde_json::to_string_pretty(&value).context("json")?);
        return Ok(());
    }
    for r in reports {
        print_run(r);
    }
    if reports.len() > 1 {
        print_comparison(reports);
    }
    for (wait, array, single) in array_vs_single(reports) {
        println!(
            "classification stage p50, wait {wait}: array {:.1} us, single sensor {:.1} us \
             ({:.2} times)",
            us(array.stage_p50(CLASSIFICATION)),
            us(single.stage_p50(CLASSIFICATION)),
            stage_ratio(array, single)
        );
        if let (Some(a), Some(s), Some(ratio)) =
            (array.warm, single.warm, warm_ratio(array, single))
        {
            println!(
                "warm classification p50, wait {wait}: array {:.1} us, single sensor {:.1} us \
                 ({ratio:.2} times)",
                us(a.p50_ns),
                us(s.p50_ns)
            );
        }
    }
    Ok(())
}

/// Per wait strategy with both runs: the array run and the single sensor's, measured back to
/// back in this run.
fn array_vs_single(reports: &[RunReport]) -> Vec<(String, &RunReport, &RunReport)> {
    reports
        .iter()
        .filter(|r| r.channels.is_some())
        .filter_map(|a| {
            let single = reports
                .iter()
                .find(|s| s.channels.is_none() && s.wait.describe() == a.wait.describe())?;
            Some((a.wait.describe(), a, single))
        })
        .collect()
}

/// The array's classification stage p50 over the single sensor's.
fn stage_ratio(array: &RunReport, single: &RunReport) -> f64 {
    array.stage_p50(CLASSIFICATION) as f64 / single.stage_p50(CLASSIFICATION).max(1) as f64
}

/// The array's warm classification p50 over the single sensor's (`None` if either is missing).
fn warm_ratio(array: &RunReport, single: &RunReport) -> Option<f64> {
    let (a, s) = (array.warm?, single.warm.filter(|w| w.p50_ns > 0)?);
    Some(a.p50_ns as f64 / s.p50_ns as f64)
}

fn print_run(r: &RunReport) {
    println!(
        "\nwait {}, {}",
        r.wait.describe(),
        r.channels
            .as_deref()
            .map_or("one sensor".to_string(), |c| format!("channels {c}"))
    );
    println!(
        "{:<36} {:>7} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "", "count", "p50 us", "p99 us", "p99.9 us", "max us", "mean us"
    );
    let line = |name: &str, p: &Percentiles, mean: Option<f64>| {
        println!(
            "{name:<36} {:>7} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>9}",
            p.count,
            us(p.p50),
            us(p.p99),
            us(p.p999),
            us(p.max),
            mean.map_or(String::new(), |m| format!("{:.1}", m / 1e3))
        );
    };
    line(
        "window (send -> result taken)",
        &r.window,
        Some(r.window_mean_ns),
    );
    for (name, (p, mean)) in STAGES.iter().zip(&r.stages) {
        line(&format!("  {name}"), p, Some(*mean));
    }
    line("iceoryx2 one-way (pub -> classifier)", &r.one_way, None);
    if let Some(w) = r.warm {
        println!(
            "warm classification (classifier, after the stop, {} runs): p50 {:.1} us, min {:.1} us",
            w.runs,
            us(w.p50_ns),
            us(w.min_ns)
        );
    }
    let cpu: Vec<String> = PROCESSES
        .iter()
        .zip(&r.cpu)
        .map(|(name, c)| format!("{name} {}", c.map_or("-".into(), |c| format!("{c:.3}"))))
        .collect();
    println!("CPU s per wall s: {}", cpu.join(", "));
    println!(
        "lost samples: {}, lost results: {}; stages add up: {}",
        r.lost_samples,
        r.lost_results,
        if r.stage_sum_mismatches == 0 {
            "yes"
        } else {
            "NO"
        }
    );
    for g in r.goals() {
        let limit = g
            .limit_us
            .map_or("not measured".to_string(), |l| format!("{l:.1}"));
        println!(
            "goal {}: {:.1} (limit {limit}) {}",
            g.name,
            g.value_us,
            if g.met { "met" } else { "NOT met" }
        );
    }
}

/// The strategies side by side: latency and the CPU each process used per wall second.
fn print_comparison(reports: &[RunReport]) {
    print!("\n{:<34}", "");
    for r in reports {
        let what = if r.channels.is_some() {
            "array"
        } else {
            "1 sensor"
        };
        print!(" {:>12}", format!("{} {what}", r.wait.describe()));
    }
    println!();
    let row = |name: &str, value: &dyn Fn(&RunReport) -> String| {
        print!("{name:<34}");
        for r in reports {
            print!(" {:>12}", value(r));
        }
        println!();
    };
    row("window p50 us", &|r| format!("{:.1}", us(r.window.p50)));
    row("window p99 us", &|r| format!("{:.1}", us(r.window.p99)));
    row("window p99.9 us", &|r| format!("{:.1}", us(r.window.p999)));
    row("window max us", &|r| format!("{:.1}", us(r.window.max)));
    for (i, name) in STAGES.iter().enumerate() {
        row(&format!("  {name} p50 us"), &|r| {
            format!("{:.1}", us(r.stage_p50(i)))
        });
    }
    row("one-way hop p50 us", &|r| {
        format!("{:.1}", us(r.one_way.p50))
    });
    row("warm classification p50 us", &|r| {
        r.warm
            .map_or("-".into(), |w| format!("{:.1}", us(w.p50_ns)))
    });
    for (i, name) in PROCESSES.iter().enumerate() {
        row(&format!("CPU s per s, {name}"), &|r| {
            r.cpu
                .get(i)
                .copied()
                .flatten()
                .map_or("-".into(), |c| format!("{c:.3}"))
        });
    }
    row("lost samples + results", &|r| r.lost().to_string());
}

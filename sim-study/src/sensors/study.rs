//! The paper's questions about the sensors, asked of one pool of simulated wakes: how many
//! (1, 2, 4, 8 and all 10 channels of the default lateral line), which kind (its velocity
//! channels only, its canals only, both), at which sensor floor (the envelope's 10-40 dB and a
//! poor 0-10 dB), and where (the best 2 and 4 of a grid of candidates on both flanks: every
//! pair tried, then greedy forward selection from the best pair). Placements are chosen on
//! the validation split; every reported figure is on the test split, which chose nothing.

use std::fmt::Write as _;

use sim_physics::array::ChannelList;

use super::pool::{Floor, Pool};
use super::score::{Score, evaluate_subset};
use crate::array::wakes::ArrayStudyError;
use crate::progress::Progress;

/// Velocity stations of the candidate grid, x/c (each on both flanks).
pub const STATIONS: [f64; 9] = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9];
/// Canal length of the candidate canals, x/c: the lateral line's (its pores 0.3 apart).
pub const CANAL: f64 = 0.3;

/// The candidate superset: `u:X:SIDE` at every station and `p:X:X+0.3:SIDE` for every
/// station whose canal fits, on both flanks; it holds the default lateral line.
pub fn candidates() -> ChannelList {
    let mut names = Vec::new();
    for side in ["lower", "upper"] {
        for x in STATIONS {
            names.push(format!("u:{x}:{side}"));
        }
        for x in STATIONS.iter().filter(|x| **x + CANAL <= 0.9 + 1e-9) {
            names.push(format!("p:{x}:{}:{side}", round1(x + CANAL)));
        }
    }
    // Every name above is valid by construction.
    ChannelList::parse(&names.join(",")).unwrap_or_else(|_| ChannelList::lateral_line())
}

fn round1(x: f64) -> f64 {
    (x * 10.0).round() / 10.0
}

/// A named configuration: channel names of the pool.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// Row name.
    pub name: String,
    /// Its channels.
    pub channels: Vec<String>,
}

fn config(name: &str, channels: &[&str]) -> Config {
    Config {
        name: name.into(),
        channels: channels.iter().map(|c| c.to_string()).collect(),
    }
}

/// Subsets of the default lateral line by number of sensors, then by kind.
pub fn line_configs() -> (Vec<Config>, Vec<Config>) {
    let count = vec![
        config("1: u:0.5:lower", &["u:0.5:lower"]),
        config("2: u:0.5 both flanks", &["u:0.5:lower", "u:0.5:upper"]),
        config(
            "4: u:0.2, u:0.8 both flanks",
            &["u:0.2:lower", "u:0.8:lower", "u:0.2:upper", "u:0.8:upper"],
        ),
        config(
            "8: u and p:0.2:0.5, both flanks",
            &[
                "u:0.2:lower",
                "u:0.5:lower",
                "u:0.8:lower",
                "p:0.2:0.5:lower",
                "u:0.2:upper",
                "u:0.5:upper",
                "u:0.8:upper",
                "p:0.2:0.5:upper",
            ],
        ),
        Config {
            name: "10: the lateral line".into(),
            channels: ChannelList::lateral_line().names,
        },
    ];
    let kind = vec![
        config(
            "velocity only (6 u)",
            &[
                "u:0.2:lower",
                "u:0.5:lower",
                "u:0.8:lower",
                "u:0.2:upper",
                "u:0.5:upper",
                "u:0.8:upper",
            ],
        ),
        config(
            "pressure only (4 p)",
            &[
                "p:0.2:0.5:lower",
                "p:0.5:0.8:lower",
                "p:0.2:0.5:upper",
                "p:0.5:0.8:upper",
            ],
        ),
    ];
    (count, kind)
}

/// One step of the placement search: the subset and its validation score.
#[derive(Clone, Debug)]
pub struct Step {
    /// Candidate indices.
    pub subset: Vec<usize>,
    /// On the validation split.
    pub validation: Score,
}

/// The best pair over every pair of candidates, then greedy additions up to `size`; each
/// step scored on validation (ties: the smaller median h error).
pub fn search_placements(
    pool: &Pool,
    size: usize,
    progress: &Progress,
) -> Result<Vec<Step>, ArrayStudyError> {
    let n = pool.channels.len();
    let floor = Floor::ENVELOPE;
    let best_of = |tries: Vec<Vec<usize>>, what: &str| -> Result<Step, ArrayStudyError> {
        let bar = progress.bar(tries.len(), what);
        let mut best: Option<Step> = None;
        for subset in tries {
            let validation = evaluate_subset(pool, &subset, floor, &pool.validation)?;
            bar.inc(1);
            let better = best.as_ref().is_none_or(|b| {
                (validation.right, -validation.h_error.0)
                    > (b.validation.right, -b.validation.h_error.0)
            });
            if better {
                best = Some(Step { subset, validation });
            }
        }
        bar.finish_and_clear();
        best.ok_or_else(|| ArrayStudyError::Channels("no candidate channels".into()))
    };
    let mut steps = vec![best_of(
        (0..n).map(|c| vec![c]).collect(),
        "placing 1 sensor",
    )?];
    let pairs = (0..n)
        .flat_map(|a| (a + 1..n).map(move |b| vec![a, b]))
        .collect();
    steps.push(best_of(pairs, "placing 2 sensors")?);
    while steps.len() < size {
        let last = steps[steps.len() - 1].subset.clone();
        let tries = (0..n)
            .filter(|c| !last.contains(c))
            .map(|c| {
                let mut s = last.clone();
                s.push(c);
                s
            })
            .collect();
        let what = format!("placing {} sensors", last.len() + 1);
        steps.push(best_of(tries, &what)?);
    }
    Ok(steps)
}

/// A reported row: a configuration on the test split at both floors.
#[derive(Clone, Debug)]
pub struct Row {
    /// Section of the table ("number", "kind", "placement").
    pub group: &'static str,
    /// The configuration.
    pub config: Config,
    /// At the envelope's floor and at the poor floor.
    pub test: [Score; 2],
}

/// Everything the study measured.
#[derive(Clone, Debug)]
pub struct Study {
    /// The placement search's steps (validation).
    pub steps: Vec<Step>,
    /// The reported rows (test).
    pub rows: Vec<Row>,
    /// Wakes of the library, validation and test splits.
    pub sizes: [usize; 3],
}

/// The indices of `config`'s channels in the pool.
fn subset_of(pool: &Pool, config: &Config) -> Result<Vec<usize>, ArrayStudyError> {
    config
        .channels
        .iter()
        .map(|n| {
            pool.index(n)
                .ok_or_else(|| ArrayStudyError::Channels(format!("channel {n} is no candidate")))
        })
        .collect()
}

/// Runs the search and scores every configuration on the test split.
pub fn run(pool: &Pool, progress: &Progress) -> Result<Study, ArrayStudyError> {
    let (count, kind) = line_configs();
    let total = count.len() + kind.len() + 2;
    let stages = progress.stages(total + 1, "searching placements");
    let steps = search_placements(pool, 4, progress)?;
    stages.inc(1);
    let mut placed = Vec::new();
    for step in steps.iter().filter(|s| matches!(s.subset.len(), 2 | 4)) {
        let channels: Vec<String> = step
            .subset
            .iter()
            .map(|&c| pool.list.names[c].clone())
            .collect();
        placed.push(Config {
            name: format!("{}: best of the grid", channels.len()),
            channels,
        });
    }
    let mut rows = Vec::new();
    let groups = [("number", count), ("kind", kind), ("placement", placed)];
    for (group, configs) in groups {
        for config in configs {
            stages.set_message(format!("testing {}", config.name));
            let subset = subset_of(pool, &config)?;
            let test = [
                evaluate_subset(pool, &subset, Floor::ENVELOPE, &pool.test)?,
                evaluate_subset(pool, &subset, Floor::POOR, &pool.test)?,
            ];
            rows.push(Row {
                group,
                config,
                test,
            });
            stages.inc(1);
        }
    }
    stages.finish_and_clear();
    Ok(Study {
        steps,
        rows,
        sizes: [pool.library.len(), pool.validation.len(), pool.test.len()],
    })
}

fn num(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        "-".into()
    }
}

fn cells(s: &Score) -> String {
    let i = s.accuracy_interval();
    format!(
        "{:.1} [{:.1}, {:.1}] | {} | {} / {} | {} | {}",
        100.0 * s.accuracy(),
        100.0 * i.lo,
        100.0 * i.hi,
        num(100.0 * s.side_accuracy(), 1),
        num(s.h_error.0, 3),
        num(s.h_error.1, 3),
        num(s.yaw_error, 1),
        num(100.0 * s.strength_error, 0)
    )
}

/// The study as Markdown: the test table, then the search's steps.
pub fn render(study: &Study, pool: &Pool) -> String {
    let mut out = String::new();
    let [lib, val, test] = study.sizes;
    let _ = writeln!(
        out,
        "Library {lib} wakes, validation {val}, test {test}; the vote's label (no `unknown`), \
         Wilson 95% intervals; errors over the wakes labelled right.\n"
    );
    let _ = writeln!(
        out,
        "| sensors | floor | right % | side right % | h error median / p90, L | yaw error, deg | strength error, % |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|");
    for row in &study.rows {
        for (floor, score) in [Floor::ENVELOPE, Floor::POOR].iter().zip(&row.test) {
            let _ = writeln!(
                out,
                "| {} ({}) | {} | {} |",
                row.config.name,
                row.group,
                floor.name(),
                cells(score)
            );
        }
    }
    let _ = writeln!(
        out,
        "\nPlacement search (validation, {} candidates, floor 10-40 dB):\n",
        pool.channels.len()
    );
    for step in &study.steps {
        let names: Vec<&str> = step
            .subset
            .iter()
            .map(|&c| pool.list.names[c].as_str())
            .collect();
        let _ = writeln!(
            out,
            "- {} sensors: {} — right {:.1}%, h error median {} L",
            step.subset.len(),
            names.join(", "),
            100.0 * step.validation.accuracy(),
            num(step.validation.h_error.0, 3)
        );
    }
    out
}

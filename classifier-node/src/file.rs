//! `classifier file [--library L] [--json] [--k K] FILE...`: classify CSV windows offline.
//!
//! Each FILE is a CSV with header `t,u` (as written by `sim-publisher signal`) holding exactly
//! `WINDOW_LEN` samples at `dt = DT`. One line per file on stdout:
//! `FILE label=<vK|rvK|E1|O1|O2> mu=.. a=.. sigma=..`, or with `--json` one JSON object per line.
//! A file that cannot be classified gets one line on stderr; the others still run and the exit
//! code is non-zero at the end.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail, ensure};
use classifier_core::Table;
use classifier_core::classify::{Classification, classify_window};
use classifier_core::config::{DT, DT_TOLERANCE, WINDOW_LEN};
use classifier_core::features::FeatureSet;

use crate::engine::{Engine, parse_set};

#[derive(clap::Args)]
pub struct Args {
    /// Library file (default: the library embedded in the binary for --feature-set).
    #[arg(long)]
    library: Option<PathBuf>,
    /// Feature set of the embedded library used when --library is not given.
    #[arg(long, default_value = "paper", value_parser = parse_set)]
    feature_set: FeatureSet,
    /// Neighbours to consult, 0..=15 (0: the library's recommended k).
    #[arg(long, default_value_t = 0, value_parser = pipeline::cli::range::int_in(0, classifier_core::config::K_MAX))]
    k: usize,
    /// One JSON object per line instead of text.
    #[arg(long)]
    json: bool,
    /// CSV files with header `t,u`.
    #[arg(required = true)]
    files: Vec<PathBuf>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let engine = Engine::load(args.library.as_deref(), args.feature_set)?;
    let table = engine.table();
    let mut failed = 0usize;
    for file in &args.files {
        match classify_file(&table, file, args.k) {
            Ok(c) => println!(
                "{}",
                if args.json {
                    json_line(file, &c)
                } else {
                    text_line(file, &c)
                }
            ),
            Err(e) => {
                failed += 1;
                eprintln!("{}: {e:#}", file.display());
            }
        }
    }
    if failed > 0 {
        bail!(
            "{failed} of {} files could not be classified",
            args.files.len()
        );
    }
    Ok(())
}

fn classify_file(table: &Table<'_>, path: &Path, k: usize) -> anyhow::Result<Classification> {
    let text = std::fs::read_to_string(path).context("cannot read")?;
    let window = parse_csv(&text)?;
    Ok(classify_window(table, &window, k)?)
}

/// Parses `t,u` rows into a window, checking the row count and the sample interval.
fn parse_csv(text: &str) -> anyhow::Result<Box<[f32; WINDOW_LEN]>> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().context("empty file")?;
    let columns: Vec<&str> = header.split(',').map(str::trim).collect();
    ensure!(
        columns == ["t", "u"],
        "header is {header:?}, expected \"t,u\""
    );
    let mut window = Box::new([0.0f32; WINDOW_LEN]);
    let mut first_t = 0.0f64;
    let mut prev_t = 0.0f64;
    let mut n = 0usize;
    for (line_no, line) in lines {
        let (t, u) = line
            .split_once(',')
            .with_context(|| format!("line {}: expected two columns", line_no + 1))?;
        let t: f64 = t
            .trim()
            .parse()
            .with_context(|| format!("line {}: bad t", line_no + 1))?;
        // `parse` accepts NaN/inf: the classifier reports them as non-finite samples.
        let u: f32 = u
            .trim()
            .parse()
            .with_context(|| format!("line {}: bad u", line_no + 1))?;
        if n >= WINDOW_LEN {
            bail!("more than {WINDOW_LEN} samples; a window is exactly {WINDOW_LEN}");
        }
        if n == 0 {
            first_t = t;
        } else {
            let step = t - prev_t;
            ensure!(
                (step - DT as f64).abs() <= DT_TOLERANCE as f64 * DT as f64 * 10.0,
                "line {}: sample interval {step} differs from dt = {DT} (wrong sample rate)",
                line_no + 1
            );
        }
        prev_t = t;
        window[n] = u;
        n += 1;
    }
    ensure!(
        n == WINDOW_LEN,
        "{n} samples; a window is exactly {WINDOW_LEN}"
    );
    let mean_dt = (prev_t - first_t) / (WINDOW_LEN - 1) as f64;
    ensure!(
        (mean_dt - DT as f64).abs() <= DT_TOLERANCE as f64 * DT as f64,
        "mean sample interval {mean_dt} differs from dt = {DT} (wrong sample rate)"
    );
    Ok(window)
}

fn text_line(file: &Path, c: &Classification) -> String {
    let fit = &c.extraction.fit;
    format!(
        "{} label={} mu={} a={} sigma={}",
        file.display(),
        c.label,
        fit.mu,
        fit.a,
        fit.sigma
    )
}

fn json_line(file: &Path, c: &Classification) -> String {
    let fit = &c.extraction.fit;
    serde_json::json!({
        "file": file.display().to_string(),
        "label": c.label.name(),
        "mu": fit.mu,
        "a": fit.a,
        "sigma": fit.sigma,
        "class_votes": c.votes,
        "k": c.k,
        "nearest_distance": c.nearest_distance,
        "nearest_index": c.nearest_index,
        "sign_statistic": c.extraction.sign_statistic,
        "feature_set": c.extraction.features.set.name(),
        "features": c.extraction.features.as_slice(),
    })
    .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn csv(n: usize, dt: f64) -> String {
        let mut s = String::from("t,u\n");
        for i in 0..n {
            s.push_str(&format!("{},{}\n", i as f64 * dt, (i as f64 * 0.1).sin()));
        }
        s
    }

    #[test]
    fn parses_a_window_and_rejects_bad_shapes() {
        let w = parse_csv(&csv(WINDOW_LEN, 0.01)).unwrap();
        assert_eq!(w[1], 0.1f64.sin() as f32);
        assert!(parse_csv(&csv(WINDOW_LEN - 1, 0.01)).is_err());
        assert!(parse_csv(&csv(WINDOW_LEN + 1, 0.01)).is_err());
        let err = parse_csv(&csv(WINDOW_LEN, 0.02)).unwrap_err().to_string();
        assert!(err.contains("wrong sample rate"), "{err}");
        assert!(parse_csv("x,y\n1,2\n").is_err());
        assert!(parse_csv("").is_err());
    }
}

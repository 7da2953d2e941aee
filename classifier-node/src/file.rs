//! `classifier file [--library L] [--feature-set S] [--sensor-x XC] [--json] [--k K] FILE...`:
//! classify CSV windows offline.
//!
//! Each FILE is a CSV with header `t,u` (as written by `sim-publisher signal`) holding exactly
//! `WINDOW_LEN` samples at `dt = DT`. One line per file on stdout:
//! `FILE label=<vK|rvK|E1|O1|O2|unknown> votes=V/K dist=D mu=.. a=.. sigma=..` (see
//! `classifier_core::summary`: the firmware prints the same line), or with `--json` one JSON
//! object per line. `unknown` is an answer (exit 0): the window's nearest library entry is beyond
//! the library's rejection distance, its amplitude is steadier than the library's wakes of the
//! class it was voted (`classifier_core::classify`), or its spectrum has no Gaussian fit (then
//! the numbers are `-`). A library built for another sensor position than `--sensor-x` is refused.
//! A file that cannot be classified gets one line on stderr; the others still run and the exit
//! code is non-zero at the end: 2 if a file was refused unread (a directory, or more than
//! `pipeline::input::MAX_CSV_WINDOW_BYTES`, 1 MiB: found on a regular file's size before
//! reading, on a device or pipe after reading that much), else 1.

use std::path::{Path, PathBuf};

use anyhow::bail;
use classifier_core::classify::{
    Classification, ClassifyError, UNKNOWN, check_sensor_position, classify_window,
};
use classifier_core::config::WINDOW_LEN;
use classifier_core::features::FeatureError;
use classifier_core::features::FeatureSet;
use classifier_core::{Table, csv, default_library, summary};

use crate::engine::{Engine, parse_set};

#[derive(clap::Args)]
pub struct Args {
    /// Library file, at most 8 MiB (default: the library embedded in the binary for
    /// --feature-set).
    #[arg(long)]
    library: Option<PathBuf>,
    /// Feature set of the embedded library used when --library is not given.
    #[arg(long, default_value_t = default_library::DEFAULT, value_parser = parse_set)]
    feature_set: FeatureSet,
    /// Position x/c of the sensor that recorded the windows; the library must be built for it.
    #[arg(long = "sensor-x", default_value_t = 0.5, value_parser = parse_sensor_x)]
    sensor_x: f32,
    /// Neighbours to consult, 0..=15 (0: the library's recommended k).
    #[arg(long, default_value_t = 0, value_parser = pipeline::cli::range::int_in(0, classifier_core::config::K_MAX))]
    k: usize,
    /// One JSON object per line instead of text.
    #[arg(long)]
    json: bool,
    /// Multi-channel CSVs (`t,<channel>,...`, from `sim-publisher signal --channels`) against
    /// an array library (--library, default: the embedded lateral-line library).
    #[arg(long)]
    array: bool,
    /// CSV files with header `t,u`, at most 1 MiB each (a window is 4096 rows); with --array,
    /// `t,<channel>,...`, at most 4 MiB.
    #[arg(required = true)]
    files: Vec<PathBuf>,
}

fn parse_sensor_x(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(x) if (0.0..=1.0).contains(&x) => Ok(x),
        _ => Err(format!("{s:?} is not a sensor position x/c in [0, 1]")),
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if args.array {
        return crate::array_file::run(args.library.as_deref(), args.json, &args.files);
    }
    let engine = Engine::load(args.library.as_deref(), args.feature_set)?;
    let table = engine.table();
    check_sensor_position(&table, args.sensor_x)?;
    let mut failed = 0usize;
    let mut refused = false;
    for file in &args.files {
        match classify_file(&table, file, args.k) {
            Ok(c) => println!(
                "{}",
                if args.json {
                    json_line(file, c.as_ref())
                } else {
                    text_line(file, c.as_ref())
                }
            ),
            Err(e) => {
                failed += 1;
                refused |= pipeline::cli::is_usage_error(&e);
                eprintln!("{}: {e:#}", file.display());
            }
        }
    }
    if failed > 0 {
        let summary = format!(
            "{failed} of {} files could not be classified",
            args.files.len()
        );
        // A file refused unread (a directory, larger than a window can be) is a bad argument.
        if refused {
            return Err(pipeline::cli::BadArgument(summary).into());
        }
        bail!(summary);
    }
    Ok(())
}

/// A classification, or `None` for a window without a spectrum fit (answered `unknown`).
fn classify_file(
    table: &Table<'_>,
    path: &Path,
    k: usize,
) -> anyhow::Result<Option<Classification>> {
    let text = pipeline::input::read_bounded_text(
        path,
        pipeline::input::MAX_CSV_WINDOW_BYTES,
        "CSV window",
    )?;
    let window = parse_csv(&text)?;
    match classify_window(table, &window, k) {
        Ok(c) => Ok(Some(c)),
        Err(ClassifyError::Features(FeatureError::Fit(_))) => Ok(None),
        Err(e) => Err(e.into()),
    }
}

/// The window of CSV text, parsed by the code the firmware's build uses too.
fn parse_csv(text: &str) -> anyhow::Result<Box<[f32; WINDOW_LEN]>> {
    let mut window = Box::new([0.0f32; WINDOW_LEN]);
    csv::parse_window(text, &mut window)?;
    Ok(window)
}

/// The text line, from the formatter the firmware prints with too (same bits, same text).
fn text_line(file: &Path, c: Option<&Classification>) -> String {
    let mut line = String::new();
    // Writing to a String cannot fail.
    let _ = match c {
        Some(c) => summary::write_line(&mut line, &file.display(), c),
        None => summary::write_no_fit_line(&mut line, &file.display()),
    };
    line
}

fn json_line(file: &Path, c: Option<&Classification>) -> String {
    let Some(c) = c else {
        return serde_json::json!({
            "file": file.display().to_string(),
            "label": UNKNOWN,
            "votes": 0,
            "k": 0,
            "dist": null,
            "reason": "no spectrum fit",
        })
        .to_string();
    };
    let fit = &c.extraction.fit;
    serde_json::json!({
        "file": file.display().to_string(),
        "label": c.answer_name(),
        "rejected": c.rejected,
        "mu": fit.mu,
        "a": fit.a,
        "sigma": fit.sigma,
        "votes": c.votes,
        "k": c.k,
        "dist": c.nearest_distance,
        "class_votes": c.votes,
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

    #[test]
    fn parse_errors_keep_their_cause() {
        let err = parse_csv("t,u\n0,zero\n").unwrap_err();
        assert_eq!(format!("{err:#}"), "line 2: bad u: invalid float literal");
    }
}

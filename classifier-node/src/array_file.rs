//! `classifier file --array [--library L] [--json] FILE...`: classify multi-channel CSV windows
//! of a lateral line with an array library (default: the embedded lateral-line library).
//!
//! Each FILE is the CSV `sim-publisher signal --channels` writes: header `t,<channel>,...`
//! naming the channels, then `WINDOW_LEN` rows at `dt = DT`. The columns are matched to the
//! library's channels by name (any order); a file with other channels is refused in one line.
//! One line per file on stdout:
//! `FILE label=L votes=V/K dist=D side=S h=H [LO,HI] yaw=Y [LO,HI] strength=G [LO,HI]`,
//! followed by ` faults=NAME:KIND,...` when channels were left out (dead, stuck, saturated),
//! written by `classifier_core::summary::write_array_line` (the array firmware's printer too);
//! `--json` gives the same fields. Failures and exit codes are those of the single-sensor
//! `classifier file`.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use classifier_core::array::{ArrayClassification, ArrayTable, HostArrayScratch, classify_array};
use classifier_core::config::{DT, DT_TOLERANCE, WINDOW_LEN};
use pipeline::cli::BadArgument;

/// Largest array CSV read: ten channels of a window in `sim-publisher signal`'s notation are
/// about 0.9 MB.
pub const MAX_ARRAY_CSV_BYTES: u64 = 4 << 20;

/// Runs the array files.
pub fn run(library: Option<&Path>, json: bool, files: &[PathBuf]) -> anyhow::Result<()> {
    let bytes = match library {
        Some(path) => {
            let bytes = std::fs::read(path)
                .with_context(|| format!("reading library {}", path.display()))?;
            if bytes.get(4) == Some(&classifier_core::library::FORMAT_VERSION) {
                return Err(BadArgument(format!(
                    "{}: a single-sensor library; --array needs an array library \
                     (build-library --mode array)",
                    path.display()
                ))
                .into());
            }
            bytes
        }
        None => classifier_core::array::default::LATERAL_LINE.to_vec(),
    };
    let table = ArrayTable::decode(&bytes).map_err(|e| {
        BadArgument(format!(
            "{}: {e}",
            library.map_or("embedded array library".into(), |p| p.display().to_string())
        ))
    })?;
    let mut scratch = HostArrayScratch::new();
    let mut failed = 0usize;
    for file in files {
        match classify_file(&table, file, &mut scratch) {
            Ok(c) => println!(
                "{}",
                if json {
                    json_line(&table, file, &c)
                } else {
                    text_line(&table, file, &c)
                }
            ),
            Err(e) => {
                failed += 1;
                eprintln!("{}: {e:#}", file.display());
            }
        }
    }
    if failed > 0 {
        bail!("{failed} of {} files could not be classified", files.len());
    }
    Ok(())
}

fn classify_file(
    table: &ArrayTable<'_>,
    path: &Path,
    scratch: &mut HostArrayScratch,
) -> anyhow::Result<ArrayClassification> {
    let text = pipeline::input::read_bounded_text(path, MAX_ARRAY_CSV_BYTES, "array CSV window")?;
    let windows = parse_array_csv(table, &text)?;
    Ok(classify_array(table, &windows, scratch)?)
}

/// The library's channels, in its order, from CSV text with header `t,<names>`.
pub fn parse_array_csv(
    table: &ArrayTable<'_>,
    text: &str,
) -> anyhow::Result<Vec<[f32; WINDOW_LEN]>> {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header = lines.next().context("empty file")?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let channels = &table.header().channels;
    let wanted: Vec<&str> = channels.iter().map(|c| c.name.as_str()).collect();
    let mut sorted_have: Vec<&str> = names.iter().skip(1).copied().collect();
    let mut sorted_want = wanted.clone();
    sorted_have.sort_unstable();
    sorted_want.sort_unstable();
    if names.first() != Some(&"t") || sorted_have != sorted_want {
        bail!(
            "header {header:?}: the library's channels are t,{}",
            wanted.join(",")
        );
    }
    let column: Vec<usize> = wanted
        .iter()
        .map(|w| names.iter().position(|n| n == w).unwrap_or(0))
        .collect();
    let mut windows = vec![[0.0f32; WINDOW_LEN]; channels.len()];
    let mut t_prev: Option<f64> = None;
    let mut rows = 0usize;
    for (i, line) in lines.enumerate() {
        let lineno = i + 2;
        if rows == WINDOW_LEN {
            bail!("line {lineno}: more than {WINDOW_LEN} rows");
        }
        let values: Vec<&str> = line.split(',').map(str::trim).collect();
        if values.len() != names.len() {
            bail!(
                "line {lineno}: {} fields, the header has {}",
                values.len(),
                names.len()
            );
        }
        let t: f64 = values[0]
            .parse()
            .with_context(|| format!("line {lineno}: bad t"))?;
        if let Some(prev) = t_prev {
            let step = t - prev;
            let off = (step - DT as f64).abs();
            if off.is_nan() || off > 10.0 * DT_TOLERANCE as f64 * DT as f64 {
                bail!("line {lineno}: t steps by {step}, the library's dt is {DT}");
            }
        }
        t_prev = Some(t);
        for (c, &col) in column.iter().enumerate() {
            let x: f32 = values[col]
                .parse()
                .with_context(|| format!("line {lineno}: bad {}", names[col]))?;
            windows[c][rows] = x;
        }
        rows += 1;
    }
    if rows != WINDOW_LEN {
        bail!("{rows} rows, a window has {WINDOW_LEN}");
    }
    Ok(windows)
}

fn faults(table: &ArrayTable<'_>, c: &ArrayClassification) -> Vec<String> {
    table
        .header()
        .channels
        .iter()
        .zip(&c.features.faults)
        .filter_map(|(ch, f)| f.map(|f| format!("{}:{}", ch.name, f.name())))
        .collect()
}

/// The line `classifier_core::summary::write_array_line` writes, as the array firmware does.
fn text_line(table: &ArrayTable<'_>, file: &Path, c: &ArrayClassification) -> String {
    let mut line = String::new();
    // Writing to a String cannot fail.
    let _ = classifier_core::summary::write_array_line(
        &mut line,
        &file.display(),
        &table.header().channels,
        c,
    );
    line
}

fn json_line(table: &ArrayTable<'_>, file: &Path, c: &ArrayClassification) -> String {
    let interval = |e: classifier_core::array::Estimate| serde_json::json!([e.lo, e.hi]);
    serde_json::json!({
        "file": file.display().to_string(),
        "label": c.answer_name(),
        "votes": c.votes,
        "k": c.k,
        "confidence": c.confidence,
        "dist": c.distance,
        "side": c.side.name(),
        "h": c.h.value,
        "h_interval": interval(c.h),
        "yaw": c.yaw.value,
        "yaw_interval": interval(c.yaw),
        "strength": c.strength.value,
        "strength_interval": interval(c.strength),
        "faults": faults(table, c),
        "lead": table.header().channels.get(c.features.lead).map(|ch| ch.name.as_str()),
    })
    .to_string()
}

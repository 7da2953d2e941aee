//! `sim-publisher dataset --per-regime N --seed S [--envelope paper|field|array] [--channels LIST]
//! --out FILE [--csv FILE]`: labelled realizations of the benchmark protocol (format:
//! `sim_physics::dataset`, magic `LLDSET02` + postcard) or, with `--envelope array`, of the
//! array envelope for a channel list (`sim_physics::array::envelope`, `LLDSET03`). `--bench`
//! instead times the paper-size set (and the lateral line against one sensor) and prints JSON.

use anyhow::Context;
use pipeline::cli::BadArgument;
use pipeline::output::AtomicFile;
use sim_physics::array::envelope::ArrayDataset;
use sim_physics::array::{ArrayModel, ChannelList, Geometry};
use sim_physics::bench::benchmark;
use sim_physics::dataset::{Dataset, Envelope};
use sim_physics::signal::SensorConfig;
use std::io::Write;
use std::path::{Path, PathBuf};

use super::evaluate::EnvelopeArg;
use super::limits;

#[derive(clap::Args)]
pub struct Args {
    /// Realizations per label (vK, rvK, E1, O1, O2), 1..=10^4 (and at most 2^27 samples in all).
    #[arg(long = "per-regime", default_value_t = 36, value_parser = pipeline::cli::range::int_in(limits::PER_REGIME.0, limits::PER_REGIME.1))]
    per_regime: usize,
    /// RNG seed of the draws.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output file (postcard); a previous file is replaced only once the new one is complete.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write a CSV `id,label,wake,gamma_abs,phase,gamma,impulse_p,x0,y0,s,warmup,u0..`
    /// (replaced the same way).
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Samples per window, 1..=2^20.
    #[arg(long, default_value_t = 4096, value_parser = pipeline::cli::range::int_in(limits::SAMPLES.0, limits::SAMPLES.1))]
    samples: usize,
    /// Sensor position x/c, [0, 1].
    #[arg(long = "sensor-x", default_value_t = 0.5, value_parser = pipeline::cli::range::f64_in(0.0, 1.0))]
    sensor_x: f64,
    /// Panel count, even, 4..=1000.
    #[arg(long, default_value_t = 40, value_parser = pipeline::cli::range::int_in(limits::PANELS.0, limits::PANELS.1))]
    panels: usize,
    /// Time the paper-size set (180 x 4096) and print JSON instead of writing a file.
    #[arg(long)]
    bench: bool,
    /// Wake population: the paper's protocol, the field envelope, or the array envelope (h in
    /// [0.1, 1] L, yaw in [-20, 20] degrees, either side, a 10-40 dB noise floor).
    #[arg(long, value_enum, default_value = "paper")]
    envelope: super::evaluate::EnvelopeArg,
    /// With --envelope array: the channels, lateral-line (default) or a list of u:X:SIDE and
    /// p:X1:X2:SIDE.
    #[arg(long)]
    channels: Option<String>,
    /// Hide the progress bar.
    #[arg(long)]
    quiet: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    limits::even_panels(args.panels)?;
    let total = args
        .per_regime
        .saturating_mul(5)
        .saturating_mul(args.samples);
    pipeline::cli::require(total <= limits::DATASET_SAMPLES_MAX, || {
        format!(
            "--per-regime {} x 5 regimes x --samples {} = {total} samples, more than {} \
             (512 MiB)",
            args.per_regime,
            args.samples,
            limits::DATASET_SAMPLES_MAX
        )
    })?;
    let config = SensorConfig {
        samples: args.samples,
        sensor_x: args.sensor_x,
        panels: args.panels,
        ..SensorConfig::default()
    };
    if args.bench {
        let report = benchmark(&config, args.per_regime, args.seed)?;
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    let Some(out) = args.out else {
        Err(BadArgument(
            "--out FILE is required (or use --bench)".into(),
        ))?
    };
    let list = match (args.envelope, &args.channels) {
        (EnvelopeArg::Array, text) => Some(
            ChannelList::parse(text.as_deref().unwrap_or("lateral-line"))
                .map_err(|e| BadArgument(format!("--channels: {e}")))?,
        ),
        (_, Some(_)) => Err(BadArgument(
            "--channels needs --envelope array (the single-sensor sets have one channel)".into(),
        ))?,
        (_, None) => None,
    };
    // Claimed before the simulation, so a path that cannot be written costs no work; each file
    // replaces its destination only once complete (`pipeline::output`).
    let out_file = AtomicFile::create("--out", &out)?;
    let csv_file = args
        .csv
        .as_deref()
        .map(|csv| AtomicFile::create("--csv", csv))
        .transpose()?;
    let writing = |path: &Path| format!("writing {}", path.display());
    if let Some(list) = list {
        // Pores that coincide are refused before any simulation.
        ArrayModel::new(&config, Geometry::paper(), &list)
            .map_err(|e| BadArgument(format!("--channels: {e}")))?;
        let set = ArrayDataset::build(&config, &list, args.per_regime, args.seed, !args.quiet)?;
        set.write(out_file.staging_path())
            .with_context(|| writing(&out))?;
        if let (Some(file), Some(csv)) = (&csv_file, &args.csv) {
            write_array_csv(&set, file).with_context(|| writing(csv))?;
        }
        out_file.commit().with_context(|| writing(&out))?;
        if let (Some(file), Some(csv)) = (csv_file, &args.csv) {
            file.commit().with_context(|| writing(csv))?;
        }
        eprintln!(
            "wrote {} realizations x {} channels to {}",
            set.realizations.len(),
            set.channels.len(),
            out.display()
        );
        return Ok(());
    }
    let envelope: Envelope = args.envelope.into();
    let set = Dataset::build(&config, envelope, args.per_regime, args.seed, !args.quiet)?;
    let bytes = set.to_bytes()?;
    std::fs::write(out_file.staging_path(), bytes).with_context(|| writing(&out))?;
    if let (Some(file), Some(csv)) = (&csv_file, &args.csv) {
        write_csv(&set, file).with_context(|| writing(csv))?;
    }
    out_file.commit().with_context(|| writing(&out))?;
    if let (Some(file), Some(csv)) = (csv_file, &args.csv) {
        file.commit().with_context(|| writing(csv))?;
    }
    eprintln!(
        "wrote {} realizations to {}",
        set.realizations.len(),
        out.display()
    );
    Ok(())
}

/// The wake's parameters as the CSV columns `wake,gamma_abs,phase,gamma,impulse_p,x0,y0,s`.
fn spec_columns(spec: &sim_physics::wake::WakeSpec) -> String {
    use sim_physics::wake::{StreetKind, WakeSpec};
    match *spec {
        WakeSpec::TwoS {
            kind,
            gamma_abs,
            phase,
        } => {
            let k = if kind == StreetKind::Vk { "vk" } else { "rvk" };
            format!("{k},{gamma_abs},{phase},,,,,")
        }
        WakeSpec::TwoP {
            gamma,
            impulse_p,
            x0,
            y0,
            strength_s,
        } => format!("2p,,,{gamma},{impulse_p},{x0},{y0},{strength_s}"),
    }
}

/// One row per realization and channel:
/// `id,label,wake,...,warmup,h,side,yaw,snr_db,channel,v0..`.
fn write_array_csv(set: &ArrayDataset, file: &AtomicFile) -> anyhow::Result<()> {
    let mut f = pipeline::output::buffered(file)?;
    write!(
        f,
        "id,label,wake,gamma_abs,phase,gamma,impulse_p,x0,y0,s,warmup,h,side,yaw,snr_db,channel"
    )?;
    for i in 0..set.config.samples {
        write!(f, ",v{i}")?;
    }
    writeln!(f)?;
    for r in &set.realizations {
        let snr = r.noise.map_or(String::new(), |n| n.snr_db.to_string());
        for (name, samples) in set.channels.names.iter().zip(&r.channels) {
            write!(
                f,
                "{},{},{},{},{},{},{},{snr},{name}",
                r.id,
                r.label,
                spec_columns(&r.spec),
                r.warmup,
                r.h_over_l,
                r.geometry.side.name(),
                r.geometry.yaw_deg
            )?;
            for v in samples {
                write!(f, ",{v}")?;
            }
            writeln!(f)?;
        }
    }
    pipeline::output::finish(f)?;
    Ok(())
}

fn write_csv(set: &Dataset, file: &AtomicFile) -> anyhow::Result<()> {
    let mut f = pipeline::output::buffered(file)?;
    write!(
        f,
        "id,label,wake,gamma_abs,phase,gamma,impulse_p,x0,y0,s,warmup"
    )?;
    for i in 0..set.config.samples {
        write!(f, ",u{i}")?;
    }
    writeln!(f)?;
    for r in &set.realizations {
        let params = spec_columns(&r.spec);
        write!(f, "{},{},{params},{}", r.id, r.label, r.warmup)?;
        for u in &r.samples {
            write!(f, ",{u}")?;
        }
        writeln!(f)?;
    }
    pipeline::output::finish(f)?;
    Ok(())
}

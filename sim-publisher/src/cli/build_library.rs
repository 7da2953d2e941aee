//! `sim-publisher build-library`: simulate protocol wakes and write a classifier library.
//!
//! ```text
//! sim-publisher build-library --per-regime N --seed S --mode paper|enhanced --out FILE [--csv FILE]
//! sim-publisher build-library --mode array [--channels LIST] --per-regime N --out FILE
//! ```
//! The committed default libraries in `classifier-core/data/` are each made by one such command
//! (see `sim_study::library::build::DEFAULT_LIBRARIES` and docs/results.md).

use std::path::{Path, PathBuf};

use pipeline::output::AtomicFile;

use anyhow::Context as _;
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::library::build::{BuildSpec, build};
use sim_study::progress::Progress;
use sim_study::samples::csv::write_csv;
use sim_study::seeds;

use super::evaluate::Mode;

#[derive(clap::Args)]
pub struct Args {
    /// Library entries per regime (vK, rvK, E1, O1, O2), 1..=10^4. A field library has the same
    /// 5 N entries, split 7:7:8:8:10 over the regimes (fewer for the rigid 2S streets); one of
    /// the field envelope is learned on 20 N field, 2 N / 5 protocol and N low-SNR wakes per
    /// regime (docs/conventions.md §8): N = 400 takes about 85 s on 2 cores, and the learning
    /// grows with N^2.
    #[arg(long, value_parser = pipeline::cli::range::int_in(super::limits::PER_REGIME.0, super::limits::PER_REGIME.1))]
    per_regime: usize,
    /// Protocol seed (default: 2017, the committed libraries'; 3017 with --mode array).
    #[arg(long)]
    seed: Option<u64>,
    /// Feature set.
    #[arg(long, value_enum, default_value = "paper")]
    mode: Mode,
    /// Wake population the library is drawn from (array: with --channels u:X:SIDE, one
    /// velocity channel on the array envelope's wakes, entries as drawn).
    #[arg(long, value_enum, default_value = "paper")]
    envelope: super::evaluate::EnvelopeArg,
    /// With --envelope array: the one velocity channel u:X:SIDE the library is made for; with
    /// --mode array: the array's channels (default lateral-line, at most 10).
    #[arg(long)]
    channels: Option<String>,
    /// Library file to write; a previous file is replaced only once the new one is complete.
    #[arg(long)]
    out: PathBuf,
    /// Also write a CSV of wake parameters, fits, features and labels (replaced the same way).
    #[arg(long)]
    csv: Option<PathBuf>,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    // Claimed before the simulation, so a path that cannot be written costs no work; each file
    // replaces its destination only once complete (`pipeline::output`).
    let out_file = AtomicFile::create("--out", &args.out)?;
    let csv_file = args
        .csv
        .as_deref()
        .map(|csv| AtomicFile::create("--csv", csv))
        .transpose()?;
    if args.mode == Mode::Array {
        pipeline::cli::require(args.csv.is_none(), || "--csv: not for --mode array".into())?;
        return super::array_library::build_array(
            args.channels.as_deref(),
            args.per_regime,
            args.seed.unwrap_or(sim_study::array::seeds::LIBRARY),
            out_file,
            &args.out,
            args.quiet,
        );
    }
    let seed = args.seed.unwrap_or(seeds::LIBRARY);
    let set = args.mode.feature_set();
    let built = if args.envelope == super::evaluate::EnvelopeArg::Array {
        let list = super::array_library::single_channel(args.channels.as_deref())?;
        super::array_library::build(&list, args.per_regime, seed, set)?
    } else {
        pipeline::cli::require(args.channels.is_none(), || {
            "--channels needs --envelope array".into()
        })?;
        let model =
            SensorModel::new(&SensorConfig::default()).context("building the sensor model")?;
        let spec = BuildSpec::new(args.envelope.into(), args.per_regime, seed, set);
        build(&model, &spec, &Progress::shown(!args.quiet))?
    };
    let bytes = built.library.encode()?;
    let writing = |path: &Path| format!("writing {}", path.display());
    std::fs::write(out_file.staging_path(), &bytes).with_context(|| writing(&args.out))?;
    if let (Some(file), Some(csv)) = (&csv_file, &args.csv) {
        write_csv(file.staging_path(), &built.samples, set).with_context(|| writing(csv))?;
    }
    out_file.commit().with_context(|| writing(&args.out))?;
    if let (Some(file), Some(csv)) = (csv_file, &args.csv) {
        file.commit().with_context(|| writing(csv))?;
    }
    eprintln!(
        "wrote {} ({} entries, {} features each, {} bytes)",
        args.out.display(),
        built.library.len(),
        set.dim(),
        bytes.len()
    );
    Ok(())
}

//! `sim-publisher build-library`: simulate protocol wakes and write a classifier library.
//!
//! ```text
//! sim-publisher build-library --per-regime N --seed S --mode paper|enhanced --out FILE [--csv FILE]
//! ```
//! The committed default libraries in `classifier-core/data/` are each made by one such command
//! (see `library_build::DEFAULT_LIBRARIES` and docs/results.md).

use std::path::PathBuf;

use anyhow::Context as _;
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::library_build;

use super::evaluate::Mode;
use sim_study::library_build::DEFAULT_SEED;

#[derive(clap::Args)]
pub struct Args {
    /// Library entries per regime (vK, rvK, E1, O1, O2), 1..=10^4. A field library has the same
    /// 5 N entries, split 7:7:8:8:10 over the regimes (fewer for the rigid 2S streets); one of
    /// the field envelope is learned on 20 N field, 2 N / 5 protocol and N low-SNR wakes per
    /// regime (docs/conventions.md §8): N = 400 takes about 85 s on 2 cores, and the learning
    /// grows with N^2.
    #[arg(long, value_parser = pipeline::cli::range::int_in(super::limits::PER_REGIME.0, super::limits::PER_REGIME.1))]
    per_regime: usize,
    /// Protocol seed.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    seed: u64,
    /// Feature set.
    #[arg(long, value_enum, default_value = "paper")]
    mode: Mode,
    /// Wake population the library is drawn from (array: with --channels u:X:SIDE, one
    /// velocity channel on the array envelope's wakes, entries as drawn).
    #[arg(long, value_enum, default_value = "paper")]
    envelope: super::evaluate::EnvelopeArg,
    /// With --envelope array: the one velocity channel u:X:SIDE the library is made for.
    #[arg(long)]
    channels: Option<String>,
    /// Library file to write.
    #[arg(long)]
    out: PathBuf,
    /// Also write a CSV of wake parameters, fits, features and labels.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    super::check_writable("--out", &args.out)?;
    if let Some(csv) = &args.csv {
        super::check_writable("--csv", csv)?;
    }
    let set = args.mode.feature_set();
    let built = if args.envelope == super::evaluate::EnvelopeArg::Array {
        let list = super::array_library::single_channel(args.channels.as_deref())?;
        super::array_library::build(&list, args.per_regime, args.seed, set)?
    } else {
        pipeline::cli::require(args.channels.is_none(), || {
            "--channels needs --envelope array".into()
        })?;
        let model =
            SensorModel::new(&SensorConfig::default()).context("building the sensor model")?;
        library_build::build(
            &model,
            args.envelope.into(),
            args.per_regime,
            args.seed,
            set,
            !args.quiet,
        )?
    };
    let bytes = built.library.encode()?;
    std::fs::write(&args.out, &bytes).with_context(|| format!("writing {}", args.out.display()))?;
    if let Some(csv) = &args.csv {
        library_build::write_csv(csv, &built.samples, set)
            .with_context(|| format!("writing {}", csv.display()))?;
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

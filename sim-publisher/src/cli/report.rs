//! `sim-publisher report --out DIR`: the paper's figures as PNG with a README that embeds them.

use std::path::PathBuf;

use anyhow::Context as _;
use pipeline::output::AtomicDir;

use sim_physics::dataset::Envelope;
use sim_study::progress::Progress;
use sim_study::report::{self, ReportOptions};

use super::evaluate::{Mode, default_config};

#[derive(clap::Args)]
pub struct Args {
    /// Directory to write the PNGs, the evaluation JSON and README.md into (created if missing;
    /// other files in it are kept). Everything is drawn in a staging folder first and moved in
    /// only when complete, so a failed run leaves a previous report as it was.
    #[arg(long)]
    out: PathBuf,
    /// Test wakes of the two accuracy studies, 5..=10^5 (multiple of 5).
    #[arg(long, default_value_t = 1000, value_parser = pipeline::cli::range::int_in(super::limits::TESTS.0, super::limits::TESTS.1))]
    tests: usize,
    /// Library seed.
    #[arg(long, default_value_t = sim_study::seeds::LIBRARY)]
    seed: u64,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    // Claimed before the minutes of computation: a path that is a file, or where no folder can
    // be made, is refused now; the figures replace a previous report's only once all are drawn.
    let staged = AtomicDir::create("--out", &args.out)?;
    let options = ReportOptions {
        paper: default_config(Mode::Paper, Envelope::Paper, args.tests, args.seed),
        enhanced: default_config(Mode::Enhanced, Envelope::Paper, args.tests, args.seed),
        field: Some(default_config(
            Mode::Field,
            Envelope::Field,
            args.tests,
            args.seed,
        )),
        progress: Progress::shown(!args.quiet),
    };
    let figures = report::write_report(staged.staging_path(), &options)?;
    staged
        .commit()
        .with_context(|| format!("moving the report into {}", args.out.display()))?;
    eprintln!(
        "wrote {} figures and README.md to {}",
        figures.len(),
        args.out.display()
    );
    Ok(())
}

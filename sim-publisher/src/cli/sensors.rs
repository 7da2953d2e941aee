//! `sim-publisher sensors --out DIR`: the paper's questions about the lateral line answered
//! with numbers: accuracy and localization error against the number of sensors, their kind
//! and the sensor floor, and the best placements of 2 and 4 sensors on a candidate grid
//! (`sim_study::sensors`). The wakes are simulated once on every candidate channel; each
//! configuration then gets its own noise, library and score. Placements are chosen on the
//! array study's validation seed, the table (stdout, Markdown) and the figures (DIR) are on
//! its test seed.

use std::path::PathBuf;

use anyhow::Context as _;
use pipeline::output::AtomicDir;
use sim_physics::signal::SensorConfig;
use sim_study::array::seeds;
use sim_study::progress::Progress;
use sim_study::report::sensors::figures;
use sim_study::sensors::pool::{Pool, Splits};
use sim_study::sensors::study::{candidates, render, run as run_study};

#[derive(clap::Args)]
pub struct Args {
    /// Directory the two PNGs are written into (created if missing; other files in it are
    /// kept; drawn in a staging folder and moved in only when complete).
    #[arg(long)]
    out: PathBuf,
    /// Library wakes per label of every configuration, 4..=1000 (validation: a quarter). The
    /// wakes of all splits are held in memory on 30 channels, about 0.5 MiB each: the
    /// default 400 with 1000 tests needs about 1.7 GiB.
    #[arg(long, default_value_t = 400, value_parser = pipeline::cli::range::int_in(4usize, 1000))]
    per_regime: usize,
    /// Test wakes, 5..=5000 (rounded up to a multiple of 5).
    #[arg(long, default_value_t = 1000, value_parser = pipeline::cli::range::int_in(5usize, 5000))]
    tests: usize,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let staged = AtomicDir::create("--out", &args.out)?;
    let progress = Progress::shown(!args.quiet);
    let splits = Splits {
        library: (args.per_regime, seeds::LIBRARY),
        validation: ((args.per_regime / 4).max(1), seeds::VALIDATION),
        test: (args.tests.div_ceil(5), seeds::TEST),
    };
    let pool = Pool::simulate(&SensorConfig::default(), candidates(), splits, &progress)?;
    let study = run_study(&pool, &progress)?;
    let written = figures(staged.staging_path(), &study, &pool)?;
    staged
        .commit()
        .with_context(|| format!("moving the figures into {}", args.out.display()))?;
    print!("{}", render(&study, &pool));
    for (file, _, _) in written {
        eprintln!("wrote {}", args.out.join(file).display());
    }
    Ok(())
}

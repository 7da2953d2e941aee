//! `sim-publisher`: simulates point-vortex wakes passing a NACA 0020 body and the sensor signal
//! U'(t) (physics in `sim-physics`); builds and evaluates wake libraries and draws the report's
//! figures (`sim-study`); streams samples over iceoryx2 ([`publish`]). Each subcommand lives in its
//! own module under `cli/`.

use clap::{Parser, Subcommand};

mod cli;
mod pacer;
mod publish;
mod publish_array;
mod replay;
mod scenario;

#[derive(Parser)]
#[command(
    name = "sim-publisher",
    version,
    about = "Lateral-line wake simulator and publisher"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the sensor signal U'(t) of one wake as CSV `t,u`.
    Signal(cli::signal::Args),
    /// Print the 2P regime (E1, O1, O2, other) of an initial separation.
    Regime(cli::regime::Args),
    /// Print the body's collocation points and freestream surface speed as CSV.
    Body(cli::body::Args),
    /// Write a labelled set of benchmark-protocol realizations.
    Dataset(cli::dataset::Args),
    /// Simulate the benchmark protocol and write a classifier library.
    BuildLibrary(cli::build_library::Args),
    /// Accuracy study over k and library size.
    Evaluate(cli::evaluate::Args),
    /// Write the paper's figures as PNG with a README.
    Report(cli::report::Args),
    /// How many sensors, which kind and where: accuracy and localization on the array envelope.
    Sensors(cli::sensors::Args),
    /// Stream random protocol wakes (or a scenario's timeline) over iceoryx2.
    Stream(cli::stream::Args),
    /// Publish a recorded signal (CSV, NPY or WAV) over iceoryx2.
    Replay(replay::Args),
}

fn main() -> std::process::ExitCode {
    // First: a stop signal from now on is a clean stop, never lost (see `pipeline::stop`).
    pipeline::stop::install();
    let cli: Cli = match pipeline::cli::parse_or_exit("sim-publisher") {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    let outcome = match cli.command {
        Command::Signal(args) => cli::signal::run(args),
        Command::Regime(args) => cli::regime::run(args),
        Command::Body(args) => cli::body::run(args),
        Command::Dataset(args) => cli::dataset::run(args),
        Command::BuildLibrary(args) => cli::build_library::run(args),
        Command::Evaluate(args) => cli::evaluate::run(args),
        Command::Report(args) => cli::report::run(args),
        Command::Sensors(args) => cli::sensors::run(args),
        Command::Stream(args) => cli::stream::run(args),
        Command::Replay(args) => replay::run(args),
    };
    pipeline::cli::finish("sim-publisher", pipeline::stop::excuse(outcome))
}

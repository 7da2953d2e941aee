//! `classifier`: the host-side classifier node.
//!
//! - `classifier file [--library L] [--json] FILE...` classifies CSV windows offline
//!   (`--array`: multi-channel windows of a lateral line).
//! - `classifier run [--library L] [--hop H]` subscribes to the live sample stream over iceoryx2.

use clap::{Parser, Subcommand};

mod array_assembler;
mod array_file;
mod assembler;
mod engine;
mod file;
mod quiet;
mod run;
mod track;
mod warm;

#[derive(Parser)]
#[command(
    name = "classifier",
    version,
    about = "Classify lateral-line wake signals"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Classify CSV files (header `t,u`, as written by `sim-publisher signal`).
    File(file::Args),
    /// Classify the live iceoryx2 sample stream and publish results.
    Run(run::Args),
}

fn main() -> std::process::ExitCode {
    // First: a stop signal from now on is a clean stop, never lost (see `pipeline::stop`).
    pipeline::stop::install();
    let cli: Cli = match pipeline::cli::parse_or_exit("classifier") {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    let outcome = match cli.command {
        Command::File(args) => file::run(args),
        Command::Run(args) => run::run(args),
    };
    pipeline::cli::finish("classifier", pipeline::stop::excuse(outcome))
}

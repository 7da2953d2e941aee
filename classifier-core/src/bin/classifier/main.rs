//! `classifier`: the host-side classifier node.
//!
//! - `classifier file [--library L] [--json] FILE...` classifies CSV windows offline.
//! - `classifier run [--library L] [--hop H]` subscribes to the live sample stream over iceoryx2.

use clap::{Parser, Subcommand};

mod file;
mod run;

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
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // Help and version are not errors; everything else is one line, as the CLI contract says.
        Err(err) if !err.use_stderr() => {
            let _ = err.print();
            return std::process::ExitCode::SUCCESS;
        }
        Err(err) => {
            let rendered = err.to_string();
            let first = rendered.lines().next().unwrap_or("invalid arguments");
            let first = first.trim_start_matches("error: ");
            eprintln!("classifier: {first} (see --help)");
            return std::process::ExitCode::from(2);
        }
    };
    let outcome = match cli.command {
        Command::File(args) => file::run(args),
        Command::Run(args) => run::run(args),
    };
    match outcome {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("classifier: {err:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

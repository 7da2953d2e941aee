//! `inspector`: live view of the lateral-line pipeline, the one-command demo and the latency
//! benchmark.
//!
//! - `inspector [--plain | --json]`: subscribe to the results (and, for the terminal UI, to the
//!   samples) of a running pipeline and show them.
//! - `inspector demo [--plain] [--duration SECS]`: start `classifier run` and
//!   `sim-publisher stream` (embedded default library), show the results, stop both on exit.
//! - `inspector latency [--windows N] [--hop H] [--json]`: the three processes pinned to two
//!   cores; per-window latency percentiles against the raw iceoryx2 one-way latency.
//! - `inspector track [--scenarios FILE...] [--json]`: the tracking benchmark ([`track`]).
//!
//! Module map: [`monitor`] receives and keeps statistics, [`output`] prints `--plain`/`--json`
//! lines, [`tui`] draws the terminal UI, [`procs`] finds/builds and supervises the other two
//! binaries, [`demo`] and [`latency`] are the two subcommands.

use clap::{Parser, Subcommand};

mod array_stats;
mod array_view;
mod demo;
mod latency;
mod monitor;
mod output;
mod procs;
mod stats;
mod throughput;
mod timeline;
mod track;
mod tui;
mod watch;

/// How results are shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Terminal UI.
    Tui,
    /// One `seq=.. truth=.. label=.. latency_us=..` line per result.
    Plain,
    /// One JSON object per result.
    Json,
}

#[derive(Parser)]
#[command(
    name = "inspector",
    version,
    about = "Live view of the lateral-line pipeline"
)]
struct Cli {
    /// One text line per result instead of the terminal UI.
    #[arg(long, global = true, conflicts_with = "json")]
    plain: bool,
    /// One JSON object per result instead of the terminal UI.
    #[arg(long, global = true)]
    json: bool,
    /// Service namespace (`NS/samples`, `NS/results`), at most 247 bytes.
    #[arg(long, global = true, default_value = pipeline::DEFAULT_NAMESPACE, value_parser = pipeline::cli::namespace)]
    services: String,
    /// Stop after this many results, 1..=10^9 (default: until Ctrl-C).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1_000_000_000))]
    results: Option<u64>,
    #[command(flatten)]
    wait: pipeline::WaitArgs,
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Start the simulator stream and the classifier node, show their results, stop them on exit.
    Demo(demo::Args),
    /// Latency benchmark: three processes on two cores.
    Latency(latency::Args),
    /// Throughput benchmark: the stream at --max-rate through the classifier (hop 4096).
    Throughput(throughput::Args),
    /// Tracking benchmark: seeded scenarios through the pipeline, change delays and accuracy.
    Track(track::Args),
}

fn main() -> std::process::ExitCode {
    // First: a stop signal from now on is a clean stop, never lost (see `pipeline::stop`).
    pipeline::stop::install();
    let cli: Cli = match pipeline::cli::parse_or_exit("inspector") {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    let mode = if cli.json {
        Mode::Json
    } else if cli.plain {
        Mode::Plain
    } else {
        Mode::Tui
    };
    let names = pipeline::ServiceNames::new(&cli.services);
    let outcome = match cli.command {
        None => watch::watch(&names, mode, cli.results, cli.wait.strategy()).map(|_| ()),
        Some(Command::Demo(args)) => demo::run(args, &names, mode),
        Some(Command::Latency(args)) => latency::run(args, &names, cli.json),
        Some(Command::Throughput(args)) => throughput::run(args, &names, cli.json),
        Some(Command::Track(args)) => track::run(args, &names, cli.json),
    };
    pipeline::cli::finish("inspector", pipeline::stop::excuse(outcome))
}

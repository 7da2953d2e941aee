//! Command-line conventions shared by the three host binaries (`sim-publisher`, `classifier`,
//! `inspector`; feature `node`): one line per error, prefixed with the program name, and exit
//! codes a script can rely on (0 success, 1 the command failed, 2 bad arguments).

use std::process::ExitCode;

/// Parses the command line. Help and version are printed as clap renders them; any other clap
/// error becomes the single line `PROGRAM: reason (see --help)` with exit code 2, because clap's
/// own rendering spans several lines and the CLI contracts promise one.
pub fn parse_or_exit<C: clap::Parser>(program: &str) -> Result<C, ExitCode> {
    match C::try_parse() {
        Ok(cli) => Ok(cli),
        Err(err) if !err.use_stderr() => {
            let _ = err.print();
            Err(ExitCode::SUCCESS)
        }
        Err(err) => {
            let rendered = err.to_string();
            let first = rendered.lines().next().unwrap_or("invalid arguments");
            eprintln!(
                "{program}: {} (see --help)",
                first.trim_start_matches("error: ")
            );
            Err(ExitCode::from(2))
        }
    }
}

/// Turns a command's outcome into the exit code, printing the error chain on one line.
pub fn finish(program: &str, outcome: anyhow::Result<()>) -> ExitCode {
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("{program}: {err:#}");
            ExitCode::FAILURE
        }
    }
}

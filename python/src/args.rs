//! The command line's argument checks, applied to keyword arguments: a bad value raises
//! `ValueError` with the line the binary prints for the same value (less its `PROGRAM: ` prefix
//! and ` (see --help)` suffix). The ranges are the binaries' own: sim-publisher's `limits`
//! module is compiled in from its source and the values go through the same
//! `pipeline::cli::range` parsers clap runs, as text, so even the number in the message is
//! spelled the same. python/tests/test_errors.py runs the binaries on the same values and
//! requires equal messages.

use core::fmt::Display;

use pipeline::cli::BadArgument;
use pyo3::PyErr;
use pyo3::exceptions::PyValueError;

/// sim-publisher's documented ranges (`sim-publisher/src/cli/limits.rs`), compiled from its
/// source rather than copied; some are for subcommands Python does not offer.
#[allow(dead_code)]
#[path = "../../sim-publisher/src/cli/limits.rs"]
pub mod limits;

/// A command-line flag as clap names it in its errors: `--long <VALUE_NAME>`.
#[derive(Clone, Copy)]
pub struct Flag {
    /// The long name without dashes.
    pub long: &'static str,
    /// clap's value name (the field name in capitals).
    pub value_name: &'static str,
}

impl Flag {
    /// `--long <VALUE_NAME>`.
    pub const fn new(long: &'static str, value_name: &'static str) -> Self {
        Self { long, value_name }
    }

    /// Runs `parser` (a clap value parser) on `value` spelled as the command line would spell
    /// it, and turns its refusal into clap's one-line error.
    pub fn parse<T>(
        self,
        value: impl Display,
        parser: impl Fn(&str) -> Result<T, String>,
    ) -> Result<T, PyErr> {
        let text = value.to_string();
        parser(&text).map_err(|reason| self.invalid(&text, &reason))
    }

    /// clap's one line for a value outside a fixed set, with the choices the binary offers.
    pub fn refused_among(self, text: &str, choices: &str) -> PyErr {
        PyValueError::new_err(format!(
            "invalid value '{text}' for '--{} <{}>' [possible values: {choices}]",
            self.long, self.value_name
        ))
    }

    /// clap's line for a value its parser refused.
    pub fn invalid(self, text: &str, reason: &str) -> PyErr {
        PyValueError::new_err(format!(
            "invalid value '{text}' for '--{} <{}>': {reason}",
            self.long, self.value_name
        ))
    }
}

/// A check clap cannot express, refused: the binary's message as it is.
pub fn bad(e: BadArgument) -> PyErr {
    PyValueError::new_err(e.0)
}

/// `error: cause: cause ...`, the one line the binaries print for an error chain.
pub fn chain(e: &dyn std::error::Error) -> String {
    let mut line = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        line.push_str(": ");
        line.push_str(&c.to_string());
        cause = c.source();
    }
    line
}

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
            eprintln!("{program}: {} (see --help)", one_line(&err));
            Err(ExitCode::from(2))
        }
    }
}

/// clap's error as one line: its first paragraph (the reason, e.g. the missing arguments listed
/// below it) with the line breaks joined, and a value that holds control characters (a newline
/// in a namespace) quoted escaped, so it cannot split the line.
fn one_line(err: &clap::Error) -> String {
    let mut rendered = err.to_string();
    if let Some(clap::error::ContextValue::String(value)) =
        err.get(clap::error::ContextKind::InvalidValue)
        && value.chars().any(char::is_control)
    {
        rendered = rendered.replace(value.as_str(), &value.escape_default().to_string());
    }
    let reason = rendered.split("\n\n").next().unwrap_or_default();
    let line = reason
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ");
    match line.trim_start_matches("error: ") {
        "" => "invalid arguments".to_string(),
        reason => reason.to_string(),
    }
}

/// Turns a command's outcome into the exit code, printing the error chain on one line: 2 for a
/// [`BadArgument`] or a refused second publisher anywhere in the chain, 1 for anything else.
pub fn finish(program: &str, outcome: anyhow::Result<()>) -> ExitCode {
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("{program}: {err:#}");
            if is_usage_error(&err) {
                ExitCode::from(2)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}

/// Whether `err` is the caller's to fix (exit code 2) rather than a failure of the command.
pub fn is_usage_error(err: &anyhow::Error) -> bool {
    // `downcast_ref` also finds a `BadArgument` given as context, which `chain` hides.
    err.downcast_ref::<BadArgument>().is_some()
        || err.chain().any(|cause| {
            cause.is::<BadArgument>()
                || cause
                    .downcast_ref::<crate::input::InputError>()
                    .is_some_and(crate::input::InputError::is_usage_error)
                || matches!(
                    cause.downcast_ref::<crate::service::IpcError>(),
                    Some(crate::service::IpcError::PublisherBusy(_))
                )
        })
}

/// An argument outside its documented range, found by a check clap cannot express (exit 2).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BadArgument(pub String);

impl core::fmt::Display for BadArgument {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadArgument {}

/// Fails with a [`BadArgument`] unless `ok`.
pub fn require(ok: bool, message: impl FnOnce() -> String) -> Result<(), BadArgument> {
    if ok {
        Ok(())
    } else {
        Err(BadArgument(message()))
    }
}

/// Resource bounds shared by several binaries' arguments.
pub mod limits {
    /// Longest `--duration`, seconds (about 11 days).
    pub const MAX_DURATION_S: f64 = 1e6;
    /// Fastest `--rate`, multiples of real time (10^6 samples per second).
    pub const MAX_RATE: f64 = 1e4;
    /// Slowest `--rate`, multiples of real time: one sample every 10^4 s (2.8 hours). The send
    /// time of sample `s` is `s / (100 rate)` seconds; at this rate it stays far below the
    /// longest `Duration` (about 1.8 x 10^19 s) for any stream of at most [`MAX_WAKES`] wakes.
    pub const MIN_RATE: f64 = 1e-6;
    /// Most wakes one stream may be asked for.
    pub const MAX_WAKES: u64 = 1_000_000_000;
    /// Largest `--hop`, samples (16 windows).
    pub const MAX_HOP: u64 = 65_536;
    /// Most wakes a stream simulates before it sends (`--precompute`): 16 KiB of f32 samples
    /// each, about 1.5 GiB in all.
    pub const MAX_PRECOMPUTED_WAKES: u64 = 100_000;
}

/// clap value parser of a `--services` namespace: not empty (slashes at its end do not count),
/// at most [`crate::service::ServiceNames::MAX_NAMESPACE_BYTES`], printable ASCII only (iceoryx2
/// refuses any byte above 127 in a service name, and a control character such as a newline
/// would split the one-line messages that quote the namespace) and not iceoryx2's reserved
/// `iox2://` prefix; checked here so a bad value is a one-line argument error (exit 2) instead
/// of a failure to open a service.
pub fn namespace(text: &str) -> Result<String, String> {
    let max = crate::service::ServiceNames::MAX_NAMESPACE_BYTES;
    if text.trim_end_matches('/').is_empty() {
        Err("the namespace is empty".into())
    } else if let Some(c) = text.chars().find(|c| !(c.is_ascii_graphic() || *c == ' ')) {
        Err(format!(
            "the namespace holds {}, iceoryx2 service names take printable ASCII only",
            c.escape_default()
        ))
    } else if text.len() > max {
        Err(format!(
            "the namespace has {} bytes, at most {max} fit an iceoryx2 service name",
            text.len()
        ))
    } else if iceoryx2::prelude::ServiceName::has_iox2_prefix(text) {
        Err(format!(
            "the namespace starts with {:?}, which iceoryx2 reserves",
            iceoryx2::service::service_name::INTERNAL_SERVICE_PREFIX
        ))
    } else {
        Ok(text.to_string())
    }
}

/// clap value parsers for numeric arguments with a documented range, so clap rejects a value
/// before any work starts with its usual one-line error (exit 2). Use as
/// `#[arg(value_parser = cli::range::f64_in(0.0, 10.0))]`.
pub mod range {
    use core::fmt::Display;
    use core::str::FromStr;

    /// A finite `f64` in `[min, max]`.
    pub fn f64_in(min: f64, max: f64) -> impl Fn(&str) -> Result<f64, String> + Clone {
        move |text| {
            let value: f64 = text
                .trim()
                .parse()
                .map_err(|_| format!("{text:?} is not a number"))?;
            if value.is_finite() && (min..=max).contains(&value) {
                Ok(value)
            } else {
                Err(format!("{} is outside [{min}, {max}]", text.trim()))
            }
        }
    }

    /// A finite `f64` in `(min, max]` (for quantities that must be positive).
    pub fn f64_above(min: f64, max: f64) -> impl Fn(&str) -> Result<f64, String> + Clone {
        move |text| match f64_in(min, max)(text) {
            Ok(value) if value > min => Ok(value),
            _ => Err(format!("{} is outside ({min}, {max}]", text.trim())),
        }
    }

    /// An integer in `[min, max]`.
    pub fn int_in<T>(min: T, max: T) -> impl Fn(&str) -> Result<T, String> + Clone
    where
        T: FromStr + PartialOrd + Display + Copy + Send + Sync + 'static,
    {
        move |text| {
            let value: T = text
                .trim()
                .parse()
                .map_err(|_| format!("{text:?} is not a whole number in [{min}, {max}]"))?;
            if min <= value && value <= max {
                Ok(value)
            } else {
                Err(format!("{} is outside [{min}, {max}]", text.trim()))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_parsers_reject_non_finite_and_out_of_range_values() {
        let f = range::f64_in(-1.0, 1.0);
        assert_eq!(f("0.5"), Ok(0.5));
        assert_eq!(f("-1"), Ok(-1.0));
        for bad in ["1.0001", "nan", "inf", "-inf", "1e300", "x", ""] {
            assert!(f(bad).is_err(), "{bad}");
        }
        let p = range::f64_above(0.0, 10.0);
        assert!(p("0").is_err());
        assert_eq!(p("10"), Ok(10.0));
        let n = range::int_in(4usize, 2000);
        assert_eq!(n("40"), Ok(40));
        for bad in ["3", "2001", "-1", "1e3", "100000"] {
            assert!(n(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn a_namespace_must_fit_every_service_name_iceoryx2_can_hold() {
        let longest = "n".repeat(crate::service::ServiceNames::MAX_NAMESPACE_BYTES);
        let names = crate::service::ServiceNames::new(&namespace(&longest).expect("fits"));
        for name in [names.samples(), names.results()] {
            iceoryx2::prelude::ServiceName::new(&name).expect("iceoryx2 takes the longest name");
        }
        // One byte more and iceoryx2 refuses a name: the limit is the tightest, not just safe.
        let over = crate::service::ServiceNames::new(&format!("{longest}n"));
        assert!(iceoryx2::prelude::ServiceName::new(&over.samples()).is_err());
        assert!(namespace(&format!("{longest}n")).is_err());
        assert!(namespace("").is_err());
        assert!(namespace("//").is_err());
        assert_eq!(
            namespace("lateral-line/test-1"),
            Ok("lateral-line/test-1".into())
        );
    }

    #[test]
    fn a_namespace_is_printable_ascii_that_iceoryx2_takes() {
        // Every printable ASCII byte is a service name iceoryx2 accepts.
        let printable: String = (b' '..=b'~').map(char::from).collect();
        let ns = namespace(&printable).expect("printable ASCII");
        iceoryx2::prelude::ServiceName::new(&crate::service::ServiceNames::new(&ns).samples())
            .expect("iceoryx2 takes printable ASCII");
        // What iceoryx2 refuses (non-ASCII, its own prefix) and what would break a line.
        for bad in [
            "\u{e9}",
            "\u{1f41f} fish",
            "a\nb",
            "tab\there",
            "del\u{7f}",
            "iox2://x",
        ] {
            let err = namespace(bad).expect_err(bad);
            assert!(!err.contains('\n'), "{err:?}");
        }
        assert!(iceoryx2::prelude::ServiceName::new("\u{e9}/samples").is_err());
        assert!(iceoryx2::prelude::ServiceName::new("iox2://x/samples").is_err());
    }

    #[test]
    fn usage_errors_are_found_anywhere_in_the_chain() {
        let bad = anyhow::Error::new(BadArgument("--panels must be even".into()));
        assert!(is_usage_error(&bad.context("building the body")));
        let as_context = anyhow::anyhow!("--tests 7 is not a multiple of 5")
            .context(BadArgument("invalid settings".into()));
        assert!(is_usage_error(&as_context));
        let busy = anyhow::Error::new(crate::service::IpcError::PublisherBusy("x".into()));
        assert!(is_usage_error(&busy));
        assert!(!is_usage_error(&anyhow::anyhow!("simulation failed")));
    }
}

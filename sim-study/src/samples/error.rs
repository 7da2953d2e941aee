//! Why wakes could not be simulated into samples, or samples into a library file.

use classifier_core::WakeLabel;
use classifier_core::library::{EncodeError, TableError};
use sim_physics::signal::SignalError;

/// Why a library could not be built.
#[derive(Debug)]
pub enum BuildError {
    /// The simulator rejected a wake or its configuration.
    Signal(SignalError),
    /// A realization does not have `WINDOW_LEN` samples (the sensor model is misconfigured).
    WindowLength {
        /// Samples expected.
        expected: usize,
        /// Samples found.
        found: usize,
    },
    /// Too many draws of one label failed simulation or feature extraction to fill the library.
    TooManyFailures {
        /// The label.
        label: WakeLabel,
        /// Usable wakes found.
        usable: usize,
        /// Draws tried.
        tried: usize,
    },
    /// classifier-core refused the assembled table.
    Table(TableError),
    /// classifier-core could not encode the table.
    Encode(EncodeError),
    /// Writing a file failed.
    Io(std::io::Error),
}

impl std::fmt::Display for BuildError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BuildError::Signal(_) => f.write_str("simulating a wake failed"),
            BuildError::WindowLength { expected, found } => {
                write!(
                    f,
                    "a realization has {found} samples, the classifier needs {expected}"
                )
            }
            BuildError::TooManyFailures {
                label,
                usable,
                tried,
            } => write!(
                f,
                "only {usable} of {tried} {label} wakes gave a usable spectrum fit; cannot fill the library"
            ),
            BuildError::Table(_) => f.write_str("classifier-core rejected the library table"),
            BuildError::Encode(_) => f.write_str("encoding the library failed"),
            BuildError::Io(_) => f.write_str("writing failed"),
        }
    }
}

impl std::error::Error for BuildError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            BuildError::Signal(e) => Some(e),
            BuildError::Table(e) => Some(e),
            BuildError::Encode(e) => Some(e),
            BuildError::Io(e) => Some(e),
            _ => None,
        }
    }
}

impl From<SignalError> for BuildError {
    fn from(e: SignalError) -> Self {
        BuildError::Signal(e)
    }
}

impl From<std::io::Error> for BuildError {
    fn from(e: std::io::Error) -> Self {
        BuildError::Io(e)
    }
}

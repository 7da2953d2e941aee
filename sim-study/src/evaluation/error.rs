//! Why an evaluation could not run.

use classifier_core::classify::ClassifyError;
use classifier_core::library::TableError;

use crate::samples::error::BuildError;

/// Why an evaluation could not run.
#[derive(Debug)]
pub enum EvalError {
    /// The requested table is malformed (sizes not multiples of 5, k out of range, ...).
    Config(String),
    /// Simulating or extracting features failed.
    Build(BuildError),
    /// classifier-core refused a library subset.
    Table(TableError),
    /// classifier-core failed to classify a test wake for a reason other than its features.
    Classify(ClassifyError),
}

impl std::fmt::Display for EvalError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EvalError::Config(m) => write!(f, "{m}"),
            EvalError::Build(_) => f.write_str("building the study's wakes failed"),
            EvalError::Table(_) => f.write_str("classifier-core rejected a library subset"),
            EvalError::Classify(_) => f.write_str("classification failed"),
        }
    }
}

impl std::error::Error for EvalError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            EvalError::Build(e) => Some(e),
            EvalError::Table(e) => Some(e),
            EvalError::Classify(e) => Some(e),
            EvalError::Config(_) => None,
        }
    }
}

impl From<BuildError> for EvalError {
    fn from(e: BuildError) -> Self {
        EvalError::Build(e)
    }
}

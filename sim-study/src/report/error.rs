//! Why a report could not be written.

/// Why a report could not be written.
#[derive(Debug)]
pub enum ReportError {
    /// Creating the directory or writing a file failed.
    Io(std::io::Error),
    /// plotters failed to draw or encode a figure.
    Plot(String),
    /// Simulation or classification of an example wake failed: what was being prepared, and why.
    Pipeline {
        /// The figure data being prepared.
        what: String,
        /// The underlying failure, if it is an error of its own.
        source: Option<Box<dyn std::error::Error + Send + Sync>>,
    },
}

impl std::fmt::Display for ReportError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReportError::Io(_) => f.write_str("writing the report failed"),
            ReportError::Plot(e) => write!(f, "drawing a figure failed: {e}"),
            ReportError::Pipeline { what, .. } => write!(f, "preparing {what} failed"),
        }
    }
}

impl std::error::Error for ReportError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ReportError::Io(e) => Some(e),
            ReportError::Pipeline {
                source: Some(e), ..
            } => Some(e.as_ref()),
            _ => None,
        }
    }
}

impl From<std::io::Error> for ReportError {
    fn from(e: std::io::Error) -> Self {
        ReportError::Io(e)
    }
}

/// Wraps a failure while preparing `what` into a [`ReportError::Pipeline`] that keeps it as source.
pub(crate) fn pipe<E>(what: impl std::fmt::Display) -> impl Fn(E) -> ReportError
where
    E: std::error::Error + Send + Sync + 'static,
{
    let what = what.to_string();
    move |e| ReportError::Pipeline {
        what: what.clone(),
        source: Some(Box::new(e)),
    }
}

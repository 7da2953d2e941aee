//! The paper's figures as PNG (plotters), written by `sim-publisher report --out DIR` with a
//! `README.md` that embeds them.

pub mod contour;
pub mod palette;
pub mod plot;

/// Why a report could not be written.
#[derive(Debug)]
pub enum ReportError {
    /// Creating the directory or writing a file failed.
    Io(std::io::Error),
    /// plotters failed to draw or encode a figure.
    Plot(String),
    /// Simulation or classification of an example wake failed.
    Pipeline(String),
}

impl std::fmt::Display for ReportError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReportError::Io(e) => write!(f, "writing the report failed: {e}"),
            ReportError::Plot(e) => write!(f, "drawing a figure failed: {e}"),
            ReportError::Pipeline(e) => write!(f, "preparing a figure's data failed: {e}"),
        }
    }
}

impl std::error::Error for ReportError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ReportError::Io(e) => Some(e),
            _ => None,
        }
    }
}

impl From<std::io::Error> for ReportError {
    fn from(e: std::io::Error) -> Self {
        ReportError::Io(e)
    }
}

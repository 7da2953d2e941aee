//! One module per subcommand. Each exposes `Args` (clap) and `run(Args) -> anyhow::Result<()>`.

pub mod body;
pub mod build_library;
pub mod dataset;
pub mod evaluate;
pub mod limits;
pub mod regime;
pub mod report;
pub mod signal;
pub mod stream;

/// clap value parser: a finite number.
pub fn parse_finite(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{s} must be finite"))
    }
}

/// clap value parser: a number in [0, 1] (a sensor position x/c).
pub fn parse_unit_interval(s: &str) -> Result<f64, String> {
    let v = parse_finite(s)?;
    if (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{s} must be in [0, 1]"))
    }
}

//! Reading one window from CSV text with header `t,u` (as `sim-publisher signal` writes it).
//!
//! `classifier file` and the firmware's build script both parse through [`parse_window`], so a
//! CSV file becomes the same `f32` bits wherever it is classified: `u` goes through
//! `str::parse::<f32>` (correctly rounded, accepts `NaN` and `inf`, which the classifier then
//! reports as non-finite samples), `t` through `str::parse::<f64>` only to check the sample
//! interval.

use crate::config::{DT, DT_TOLERANCE, WINDOW_LEN};

/// Why CSV text is not a window. Line numbers count from 1, blank lines included.
#[derive(Clone, Debug, PartialEq)]
pub enum CsvError {
    /// No non-blank line.
    Empty,
    /// The first non-blank line is not `t,u`.
    Header,
    /// A row without a comma.
    Columns {
        /// Line number.
        line: usize,
    },
    /// `t` is not a number.
    BadT {
        /// Line number.
        line: usize,
        /// The parser's reason.
        source: core::num::ParseFloatError,
    },
    /// `u` is not a number.
    BadU {
        /// Line number.
        line: usize,
        /// The parser's reason.
        source: core::num::ParseFloatError,
    },
    /// More rows than a window holds.
    TooMany,
    /// Fewer rows than a window holds.
    TooFew {
        /// Rows read.
        rows: usize,
    },
    /// One step `t[i] - t[i-1]` is not `DT`.
    Step {
        /// Line number.
        line: usize,
        /// The step.
        step: f64,
    },
    /// The mean step over the window is not `DT`.
    MeanStep {
        /// The mean step.
        mean: f64,
    },
}

impl core::fmt::Display for CsvError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            CsvError::Empty => f.write_str("empty file"),
            CsvError::Header => f.write_str("header is not \"t,u\""),
            CsvError::Columns { line } => write!(f, "line {line}: expected two columns"),
            CsvError::BadT { line, .. } => write!(f, "line {line}: bad t"),
            CsvError::BadU { line, .. } => write!(f, "line {line}: bad u"),
            CsvError::TooMany => write!(
                f,
                "more than {WINDOW_LEN} samples; a window is exactly {WINDOW_LEN}"
            ),
            CsvError::TooFew { rows } => {
                write!(f, "{rows} samples; a window is exactly {WINDOW_LEN}")
            }
            CsvError::Step { line, step } => write!(
                f,
                "line {line}: sample interval {step} differs from dt = {DT} (wrong sample rate)"
            ),
            CsvError::MeanStep { mean } => write!(
                f,
                "mean sample interval {mean} differs from dt = {DT} (wrong sample rate)"
            ),
        }
    }
}

impl core::error::Error for CsvError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            CsvError::BadT { source, .. } | CsvError::BadU { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Parses `t,u` rows of `text` into `out`: exactly `WINDOW_LEN` rows, every step and the mean
/// step within the tolerance of `DT`. On error `out` holds whatever was read.
pub fn parse_window(text: &str, out: &mut [f32; WINDOW_LEN]) -> Result<(), CsvError> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or(CsvError::Empty)?;
    let mut columns = header.split(',').map(str::trim);
    if (columns.next(), columns.next(), columns.next()) != (Some("t"), Some("u"), None) {
        return Err(CsvError::Header);
    }
    let dt = DT as f64;
    let (mut first_t, mut prev_t, mut n) = (0.0f64, 0.0f64, 0usize);
    for (index, row) in lines {
        let line = index + 1;
        let (t, u) = row.split_once(',').ok_or(CsvError::Columns { line })?;
        let t: f64 = t
            .trim()
            .parse()
            .map_err(|source| CsvError::BadT { line, source })?;
        let u: f32 = u
            .trim()
            .parse()
            .map_err(|source| CsvError::BadU { line, source })?;
        let Some(slot) = out.get_mut(n) else {
            return Err(CsvError::TooMany);
        };
        if n == 0 {
            first_t = t;
        } else {
            let step = t - prev_t;
            if (step - dt).abs() > DT_TOLERANCE as f64 * dt * 10.0 {
                return Err(CsvError::Step { line, step });
            }
        }
        prev_t = t;
        *slot = u;
        n += 1;
    }
    if n != WINDOW_LEN {
        return Err(CsvError::TooFew { rows: n });
    }
    let mean = (prev_t - first_t) / (WINDOW_LEN - 1) as f64;
    if (mean - dt).abs() > DT_TOLERANCE as f64 * dt {
        return Err(CsvError::MeanStep { mean });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn csv(n: usize, dt: f64) -> String {
        let mut s = String::from("t,u\n");
        for i in 0..n {
            s.push_str(&format!("{},{}\n", i as f64 * dt, (i as f64 * 0.1).sin()));
        }
        s
    }

    #[test]
    fn parses_a_window_and_rejects_bad_shapes() {
        let mut w = [0.0f32; WINDOW_LEN];
        parse_window(&csv(WINDOW_LEN, 0.01), &mut w).unwrap();
        assert_eq!(w[1], 0.1f64.sin() as f32);
        assert_eq!(
            parse_window(&csv(WINDOW_LEN - 1, 0.01), &mut w),
            Err(CsvError::TooFew {
                rows: WINDOW_LEN - 1
            })
        );
        assert_eq!(
            parse_window(&csv(WINDOW_LEN + 1, 0.01), &mut w),
            Err(CsvError::TooMany)
        );
        let err = parse_window(&csv(WINDOW_LEN, 0.02), &mut w).unwrap_err();
        assert!(matches!(err, CsvError::Step { line: 3, .. }), "{err:?}");
        assert!(err.to_string().contains("wrong sample rate"), "{err}");
        assert_eq!(parse_window("x,y\n1,2\n", &mut w), Err(CsvError::Header));
        assert_eq!(parse_window("t,u,v\n", &mut w), Err(CsvError::Header));
        assert_eq!(parse_window("\n \n", &mut w), Err(CsvError::Empty));
        assert!(matches!(
            parse_window("t,u\n0,x\n", &mut w),
            Err(CsvError::BadU { line: 2, .. })
        ));
        assert_eq!(
            parse_window("t,u\n0\n", &mut w),
            Err(CsvError::Columns { line: 2 })
        );
    }

    #[test]
    fn samples_are_the_correctly_rounded_f32_of_the_text() {
        // 0.1 is not an f32; the nearest one is 0x3dcccccd. A double rounding through f64 would
        // give the same here, so also a value where it differs: 1 + 2^-24 + 2^-60 rounds up to
        // 1 + 2^-23 directly, but to 1.0 via f64 (1 + 2^-24 exactly, a tie, then to even).
        let mut text = String::from("t,u\n0,0.1\n");
        text.push_str("0.01,1.000000059604644776257986737988403547205962240695953369140625\n");
        for i in 2..WINDOW_LEN {
            text.push_str(&format!("{},0\n", i as f64 * 0.01));
        }
        let mut w = [0.0f32; WINDOW_LEN];
        parse_window(&text, &mut w).unwrap();
        assert_eq!(w[0].to_bits(), 0x3dcc_cccd);
        assert_eq!(w[1].to_bits(), 0x3f80_0001);
    }
}

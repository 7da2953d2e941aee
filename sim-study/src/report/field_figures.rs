//! The field envelope's figures: accuracy against distance, strength and SNR, the fixed-SNR
//! sweep, and the ROC of the `unknown` rule.

use std::path::Path;

use plotters::prelude::SeriesLabelPosition;

use super::error::ReportError;
use super::palette::{HIGHLIGHT, SEPARATRIX};
use super::plot::{Mark, Series, XyPlot, write_grid, write_single};
use crate::evaluation::envelope::{EnvelopeStudy, ParamBin};
use crate::evaluation::rejection::RejectionStudy;
use crate::statistics::Interval;

/// Points, Wilson bars and a line through `(x, accuracy, interval)`.
fn accuracy_series(name: &str, points: &[(f64, f64, Interval)]) -> Vec<Series> {
    let line: Vec<(f64, f64)> = points.iter().map(|p| (p.0, 100.0 * p.1)).collect();
    let bars: Vec<(f64, f64)> = points
        .iter()
        .flat_map(|p| [(p.0, 100.0 * p.2.lo), (p.0, 100.0 * p.2.hi)])
        .collect();
    vec![
        Series::line(name, SEPARATRIX, line.clone()),
        Series::dots("", SEPARATRIX, 5, line),
        Series::line("", SEPARATRIX, bars).with_mark(Mark::Segments(2)),
    ]
}

fn bin_panel(title: &str, x_label: &str, bins: &[ParamBin]) -> XyPlot {
    let points: Vec<(f64, f64, Interval)> = bins
        .iter()
        .filter(|b| b.total > 0)
        .map(|b| (0.5 * (b.from + b.to), b.accuracy, b.ci95))
        .collect();
    XyPlot {
        title: title.into(),
        x_label: x_label.into(),
        y_label: "accuracy (%), Wilson 95% bars".into(),
        y_range: Some((50.0, 101.0)),
        series: accuracy_series("field test wakes", &points),
        legend: None,
        ..Default::default()
    }
}

/// Accuracy against h, |Gamma|, S and SNR (one panel each) and the SNR sweep.
pub fn envelope_accuracy(
    path_bins: &Path,
    path_sweep: &Path,
    e: &EnvelopeStudy,
) -> Result<(String, String), ReportError> {
    let panels = [
        bin_panel("by closest-vortex distance", "h / L", &e.by_h),
        bin_panel("2S wakes by strength", "|Gamma|", &e.by_gamma),
        bin_panel("2P wakes by strength", "S", &e.by_strength),
        bin_panel("by sensor SNR", "SNR (dB)", &e.by_snr),
    ];
    write_grid(
        path_bins,
        "Field envelope: accuracy against the wake's distance, strength and noise",
        2,
        2,
        (700, 480),
        &panels,
    )?;
    let points: Vec<(f64, f64, Interval)> = e
        .snr_sweep
        .iter()
        .map(|p| (p.snr_db, p.accuracy, p.ci95))
        .collect();
    let sweep = XyPlot {
        title: "Every field test wake re-noised at a fixed SNR".into(),
        x_label: "SNR (dB)".into(),
        y_label: "accuracy (%), Wilson 95% bars".into(),
        y_range: Some((50.0, 101.0)),
        series: accuracy_series("field library", &points),
        legend: Some(SeriesLabelPosition::LowerRight),
        ..Default::default()
    };
    write_single(path_sweep, &sweep)?;
    Ok((
        "Five-way accuracy of the field library (default setting) in bins of the test wake's \
         closest-vortex distance h, its strength (2S `|Gamma|`, 2P `S`) and its SNR; bars are \
         Wilson 95% intervals. Unknown answers count as wrong."
            .into(),
        "The same test wakes with their noise replaced by white noise at 30, 20, 10, 5 and 0 dB."
            .into(),
    ))
}

/// The ROC of the nearest-distance rejection rule, with the library's operating point.
pub fn roc(path: &Path, r: &RejectionStudy) -> Result<String, ReportError> {
    let curve: Vec<(f64, f64)> = r
        .roc
        .iter()
        .map(|p| (100.0 * p.wakes_rejected, 100.0 * p.non_wakes_rejected))
        .collect();
    let frac = |a: usize, b: usize| {
        if b == 0 {
            0.0
        } else {
            100.0 * a as f64 / b as f64
        }
    };
    let point = (
        frac(r.wakes_rejected, r.wakes),
        frac(r.non_wakes_rejected, r.non_wakes),
    );
    let plot = XyPlot {
        title: "Rejection rule: non-wake inputs against field test wakes answered unknown".into(),
        x_label: "field test wakes answered unknown (%)".into(),
        y_label: "non-wake inputs answered unknown (%)".into(),
        x_range: Some((0.0, 20.0)),
        y_range: Some((0.0, 101.0)),
        series: vec![
            Series::line(
                "nearest distance > threshold (envelope gate as shipped)",
                SEPARATRIX,
                curve,
            ),
            Series::dots(
                format!("library's threshold {:.2}", r.reject_distance),
                HIGHLIGHT,
                7,
                vec![point],
            ),
        ],
        legend: Some(SeriesLabelPosition::LowerRight),
        ..Default::default()
    };
    write_single(path, &plot)?;
    Ok(format!(
        "Each point is one rejection distance: the share of field test wakes (x) and of non-wake \
         inputs (y; noise, tones, chirps, drifts, random walks, x1000 wakes, square waves, spikes) \
         whose nearest library entry is further or whose amplitude is steadier than the envelope \
         threshold of the class they were voted (the library's, kept fixed along the curve). The \
         library's own distance ({:.3}, calibrated on the library's leave-one-out distances) \
         rejects {:.1}% of the wakes and {:.1}% of the non-wakes.",
        r.reject_distance, point.0, point.1
    ))
}

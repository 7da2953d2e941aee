//! The picture `inspector` draws for a lateral line, for a few test wakes: the body, the true
//! closest-vortex track of the wake and the one the committed array library estimates (side,
//! distance h and yaw, the h interval as two thin tracks).
//!
//! Which wakes: the first 20 test wakes of the array study (seed
//! [`crate::array::seeds::TEST`], 4 per label) sorted by h, the four closest: chosen by where
//! they are, not by how they were classified.

use std::path::Path;

use classifier_core::array::{HostArrayScratch, WakeSide, classify_array};
use plotters::prelude::{RGBColor, SeriesLabelPosition};

use super::array::ArrayFigure;
use super::error::{ReportError, pipe};
use super::plot::{Mark, Note, Series, XyPlot, write_grid};
use crate::array::wakes::simulate;
use crate::progress::Progress;
use sim_physics::array::ChannelList;
use sim_physics::signal::SensorConfig;

const TRUE_COLOUR: RGBColor = RGBColor(0, 140, 60);
const ESTIMATE_COLOUR: RGBColor = RGBColor(230, 120, 0);
const INTERVAL_COLOUR: RGBColor = RGBColor(245, 190, 130);

/// The closest-vortex track at distance `h` (chords), yaw `yaw_deg`, on `side`, between
/// wake-frame `x = -1.5` and `x = 2.5` (conventions §10: `y = -h` in the wake's frame, mirrored
/// above, rotated about the mid-chord point).
fn track(h: f64, yaw_deg: f64, side: WakeSide) -> Vec<(f64, f64)> {
    let y = if side == WakeSide::Above { h } else { -h };
    let (s, c) = yaw_deg.to_radians().sin_cos();
    [-1.5, 2.5]
        .into_iter()
        .map(|x: f64| {
            let dx = x - 0.5;
            (0.5 + c * dx - s * y, c * y + s * dx)
        })
        .collect()
}

/// The NACA 0020 outline (conventions §2), closed.
fn outline() -> Vec<(f64, f64)> {
    let yt = |x: f64| {
        1.0 * (0.2969 * x.sqrt() - 0.1260 * x - 0.3516 * x * x + 0.2843 * x.powi(3)
            - 0.1036 * x.powi(4))
    };
    let xs: Vec<f64> = (0..=60)
        .map(|i| (1.0 - (std::f64::consts::PI * f64::from(i) / 60.0).cos()) / 2.0)
        .collect();
    let mut points: Vec<(f64, f64)> = xs.iter().map(|&x| (x, yt(x))).collect();
    points.extend(xs.iter().rev().map(|&x| (x, -yt(x))));
    points
}

/// Writes `array_estimates.png` into `dir`.
pub fn figure(dir: &Path) -> Result<ArrayFigure, ReportError> {
    let table = classifier_core::array::default::lateral_line()
        .map_err(|e| ReportError::Plot(format!("the committed array library: {e}")))?;
    let config = SensorConfig::default();
    let list = ChannelList::lateral_line();
    let mut wakes = simulate(
        &config,
        &list,
        4,
        crate::array::seeds::TEST,
        &Progress::shown(false),
    )
    .map_err(pipe("the test wakes of the estimate figure"))?;
    wakes.sort_by(|a, b| a.target.h.total_cmp(&b.target.h));
    let mut scratch = HostArrayScratch::new();
    let mut panels = Vec::new();
    for w in wakes.iter().take(4) {
        let t = w.target;
        let mut series = vec![
            Series::line("NACA 0020", RGBColor(0, 0, 0), outline()),
            Series::line(
                "true track",
                TRUE_COLOUR,
                track(f64::from(t.h), f64::from(t.yaw_deg), t.side),
            ),
        ];
        let mut notes = Vec::new();
        let answer = match classify_array(&table, &w.windows, &mut scratch) {
            Ok(c) => {
                for h in [c.h.lo, c.h.hi] {
                    series.push(
                        Series::line(
                            "",
                            INTERVAL_COLOUR,
                            track(f64::from(h), f64::from(c.yaw.value), c.side),
                        )
                        .with_mark(Mark::Line(1)),
                    );
                }
                series.push(Series::line(
                    "estimated track",
                    ESTIMATE_COLOUR,
                    track(f64::from(c.h.value), f64::from(c.yaw.value), c.side),
                ));
                format!(
                    "estimate: {} (voted {} {}/{}), {}, h {:.2} [{:.2}, {:.2}], yaw {:.0} [{:.0}, {:.0}] deg",
                    c.answer_name(),
                    c.voted.name(),
                    c.votes,
                    c.k,
                    c.side.name(),
                    c.h.value,
                    c.h.lo,
                    c.h.hi,
                    c.yaw.value,
                    c.yaw.lo,
                    c.yaw.hi
                )
            }
            Err(e) => format!("no estimate: {e}"),
        };
        notes.push(Note {
            at: (-0.9, -1.05),
            text: answer,
            colour: ESTIMATE_COLOUR,
        });
        panels.push(XyPlot {
            title: format!(
                "true {} {}, h {:.2}, yaw {:.0} deg, {:.0} dB",
                t.label.name(),
                t.side.name(),
                t.h,
                t.yaw_deg,
                w.snr_db
            ),
            x_label: "x (c)".into(),
            y_label: "y (c)".into(),
            x_range: Some((-1.0, 2.0)),
            y_range: Some((-1.2, 1.2)),
            series,
            notes,
            legend: Some(SeriesLabelPosition::UpperRight),
        });
    }
    let file = "array_estimates.png";
    write_grid(
        &dir.join(file),
        "Where the wake is: the lateral line's estimate against the truth",
        2,
        2,
        (700, 560),
        &panels,
    )?;
    Ok((
        file.into(),
        "Estimated wake against the true one".into(),
        "What `inspector` draws for a lateral line, for the four closest of the first 20 array \
         test wakes (seed 3901): the NACA 0020, the true closest-vortex track (green) and the \
         track the committed array library estimates from the 10 channels (orange: side, h and \
         yaw; the thin tracks are the ends of the nominal 90% interval of h). The line under \
         each panel is the answer: `unknown` when the library cannot stand behind the vote, \
         whose label it still names."
            .into(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_track_passes_at_h_from_mid_chord_on_its_side() {
        for (h, yaw, side) in [(0.3, 0.0, WakeSide::Below), (0.6, 15.0, WakeSide::Above)] {
            let p = track(h, yaw, side);
            let ((x1, y1), (x2, y2)) = (p[0], p[1]);
            let (dx, dy) = (x2 - x1, y2 - y1);
            let dist = ((x1 - 0.5) * dy - y1 * dx).abs() / dx.hypot(dy);
            assert!((dist - h).abs() < 1e-12);
            assert!((dy.atan2(dx).to_degrees() - yaw).abs() < 1e-9);
        }
        // Closed, 20% thick.
        let o = outline();
        let top = o.iter().map(|p| p.1).fold(0.0, f64::max);
        assert!((top - 0.100).abs() < 5e-4, "{top}");
    }
}

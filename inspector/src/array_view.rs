//! The terminal UI's view of a lateral line: a heat map of every channel over the last window
//! (one row per channel, time to the right, each row scaled to its own peak), and the body
//! (NACA 0020 outline, chord units, mid-chord point at x = 0.5) with the wake's closest-vortex
//! track as estimated (its distance interval as two dim tracks) next to the true one.
//!
//! Geometry as in the conventions (§10): the track is `y = -h` in the wake's own frame (side
//! `above` mirrors it to `y = +h`), rotated by the yaw about the mid-chord point; h is in units
//! of the strip period L, which is one chord.

use classifier_core::config::ARRAY_MAX_CHANNELS;
use pipeline::ArrayEstimate;
use pipeline::array::side_name;
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{Canvas, Context, Line as CanvasLine, Points};
use ratatui::widgets::{Block, Paragraph};

use crate::stats::{Stats, label_name};

/// NACA 0020 half thickness at `x` (chord units), conventions §2.
pub fn naca0020_half_thickness(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    5.0 * 0.20
        * (0.2969 * x.sqrt() - 0.1260 * x - 0.3516 * x * x + 0.2843 * x.powi(3)
            - 0.1036 * x.powi(4))
}

/// The closest-vortex track of a wake at distance `h` (chords), yaw `yaw_deg`, on `above` or
/// below: its two ends at wake-frame `x = x0` and `x = x1` (body frame).
pub fn track(h: f64, yaw_deg: f64, above: bool, x0: f64, x1: f64) -> [(f64, f64); 2] {
    let y = if above { h } else { -h };
    let (s, c) = yaw_deg.to_radians().sin_cos();
    [x0, x1].map(|x| {
        let (dx, dy) = (x - 0.5, y);
        (0.5 + c * dx - s * dy, c * dy + s * dx)
    })
}

/// The heat map of the channels: one row each, the window's frames binned into the columns.
pub fn render_heat(frame: &mut Frame, area: Rect, stats: &Stats) {
    let array = &stats.array;
    let Some((stream, channels)) = array.frames_stream else {
        return;
    };
    let names = array.names(stream);
    let label_width = 18usize;
    let columns = usize::from(area.width.saturating_sub(2)).saturating_sub(label_width + 1);
    let n = array.frames.len();
    let mut lines = Vec::new();
    for c in 0..channels.min(ARRAY_MAX_CHANNELS) {
        // Column means (a bin averages the noise down), scaled to the row's largest.
        let bins: Vec<f32> = (0..columns)
            .map(|col| {
                let (a, b) = (
                    col * n / columns.max(1),
                    ((col + 1) * n / columns.max(1)).max(1),
                );
                let bin = array.frames.range(a.min(n)..b.min(n));
                let (sum, count) = bin.fold((0.0f32, 0u32), |(s, k), f| (s + f[c], k + 1));
                if count > 0 { sum / count as f32 } else { 0.0 }
            })
            .collect();
        let peak = bins
            .iter()
            .map(|x| x.abs())
            .filter(|x| x.is_finite())
            .fold(1e-12f32, f32::max);
        let name = names
            .and_then(|n| n.get(c).cloned())
            .unwrap_or_else(|| format!("channel {c}"));
        let mut spans = vec![Span::raw(format!("{name:<label_width$.label_width$} "))];
        for value in bins {
            spans.push(Span::styled(
                " ",
                Style::default().bg(diverging(value / peak)),
            ));
        }
        lines.push(Line::from(spans));
    }
    let title = format!(
        " channels, last {} frames (blue < 0 < red, each row to its own peak) ",
        n
    );
    frame.render_widget(
        Paragraph::new(lines).block(Block::bordered().title(title)),
        area,
    );
}

/// Blue (-1) through white (0) to red (+1); NaN grey.
fn diverging(x: f32) -> Color {
    if !x.is_finite() {
        return Color::Rgb(90, 90, 90);
    }
    let x = x.clamp(-1.0, 1.0);
    let fade = |t: f32| (255.0 * (1.0 - t)) as u8;
    if x >= 0.0 {
        Color::Rgb(255, fade(x), fade(x))
    } else {
        Color::Rgb(fade(-x), fade(-x), 255)
    }
}

/// Draws the body outline.
fn draw_body(ctx: &mut Context) {
    const STEPS: usize = 40;
    let xs: Vec<f64> = (0..=STEPS)
        .map(|i| (1.0 - (std::f64::consts::PI * i as f64 / STEPS as f64).cos()) / 2.0)
        .collect();
    for sign in [1.0, -1.0] {
        for w in xs.windows(2) {
            ctx.draw(&CanvasLine {
                x1: w[0],
                y1: sign * naca0020_half_thickness(w[0]),
                x2: w[1],
                y2: sign * naca0020_half_thickness(w[1]),
                color: Color::White,
            });
        }
    }
}

/// Draws one track with vortex marks every half period.
fn draw_track(ctx: &mut Context, h: f64, yaw: f64, above: bool, color: Color, marks: bool) {
    let [(x1, y1), (x2, y2)] = track(h, yaw, above, -1.0, 2.0);
    ctx.draw(&CanvasLine {
        x1,
        y1,
        x2,
        y2,
        color,
    });
    if marks {
        let coords: Vec<(f64, f64)> = (0..7)
            .map(|i| track(h, yaw, above, -1.0 + 0.5 * i as f64, 0.0)[0])
            .collect();
        ctx.draw(&Points {
            coords: &coords,
            color,
        });
    }
}

/// Whether the latest result was answered `unknown`.
fn unknown(stats: &Stats) -> bool {
    stats
        .last
        .as_ref()
        .is_some_and(|r| r.status & pipeline::status::UNKNOWN != 0)
}

/// The estimated track's colour: yellow for a classified window; grey for one answered
/// `unknown`, whose estimates are still drawn (where the wake is may hold when its regime is
/// undecided) but not vouched for (their 90% coverage is measured on answered windows).
fn estimate_color(stats: &Stats) -> Color {
    if unknown(stats) {
        Color::Gray
    } else {
        Color::Yellow
    }
}

/// The body with the estimated wake (yellow, grey when not classified; its h interval dim)
/// and the true one (green).
pub fn render_body(frame: &mut Frame, area: Rect, stats: &Stats) {
    let Some(e) = stats.array.last.as_ref() else {
        frame.render_widget(
            Paragraph::new("waiting for an array window ...")
                .block(Block::bordered().title(" where the wake is ")),
            area,
        );
        return;
    };
    let estimated = e.is_estimated();
    let above = e.side == classifier_core::array::WakeSide::Above as u8;
    let truth_known = e.truth_h.is_finite() && e.truth_yaw.is_finite();
    let truth_above = e.truth_side == classifier_core::array::WakeSide::Above as u8;
    let color = estimate_color(stats);
    let canvas = Canvas::default()
        .block({
            let (estimate, truth) = titles(e, stats);
            Block::bordered().title(estimate).title_bottom(truth)
        })
        .marker(Marker::Braille)
        .x_bounds([-0.6, 1.6])
        .y_bounds([-1.2, 1.2])
        .paint(move |ctx| {
            draw_body(ctx);
            if truth_known {
                let (h, yaw) = (f64::from(e.truth_h), f64::from(e.truth_yaw));
                draw_track(ctx, h, yaw, truth_above, Color::Green, true);
            }
            if estimated {
                let yaw = f64::from(e.yaw.value);
                for h in [e.h.lo, e.h.hi] {
                    if h.is_finite() {
                        draw_track(ctx, f64::from(h), yaw, above, Color::DarkGray, false);
                    }
                }
                draw_track(ctx, f64::from(e.h.value), yaw, above, color, true);
            }
        });
    frame.render_widget(canvas, area);
}

/// The drawing's titles: the answer and estimates on top (the estimate's colour), the truth
/// below (green), after a note when the window was not classified.
fn titles(e: &ArrayEstimate, stats: &Stats) -> (Line<'static>, Line<'static>) {
    let answer = match stats.last.as_ref() {
        None => "-".to_string(),
        Some(_) if unknown(stats) => "unknown".to_string(),
        Some(r) => label_name(r.label).to_string(),
    };
    // `-` for a bound that is not a number: a title never shows NaN.
    let num = |x: f32, digits: usize| {
        if x.is_finite() {
            format!("{x:.digits$}")
        } else {
            "-".to_string()
        }
    };
    let estimate = if e.is_estimated() {
        format!(
            " {answer} (voted {}) {} h={} [{},{}] yaw={} [{},{}] ",
            label_name(e.voted),
            side_name(e.side),
            num(e.h.value, 2),
            num(e.h.lo, 2),
            num(e.h.hi, 2),
            num(e.yaw.value, 0),
            num(e.yaw.lo, 0),
            num(e.yaw.hi, 0)
        )
    } else {
        " no estimate ".to_string()
    };
    let mut truth = if e.truth_h.is_finite() {
        format!(
            " true: {} h={} yaw={} ",
            side_name(e.truth_side),
            num(e.truth_h, 2),
            num(e.truth_yaw, 0)
        )
    } else {
        String::new()
    };
    if e.is_estimated() && unknown(stats) {
        truth.insert_str(0, " not classified (estimate grey) ");
    }
    (
        Line::from(Span::styled(
            estimate,
            Style::default().fg(estimate_color(stats)),
        )),
        Line::from(Span::styled(truth, Style::default().fg(Color::Green))),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_outline_is_the_naca_0020() {
        // 20% thick: the half thickness peaks at 0.10 c near x = 0.3 c; closed ends.
        let peak = (0..=1000)
            .map(|i| naca0020_half_thickness(i as f64 / 1000.0))
            .fold(0.0, f64::max);
        assert!((peak - 0.100).abs() < 5e-4, "{peak}");
        assert_eq!(naca0020_half_thickness(0.0), 0.0);
        assert!(naca0020_half_thickness(1.0).abs() < 1e-3);
    }

    #[test]
    fn a_track_is_at_distance_h_from_mid_chord_across_its_yawed_direction() {
        for (h, yaw, above) in [(0.3, 0.0, false), (0.5, 15.0, true), (0.8, -20.0, false)] {
            let [(x1, y1), (x2, y2)] = track(h, yaw, above, -3.0, 4.0);
            // Distance from (0.5, 0) to the line through the two ends.
            let (dx, dy) = (x2 - x1, y2 - y1);
            let dist = ((x1 - 0.5) * dy - y1 * dx).abs() / (dx * dx + dy * dy).sqrt();
            assert!((dist - h).abs() < 1e-12, "{h} {yaw}: {dist}");
            let angle = dy.atan2(dx).to_degrees();
            assert!((angle - yaw).abs() < 1e-9, "{angle}");
            // The side: at mid-chord's foot point the track is above or below the chord.
            let mid = track(h, yaw, above, 0.5, 0.5)[0];
            assert_eq!(mid.1 > 0.0, above, "{mid:?}");
        }
    }
}

//! The terminal UI (ratatui): live U' trace, latest spectrum with its fitted Gaussian (for a
//! lateral line instead: its channels and the body with the wake, [`crate::array_view`]),
//! predicted vs true regime, running accuracy and confusion counts, latency percentiles, gaps.
//!
//! Event loop: the monitor's WaitSet wakes on results, samples and a 50 ms tick; on each tick the
//! keyboard is polled without blocking and the screen is redrawn (at most 20 frames/s).
//! `q`, `Esc` or `Ctrl-C` quit (raw mode turns Ctrl-C into a key, not a signal).

use std::time::Duration;

use classifier_core::WakeLabel;
use classifier_core::config::{DT, WINDOW_LEN};
use pipeline::{ServiceNames, status};
use ratatui::crossterm::event::{self, Event as TermEvent, KeyCode, KeyEventKind, KeyModifiers};
use ratatui::layout::{Constraint, Direction, Layout};
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::{
    Axis, Block, Chart, Dataset, GraphType, LegendPosition, Paragraph, Row, Table,
};
use ratatui::{DefaultTerminal, Frame};

use crate::monitor::{Event, Flow, Monitor};
use crate::stats::{Stats, label_name};
use pipeline::Percentiles;

const TICK: Duration = Duration::from_millis(50);

/// Runs the UI until quit, `max_results`, a signal, or `stop_reason` says so.
pub fn run(
    monitor: &mut Monitor,
    names: &ServiceNames,
    max_results: Option<u64>,
    stop_reason: &mut dyn FnMut() -> Option<String>,
) -> anyhow::Result<()> {
    // The tracker's states, for the timeline (the node publishes them beside its results).
    let track = crate::track::TrackWatch::open(names)?;
    let mut timeline = crate::timeline::Timeline::default();
    let mut terminal = ratatui::try_init()?;
    let mut reason = None;
    let mut draw_error = None;
    let outcome = monitor.run(TICK, |stats, event| {
        match event {
            Event::Result(..) => {
                if max_results.is_some_and(|n| stats.results >= n) {
                    return Flow::Stop;
                }
                return Flow::Continue;
            }
            Event::Tick => {}
        }
        if let Some(why) = stop_reason() {
            reason = Some(why);
            return Flow::Stop;
        }
        while event::poll(Duration::ZERO).unwrap_or(false) {
            if let Ok(TermEvent::Key(key)) = event::read()
                && key.kind == KeyEventKind::Press
                && (matches!(key.code, KeyCode::Char('q') | KeyCode::Esc)
                    || (key.code == KeyCode::Char('c')
                        && key.modifiers.contains(KeyModifiers::CONTROL)))
            {
                reason = Some("quit".to_string());
                return Flow::Stop;
            }
        }
        if let Err(e) = track.drain(|s| timeline.push(s)) {
            reason = Some(format!("the track subscription failed: {e}"));
            return Flow::Stop;
        }
        if let Err(e) = draw(&mut terminal, stats, names, &timeline) {
            draw_error = Some(e);
            return Flow::Stop;
        }
        Flow::Continue
    });
    ratatui::restore();
    if let Some(e) = draw_error {
        return Err(e.into());
    }
    if let Some(why) = reason.filter(|r| r != "quit") {
        eprintln!("inspector: {why}");
    }
    outcome.map(|_| ())
}

fn draw(
    terminal: &mut DefaultTerminal,
    stats: &Stats,
    names: &ServiceNames,
    timeline: &crate::timeline::Timeline,
) -> std::io::Result<()> {
    terminal
        .draw(|frame| render(frame, stats, names, timeline))
        .map(|_| ())
}

fn render(
    frame: &mut Frame,
    stats: &Stats,
    names: &ServiceNames,
    timeline: &crate::timeline::Timeline,
) {
    let rows = Layout::default()
        .direction(Direction::Vertical)
        .constraints([
            Constraint::Length(3),
            Constraint::Percentage(45),
            Constraint::Min(9),
            Constraint::Length(6),
            Constraint::Length(1),
        ])
        .split(frame.area());
    render_header(frame, rows[0], stats, names);
    let charts = Layout::default()
        .direction(Direction::Horizontal)
        .constraints([Constraint::Percentage(55), Constraint::Percentage(45)])
        .split(rows[1]);
    // A lateral line: its channels and where the wake is, instead of one trace and spectrum.
    if stats.array.frames_stream.is_some() {
        crate::array_view::render_heat(frame, charts[0], stats);
        crate::array_view::render_body(frame, charts[1], stats);
    } else {
        render_trace(frame, charts[0], stats);
        render_spectrum(frame, charts[1], stats);
    }
    let bottom = Layout::default()
        .direction(Direction::Horizontal)
        .constraints([Constraint::Percentage(55), Constraint::Percentage(45)])
        .split(rows[2]);
    render_latest(frame, bottom[0], stats);
    render_confusion(frame, bottom[1], stats);
    crate::timeline::render(frame, rows[3], timeline);
    frame.render_widget(
        Paragraph::new("q / Esc / Ctrl-C: quit").style(Style::default().fg(Color::DarkGray)),
        rows[4],
    );
}

fn render_header(
    frame: &mut Frame,
    area: ratatui::layout::Rect,
    stats: &Stats,
    names: &ServiceNames,
) {
    let latency = Percentiles::of(&stats.latencies_ns);
    let accuracy = stats
        .accuracy()
        .map_or("-".to_string(), |a| format!("{:.1}%", 100.0 * a));
    let text = Line::from(vec![
        Span::styled(
            " lateral line ",
            Style::default().add_modifier(Modifier::BOLD),
        ),
        Span::raw(format!("[{}]  ", names.namespace)),
        Span::raw(format!(
            "results {}  accuracy {accuracy} ({} scored)  ",
            stats.results, stats.scored
        )),
        Span::raw(format!(
            "latency p50/p99/max {:.0}/{:.0}/{:.0} us  ",
            latency.p50 as f64 / 1e3,
            latency.p99 as f64 / 1e3,
            latency.max as f64 / 1e3
        )),
        Span::styled(
            format!(
                "lost samples {} results {} lost_windows={}, restarts {}",
                stats.classifier_lost,
                stats.result_gaps.lost,
                stats.window_gaps.lost,
                stats.result_gaps.restarts
            ),
            if stats.classifier_lost + stats.result_gaps.lost + stats.window_gaps.lost > 0 {
                Style::default().fg(Color::Red)
            } else {
                Style::default().fg(Color::Green)
            },
        ),
    ]);
    frame.render_widget(Paragraph::new(text).block(Block::bordered()), area);
}

fn render_trace(frame: &mut Frame, area: ratatui::layout::Rect, stats: &Stats) {
    let n = stats.trace.len().min(WINDOW_LEN);
    let start = stats.trace.len() - n;
    // Min/max decimation to about two points per column keeps peaks visible.
    let columns = usize::from(area.width.max(10)) * 2;
    let step = n.div_ceil(columns).max(1);
    let mut points = Vec::with_capacity(2 * columns);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for chunk_start in (0..n).step_by(step) {
        let chunk = stats
            .trace
            .range(start + chunk_start..start + (chunk_start + step).min(n));
        let (mut cmin, mut cmax) = (f64::INFINITY, f64::NEG_INFINITY);
        for &u in chunk {
            if u.is_finite() {
                cmin = cmin.min(f64::from(u));
                cmax = cmax.max(f64::from(u));
            }
        }
        if cmin.is_finite() {
            let t = chunk_start as f64 * f64::from(DT);
            points.push((t, cmin));
            points.push((t, cmax));
            lo = lo.min(cmin);
            hi = hi.max(cmax);
        }
    }
    if !lo.is_finite() {
        (lo, hi) = (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-6);
    let span = n as f64 * f64::from(DT);
    let chart = Chart::new(vec![
        Dataset::default()
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::default().fg(Color::Cyan))
            .data(&points),
    ])
    .block(Block::bordered().title(" U'(t), last window "))
    .x_axis(
        Axis::default()
            .bounds([0.0, span.max(1.0)])
            .labels(["0".to_string(), format!("{span:.1}")]),
    )
    .y_axis(
        Axis::default()
            .bounds([lo - pad, hi + pad])
            .labels([format!("{:.3}", lo), format!("{:.3}", hi)]),
    );
    frame.render_widget(chart, area);
}

fn render_spectrum(frame: &mut Frame, area: ratatui::layout::Rect, stats: &Stats) {
    let Some(result) = stats.last.as_ref() else {
        frame.render_widget(
            Paragraph::new("waiting for results ...").block(Block::bordered().title(" spectrum ")),
            area,
        );
        return;
    };
    let df = 1.0 / (WINDOW_LEN as f64 * f64::from(result.dt.max(1e-6)));
    let bars: Vec<(f64, f64)> = result
        .spectrum
        .iter()
        .enumerate()
        .map(|(i, &a)| ((i + 1) as f64 * df, f64::from(a)))
        .collect();
    let [mu, a, sigma] = result.fit.map(f64::from);
    let fit: Vec<(f64, f64)> = if a > 0.0 && sigma > 0.0 {
        bars.iter()
            .map(|&(f, _)| (f, a * (-(f - mu).powi(2) / (2.0 * sigma * sigma)).exp()))
            .collect()
    } else {
        Vec::new()
    };
    let top = bars
        .iter()
        .map(|p| p.1)
        .chain(fit.iter().map(|p| p.1))
        .fold(1e-9, f64::max);
    let f_max = bars.last().map_or(5.0, |p| p.0);
    let chart = Chart::new(vec![
        Dataset::default()
            .name("spectrum")
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::default().fg(Color::Yellow))
            .data(&bars),
        Dataset::default()
            .name("Gaussian fit")
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::default().fg(Color::Magenta))
            .data(&fit),
    ])
    // Which curve is the fit: the legend names both. Shown up to half the chart's size, so a
    // small terminal keeps it too (the default hides it past a quarter).
    .legend_position(Some(LegendPosition::TopRight))
    .hidden_legend_constraints((Constraint::Ratio(1, 2), Constraint::Ratio(1, 2)))
    .block(Block::bordered().title(format!(
        " spectrum of window {}..={}, fit mu={mu:.2} a={a:.3} sigma={sigma:.2} ",
        result.window_first_seq, result.window_last_seq
    )))
    .x_axis(
        Axis::default()
            .bounds([0.0, f_max])
            .labels(["0".to_string(), format!("{f_max:.1}")]),
    )
    .y_axis(
        Axis::default()
            .bounds([0.0, top * 1.05])
            .labels(["0".to_string(), format!("{top:.3}")]),
    );
    frame.render_widget(chart, area);
}

fn render_latest(frame: &mut Frame, area: ratatui::layout::Rect, stats: &Stats) {
    let mut lines = Vec::new();
    if let Some(r) = stats.last.as_ref() {
        let correct = r.label().is_some() && r.label() == r.truth();
        let verdict = if r.label().is_none() {
            Span::styled("no label", Style::default().fg(Color::Red))
        } else if r.truth().is_none() {
            Span::raw("truth unknown")
        } else if correct {
            Span::styled("correct", Style::default().fg(Color::Green))
        } else {
            Span::styled("wrong", Style::default().fg(Color::Red))
        };
        lines.push(Line::from(vec![
            Span::raw("predicted "),
            Span::styled(
                label_name(r.label),
                Style::default().add_modifier(Modifier::BOLD),
            ),
            Span::raw("   true "),
            Span::styled(
                label_name(r.truth),
                Style::default().add_modifier(Modifier::BOLD),
            ),
            Span::raw("   "),
            verdict,
        ]));
        lines.push(Line::from(format!(
            "votes 2S {} E1 {} O1 {} O2 {}   nearest distance {:.4}",
            r.votes[0], r.votes[1], r.votes[2], r.votes[3], r.nearest_distance
        )));
        let flags: Vec<_> = status::names(r.status).collect();
        lines.push(Line::from(format!(
            "wake {}  window {}..={}  status {}",
            r.wake_id,
            r.window_first_seq,
            r.window_last_seq,
            if flags.is_empty() {
                "ok".to_string()
            } else {
                flags.join(",")
            }
        )));
        let features: Vec<String> = r.features[..(r.feature_count as usize).min(r.features.len())]
            .iter()
            .map(|v| format!("{v:.3}"))
            .collect();
        lines.push(Line::from(format!("features [{}]", features.join(", "))));
    } else {
        lines.push(Line::from("waiting for the first result ..."));
    }
    lines.push(Line::from(format!(
        "invalid windows {}   sample gaps seen here {}   batches {}",
        stats.invalid, stats.sample_gaps.lost, stats.batches
    )));
    frame.render_widget(
        Paragraph::new(lines).block(Block::bordered().title(" latest result ")),
        area,
    );
}

fn render_confusion(frame: &mut Frame, area: ratatui::layout::Rect, stats: &Stats) {
    let header = Row::new(
        std::iter::once("true \\ pred".to_string())
            .chain(WakeLabel::ALL.iter().map(|l| l.name().to_string())),
    )
    .style(Style::default().add_modifier(Modifier::BOLD));
    let rows = WakeLabel::ALL.iter().map(|truth| {
        let counts = &stats.confusion.counts[truth.to_u8() as usize];
        Row::new(
            std::iter::once(truth.name().to_string()).chain(counts.iter().map(|c| c.to_string())),
        )
    });
    let widths = [Constraint::Length(12); 6];
    frame.render_widget(
        Table::new(rows, widths)
            .header(header)
            .block(Block::bordered().title(" confusion (scored windows) ")),
        area,
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use pipeline::ClassificationResult;
    use ratatui::Terminal;
    use ratatui::backend::TestBackend;

    #[test]
    fn screen_shows_prediction_truth_accuracy_and_confusion() {
        let mut stats = crate::stats::tests::stats_for_tests();
        let mut r = ClassificationResult::empty();
        r.truth = WakeLabel::O2.to_u8();
        r.label = WakeLabel::O2.to_u8();
        r.dt = DT;
        r.fit = [1.0, 0.5, 0.2];
        r.votes = [0, 1, 0, 4];
        for (k, a) in r.spectrum.iter_mut().enumerate() {
            let f = (k + 1) as f32 / 40.96;
            *a = 0.5 * (-(f - 1.0).powi(2) / 0.08).exp();
        }
        stats.record_result(&r, 1_000);
        for i in 0..WINDOW_LEN {
            stats.trace.push_back((i as f32 * 0.05).sin());
        }
        let mut timeline = crate::timeline::Timeline::default();
        let mut change = pipeline::TrackState::empty();
        change.regime = WakeLabel::O2.to_u8();
        change.truth = WakeLabel::O2.to_u8();
        change.changed = 1;
        change.confidence = 0.75;
        change.since_seq = 2048;
        change.changes = 1;
        timeline.push(&change);
        let mut terminal = Terminal::new(TestBackend::new(140, 46)).expect("terminal");
        let names = ServiceNames::new("lateral-line");
        terminal
            .draw(|f| render(f, &stats, &names, &timeline))
            .expect("draw");
        let screen: String = terminal
            .backend()
            .buffer()
            .content()
            .chunks(140)
            .map(|row| row.iter().map(|c| c.symbol()).collect::<String>() + "\n")
            .collect();
        for needle in [
            "accuracy 100.0%",
            "predicted O2",
            "true O2",
            "correct",
            "confusion",
            "fit mu=1.00",
            // The spectrum's legend says which curve is which.
            "Gaussian fit",
            // The timeline: regime and truth columns, the change marked, the current regime.
            "regime  2",
            "truth   2",
            "changes ^",
            "current O2 (confidence 0.75) since seq 2048; 1 changes",
        ] {
            assert!(screen.contains(needle), "{needle:?} missing from\n{screen}");
        }
    }

    #[test]
    fn a_lateral_line_shows_its_channels_and_the_wake_next_to_the_truth() {
        let mut stats = crate::stats::tests::stats_for_tests();
        let names = ["u:0.2:lower", "p:0.2:0.5:upper"];
        stats
            .array
            .record_layout(&pipeline::ArrayLayout::new(9, &names).unwrap());
        let mut batch = pipeline::ArrayBatch::empty();
        batch.stream_id = 9;
        batch.channels = 2;
        batch.count = 64;
        for (i, x) in batch.samples.iter_mut().enumerate().take(128) {
            *x = (i as f32 * 0.3).sin();
        }
        stats.record_array_batch(&batch, 0);
        let mut e = pipeline::ArrayEstimate::empty();
        e.node_id = 5;
        e.stream_id = 9;
        e.channels = 2;
        e.voted = WakeLabel::O1.to_u8();
        e.votes = 8;
        e.k = 11;
        e.side = 1;
        e.h = pipeline::Interval {
            value: 0.46,
            lo: 0.40,
            hi: 0.54,
        };
        e.yaw = pipeline::Interval {
            value: 16.7,
            lo: 13.8,
            hi: 19.2,
        };
        e.truth_side = 1;
        e.truth_h = 0.5;
        e.truth_yaw = 17.0;
        e.faults[1] = pipeline::array::FAULT_DEAD;
        stats.array.record_estimate(&e);
        let mut r = ClassificationResult::empty();
        r.node_id = 5;
        r.status = status::UNKNOWN;
        stats.record_result(&r, 0);
        let mut terminal = Terminal::new(TestBackend::new(160, 46)).expect("terminal");
        let timeline = crate::timeline::Timeline::default();
        terminal
            .draw(|f| render(f, &stats, &ServiceNames::new("ll"), &timeline))
            .expect("draw");
        let screen: String = terminal
            .backend()
            .buffer()
            .content()
            .chunks(160)
            .map(|row| row.iter().map(|c| c.symbol()).collect::<String>() + "\n")
            .collect();
        for needle in [
            "u:0.2:lower",
            "p:0.2:0.5:upper",
            "channels, last 64 frames",
            "unknown (voted O1) above h=0.46 [0.40,0.54] yaw=17 [14,19]",
            "not classified (estimate grey)  true: above h=0.50 yaw=17",
            "true: above h=0.50 yaw=17",
        ] {
            assert!(
                screen.contains(needle),
                "{needle:?} not on screen:\n{screen}"
            );
        }
        assert_eq!(stats.array.fault_names(&e), ["p:0.2:0.5:upper:dead"]);
    }
}

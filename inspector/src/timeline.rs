//! The terminal UI's regime timeline: the tracker's regime per window (from `NS/track`) next to
//! the truth, one column per window, the latest on the right, changes marked.

use std::collections::VecDeque;

use classifier_core::WakeLabel;
use pipeline::TrackState;
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph};

/// States kept: more than any terminal is wide.
const KEEP: usize = 512;

/// The latest track states.
#[derive(Default)]
pub struct Timeline {
    states: VecDeque<TrackState>,
}

impl Timeline {
    /// Appends one state (a new stream starts a new timeline).
    pub fn push(&mut self, state: &TrackState) {
        if self
            .states
            .back()
            .is_some_and(|s| s.stream_id != state.stream_id)
        {
            self.states.clear();
        }
        if self.states.len() == KEEP {
            self.states.pop_front();
        }
        self.states.push_back(*state);
    }
}

/// One letter and colour per regime: v r E 1 2, `?` for unknown.
fn cell(label: u8) -> (char, Color) {
    match WakeLabel::from_u8(label) {
        Some(WakeLabel::Vk) => ('v', Color::Cyan),
        Some(WakeLabel::Rvk) => ('r', Color::Blue),
        Some(WakeLabel::E1) => ('E', Color::Yellow),
        Some(WakeLabel::O1) => ('1', Color::Green),
        Some(WakeLabel::O2) => ('2', Color::Magenta),
        None => ('?', Color::DarkGray),
    }
}

fn name(label: u8) -> &'static str {
    WakeLabel::from_u8(label).map_or("unknown", WakeLabel::name)
}

fn row<'a>(title: &'a str, states: &[&TrackState], pick: impl Fn(&TrackState) -> u8) -> Line<'a> {
    let mut spans = vec![Span::raw(title)];
    spans.extend(states.iter().map(|s| {
        let (c, color) = cell(pick(s));
        Span::styled(c.to_string(), Style::default().fg(color))
    }));
    Line::from(spans)
}

/// Draws the timeline into `area`.
pub fn render(frame: &mut Frame, area: Rect, timeline: &Timeline) {
    let width = usize::from(area.width.saturating_sub(2 + 8));
    let start = timeline.states.len().saturating_sub(width);
    let shown: Vec<&TrackState> = timeline.states.iter().skip(start).collect();
    let mut lines = vec![
        row("regime  ", &shown, |s| s.regime),
        row("truth   ", &shown, |s| s.truth),
    ];
    let marks: String = shown
        .iter()
        .map(|s| if s.changed == 1 { '^' } else { ' ' })
        .collect();
    lines.push(Line::from(format!("changes {marks}")));
    lines.push(Line::from(match timeline.states.back() {
        Some(s) => format!(
            "current {} (confidence {:.2}) since seq {}; {} changes   v vK  r rvK  E E1  1 O1  2 O2  ? unknown",
            name(s.regime),
            s.confidence,
            s.since_seq,
            s.changes
        ),
        None => "no track states yet (classifier run publishes them on NS/track)".to_string(),
    }));
    frame.render_widget(
        Paragraph::new(lines).block(Block::bordered().title(" regime timeline ")),
        area,
    );
}

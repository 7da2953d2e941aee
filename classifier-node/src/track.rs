//! Tracking: the per-window answers fused over consecutive (overlapping) windows into a current
//! regime, its confidence and change events (docs/pipeline.md, "Tracking").
//!
//! A hidden Markov model over the six regimes (vK, rvK, E1, O1, O2, unknown), filtered forward:
//! between windows the regime stays with probability `stay` or jumps to any other one; a
//! window's answer is the emission, right with probability `hit` and otherwise any of the other
//! five. The current regime changes when another regime's posterior passes one half: with the
//! defaults, five agreeing windows after a confident regime, so a short run of wrong windows
//! never makes a change. The defaults were chosen with `inspector track` on validation seeds
//! (docs/results.md, "Tracking"), for `--hop 64`. Windows without an answer (gap, non-finite,
//! failed fit) carry no evidence. The change is dated at the start of the run of windows that
//! carried it back half a window: a window answers the new regime once about half of it holds
//! the new wake.
//!
//! Beside the answers, the newest samples of every window ([`crate::quiet`]): a window answers
//! a wake that went quiet only once most of it is quiet, but its newest samples are noise a
//! fraction of a window after the wake ended. So the regime becomes unknown as soon as they have
//! been noise for [`QUIET_HOLD`] samples after a 2S street or an O2 wake (steady amplitude), and
//! for [`QUIET_HOLD_2P`] after an E1 or O1 wake, whose pairs pass the sensor far away for whole
//! stretches (lulls of up to 1.6 windows on validation seeds); the change is dated where the
//! quiet began. While the samples stay quiet the regime stays unknown, whatever the windows
//! answer (white noise is sometimes voted O1). And while a wake is in sight (the newest samples
//! are not noise), a window answered `unknown` is no evidence against the current wake: the
//! library could not name this window of it (its envelope gate answers some steady O1 and O2
//! windows `unknown`), not that the wake ended.
//!
//! Overlapping windows of one wake answer a wrong label in long runs (an O2 wake near the E1
//! separatrix answers E1 for a tenth of a window or more), so no number of agreeing windows
//! tells such a run from a change. What does is the wake itself: a window of a new wake has
//! features unlike those of the window one window length before it, which holds none of the
//! same samples, while a wrong run of one wake does not. So a change from one wake to another
//! waits until the window's features are at least [`CHANGE_DISTANCE`] (in the library's kNN
//! metric) from those of the latest window that ended a window length or more before.
//!
//! A window that straddles a change names the new wake only once most of it holds the new wake;
//! its newest half ([`classifier_core::half_window`]) holds only the new wake half a window
//! sooner. So a second filter, of the same model but [`HALF_STAY`], follows the newest halves'
//! answers (the same library's, a second classification per window), and carries a change on
//! its own when it names a wake other than the current regime, the half's features moved at
//! least [`HALF_CHANGE_DISTANCE`] from those of the half a half window before, and the window
//! itself did not answer the current regime. The windows' filter then starts from the halves'
//! posterior, and windows that still hold samples from before the change carry no evidence
//! until they have passed: they are the mix of two wakes that named third regimes. Halves are
//! less often right than windows (87% against 96% on validation wakes), so they never make a
//! change the windows would not: steady O1 and O2 halves answer E1 in runs (a pair that
//! separates for half a window), so halves never change an O1 or O2 regime to E1; the windows
//! still do.

use std::collections::VecDeque;

use classifier_core::WakeLabel;
use classifier_core::config::{MAX_FEATURES, WINDOW_LEN};
use pipeline::{NO_LABEL, TRACK_STATES, TRACK_UNKNOWN, TrackState};

use classifier_core::half_window::HALF_LEN;

use crate::quiet::QUIET_SPAN;

/// Smallest kNN distance between a window's features and those of the window a window length
/// before it for a change from one wake to another (chosen on validation seeds for the field
/// library, whose nearest-entry distances are mostly 0.3-1.1 and whose rejection distance is
/// 3.3).
pub const CHANGE_DISTANCE: f32 = 2.0;

/// Smallest kNN distance between a newest half's features and those of the half a half window
/// before it (which shares none of its samples) for a change the halves carry (2.0-3.0 measured
/// the same on validation seeds).
pub const HALF_CHANGE_DISTANCE: f32 = 2.0;

/// The halves' filter's probability that the regime stays from one window to the next: three
/// agreeing halves after a confident regime (chosen on validation seeds against the windows'
/// `stay`, five: 0.05 window sooner, about one more false change per 10,000 windows).
pub const HALF_STAY: f64 = 0.999;

/// Quiet samples after which a 2S street or an O2 wake has ended: the first quiet span.
pub const QUIET_HOLD: u64 = QUIET_SPAN as u64;

/// Quiet samples after which an E1 or O1 wake has ended: 0.9 window (chosen on validation seeds
/// with the to-unknown delay goal of one window: shorter holds cut into the lulls of far pairs
/// and made false changes).
pub const QUIET_HOLD_2P: u64 = WINDOW_LEN as u64 * 9 / 10;

/// The model's two numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackModel {
    /// Probability that the regime is the same at the next window.
    pub stay: f64,
    /// Probability that a window answers its regime.
    pub hit: f64,
}

impl Default for TrackModel {
    fn default() -> Self {
        Self {
            stay: 0.99999,
            hit: 0.8,
        }
    }
}

/// One window as the tracker sees it.
#[derive(Debug, Clone, Copy)]
pub struct Seen<'a> {
    /// Its answer.
    pub answer: Answer,
    /// Whether its newest samples are only noise ([`crate::quiet::is_quiet`]); `None` without
    /// whole samples.
    pub quiet: Option<bool>,
    /// Its feature vector, when it has one.
    pub features: Option<&'a [f32]>,
    /// Its last sample.
    pub last_seq: u64,
    /// The answer and features of its newest half ([`classifier_core::half_window`]), when it
    /// was classified.
    pub half: Option<HalfSeen<'a>>,
}

/// The newest half of a window as the tracker sees it.
#[derive(Debug, Clone, Copy)]
pub struct HalfSeen<'a> {
    /// Its answer.
    pub answer: Answer,
    /// Its feature vector, when it has one.
    pub features: Option<&'a [f32]>,
}

/// One window's answer as the tracker sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Answer {
    /// A label, or `None` for unknown.
    Regime(Option<WakeLabel>),
    /// No answer (the window could not be classified): no evidence.
    Nothing,
}

fn state_of(regime: Option<WakeLabel>) -> usize {
    regime.map_or(TRACK_UNKNOWN, |l| usize::from(l.to_u8()))
}

fn byte_of(state: usize) -> u8 {
    if state == TRACK_UNKNOWN {
        NO_LABEL
    } else {
        state as u8
    }
}

/// What one window did to the track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The current regime's state index (label byte order, then unknown).
    pub regime: usize,
    /// Its posterior.
    pub confidence: f64,
    /// `Some(estimated change seq)` when this window changed the regime.
    pub change: Option<u64>,
}

/// The forward filter of one stream.
#[derive(Debug, Clone)]
pub struct Tracker {
    model: TrackModel,
    posterior: [f64; TRACK_STATES],
    regime: usize,
    previous: usize,
    since_seq: u64,
    changes: u64,
    /// The latest answer and the last sample of the first window of its current run.
    run: Option<(usize, u64)>,
    /// First sample of the current quiet stretch of newest samples, while they are quiet.
    quiet_since: Option<u64>,
    /// The library's kNN scale of each feature.
    scale: Vec<f32>,
    /// Recent windows' last samples and features, oldest first: the first one ended a window
    /// length or more before the newest (once the stream is that long).
    recent: VecDeque<(u64, [f32; MAX_FEATURES])>,
    /// The filter of the newest halves' answers, which name a new wake half a window sooner.
    half: HalfFilter,
    /// Windows with a sample before this one hold the wake before a change the newest halves
    /// made: their answers are no evidence.
    mixed_before: u64,
}

/// The forward filter of the newest halves' answers, beside the windows'.
#[derive(Debug, Clone)]
struct HalfFilter {
    posterior: [f64; TRACK_STATES],
    /// The latest answer and the last sample of the first window of its current run.
    run: Option<(usize, u64)>,
    /// Recent halves' last samples and features, oldest first: the first one ended a half
    /// window or more before the newest.
    recent: VecDeque<(u64, [f32; MAX_FEATURES])>,
}

impl HalfFilter {
    fn new() -> Self {
        let mut posterior = [0.0; TRACK_STATES];
        posterior[TRACK_UNKNOWN] = 1.0;
        Self {
            posterior,
            run: None,
            recent: VecDeque::new(),
        }
    }
}

impl Tracker {
    /// A tracker that starts certain of "no wake known" (before the stream there is none);
    /// `scale` is the library's kNN scale of each feature.
    pub fn new(model: TrackModel, scale: &[f32]) -> Self {
        let mut posterior = [0.0; TRACK_STATES];
        posterior[TRACK_UNKNOWN] = 1.0;
        Self {
            model,
            posterior,
            regime: TRACK_UNKNOWN,
            previous: TRACK_UNKNOWN,
            since_seq: 0,
            changes: 0,
            run: None,
            quiet_since: None,
            scale: scale.to_vec(),
            recent: VecDeque::new(),
            half: HalfFilter::new(),
            mixed_before: 0,
        }
    }

    /// Posterior of each state.
    #[cfg(test)]
    pub fn posterior(&self) -> &[f64; TRACK_STATES] {
        &self.posterior
    }

    /// Feeds the next window.
    pub fn push(&mut self, seen: Seen<'_>) -> Step {
        let Seen {
            answer,
            quiet,
            features,
            last_seq,
            half,
        } = seen;
        let len = WINDOW_LEN as u64;
        let full_distance = features.map_or(f32::INFINITY, |f| {
            like_before(&mut self.recent, &self.scale, f, last_seq, len)
        });
        let same_wake = full_distance < CHANGE_DISTANCE;
        let half_moved = half.and_then(|h| h.features).is_some_and(|f| {
            let lag = HALF_LEN as u64;
            like_before(&mut self.half.recent, &self.scale, f, last_seq, lag)
                >= HALF_CHANGE_DISTANCE
        });
        match quiet {
            Some(true) => {
                let end = last_seq.saturating_add(1);
                let since = *self
                    .quiet_since
                    .get_or_insert(end.saturating_sub(QUIET_SPAN as u64));
                if self.regime != TRACK_UNKNOWN && end.saturating_sub(since) >= self.quiet_hold() {
                    return self.went_quiet(since);
                }
                if self.regime == TRACK_UNKNOWN {
                    let model = self.model;
                    update(&mut self.posterior, model, TRACK_UNKNOWN);
                    return self.step(None);
                }
            }
            Some(false) => self.quiet_since = None,
            None => {}
        }
        let wake_in_sight = quiet == Some(false) && self.regime != TRACK_UNKNOWN;
        let mixed = (last_seq + 1).saturating_sub(len) < self.mixed_before;
        let mut window_answer = None;
        if let (Answer::Regime(regime), false) = (answer, mixed) {
            let seen = state_of(regime);
            window_answer = Some(seen);
            if !(seen == TRACK_UNKNOWN && wake_in_sight) {
                self.run = next_run(self.run, seen, last_seq);
                let model = self.model;
                update(&mut self.posterior, model, seen);
            }
        }
        if let Some(HalfSeen {
            answer: Answer::Regime(regime),
            ..
        }) = half
        {
            let seen = state_of(regime);
            if !(seen == TRACK_UNKNOWN && wake_in_sight) {
                self.half.run = next_run(self.half.run, seen, last_seq);
                let half_model = TrackModel {
                    stay: HALF_STAY,
                    ..self.model
                };
                update(&mut self.half.posterior, half_model, seen);
            }
        }
        let change = self
            .decide(last_seq, same_wake)
            .or_else(|| self.decide_half(last_seq, half_moved, window_answer));
        self.step(change)
    }

    /// A change the newest halves carry: their filter names another wake than the current
    /// regime, their features moved from those of the half a half window before, and the window
    /// did not answer the current regime. Windows that still hold the wake before are then no
    /// evidence until they have passed.
    fn decide_half(
        &mut self,
        last_seq: u64,
        moved: bool,
        window_answer: Option<usize>,
    ) -> Option<u64> {
        let (best, p) = most_likely(&self.half.posterior, self.regime);
        if best == self.regime || best == TRACK_UNKNOWN || p <= 0.5 || !moved {
            return None;
        }
        let orbiting = [WakeLabel::O1, WakeLabel::O2].map(|l| state_of(Some(l)));
        if best == state_of(Some(WakeLabel::E1)) && orbiting.contains(&self.regime) {
            return None;
        }
        if window_answer == Some(self.regime) {
            return None;
        }
        let run_start = match self.half.run {
            Some((s, start)) if s == best => start,
            _ => last_seq,
        };
        let since = (run_start + 1)
            .saturating_sub((HALF_LEN / 2) as u64)
            .max(self.since_seq);
        self.posterior = self.half.posterior;
        self.run = Some((best, last_seq));
        self.mixed_before = since;
        self.previous = self.regime;
        self.regime = best;
        self.since_seq = since;
        self.changes += 1;
        Some(since)
    }

    fn step(&self, change: Option<u64>) -> Step {
        Step {
            regime: self.regime,
            confidence: self.posterior[self.regime],
            change,
        }
    }

    /// How long the newest samples must be quiet before the current wake has ended.
    fn quiet_hold(&self) -> u64 {
        let two_p = [WakeLabel::E1, WakeLabel::O1].map(|l| state_of(Some(l)));
        if two_p.contains(&self.regime) {
            QUIET_HOLD_2P
        } else {
            QUIET_HOLD
        }
    }

    /// The wake ended at `since`: certain of unknown from here.
    fn went_quiet(&mut self, since: u64) -> Step {
        let since = since.max(self.since_seq);
        self.posterior = [0.0; TRACK_STATES];
        self.posterior[TRACK_UNKNOWN] = 1.0;
        self.run = None;
        self.half = HalfFilter::new();
        self.previous = self.regime;
        self.regime = TRACK_UNKNOWN;
        self.since_seq = since;
        self.changes += 1;
        self.step(Some(since))
    }

    fn decide(&mut self, last_seq: u64, same_wake: bool) -> Option<u64> {
        let (best, p) = most_likely(&self.posterior, self.regime);
        if best == self.regime || p <= 0.5 {
            return None;
        }
        if same_wake && best != TRACK_UNKNOWN && self.regime != TRACK_UNKNOWN {
            return None;
        }
        let run_start = match self.run {
            Some((s, start)) if s == best => start,
            _ => last_seq,
        };
        let half = (WINDOW_LEN / 2) as u64;
        let since = (run_start + 1).saturating_sub(half).max(self.since_seq);
        self.previous = self.regime;
        self.regime = best;
        self.since_seq = since;
        self.changes += 1;
        Some(since)
    }

    /// Fills the tracker's part of `state` (the caller sets ids and truth).
    pub fn fill(&self, step: &Step, state: &mut TrackState) {
        state.posterior = self.posterior.map(|p| p as f32);
        state.confidence = step.confidence as f32;
        state.regime = byte_of(self.regime);
        state.previous = byte_of(self.previous);
        state.changed = u8::from(step.change.is_some());
        state.since_seq = self.since_seq;
        state.changes = self.changes;
    }
}

/// The run of answers after `seen` at `last_seq`: the same run when it answers the same.
fn next_run(run: Option<(usize, u64)>, seen: usize, last_seq: u64) -> Option<(usize, u64)> {
    match run {
        Some((s, start)) if s == seen => Some((s, start)),
        _ => Some((seen, last_seq)),
    }
}

/// The state of largest posterior (the first of equals, from `current`'s zero).
fn most_likely(posterior: &[f64; TRACK_STATES], current: usize) -> (usize, f64) {
    posterior.iter().copied().enumerate().fold(
        (current, 0.0),
        |acc, (i, p)| if p > acc.1 { (i, p) } else { acc },
    )
}

/// One forward step of the filter: the transition, then the emission of `seen`.
fn update(posterior: &mut [f64; TRACK_STATES], model: TrackModel, seen: usize) {
    let TrackModel { stay, hit } = model;
    let others = (TRACK_STATES - 1) as f64;
    let jump = (1.0 - stay) / others;
    let miss = (1.0 - hit) / others;
    let mut next = [0.0; TRACK_STATES];
    let mut total = 0.0;
    for (j, p) in next.iter_mut().enumerate() {
        let prior: f64 = posterior
            .iter()
            .enumerate()
            .map(|(i, q)| q * if i == j { stay } else { jump })
            .sum();
        *p = prior * if j == seen { hit } else { miss };
        total += *p;
    }
    if total > 0.0 && total.is_finite() {
        *posterior = next.map(|p| p / total);
    }
}

/// The distance from `features` to those of the latest window of `recent` that ended `lag`
/// samples or more before `last_seq` (infinite without one, or for non-finite features);
/// remembers them.
fn like_before(
    recent: &mut VecDeque<(u64, [f32; MAX_FEATURES])>,
    scale: &[f32],
    features: &[f32],
    last_seq: u64,
    lag: u64,
) -> f32 {
    let n = features.len().min(MAX_FEATURES);
    if !features.iter().all(|x| x.is_finite()) {
        return f32::INFINITY;
    }
    let mut stored = [f32::NAN; MAX_FEATURES];
    stored[..n].copy_from_slice(&features[..n]);
    while recent
        .get(1)
        .is_some_and(|(s, _)| s.saturating_add(lag) <= last_seq)
    {
        recent.pop_front();
    }
    let before = recent
        .front()
        .filter(|(s, _)| s.saturating_add(lag) <= last_seq)
        .map(|(_, f)| distance(scale, &f[..n], features));
    recent.push_back((last_seq, stored));
    before.unwrap_or(f32::INFINITY)
}

/// The kNN distance between two feature vectors (`scale` as the library's); infinite when their
/// lengths differ from it.
fn distance(scale: &[f32], a: &[f32], b: &[f32]) -> f32 {
    if a.len() != b.len() || a.len() != scale.len() {
        return f32::INFINITY;
    }
    let sum: f32 = scale
        .iter()
        .zip(a.iter().zip(b))
        .map(|(s, (x, y))| (s * (x - y)).powi(2))
        .sum();
    sum.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    const N: u64 = WINDOW_LEN as u64;

    /// The field library's dimension, every feature of unit scale.
    const SCALE: [f32; 10] = [1.0; 10];

    fn tracker() -> Tracker {
        Tracker::new(TrackModel::default(), &SCALE)
    }

    fn seen(answer: Answer, quiet: Option<bool>, last_seq: u64) -> Seen<'static> {
        Seen {
            answer,
            quiet,
            features: None,
            last_seq,
            half: None,
        }
    }

    /// `times` windows answering `label`, a wake in sight (newest samples not quiet).
    fn feed(
        t: &mut Tracker,
        label: Option<WakeLabel>,
        times: usize,
        first: u64,
        hop: u64,
    ) -> Vec<Step> {
        feed_quiet(t, label, false, times, first, hop)
    }

    fn feed_quiet(
        t: &mut Tracker,
        label: Option<WakeLabel>,
        quiet: bool,
        times: usize,
        first: u64,
        hop: u64,
    ) -> Vec<Step> {
        (0..times as u64)
            .map(|i| t.push(seen(Answer::Regime(label), Some(quiet), first + i * hop)))
            .collect()
    }

    #[test]
    fn one_update_is_bayes_rule() {
        // From certainty of unknown, one vK answer: prior (stay, jump...), times (miss, hit).
        let model = TrackModel::default();
        let mut t = Tracker::new(model, &SCALE);
        t.push(seen(Answer::Regime(Some(WakeLabel::Vk)), None, 0));
        let jump = (1.0 - model.stay) / 5.0;
        let miss = (1.0 - model.hit) / 5.0;
        let vk = jump * model.hit;
        let unknown = model.stay * miss;
        let other = jump * miss;
        let total = vk + unknown + 4.0 * other;
        let p = t.posterior();
        assert!((p[0] - vk / total).abs() < 1e-15);
        assert!((p[TRACK_UNKNOWN] - unknown / total).abs() < 1e-15);
        assert!((p[2] - other / total).abs() < 1e-15);
    }

    #[test]
    fn a_change_takes_five_agreeing_windows_and_is_dated_half_a_window_back() {
        let hop = 64;
        let mut t = tracker();
        let steps = feed(&mut t, Some(WakeLabel::O1), 20, N - 1, hop);
        // Odds of O1 against unknown grow by hit / miss = 20 per window from (1 - stay) / 5
        // / stay = 2e-6: 2e-6 * 20^4 = 0.32, 2e-6 * 20^5 = 6.4: the fifth window changes.
        let first = steps.iter().position(|s| s.change.is_some()).unwrap();
        assert_eq!(first, 4);
        assert_eq!(steps[4].change, Some(N - N / 2));
        assert!(
            steps[5..]
                .iter()
                .all(|s| s.change.is_none() && s.regime == 3)
        );
        // Four wrong windows in a confident run change nothing; the run goes on.
        let wrong = feed(&mut t, Some(WakeLabel::E1), 4, 30 * N, hop);
        assert!(wrong.iter().all(|s| s.change.is_none() && s.regime == 3));
        let back = feed(&mut t, Some(WakeLabel::O1), 3, 31 * N, hop);
        assert!(back.iter().all(|s| s.change.is_none()));
        assert_eq!(t.changes, 1);
    }

    #[test]
    fn windows_without_an_answer_carry_no_evidence() {
        let mut t = tracker();
        feed(&mut t, Some(WakeLabel::Vk), 10, N - 1, 512);
        let before = *t.posterior();
        let step = t.push(seen(Answer::Nothing, None, 20 * N));
        assert_eq!(*t.posterior(), before);
        assert_eq!(step.regime, 0);
        assert!(step.change.is_none());
    }

    #[test]
    fn a_street_that_goes_quiet_is_unknown_at_once_dated_where_the_quiet_began() {
        let hop = 64;
        let mut t = tracker();
        feed(&mut t, Some(WakeLabel::Vk), 40, N - 1, hop);
        assert_eq!(t.regime, 0);
        // The first window whose newest QUIET_SPAN samples are noise, still answered vK.
        let last = N - 1 + 40 * hop;
        let quiet = feed_quiet(&mut t, Some(WakeLabel::Vk), true, 1, last, hop);
        assert_eq!(quiet[0].regime, TRACK_UNKNOWN);
        assert_eq!(quiet[0].change, Some(last + 1 - QUIET_SPAN as u64));
        assert_eq!(t.posterior()[TRACK_UNKNOWN], 1.0);
        // Noise voted O1 while the samples stay quiet changes nothing.
        let voted = feed_quiet(&mut t, Some(WakeLabel::O1), true, 30, last + hop, hop);
        assert!(
            voted
                .iter()
                .all(|s| s.change.is_none() && s.regime == TRACK_UNKNOWN)
        );
    }

    #[test]
    fn an_o1_lull_shorter_than_its_hold_is_no_change_and_a_longer_one_is() {
        let hop = 64;
        let mut t = tracker();
        feed(&mut t, Some(WakeLabel::O1), 40, N - 1, hop);
        let mut last = N - 1 + 40 * hop;
        // Quiet for half a window (the windows still answer O1), then the pairs come back.
        let lull = feed_quiet(&mut t, Some(WakeLabel::O1), true, 32, last, hop);
        assert!(lull.iter().all(|s| s.change.is_none() && s.regime == 3));
        last += 32 * hop;
        feed(&mut t, Some(WakeLabel::O1), 10, last, hop);
        last += 10 * hop;
        // Now quiet for good: unknown once QUIET_HOLD_2P samples are quiet, dated where the
        // quiet began.
        let began = last + 1 - QUIET_SPAN as u64;
        let steps = feed_quiet(&mut t, Some(WakeLabel::O1), true, 64, last, hop);
        let first = steps.iter().position(|s| s.change.is_some()).unwrap();
        let at = last + first as u64 * hop;
        assert!(at + 1 - began >= QUIET_HOLD_2P && at + 1 - hop - began < QUIET_HOLD_2P);
        assert_eq!(steps[first].change, Some(began));
        assert_eq!(steps[first].regime, TRACK_UNKNOWN);
        assert_eq!(t.changes, 2);
    }

    #[test]
    fn unknown_answers_with_a_wake_in_sight_carry_no_evidence() {
        let mut t = tracker();
        feed(&mut t, Some(WakeLabel::O2), 20, N - 1, 64);
        let before = *t.posterior();
        let steps = feed(&mut t, None, 100, 2 * N, 64);
        assert_eq!(*t.posterior(), before);
        assert!(steps.iter().all(|s| s.change.is_none() && s.regime == 4));
        // Without samples to look at (quiet unknown), an unknown answer is evidence as before.
        t.push(seen(Answer::Regime(None), None, 4 * N));
        assert!(t.posterior()[TRACK_UNKNOWN] > before[TRACK_UNKNOWN]);
    }

    /// A window and its newest half, a wake in sight.
    fn both<'a>(
        window: Option<WakeLabel>,
        half: Option<WakeLabel>,
        half_features: &'a [f32; 10],
        last_seq: u64,
    ) -> Seen<'a> {
        Seen {
            answer: Answer::Regime(window),
            quiet: Some(false),
            features: None,
            last_seq,
            half: Some(HalfSeen {
                answer: Answer::Regime(half),
                features: Some(half_features),
            }),
        }
    }

    #[test]
    fn halves_that_name_a_new_wake_change_the_regime_and_mixed_windows_are_no_evidence() {
        let hop = 64;
        let mut t = tracker();
        let o1 = [0.0f32; 10];
        let mut last = N - 1;
        for _ in 0..3 * N / hop {
            t.push(both(Some(WakeLabel::O1), Some(WakeLabel::O1), &o1, last));
            last += hop;
        }
        assert_eq!((t.regime, t.changes), (3, 1));
        // The halves name vK, their features 2.1 from the O1 halves; the windows, mixed, O2.
        let vk = o1.map(|x| x + 2.1 / 10f32.sqrt());
        let first = last;
        let steps: Vec<Step> = (0..8)
            .map(|i| {
                t.push(both(
                    Some(WakeLabel::O2),
                    Some(WakeLabel::Vk),
                    &vk,
                    first + i * hop,
                ))
            })
            .collect();
        // Odds of vK against O1 from (1 - HALF_STAY) / 5 / HALF_STAY = 2e-4, times 20 per
        // half: 2e-4 * 20^2 = 0.08, 2e-4 * 20^3 = 1.6: the third half changes.
        let at = steps.iter().position(|s| s.change.is_some()).unwrap();
        assert_eq!(at, 2);
        let since = first + 1 - HALF_LEN as u64 / 2;
        assert_eq!(steps[at].change, Some(since));
        assert_eq!(steps[at].regime, 0);
        assert!(steps[at + 1..].iter().all(|s| s.change.is_none()));
        // The windows holding samples from before `since` answer O2 and change nothing, though
        // the windows' filter would change after five of them.
        last = first + 8 * hop;
        while last + 1 - N < since {
            let step = t.push(both(Some(WakeLabel::O2), Some(WakeLabel::Vk), &vk, last));
            assert!(step.change.is_none() && step.regime == 0);
            last += hop;
        }
        assert_eq!(t.changes, 2);
    }

    #[test]
    fn halves_change_nothing_the_window_still_answers_nor_an_orbiting_pair_to_e1() {
        let hop = 64;
        let far = [3.0f32; 10];
        let near = [0.0f32; 10];
        for (current, window, half) in [
            (WakeLabel::O1, Some(WakeLabel::O1), WakeLabel::Vk),
            (WakeLabel::O2, None, WakeLabel::E1),
            (WakeLabel::O1, None, WakeLabel::E1),
        ] {
            let mut t = tracker();
            let mut last = N - 1;
            for _ in 0..3 * N / hop {
                t.push(both(Some(current), Some(current), &near, last));
                last += hop;
            }
            for i in 0..N / hop / 2 {
                let halves = if i % 2 == 0 { &far } else { &near };
                let step = t.push(both(window, Some(half), halves, last));
                assert!(step.change.is_none(), "{current} {window:?} {half}");
                last += hop;
            }
        }
        // From a street, halves that name E1 do change it.
        let mut t = tracker();
        let mut last = N - 1;
        for _ in 0..3 * N / hop {
            t.push(both(
                Some(WakeLabel::Rvk),
                Some(WakeLabel::Rvk),
                &near,
                last,
            ));
            last += hop;
        }
        let changed = (0..8).any(|i| {
            t.push(both(None, Some(WakeLabel::E1), &far, last + i * hop))
                .change
                .is_some()
        });
        assert!(changed && t.regime == 2);
    }

    #[test]
    fn a_wrong_run_of_one_wake_changes_nothing_until_the_features_move() {
        let hop = 64;
        let mut t = tracker();
        let o2 = [0.5f32; 10];
        let push = |t: &mut Tracker, label, features: &[f32; 10], last| {
            t.push(Seen {
                answer: Answer::Regime(Some(label)),
                quiet: Some(false),
                features: Some(features),
                last_seq: last,
                half: None,
            })
        };
        let mut last = N - 1;
        for _ in 0..3 * N / hop {
            push(&mut t, WakeLabel::O2, &o2, last);
            last += hop;
        }
        assert_eq!(t.regime, 4);
        // The same wake answered E1 for half a window: its features stay within CHANGE_DISTANCE
        // of the O2 windows a window length before (1.9 / sqrt(10) apart in each of ten
        // unit-scale features).
        let near = o2.map(|x| x + 1.9 / 10f32.sqrt());
        for _ in 0..N / hop / 2 {
            assert!(push(&mut t, WakeLabel::E1, &near, last).change.is_none());
            last += hop;
        }
        assert_eq!(t.regime, 4);
        // A window farther from the one a window length before: the change the answers carried.
        let far = o2.map(|x| x + 2.1 / 10f32.sqrt());
        let step = push(&mut t, WakeLabel::E1, &far, last);
        assert!(step.change.is_some());
        assert_eq!(step.regime, 2);
        assert_eq!(
            distance(&SCALE, &o2, &far),
            (10.0f32 * (2.1f32 / 10f32.sqrt()).powi(2)).sqrt()
        );
        assert_eq!(distance(&SCALE, &o2, &o2[..9]), f32::INFINITY);
    }
}

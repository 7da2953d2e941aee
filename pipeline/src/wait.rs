//! How a receiver waits for its next message; one loop for every receiving process.
//!
//! - [`WaitStrategy::Event`] sleeps in an iceoryx2 [`WaitSet`] on the channels' event listeners,
//!   as a microcontroller sleeps on an interrupt: no CPU while idle, but every message pays for
//!   waking the thread (on a VM, waking a halted vCPU costs tens of microseconds).
//! - [`WaitStrategy::Spin`] busy-polls the subscribers: the lowest latency, a whole core's worth
//!   of CPU.
//! - [`WaitStrategy::Hybrid`] learns each channel's inter-arrival period, sleeps until shortly
//!   before the next expected arrival, polls for at most `window` around it, and sleeps on the
//!   event again if nothing came: spin latency for periodic streams at a fraction of the CPU.
//!
//! [`wait_loop`] hands each ready channel to the caller with the time the receiver noticed it
//! (`woken_ns`, the end of the wait), and a tick at a fixed interval for housekeeping (silence
//! reports, redraws, stop conditions). A stop signal ([`crate::stop`]) ends the loop in every
//! strategy: the waitset also watches the stop socket, and the flag is looked at every pass.

use core::time::Duration;

use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::{CallbackProgression, SignalHandlingMode, WaitSetBuilder, ipc};
use iceoryx2::waitset::{WaitSet, WaitSetGuard};

use crate::clock::monotonic_ns;
use crate::ports::{Channel, Receiver};
use crate::service::{IpcError, iox_words};

/// Default polling window of [`WaitStrategy::Hybrid`], microseconds.
pub const DEFAULT_SPIN_US: u64 = 200;

/// The `--wait` choices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum WaitKind {
    /// Sleep on the iceoryx2 event (no CPU while idle).
    Event,
    /// Busy-poll the subscribers (one core's worth of CPU).
    Spin,
    /// Poll around the expected arrival, sleep on the event otherwise.
    Hybrid,
}

impl WaitKind {
    /// The command-line spelling.
    pub fn name(self) -> &'static str {
        match self {
            WaitKind::Event => "event",
            WaitKind::Spin => "spin",
            WaitKind::Hybrid => "hybrid",
        }
    }

    /// Every strategy, in the order `--compare` runs them.
    pub const ALL: [WaitKind; 3] = [WaitKind::Event, WaitKind::Hybrid, WaitKind::Spin];
}

/// How a receiver waits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WaitStrategy {
    /// Sleep on the event.
    Event,
    /// Busy-poll.
    Spin {
        /// `sched_yield` after every pass (see [`WaitArgs::yield_polls`]).
        yield_polls: bool,
    },
    /// Poll for `window` centred on each expected arrival, sleep otherwise.
    Hybrid {
        /// Total polling time per expected arrival.
        window: Duration,
        /// `sched_yield` after every pass (see [`WaitArgs::yield_polls`]).
        yield_polls: bool,
    },
}

impl WaitStrategy {
    fn yields(self) -> bool {
        match self {
            WaitStrategy::Event => false,
            WaitStrategy::Spin { yield_polls } | WaitStrategy::Hybrid { yield_polls, .. } => {
                yield_polls
            }
        }
    }
}

/// The `--wait` and `--spin-us` flags every receiving binary takes.
#[derive(clap::Args, Debug, Clone, Copy)]
pub struct WaitArgs {
    /// How to wait for messages: event (sleep on the iceoryx2 event), spin (busy-poll), hybrid
    /// (poll around the expected arrival, sleep otherwise).
    #[arg(long = "wait", value_enum, default_value_t = WaitKind::Event)]
    pub kind: WaitKind,
    /// hybrid: microseconds of polling around each expected arrival, 1..=10^6.
    #[arg(long, default_value_t = DEFAULT_SPIN_US, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub spin_us: u64,
    /// spin, hybrid: yield the core (sched_yield) after every poll, for a receiver that shares
    /// its core with a sender: the sender then runs as soon as it wakes, instead of waiting for
    /// the poller's timeslice to end (milliseconds) and sending late.
    #[arg(long)]
    pub yield_polls: bool,
}

impl Default for WaitArgs {
    fn default() -> Self {
        Self {
            kind: WaitKind::Event,
            spin_us: DEFAULT_SPIN_US,
            yield_polls: false,
        }
    }
}

impl WaitArgs {
    /// The strategy these flags select.
    pub fn strategy(&self) -> WaitStrategy {
        match self.kind {
            WaitKind::Event => WaitStrategy::Event,
            WaitKind::Spin => WaitStrategy::Spin {
                yield_polls: self.yield_polls,
            },
            WaitKind::Hybrid => WaitStrategy::Hybrid {
                window: Duration::from_micros(self.spin_us),
                yield_polls: self.yield_polls,
            },
        }
    }

    /// The same flags as command-line arguments (to pass them on to a child process).
    pub fn to_args(&self) -> Vec<String> {
        let mut args = vec![
            "--wait".into(),
            self.kind.name().into(),
            "--spin-us".into(),
            self.spin_us.to_string(),
        ];
        if self.yield_polls {
            args.push("--yield-polls".into());
        }
        args
    }

    /// `event`, `spin` or `hybrid N us`.
    pub fn describe(&self) -> String {
        match self.kind {
            WaitKind::Hybrid => format!("hybrid {} us", self.spin_us),
            kind => kind.name().to_string(),
        }
    }
}

/// A channel a [`wait_loop`] can wait on.
pub trait Waitable {
    /// The event listener to sleep on.
    fn listener(&self) -> &Listener<ipc::Service>;
    /// Whether a message is buffered (errors count as "ready" so the receive reports them).
    fn has_pending(&self) -> bool;
}

impl<T: Channel> Waitable for Receiver<T> {
    fn listener(&self) -> &Listener<ipc::Service> {
        Receiver::listener(self)
    }

    fn has_pending(&self) -> bool {
        Receiver::has_pending(self)
    }
}

/// What [`wait_loop`] hands to its caller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wake {
    /// Channel `source` (index into the sources) may have messages; `woken_ns` is when the wait
    /// ended (`CLOCK_MONOTONIC`).
    Ready {
        /// Index of the channel.
        source: usize,
        /// When the receiver noticed it.
        woken_ns: u64,
    },
    /// The housekeeping interval passed.
    Tick,
}

/// When the receiver noticed one message of a drain that began at `woken_ns` (the end of the
/// wait): then, unless the message was sent after it (it arrived while the receiver was busy
/// draining or classifying, maybe preempted, and was taken in the same pass), in which case the
/// receiver noticed it when it took it, at `taken_ns`. Keeps every stage of a window's
/// breakdown non-negative: a message is never noticed before it was sent.
pub fn noticed_ns(woken_ns: u64, sent_ns: u64, taken_ns: u64) -> u64 {
    if sent_ns > woken_ns {
        taken_ns
    } else {
        woken_ns
    }
}

/// Whether the loop goes on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Keep waiting.
    Continue,
    /// Return from [`wait_loop`].
    Stop,
}

/// Why [`wait_loop`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ended {
    /// SIGINT or SIGTERM.
    Signal,
    /// The caller returned [`Flow::Stop`].
    Stopped,
}

/// Learns one channel's inter-arrival period and predicts its next arrival (hybrid).
///
/// The period is the median of the last [`ArrivalPredictor::INTERVALS`] intervals: exact for a
/// periodic stream after a few arrivals, and one late or early arrival (a sender that was
/// preempted and caught up) does not move it.
///
/// The phase: a paced sender's messages arrive on a grid plus a delay that is never negative
/// (the sender's timer wakes late, the classification before a result takes longer, a
/// preemption, and an arrival noticed by an event wake-up is noticed late). So the next arrival
/// is predicted as the *earliest* of the last [`ArrivalPredictor::ANCHORS`] arrivals projected
/// forward by whole periods, not as the last arrival plus a period: one late arrival would move
/// the prediction late, and the next on-time message would arrive before the polling window.
#[derive(Debug, Clone, Copy, Default)]
pub struct ArrivalPredictor {
    last_ns: Option<u64>,
    intervals: [u64; ArrivalPredictor::INTERVALS],
    seen: usize,
    period_ns: Option<u64>,
    /// The latest arrivals, newest at `seen_arrivals % ANCHORS`.
    anchors: [u64; ArrivalPredictor::ANCHORS],
    seen_arrivals: usize,
}

impl ArrivalPredictor {
    /// Intervals the median is taken over.
    pub const INTERVALS: usize = 8;

    /// Recent arrivals the phase is taken from (few: an error of the period grows with each
    /// period an arrival is projected over).
    pub const ANCHORS: usize = 4;

    /// Intervals shorter than this are one burst (several messages drained in one wake-up).
    const BURST_NS: u64 = 2_000;

    /// Records an arrival noticed at `now_ns`.
    pub fn observe(&mut self, now_ns: u64) {
        if let Some(last) = self.last_ns {
            let interval = now_ns.saturating_sub(last);
            if interval < Self::BURST_NS {
                return;
            }
            self.intervals[self.seen % Self::INTERVALS] = interval;
            self.seen += 1;
            let mut recent = self.intervals;
            let recent = &mut recent[..self.seen.min(Self::INTERVALS)];
            recent.sort_unstable();
            self.period_ns = Some(recent[recent.len() / 2]);
        }
        self.last_ns = Some(now_ns);
        self.anchors[self.seen_arrivals % Self::ANCHORS] = now_ns;
        self.seen_arrivals += 1;
    }

    /// The earliest expected arrival at or after `earliest_ns` (missed predictions roll
    /// forward by whole periods) and at least half a period after the last arrival (the one
    /// after it), or `None` before two arrivals were seen.
    pub fn next_expected(&self, earliest_ns: u64) -> Option<u64> {
        let period = self.period_ns?.max(1);
        let earliest_ns = earliest_ns.max(self.last_ns? + period / 2);
        let anchors = &self.anchors[..self.seen_arrivals.min(Self::ANCHORS)];
        anchors
            .iter()
            .map(|&anchor| {
                let mut expected = anchor + period;
                if expected < earliest_ns {
                    expected += (earliest_ns - expected).div_ceil(period) * period;
                }
                expected
            })
            .min()
    }
}

/// What to do next in a [`WaitStrategy::Hybrid`] loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HybridStep {
    /// Sleep on the events until this time at the latest.
    SleepUntil(u64),
    /// Sleep until this time, when the polling window opens.
    PollFrom(u64),
    /// Poll now.
    Poll,
}

/// How late this thread's timed sleeps end (timer slack plus the wake-up of an idle core),
/// learned so that hybrid wakes up *before* its polling window opens.
#[derive(Debug, Clone, Copy, Default)]
pub struct WakeLateness {
    estimate_ns: u64,
}

impl WakeLateness {
    /// Records one sleep meant to end at `target_ns` that ended at `woke_ns`.
    pub fn observe(&mut self, target_ns: u64, woke_ns: u64) {
        // Capped so that one preemption does not make the next sleeps end far too early.
        let late = woke_ns.saturating_sub(target_ns).min(MAX_LATENESS_NS);
        self.estimate_ns = (self.estimate_ns * 3 + late) / 4;
    }

    /// When to ask to be woken so as to be awake at `wanted_ns`.
    pub fn target_for(&self, wanted_ns: u64) -> u64 {
        wanted_ns.saturating_sub(self.estimate_ns)
    }
}

/// Upper bound of the learned wake-up lateness.
const MAX_LATENESS_NS: u64 = 500_000;

/// iceoryx2's WaitSet rounds timeouts up to whole milliseconds (epoll), so hybrid sleeps on the
/// events only while the polling window is further away than this, and sleeps the last stretch
/// with a precise timer.
const EVENT_SLEEP_MARGIN_NS: u64 = 2_000_000;

/// Share of hybrid's polling window before the expected arrival (the rest is after it: arrivals
/// are late, never early, relative to the prediction; see [`ArrivalPredictor`]).
const WINDOW_LEAD: u64 = 4;

/// Hybrid's decision at `now_ns` given the predictors: poll inside a window around the earliest
/// expected arrival (a quarter of it before, the rest after), sleep until the window opens
/// otherwise (or until `no_later_than_ns`).
pub fn hybrid_step(
    predictors: &[ArrivalPredictor],
    window: Duration,
    now_ns: u64,
    no_later_than_ns: u64,
) -> HybridStep {
    let window = window.as_nanos() as u64;
    let before = window / WINDOW_LEAD;
    let after = window - before;
    let opens = predictors
        .iter()
        .filter_map(|p| p.next_expected(now_ns.saturating_sub(after)))
        .map(|expected| expected.saturating_sub(before))
        .min();
    match opens {
        Some(opens) if opens <= now_ns => HybridStep::Poll,
        Some(opens) if opens <= no_later_than_ns => HybridStep::PollFrom(opens),
        _ => HybridStep::SleepUntil(no_later_than_ns),
    }
}

/// Waits on `sources` with `strategy` until `on` returns [`Flow::Stop`] or a termination signal
/// arrives; `on` gets every ready channel and a [`Wake::Tick`] every `tick`.
pub fn wait_loop(
    strategy: WaitStrategy,
    sources: &[&dyn Waitable],
    tick: Duration,
    mut on: impl FnMut(Wake) -> Flow,
) -> Result<Ended, IpcError> {
    crate::stop::install();
    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| IpcError::Port(format!("waitset: {}", iox_words(&e))))?;
    let guards = sources
        .iter()
        .map(|s| waitset.attach_notification(s.listener()))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| IpcError::Port(format!("waitset attachment: {}", iox_words(&e))))?;
    // Attached last: the guards of the sources keep their indices.
    let stop_guard = crate::stop::watch()
        .map(|watch| waitset.attach_notification(watch))
        .transpose()
        .map_err(|e| IpcError::Port(format!("waitset attachment: {}", iox_words(&e))))?;
    let mut state = LoopState::new(tick, sources.len());
    loop {
        let now = monotonic_ns();
        if let Some(ended) = state.housekeeping(now, &mut on) {
            return Ok(ended);
        }
        let flow = match state.next_step(strategy, now) {
            HybridStep::Poll | HybridStep::PollFrom(_) => {
                poll_once(sources, &mut state.predictors, strategy.yields(), &mut on)
            }
            HybridStep::SleepUntil(until) => {
                let timeout = Duration::from_nanos(until.saturating_sub(now));
                let waited = Waited {
                    waitset: &waitset,
                    guards: &guards,
                    stop_guard: stop_guard.as_ref(),
                };
                match sleep_on_events(&waited, &mut state.predictors, timeout, &mut on)? {
                    Some(flow) => flow,
                    None => return Ok(Ended::Signal),
                }
            }
        };
        if flow == Flow::Stop {
            return Ok(Ended::Stopped);
        }
    }
}

/// What [`wait_loop`] keeps between passes.
struct LoopState {
    tick_ns: u64,
    next_tick: u64,
    predictors: Vec<ArrivalPredictor>,
    lateness: WakeLateness,
    next_signal_check: u64,
}

impl LoopState {
    fn new(tick: Duration, sources: usize) -> Self {
        let tick_ns = tick.as_nanos() as u64;
        Self {
            tick_ns,
            next_tick: monotonic_ns() + tick_ns,
            predictors: vec![ArrivalPredictor::default(); sources],
            lateness: WakeLateness::default(),
            next_signal_check: 0,
        }
    }

    /// The termination check and the tick; `Some` when the loop ends.
    fn housekeeping(&mut self, now: u64, on: &mut impl FnMut(Wake) -> Flow) -> Option<Ended> {
        if now >= self.next_signal_check {
            if crate::stop::requested() {
                return Some(Ended::Signal);
            }
            // A cheap check (an atomic load), but not needed on every poll.
            self.next_signal_check = now + 1_000_000;
        }
        if now >= self.next_tick {
            self.next_tick = now + self.tick_ns;
            if on(Wake::Tick) == Flow::Stop {
                return Some(Ended::Stopped);
            }
        }
        None
    }

    /// Poll now or sleep on the events until when: the strategy's choice, with hybrid's wait
    /// for its polling window resolved here.
    fn next_step(&mut self, strategy: WaitStrategy, now: u64) -> HybridStep {
        let step = match strategy {
            WaitStrategy::Event => HybridStep::SleepUntil(self.next_tick),
            WaitStrategy::Spin { .. } => HybridStep::Poll,
            WaitStrategy::Hybrid { window, .. } => {
                hybrid_step(&self.predictors, window, now, self.next_tick)
            }
        };
        match step {
            HybridStep::PollFrom(opens) => self.approach(opens, now),
            step => step,
        }
    }

    /// Until the polling window opens at `opens`: far away, on the events; close, with a
    /// precise timer (then poll).
    fn approach(&mut self, opens: u64, now: u64) -> HybridStep {
        let target = self.lateness.target_for(opens);
        if target.saturating_sub(now) >= EVENT_SLEEP_MARGIN_NS {
            // Whole milliseconds on the events, ending at least 1 ms before `target`.
            let whole_ms = (target - now) / 1_000_000 - 1;
            HybridStep::SleepUntil(now + whole_ms * 1_000_000)
        } else {
            if target > now {
                std::thread::sleep(Duration::from_nanos(target - now));
                self.lateness.observe(target, monotonic_ns());
            }
            HybridStep::Poll
        }
    }
}

/// The waitset of a [`wait_loop`] and its attachments.
struct Waited<'r, 'w, 'a> {
    waitset: &'r WaitSet<ipc::Service>,
    guards: &'r [WaitSetGuard<'w, 'a, ipc::Service>],
    /// The stop socket's attachment ([`crate::stop::watch`]).
    stop_guard: Option<&'r WaitSetGuard<'w, 'a, ipc::Service>>,
}

/// Sleeps in the waitset for at most `timeout`, handing every channel with an event to `on`;
/// `None` when a stop signal ended the sleep.
fn sleep_on_events(
    waited: &Waited<'_, '_, '_>,
    predictors: &mut [ArrivalPredictor],
    timeout: Duration,
    on: &mut impl FnMut(Wake) -> Flow,
) -> Result<Option<Flow>, IpcError> {
    let mut flow = Flow::Continue;
    waited
        .waitset
        .wait_and_process_once_with_timeout(
            |id| {
                let woken_ns = monotonic_ns();
                if waited.stop_guard.is_some_and(|g| id.has_event_from(g)) {
                    crate::stop::seen_on_watch();
                }
                for (source, guard) in waited.guards.iter().enumerate() {
                    if id.has_event_from(guard) {
                        predictors[source].observe(woken_ns);
                        flow = on(Wake::Ready { source, woken_ns });
                    }
                }
                match flow {
                    Flow::Continue => CallbackProgression::Continue,
                    Flow::Stop => CallbackProgression::Stop,
                }
            },
            timeout,
        )
        .map_err(|e| IpcError::Transfer(format!("waitset: {}", iox_words(&e))))?;
    // iceoryx2 reports every EINTR as an interrupt, including the one after SIGSTOP/SIGCONT:
    // only a stop request ends the loop.
    if crate::stop::requested() {
        Ok(None)
    } else {
        Ok(Some(flow))
    }
}

/// One pass over the subscribers: hands every channel with a buffered message to `on`.
fn poll_once(
    sources: &[&dyn Waitable],
    predictors: &mut [ArrivalPredictor],
    yield_core: bool,
    on: &mut impl FnMut(Wake) -> Flow,
) -> Flow {
    for (source, channel) in sources.iter().enumerate() {
        if channel.has_pending() {
            let woken_ns = monotonic_ns();
            predictors[source].observe(woken_ns);
            if on(Wake::Ready { source, woken_ns }) == Flow::Stop {
                return Flow::Stop;
            }
        }
    }
    if yield_core {
        // sched_yield: returns at once when nothing else wants this core.
        std::thread::yield_now();
    } else {
        core::hint::spin_loop();
    }
    Flow::Continue
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn periodic(period: u64, arrivals: u64) -> ArrivalPredictor {
        let mut p = ArrivalPredictor::default();
        for i in 1..=arrivals {
            p.observe(i * period);
        }
        p
    }

    #[test]
    fn a_periodic_stream_is_predicted_one_period_ahead() {
        let p = periodic(6 * MS, 10);
        assert_eq!(p.next_expected(60 * MS), Some(66 * MS));
        // Missed predictions roll forward by whole periods.
        assert_eq!(p.next_expected(66 * MS + 1), Some(72 * MS));
    }

    #[test]
    fn one_early_arrival_does_not_move_the_period() {
        let mut p = periodic(6 * MS, 10);
        for at in [63, 66, 72, 78, 84] {
            p.observe(at * MS);
        }
        assert_eq!(p.next_expected(84 * MS), Some(90 * MS));
    }

    #[test]
    fn a_late_arrival_does_not_move_the_prediction_late() {
        // On the 6 ms grid, then one message 3 ms late: the next one is still expected on the
        // grid (an arrival+period prediction would expect it at 69 ms and miss it).
        let mut p = periodic(6 * MS, 10);
        p.observe(63 * MS);
        assert_eq!(p.next_expected(63 * MS), Some(66 * MS));
        // Arrivals late by a varying delay: the least late one sets the phase.
        let mut p = periodic(6 * MS, 10);
        for (i, late) in [40_000u64, 5_000, 90_000, 20_000].iter().enumerate() {
            p.observe((i as u64 + 11) * 6 * MS + late);
        }
        assert_eq!(p.next_expected(84 * MS), Some(90 * MS + 5_000));
    }

    #[test]
    fn a_burst_does_not_shrink_the_period() {
        let mut p = periodic(6 * MS, 10);
        p.observe(60 * MS + 500);
        assert_eq!(p.next_expected(60 * MS), Some(66 * MS));
    }

    #[test]
    fn hybrid_polls_only_inside_the_window_around_the_expected_arrival() {
        let p = [periodic(6 * MS, 10)];
        let window = Duration::from_micros(200);
        let far = 1000 * MS;
        // A quarter of the window before the expected arrival, three quarters after.
        assert_eq!(
            hybrid_step(&p, window, 61 * MS, far),
            HybridStep::PollFrom(66 * MS - 50_000)
        );
        assert_eq!(
            hybrid_step(&p, window, 66 * MS - 40_000, far),
            HybridStep::Poll
        );
        assert_eq!(
            hybrid_step(&p, window, 66 * MS + 140_000, far),
            HybridStep::Poll
        );
        // Past the window: sleep until the next period's window (the arrival was missed).
        assert_eq!(
            hybrid_step(&p, window, 66 * MS + 160_000, far),
            HybridStep::PollFrom(72 * MS - 50_000)
        );
        // The housekeeping tick caps the sleep.
        assert_eq!(
            hybrid_step(&p, window, 61 * MS, 62 * MS),
            HybridStep::SleepUntil(62 * MS)
        );
    }

    #[test]
    fn hybrid_wakes_early_by_the_learned_lateness() {
        let mut late = WakeLateness::default();
        for i in 0..20 {
            late.observe(i * MS, i * MS + 80_000);
        }
        let target = late.target_for(10 * MS);
        assert!(
            (10 * MS - 81_000..=10 * MS - 79_000).contains(&target),
            "{target}"
        );
        // One long preemption moves the estimate by at most a quarter of the cap.
        late.observe(0, 100 * MS);
        assert!(late.target_for(10 * MS) >= 10 * MS - 81_000 - MAX_LATENESS_NS / 4);
    }

    #[test]
    fn a_message_sent_during_the_drain_is_noticed_when_taken() {
        // Waiting ended at 100; one message sent at 90 (pending), one at 150 (arrived later).
        assert_eq!(noticed_ns(100, 90, 120), 100);
        assert_eq!(noticed_ns(100, 150, 160), 160);
        assert_eq!(noticed_ns(100, 100, 160), 100);
    }

    #[test]
    fn hybrid_sleeps_until_it_has_learned_a_period() {
        let mut p = ArrivalPredictor::default();
        p.observe(5 * MS);
        let step = hybrid_step(&[p], Duration::from_micros(200), 6 * MS, 9 * MS);
        assert_eq!(step, HybridStep::SleepUntil(9 * MS));
    }
}

//! `classifier run [--library L] [--hop H]`: the live classifier node.
//!
//! Subscribes to `NS/samples`, assembles windows of `WINDOW_LEN` samples and publishes one
//! [`ClassificationResult`] per window on `NS/results`, using exactly the classification code of
//! `classifier file` (classifier-core's `classify`).
//!
//! Which windows: windows are aligned to sample sequence numbers. Without `--hop` the node
//! classifies `[j N, (j + 1) N)` for every j, which is exactly one wake of `sim-publisher
//! stream`. With `--hop H` it classifies the window ending at every sequence number `s` with
//! `(s + 1) % H == 0` (and `s + 1 >= N`): sliding windows, which may straddle two wakes (flagged
//! `MIXED_WAKES`). Windows that began before the node joined the stream are skipped (they were
//! never whole here); every other due window gets a result, valid or not:
//! - a NaN/Inf sample inside the window: `NON_FINITE`, no label;
//! - lost samples inside the window: `GAP`, no label;
//! - a publisher restart (new stream id, or sequence numbers going back) starts a fresh
//!   alignment at the new stream's sequence 0; the first result after it carries
//!   `STREAM_RESTARTED`.
//!
//! The node waits for samples as `--wait` says (default: asleep in an iceoryx2 WaitSet on the
//! samples' event; `spin`, `hybrid`: see `pipeline::wait`), reports silence, and exits cleanly
//! on SIGINT/SIGTERM/SIGHUP/SIGQUIT (`pipeline::stop`), removing its iceoryx2 resources.
//! SIGSTOP/SIGCONT is not a stop. A second `classifier run` in the namespace is refused.
//! Its summary counts the windows it could not classify, by reason.
//!
//! A lateral line (`NS/array`, see [`array`]) is classified with the array library into the
//! same results, each preceded by its [`pipeline::ArrayEstimate`] on `NS/wake`; `--array-library`
//! chooses the library (default: the committed lateral-line library).
//!
//! Beside every result it publishes a [`TrackState`] on `NS/track` (see [`crate::track`]): the
//! current regime fused over the windows so far, and change events, each also printed as one
//! `change` line. A publisher restart starts a fresh track.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use classifier_core::config::F_MAX;
use classifier_core::spectrum::Spectrum;
use pipeline::wait::{Ended, Flow, Wake};
use pipeline::{
    ClassificationResult, DEFAULT_NAMESPACE, DeadNodeSweep, RECEIVE_DEADLINE, Receiver,
    SampleBatch, Sender, ServiceNames, TrackState, status,
};

use crate::assembler::{Assembler, DueWindow};
use crate::engine::{Engine, parse_set};
use crate::track::{Answer, HalfSeen, Seen, TrackModel, Tracker};

/// Writes a due window's identity into its result, with no label yet: its place in the
/// stream, its last batch's wake, truth and times, its status flags and the samples lost so
/// far. A macro, not a function, because the two assemblers' due windows ([`DueWindow`] and the
/// array's) are different types whose fields share these names.
macro_rules! fill_identity {
    ($due:expr, $result:expr) => {{
        let (due, result) = ($due, $result);
        result.window_first_seq = due.first_seq;
        result.window_last_seq = due.last_seq;
        result.wake_id = due.last.wake_id;
        result.truth = due.last.truth;
        result.last_sample_sent_ns = due.last.sent_ns;
        result.received_ns = due.last.received_ns;
        result.status = due.status;
        result.label = pipeline::NO_LABEL;
        result.dt = classifier_core::config::DT;
        result.lost_samples = due.lost_samples;
    }};
}

mod array;

#[derive(clap::Args)]
pub struct Args {
    /// Library file, at most 8 MiB (default: the library embedded in the binary).
    #[arg(long)]
    library: Option<PathBuf>,
    /// Also classify the sliding window every H samples, 1..=65536 (for a lateral line H
    /// rounded up to a multiple of 8, the decimation: said on the start line).
    #[arg(long, value_parser = pipeline::cli::range::int_in(1, pipeline::cli::limits::MAX_HOP))]
    hop: Option<u64>,
    /// Array library for a lateral-line stream (`NS/array`), at most 8 MiB (default: the
    /// embedded library of the default lateral line).
    #[arg(long)]
    array_library: Option<PathBuf>,
    /// Feature set of the embedded library used when --library is not given.
    #[arg(long, default_value = "field", value_parser = parse_set)]
    feature_set: classifier_core::features::FeatureSet,
    /// Neighbours for the vote, 0..=15 (0: the library's k).
    #[arg(long, default_value_t = 0, value_parser = pipeline::cli::range::int_in(0, classifier_core::config::K_MAX))]
    k: usize,
    /// Service namespace (`NS/samples`, `NS/results`), at most 247 bytes.
    #[arg(long, default_value = DEFAULT_NAMESPACE, value_parser = pipeline::cli::namespace)]
    services: String,
    /// Print only the start line and the final summary.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    wait: pipeline::WaitArgs,
    /// After a stop, classify the latest window N times back to back and print the timing as
    /// one JSON line (the warm peer of the live classification time), 0..=100000; 0: off.
    #[arg(long, default_value_t = 0, value_parser = pipeline::cli::range::int_in(0usize, 100_000))]
    warm_bench: usize,
    /// Tracker: probability that the regime stays from one window to the next, [0.5, 1).
    #[arg(long, default_value_t = TrackModel::default().stay, value_parser = pipeline::cli::range::f64_in(0.5, 0.999_999_999))]
    track_stay: f64,
    /// Tracker: probability that a window answers its regime, [0.2, 1).
    #[arg(long, default_value_t = TrackModel::default().hit, value_parser = pipeline::cli::range::f64_in(0.2, 0.999_999))]
    track_hit: f64,
}

/// How long the samples may stay silent before the node says so (and then again every period).
const SILENCE_REPORT: Duration = Duration::from_secs(5);

/// Windows that got a result without a label, by reason (a window can have several).
#[derive(Debug, Default, Clone, Copy)]
struct Unclassified {
    gap: u64,
    non_finite: u64,
    fit_failed: u64,
}

/// Classifies due windows and publishes their results.
struct ResultPublisher {
    engine: Engine,
    k: usize,
    /// Where classifier-core computes the spectrum; the result's spectrum is read from it.
    scratch: Box<Spectrum>,
    /// The newest half of the latest window, mirrored (the tracker's second classification).
    half_window: Box<[f32; classifier_core::config::WINDOW_LEN]>,
    results: Sender<ClassificationResult>,
    node_id: u64,
    quiet: bool,
    published: u64,
    invalid: u64,
    unclassified: Unclassified,
    failure: Option<anyhow::Error>,
    /// When the current wait ended (stamped into the results of the batches it drains).
    woken_ns: u64,
    /// One-way hop of the latest batch that closed no window (the inspector's baseline).
    batch_hop_ns: u64,
    track: TrackPublisher,
}

/// The tracker of the current stream and its port.
struct TrackPublisher {
    sender: Sender<TrackState>,
    model: TrackModel,
    /// The library's kNN scale of each feature (the tracker's distances).
    scale: Vec<f32>,
    tracker: Tracker,
    stream_id: Option<u64>,
    published: u64,
    /// Stream, truth and wake of the latest batch, and the sequence number where that wake
    /// began.
    truth: Option<(u64, u8, u64, u64)>,
}

impl TrackPublisher {
    /// Remembers where the truth's wake began (segments are whole batches, so this is
    /// exact). A new wake of the same label begins a segment too: windows across two streets
    /// of one label are a mix of two wakes, not a steady stretch of one.
    fn note_truth(&mut self, batch: &SampleBatch) {
        match self.truth {
            Some((stream, truth, wake, _))
                if stream == batch.stream_id && truth == batch.truth && wake == batch.wake_id => {}
            _ => {
                self.truth = Some((batch.stream_id, batch.truth, batch.wake_id, batch.first_seq));
            }
        }
    }

    /// Feeds one published window to the tracker (`newest_quiet`: the quiet test of its
    /// newest samples, when it had whole ones) and publishes the state; a change line unless
    /// `quiet`.
    fn follow(
        &mut self,
        result: &ClassificationResult,
        newest_quiet: Option<bool>,
        half: Option<HalfSeen<'_>>,
        node_id: u64,
        quiet: bool,
    ) -> Result<(), pipeline::IpcError> {
        if self.stream_id != Some(result.stream_id) || result.status & status::STREAM_RESTARTED != 0
        {
            self.tracker = Tracker::new(self.model, &self.scale);
            self.stream_id = Some(result.stream_id);
        }
        // A failed fit on whole samples is evidence too: no wake the library could know.
        let whole = result.status & (status::GAP | status::NON_FINITE) == 0;
        let answer = if whole {
            Answer::Regime(result.label())
        } else {
            Answer::Nothing
        };
        let count = usize::from(result.feature_count).min(result.features.len());
        let features = &result.features[..count];
        let step = self.tracker.push(Seen {
            answer,
            quiet: newest_quiet.filter(|_| whole),
            features: (count > 0).then_some(features),
            last_seq: result.window_last_seq,
            half: half.filter(|_| whole),
        });
        let (tracker, track_seq) = (&self.tracker, self.published);
        let truth_since = self
            .truth
            .filter(|(stream, _, _, _)| *stream == result.stream_id)
            .map_or(u64::MAX, |(_, _, _, since)| since);
        let mut state = TrackState::empty();
        tracker.fill(&step, &mut state);
        state.track_seq = track_seq;
        state.node_id = node_id;
        state.stream_id = result.stream_id;
        state.window_last_seq = result.window_last_seq;
        state.window_index = result.window_index;
        state.truth = result.truth;
        state.truth_since_seq = truth_since;
        self.sender.send(&state)?;
        self.published += 1;
        if let (Some(since), false) = (step.change, quiet) {
            println!(
                "change seq={} to {} from {} at seq={since} confidence={:.3}",
                result.window_last_seq,
                label_name(state.regime),
                label_name(state.previous),
                state.confidence
            );
        }
        Ok(())
    }
}

fn label_name(byte: u8) -> &'static str {
    classifier_core::WakeLabel::from_u8(byte).map_or("unknown", classifier_core::WakeLabel::name)
}

impl ResultPublisher {
    /// Classifies `window` (when whole) and publishes its result, valid or not.
    fn publish(&mut self, window: &DueWindow, stream_id: u64) {
        let (engine, k, scratch) = (&self.engine, self.k, &mut *self.scratch);
        let (result_seq, node_id) = (self.published, self.node_id);
        let (woken_ns, batch_hop_ns) = (self.woken_ns, self.batch_hop_ns);
        let mut status = window.status;
        let mut copy = ClassificationResult::empty();
        let sent = self.results.send_with(|result| {
            classify_into(engine, k, scratch, window, result);
            status = result.status;
            result.window_index = window.index;
            result.result_seq = result_seq;
            result.node_id = node_id;
            result.stream_id = stream_id;
            result.woken_ns = woken_ns;
            result.batch_hop_ns = batch_hop_ns;
            result.result_sent_ns = pipeline::monotonic_ns();
            copy = *result;
        });
        if let Err(e) = sent {
            self.failure.get_or_insert(e.into());
        }
        // After the result: tracking adds nothing to the window's latency.
        let newest_quiet = window.samples.map(crate::quiet::is_quiet);
        let half = window.samples.map(|samples| self.classify_half(samples));
        let half_seen = half.as_ref().map(|h| HalfSeen {
            answer: h
                .as_ref()
                .map_or(Answer::Regime(None), |c| Answer::Regime(c.answer())),
            features: h.as_ref().ok().map(|c| c.extraction.features.as_slice()),
        });
        if let Err(e) = self
            .track
            .follow(&copy, newest_quiet, half_seen, node_id, self.quiet)
        {
            self.failure.get_or_insert(e.into());
        }
        self.count(status);
        if !self.quiet {
            println!(
                "window seq={}..={} status={status:#x}",
                window.first_seq, window.last_seq
            );
        }
        self.published += 1;
    }
}

impl ResultPublisher {
    /// Classifies the newest half of `samples` ([`classifier_core::half_window`]) with the
    /// same library, for the tracker.
    fn classify_half(
        &mut self,
        samples: &[f32; classifier_core::config::WINDOW_LEN],
    ) -> Result<classifier_core::Classification, classifier_core::ClassifyError> {
        classifier_core::half_window::mirror_newest_half(samples, &mut self.half_window);
        self.engine
            .classify(&self.half_window, &mut self.scratch, self.k)
    }

    fn count(&mut self, flags: u32) {
        let u = &mut self.unclassified;
        u.gap += u64::from(flags & status::GAP != 0);
        u.non_finite += u64::from(flags & status::NON_FINITE != 0);
        u.fit_failed += u64::from(flags & status::CLASSIFY_FAILED != 0);
        self.invalid += u64::from(flags & status::NO_LABEL_MASK != 0);
    }
}

/// Fills `result` from one due window: classification when the samples are whole.
fn classify_into(
    engine: &Engine,
    k: usize,
    scratch: &mut Spectrum,
    window: &DueWindow,
    result: &mut ClassificationResult,
) {
    fill_identity!(window, &mut *result);
    let Some(samples) = window.samples else {
        return;
    };
    result.window_ready_ns = pipeline::monotonic_ns();
    let classified = engine.classify(samples, scratch, k);
    result.classified_ns = pipeline::monotonic_ns();
    match classified {
        Ok(c) => {
            match c.answer() {
                Some(label) => result.label = label.to_u8(),
                None => result.status |= status::UNKNOWN,
            }
            result.votes = c.counts;
            result.nearest_distance = c.nearest_distance;
            let values = c.extraction.features.as_slice();
            result.features[..values.len()].copy_from_slice(values);
            result.feature_count = values.len() as u8;
            let fit = &c.extraction.fit;
            result.fit = [fit.mu, fit.a, fit.sigma];
            let band = scratch.band(F_MAX);
            let n = band.len().min(result.spectrum.len());
            result.spectrum[..n].copy_from_slice(&band[..n]);
        }
        Err(_) => result.status |= status::CLASSIFY_FAILED,
    }
}

/// The node between wake-ups: the sample port, the assembler and the result side.
struct NodeLoop<'a> {
    node: &'a iceoryx2::prelude::Node<pipeline::IoxService>,
    sweep: DeadNodeSweep,
    samples: &'a Receiver<SampleBatch>,
    array_batches: &'a Receiver<pipeline::ArrayBatch>,
    array: array::ArrayPath,
    assembler: Assembler,
    out: ResultPublisher,
    silent_since: Option<Instant>,
    last_samples: Instant,
}

impl NodeLoop<'_> {
    /// Handles one wake-up of the wait loop.
    fn on_wake(&mut self, wake: Wake) -> Flow {
        // Only on the housekeeping tick: a sweep lists and checks every node of the domain
        // (hundreds of microseconds), which on a message's path was the tail of its window.
        if wake == Wake::Tick {
            self.sweep.tick(self.node);
        }
        match wake {
            Wake::Ready { source, woken_ns } => {
                self.silent_since = None;
                self.last_samples = Instant::now();
                if source == 1 {
                    self.array
                        .on_batches(self.array_batches, &mut self.out, woken_ns);
                } else {
                    self.on_samples(woken_ns);
                }
            }
            Wake::Tick if self.last_samples.elapsed() >= RECEIVE_DEADLINE => self.on_silence(),
            Wake::Tick => {}
        }
        if self.out.failure.is_some() {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }

    fn on_silence(&mut self) {
        let since = *self.silent_since.get_or_insert_with(Instant::now);
        if !self.out.quiet && since.elapsed() > SILENCE_REPORT {
            println!("no samples for {:.0} s", since.elapsed().as_secs_f64());
            self.silent_since = Some(Instant::now());
        }
    }

    fn on_samples(&mut self, woken_ns: u64) {
        let (assembler, out) = (&mut self.assembler, &mut self.out);
        let drained = self.samples.drain(|batch| {
            let received_ns = pipeline::monotonic_ns();
            out.woken_ns = pipeline::wait::noticed_ns(woken_ns, batch.sent_ns, received_ns);
            let published_before = out.published;
            out.track.note_truth(batch);
            assembler.push(batch, received_ns, |window| {
                out.publish(&window, batch.stream_id)
            });
            // The baseline is a wake-up hop: batches that arrived during the drain had none.
            if out.published == published_before && batch.sent_ns <= woken_ns {
                out.batch_hop_ns = woken_ns - batch.sent_ns;
            }
        });
        if let Err(e) = drained {
            self.out.failure.get_or_insert(e.into());
        }
    }

    /// Times `runs` classifications of the latest window (see [`crate::warm`]); `None` without
    /// a whole window.
    fn warm_bench(&mut self, runs: usize) -> Option<pipeline::Percentiles> {
        let window = self.assembler.latest_window()?;
        let out = &mut self.out;
        crate::warm::measure(&out.engine, window, &mut out.scratch, out.k, runs)
    }

    fn summary(&self, outcome: Ended) -> String {
        let u = self.out.unclassified;
        let sent = self.out.results.stats();
        let array = &self.array;
        let array_text = if array.windows_published + array.dropped_frames > 0 {
            format!(
                "array: {} windows, lost {} frames, {} restarts, cut by a restart {}, \
                 {} streams refused ({} frames dropped); ",
                array.windows_published,
                array.lost(),
                array.restarts(),
                array.cut_by_restart(),
                array.refused_streams,
                array.dropped_frames
            )
        } else {
            String::new()
        };
        format!(
            "published {} results ({} without label); lost {} samples, {} stream restarts; \
             unclassified windows: gap {}, non-finite {}, fit failed {}, cut by a restart {}; \
             {} result deliveries discarded for stalled subscribers; {array_text}{}",
            self.out.published,
            self.out.invalid,
            self.assembler.lost(),
            self.assembler.restarts(),
            u.gap,
            u.non_finite,
            u.fit_failed,
            self.assembler.cut_by_restart(),
            sent.discarded,
            match outcome {
                Ended::Signal => "stopped by signal",
                Ended::Stopped => "stopped",
            }
        )
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let engine =
        Engine::load(args.library.as_deref(), args.feature_set).context("loading the library")?;
    let scale = engine.table().header().scaling.scale.to_vec();
    let names = ServiceNames::new(&args.services);
    let node = pipeline::create_node("ll-classifier")?;
    let samples: Receiver<SampleBatch> = Receiver::open(&node, &names)?;
    let results: Sender<ClassificationResult> = Sender::open(&node, &names)?;
    let track: Sender<TrackState> = Sender::open(&node, &names)?;
    let array_batches: Receiver<pipeline::ArrayBatch> = Receiver::open(&node, &names)?;
    let array = array::ArrayPath::open(
        &node,
        &names,
        args.array_library.as_deref(),
        args.hop,
        args.warm_bench > 0,
    )?;
    let node_id = pipeline::run_id();
    println!(
        "classifying {} and {} -> {}, {}, {} (node {node_id:016x}, library {}, {}, {})",
        names.samples(),
        names.array(),
        names.results(),
        names.wake(),
        names.track(),
        engine.describe(),
        array.describe(args.hop),
        match args.hop {
            Some(h) => format!("hop {h}"),
            None => "aligned windows".to_string(),
        }
    );
    let mut state = NodeLoop {
        node: &node,
        sweep: DeadNodeSweep::default(),
        samples: &samples,
        array_batches: &array_batches,
        array,
        assembler: Assembler::new(args.hop),
        out: ResultPublisher {
            engine,
            k: args.k,
            scratch: Box::new(Spectrum::new()),
            half_window: Box::new([0.0; classifier_core::config::WINDOW_LEN]),
            results,
            node_id,
            quiet: args.quiet,
            published: 0,
            invalid: 0,
            unclassified: Unclassified::default(),
            failure: None,
            woken_ns: 0,
            batch_hop_ns: 0,
            track: TrackPublisher {
                sender: track,
                model: TrackModel {
                    stay: args.track_stay,
                    hit: args.track_hit,
                },
                tracker: Tracker::new(TrackModel::default(), &scale),
                scale,
                stream_id: None,
                published: 0,
                truth: None,
            },
        },
        silent_since: None,
        last_samples: Instant::now(),
    };
    let outcome = pipeline::wait_loop(
        args.wait.strategy(),
        &[&samples, &array_batches],
        RECEIVE_DEADLINE,
        |wake| state.on_wake(wake),
    )?;
    if let Some(e) = state.out.failure.take() {
        return Err(e);
    }
    if args.warm_bench > 0 {
        let single = state.warm_bench(args.warm_bench);
        let array = state.array.warm_bench(args.warm_bench);
        println!("{}", crate::warm::json_line(single, array));
    }
    println!("{}", state.summary(outcome));
    Ok(())
}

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
//! The node sleeps in an iceoryx2 WaitSet on the samples' event (deadline: it reports silence)
//! and exits cleanly on SIGINT/SIGTERM, removing its iceoryx2 resources.

use std::collections::VecDeque;
use std::path::PathBuf;

use anyhow::Context;
use classifier_core::config::WINDOW_LEN;
use pipeline::{
    ClassificationResult, Continuity, DEFAULT_NAMESPACE, GapCounter, NO_LABEL, RECEIVE_DEADLINE,
    Receiver, SPECTRUM_BINS, SampleBatch, Sender, ServiceNames, status,
};

#[derive(clap::Args)]
pub struct Args {
    /// Library file (default: the library embedded in the binary).
    #[arg(long)]
    library: Option<PathBuf>,
    /// Also classify the sliding window every H samples.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    hop: Option<u64>,
    /// Feature set of the embedded library used when --library is not given.
    #[arg(long, default_value = "paper", value_parser = parse_set)]
    feature_set: classifier_core::features::FeatureSet,
    /// Neighbours for the vote (default: the library's k).
    #[arg(long, default_value_t = 0)]
    k: usize,
    /// Service namespace (`NS/samples`, `NS/results`).
    #[arg(long, default_value = DEFAULT_NAMESPACE)]
    services: String,
    /// Print only the start line and the final summary.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    wait: pipeline::WaitArgs,
}

fn parse_set(s: &str) -> Result<classifier_core::features::FeatureSet, String> {
    classifier_core::features::FeatureSet::parse(s)
        .ok_or_else(|| format!("unknown feature set {s:?} (paper or enhanced)"))
}

/// Per-batch facts needed later for a window's wake, truth and timestamps.
#[derive(Debug, Clone, Copy)]
struct BatchMeta {
    first_seq: u64,
    end_seq: u64,
    wake_id: u64,
    truth: u8,
    sent_ns: u64,
    received_ns: u64,
}

/// Turns the batch stream into due windows. Pure bookkeeping (no iceoryx2): unit-tested below.
struct Assembler {
    window: seam::Window,
    hop: u64,
    gaps: GapCounter,
    stream_id: Option<u64>,
    /// First sequence number seen in the current stream: windows starting earlier are skipped.
    joined_at: u64,
    /// Latest sequence number that ended a run of good samples (gap or NaN) — windows starting
    /// at or before it are invalid. `None`: none in this stream.
    last_gap_at: Option<u64>,
    last_non_finite_at: Option<u64>,
    restarted: bool,
    metas: VecDeque<BatchMeta>,
    buffer: Box<[f32; WINDOW_LEN]>,
}

/// A window that is due, with what is known about it.
struct DueWindow<'a> {
    first_seq: u64,
    last_seq: u64,
    status: u32,
    samples: Option<&'a [f32; WINDOW_LEN]>,
    last: BatchMeta,
    /// Samples lost so far (all streams).
    lost_samples: u64,
}

impl Assembler {
    fn new(hop: Option<u64>) -> Self {
        Self {
            window: seam::Window::new(),
            hop: hop.unwrap_or(WINDOW_LEN as u64),
            gaps: GapCounter::default(),
            stream_id: None,
            joined_at: 0,
            last_gap_at: None,
            last_non_finite_at: None,
            restarted: false,
            metas: VecDeque::new(),
            buffer: Box::new([0.0; WINDOW_LEN]),
        }
    }

    /// Feeds one batch; calls `on_window` for every window that became due inside it.
    fn push(
        &mut self,
        batch: &SampleBatch,
        received_ns: u64,
        mut on_window: impl FnMut(DueWindow),
    ) {
        let samples = batch.valid();
        let len = samples.len() as u64;
        if len == 0 {
            return;
        }
        let continuity = self.gaps.observe(batch.stream_id, batch.first_seq, len);
        match continuity {
            Continuity::InOrder if self.stream_id.is_none() => self.start_stream(batch, false),
            Continuity::InOrder => {}
            Continuity::Gap(_) => {
                self.last_gap_at = Some(batch.first_seq);
            }
            Continuity::Restarted => self.start_stream(batch, true),
        }
        let meta = BatchMeta {
            first_seq: batch.first_seq,
            end_seq: batch.first_seq + len,
            wake_id: batch.wake_id,
            truth: batch.truth,
            sent_ns: batch.sent_ns,
            received_ns,
        };
        self.metas.push_back(meta);
        // Keep just enough batch history to cover one window.
        while self
            .metas
            .front()
            .is_some_and(|m| m.end_seq + (WINDOW_LEN as u64) < meta.end_seq)
        {
            self.metas.pop_front();
        }
        for (i, &u) in samples.iter().enumerate() {
            let seq = batch.first_seq + i as u64;
            if self.window.push(seq, u).is_err() && !u.is_finite() {
                self.last_non_finite_at = Some(seq);
            }
            let end = seq + 1;
            if !end.is_multiple_of(self.hop) || end < WINDOW_LEN as u64 {
                continue;
            }
            let first_seq = end - WINDOW_LEN as u64;
            if first_seq < self.joined_at {
                continue;
            }
            let mut flags = 0;
            if self.last_gap_at.is_some_and(|g| g > first_seq) {
                flags |= status::GAP;
            }
            if self.last_non_finite_at.is_some_and(|n| n >= first_seq) {
                flags |= status::NON_FINITE;
            }
            if std::mem::take(&mut self.restarted) {
                flags |= status::STREAM_RESTARTED;
            }
            let first_wake = self
                .metas
                .iter()
                .find(|m| m.first_seq <= first_seq && first_seq < m.end_seq)
                .map_or(meta.wake_id, |m| m.wake_id);
            if first_wake != meta.wake_id {
                flags |= status::MIXED_WAKES;
            }
            let ready = flags & status::NO_LABEL_MASK == 0
                && self
                    .window
                    .copy_latest(&mut self.buffer)
                    .is_ok_and(|newest| newest == seq);
            if !ready && flags & status::NO_LABEL_MASK == 0 {
                // Not whole for a reason the flags missed: treat as lost samples.
                flags |= status::GAP;
            }
            on_window(DueWindow {
                first_seq,
                last_seq: seq,
                status: flags,
                samples: ready.then_some(&*self.buffer),
                last: meta,
                lost_samples: self.gaps.lost,
            });
        }
    }

    fn start_stream(&mut self, batch: &SampleBatch, restarted: bool) {
        self.stream_id = Some(batch.stream_id);
        self.joined_at = batch.first_seq;
        self.last_gap_at = None;
        self.last_non_finite_at = None;
        self.restarted = restarted;
        self.metas.clear();
        self.window.reset();
    }
}

/// Fills `result` from one due window: classification when the samples are whole.
fn classify_into(
    engine: &seam::Engine,
    k: usize,
    window: &DueWindow,
    result: &mut ClassificationResult,
) {
    result.window_first_seq = window.first_seq;
    result.window_last_seq = window.last_seq;
    result.wake_id = window.last.wake_id;
    result.truth = window.last.truth;
    result.last_sample_sent_ns = window.last.sent_ns;
    result.received_ns = window.last.received_ns;
    result.status = window.status;
    result.label = NO_LABEL;
    result.dt = classifier_core::config::DT;
    result.lost_samples = window.lost_samples;
    let Some(samples) = window.samples else {
        return;
    };
    result.window_ready_ns = pipeline::monotonic_ns();
    let classified = engine.classify(samples, k, &mut result.spectrum);
    result.classified_ns = pipeline::monotonic_ns();
    match classified {
        Ok(outcome) => {
            result.label = outcome.label.to_u8();
            result.votes = outcome.counts;
            result.nearest_distance = outcome.nearest_distance;
            result.features = outcome.features;
            result.feature_count = outcome.feature_count as u8;
            result.fit = outcome.fit;
        }
        Err(_) => result.status |= status::CLASSIFY_FAILED,
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let engine = seam::Engine::load(args.library.as_deref(), args.feature_set)
        .context("loading the library")?;
    let names = ServiceNames::new(&args.services);
    let node = pipeline::create_node("ll-classifier")?;
    let samples: Receiver<SampleBatch> = Receiver::open(&node, &names)?;
    let results: Sender<ClassificationResult> = Sender::open(&node, &names)?;
    let node_id = pipeline::run_id();
    println!(
        "classifying {} -> {} (node {node_id:016x}, library {}, {})",
        names.samples(),
        names.results(),
        engine.describe(),
        match args.hop {
            Some(h) => format!("hop {h}"),
            None => "aligned windows".to_string(),
        }
    );

    let mut assembler = Assembler::new(args.hop);
    let mut published = 0u64;
    let mut invalid = 0u64;
    let mut last_samples = std::time::Instant::now();
    let mut silence_reported = last_samples;
    let mut failure: Option<anyhow::Error> = None;
    // One-way hop of the latest batch that closed no window (the baseline the inspector shows).
    let mut batch_hop_ns = 0u64;

    let outcome = pipeline::wait_loop(
        args.wait.strategy(),
        &[&samples],
        RECEIVE_DEADLINE,
        |wake| {
            let woken_ns = match wake {
                pipeline::Wake::Ready { woken_ns, .. } => woken_ns,
                pipeline::Wake::Tick => {
                    let silent = last_samples.elapsed().min(silence_reported.elapsed());
                    if !args.quiet && silent > std::time::Duration::from_secs(5) {
                        println!("no samples for {:.0} s", last_samples.elapsed().as_secs_f64());
                        silence_reported = std::time::Instant::now();
                    }
                    return pipeline::wait::Flow::Continue;
                }
            };
            let drained = samples.drain(|batch| {
                let received_ns = pipeline::monotonic_ns();
                let published_before = published;
                assembler.push(batch, received_ns, |window| {
                    let sent = results.send_with(|result| {
                        classify_into(&engine, args.k, &window, result);
                        result.result_seq = published;
                        result.node_id = node_id;
                        result.stream_id = batch.stream_id;
                        result.woken_ns = woken_ns;
                        result.batch_hop_ns = batch_hop_ns;
                        result.result_sent_ns = pipeline::monotonic_ns();
                    });
                    match sent {
                        Ok(_) => {}
                        Err(e) => {
                            failure.get_or_insert(e.into());
                        }
                    }
                    if window.status & status::NO_LABEL_MASK != 0 {
                        invalid += 1;
                    }
                    if !args.quiet {
                        println!(
                            "window seq={}..={} status={:#x}",
                            window.first_seq, window.last_seq, window.status
                        );
                    }
                    published += 1;
                });
                if published == published_before {
                    batch_hop_ns = woken_ns.saturating_sub(batch.sent_ns);
                }
            });
            match drained {
                Ok(n) if n > 0 => last_samples = std::time::Instant::now(),
                Ok(_) => {}
                Err(e) => {
                    failure.get_or_insert(e.into());
                }
            }
            if failure.is_some() {
                pipeline::wait::Flow::Stop
            } else {
                pipeline::wait::Flow::Continue
            }
        },
    )?;
    if let Some(e) = failure {
        return Err(e);
    }
    println!(
        "published {published} results ({invalid} without label); lost {} samples, {} stream restarts; {}",
        assembler.gaps.lost,
        assembler.gaps.restarts,
        match outcome {
            pipeline::wait::Ended::Signal => "stopped by signal",
            pipeline::wait::Ended::Stopped => "stopped",
        }
    );
    Ok(())
}

/// The one place the node touches classifier-core's classification: the same table loading and
/// the same `Spectrum::compute` + `extract_from_spectrum` + `classify` chain that
/// `classify_window` (and so `classifier file`) runs, with the spectrum kept for the result.
mod seam {
    use super::*;
    use classifier_core::WakeLabel;
    use classifier_core::classify::classify;
    use classifier_core::config::F_MAX;
    use classifier_core::features::{FeatureSet, extract_from_spectrum};
    use classifier_core::library::OwnedLibrary;
    use classifier_core::spectrum::Spectrum;
    use classifier_core::{Table, default_library};

    pub use classifier_core::window::Window as CoreWindow;

    /// The window ring: classifier-core's, at the default length.
    pub type Window = CoreWindow<WINDOW_LEN>;

    /// What a classified window contributes to its result.
    pub struct Outcome {
        pub label: WakeLabel,
        pub counts: [u8; 4],
        pub nearest_distance: f32,
        pub features: [f32; classifier_core::config::MAX_FEATURES],
        pub feature_count: usize,
        pub fit: [f32; 3],
    }

    /// The loaded library.
    pub enum Engine {
        Embedded(FeatureSet, Table<'static>),
        File(PathBuf, OwnedLibrary),
    }

    impl Engine {
        /// `--library L`, else the embedded library of `set` (as `classifier file` does).
        pub fn load(path: Option<&std::path::Path>, set: FeatureSet) -> anyhow::Result<Self> {
            Ok(match path {
                Some(path) => Engine::File(path.to_path_buf(), OwnedLibrary::load(path)?),
                None => Engine::Embedded(
                    set,
                    default_library::for_set(set)
                        .with_context(|| format!("embedded {set} library"))?,
                ),
            })
        }

        fn table(&self) -> Table<'_> {
            match self {
                Engine::Embedded(_, table) => table.clone(),
                Engine::File(_, owned) => owned.table(),
            }
        }

        pub fn describe(&self) -> String {
            let table = self.table();
            let origin = match self {
                Engine::Embedded(set, _) => format!("embedded {set}"),
                Engine::File(path, _) => path.display().to_string(),
            };
            format!(
                "{origin}, {} entries, {} features",
                table.len(),
                table.dim()
            )
        }

        pub fn classify(
            &self,
            samples: &[f32; WINDOW_LEN],
            k: usize,
            spectrum_out: &mut [f32; SPECTRUM_BINS],
        ) -> anyhow::Result<Outcome> {
            let table = self.table();
            let set = table.feature_set();
            let spectrum = Spectrum::compute(samples, set.taper())?;
            let band = spectrum.band(F_MAX);
            let n = band.len().min(SPECTRUM_BINS);
            spectrum_out[..n].copy_from_slice(&band[..n]);
            spectrum_out[n..].fill(0.0);
            let extraction = extract_from_spectrum(samples, &spectrum, set)?;
            let c = classify(&table, &extraction, k)?;
            let values = c.extraction.features.as_slice();
            let mut features = [0.0; classifier_core::config::MAX_FEATURES];
            features[..values.len()].copy_from_slice(values);
            let fit = &c.extraction.fit;
            Ok(Outcome {
                label: c.label,
                counts: c.counts,
                nearest_distance: c.nearest_distance,
                features,
                feature_count: values.len(),
                fit: [fit.mu, fit.a, fit.sigma],
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pipeline::BATCH_CAPACITY;

    const N: u64 = WINDOW_LEN as u64;

    /// A batch of a smooth signal (the assembler only cares about sequence numbers and NaNs).
    fn batch(stream_id: u64, first_seq: u64, wake_id: u64) -> SampleBatch {
        let mut b = SampleBatch::empty();
        b.stream_id = stream_id;
        b.first_seq = first_seq;
        b.wake_id = wake_id;
        b.truth = 2;
        b.count = BATCH_CAPACITY as u32;
        for (i, u) in b.samples.iter_mut().enumerate() {
            *u = ((first_seq + i as u64) as f32 * 0.01).sin();
        }
        b
    }

    /// Feeds batches covering `[from, to)` (wake = seq / N) and returns (first, last, status,
    /// whole) of every due window.
    fn feed(a: &mut Assembler, stream: u64, from: u64, to: u64) -> Vec<(u64, u64, u32, bool)> {
        feed_with(a, stream, from, to, |_| {})
    }

    fn feed_with(
        a: &mut Assembler,
        stream: u64,
        from: u64,
        to: u64,
        mut edit: impl FnMut(&mut SampleBatch),
    ) -> Vec<(u64, u64, u32, bool)> {
        let mut out = Vec::new();
        let mut seq = from;
        while seq < to {
            let mut b = batch(stream, seq, seq / N);
            edit(&mut b);
            a.push(&b, 0, |w| {
                out.push((w.first_seq, w.last_seq, w.status, w.samples.is_some()))
            });
            seq += BATCH_CAPACITY as u64;
        }
        out
    }

    #[test]
    fn aligned_windows_are_one_per_wake() {
        let mut a = Assembler::new(None);
        let due = feed(&mut a, 1, 0, 3 * N);
        assert_eq!(
            due,
            [
                (0, N - 1, 0, true),
                (N, 2 * N - 1, 0, true),
                (2 * N, 3 * N - 1, 0, true)
            ]
        );
    }

    #[test]
    fn hop_windows_slide_and_flag_mixed_wakes() {
        let mut a = Assembler::new(Some(1024));
        let due = feed(&mut a, 1, 0, 2 * N);
        let ends: Vec<u64> = due.iter().map(|d| d.1 + 1).collect();
        assert_eq!(ends, [4096, 5120, 6144, 7168, 8192]);
        assert_eq!(due[0].2, 0);
        assert!(due[1..4].iter().all(|d| d.2 == status::MIXED_WAKES && d.3));
        assert_eq!(due[4].2, 0, "window 4096..8192 is one wake again");
    }

    #[test]
    fn a_late_join_skips_the_partial_window() {
        let mut a = Assembler::new(None);
        let due = feed(&mut a, 1, N / 2, 3 * N);
        assert_eq!(due, [(N, 2 * N - 1, 0, true), (2 * N, 3 * N - 1, 0, true)]);
    }

    #[test]
    fn a_gap_invalidates_only_the_windows_it_touches() {
        let mut a = Assembler::new(None);
        let mut due = feed(&mut a, 1, 0, N + 640);
        // Lose 128 samples in the second window, then carry on.
        due.extend(feed(&mut a, 1, N + 768, 3 * N));
        assert_eq!(due.len(), 3);
        assert_eq!(due[0], (0, N - 1, 0, true));
        assert_eq!(due[1], (N, 2 * N - 1, status::GAP, false));
        assert_eq!(due[2], (2 * N, 3 * N - 1, 0, true));
        assert_eq!(a.gaps.lost, 128);
    }

    #[test]
    fn a_nan_invalidates_its_window_and_the_stream_recovers() {
        let mut a = Assembler::new(None);
        let due = feed_with(&mut a, 1, 0, 3 * N, |b| {
            if b.first_seq == N + 64 {
                b.samples[5] = f32::NAN;
            }
        });
        assert_eq!(due[0].2, 0);
        assert_eq!(due[1], (N, 2 * N - 1, status::NON_FINITE, false));
        assert_eq!(due[2], (2 * N, 3 * N - 1, 0, true));
    }

    #[test]
    fn a_restarted_publisher_realigns_at_its_sequence_zero() {
        let mut a = Assembler::new(None);
        let mut due = feed(&mut a, 1, 0, N + 10 * 64);
        due.extend(feed(&mut a, 2, 0, 2 * N));
        let firsts: Vec<(u64, u32)> = due.iter().map(|d| (d.0, d.2)).collect();
        assert_eq!(firsts, [(0, 0), (0, status::STREAM_RESTARTED), (N, 0)]);
        assert_eq!((a.gaps.lost, a.gaps.restarts), (0, 1));
    }

    #[test]
    fn the_window_handed_out_is_the_last_n_samples() {
        let mut a = Assembler::new(None);
        let mut seen = None;
        let mut seq = 0;
        while seq < 2 * N {
            let b = batch(1, seq, 0);
            a.push(&b, 0, |w| {
                if w.first_seq == N {
                    seen = w.samples.map(|s| (s[0], s[WINDOW_LEN - 1]));
                }
            });
            seq += 64;
        }
        let expect = |s: u64| (s as f32 * 0.01).sin();
        assert_eq!(seen, Some((expect(N), expect(2 * N - 1))));
    }
}

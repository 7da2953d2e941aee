//! The node's lateral-line path: `NS/array` frames in, the array classifier's answer out as a
//! [`ClassificationResult`] on `NS/results` (so every consumer of results, the tracker among
//! them, takes arrays unchanged) and, just before it, an [`ArrayEstimate`] on `NS/wake` with
//! the same `result_seq`: side, h, yaw and strength with their intervals, the channel faults,
//! and the truth the stream carried.
//!
//! The library is `--array-library L`, else the committed default of the lateral line
//! (`classifier_core::array::default`). A stream's channels come from its [`ArrayLayout`]
//! (`NS/layout`); they are matched to the library's by name, in any order. A stream whose
//! channels are not the library's is refused with one line on stderr and its frames are
//! dropped (counted), and the node carries on for the next stream.

use std::collections::HashMap;
use std::path::Path;

use anyhow::Context;
use classifier_core::array::{
    ArrayClassification, ArrayScratch, ArrayTable, ArrayWindow, Fault, classify_array_window,
};
use classifier_core::config::{ARRAY_BLOCKS, MAX_FEATURES};
use pipeline::array::{FAULT_DEAD, FAULT_NONE, FAULT_SATURATED, FAULT_STUCK};
use pipeline::{
    ArrayBatch, ArrayEstimate, ArrayLayout, ClassificationResult, Interval, Receiver, Sender,
    status,
};

use super::ResultPublisher;
use crate::array_assembler::{ArrayAssembler, ArrayDue};

/// What a stream's layout means for the node.
enum Accepted {
    /// Classify: library channel `c` is stream channel `order[c]`.
    Yes { order: Vec<usize> },
    /// Refused (said once).
    No,
}

/// The array side of the node.
pub(super) struct ArrayPath {
    layouts: Receiver<ArrayLayout>,
    estimates: Sender<ArrayEstimate>,
    table: ArrayTable<'static>,
    origin: String,
    /// Layouts announced, by stream id.
    known: HashMap<u64, ArrayLayout>,
    /// Verdict on each stream seen.
    verdicts: HashMap<u64, Accepted>,
    assembler: ArrayAssembler,
    scratch: Box<ArrayScratch>,
    /// The lead channel's blocks, for the quiet test.
    lead_blocks: Box<[f32; ARRAY_BLOCKS]>,
    /// Whether to keep `latest` (`--warm-bench`).
    keep_latest: bool,
    /// A copy of the latest decimated window classified, for `--warm-bench` only (copied after
    /// its result went out, outside every timed stage).
    latest: Option<Box<ArrayWindow>>,
    /// Frames dropped: refused streams, or no layout announced for them.
    pub(super) dropped_frames: u64,
    pub(super) refused_streams: u64,
    pub(super) windows_published: u64,
}

/// `--array-library L`, else the embedded lateral-line library, and a name for it.
/// A file that cannot be read or is no array library is a bad argument: one line, exit 2.
fn load(path: Option<&Path>) -> anyhow::Result<(ArrayTable<'static>, String)> {
    let bad = |path: &Path, e: &dyn std::error::Error| {
        let mut text = format!("--array-library {}: {e}", path.display());
        let mut cause = e.source();
        while let Some(c) = cause {
            text.push_str(&format!(": {c}"));
            cause = c.source();
        }
        pipeline::cli::BadArgument(text)
    };
    let (bytes, origin): (&'static [u8], String) = match path {
        Some(path) => {
            let bytes = pipeline::input::read_bounded(path, 8 << 20, "array library")
                .map_err(|e| bad(path, &e))?;
            let table = ArrayTable::decode(&bytes).map_err(|e| bad(path, &e))?;
            drop(table);
            (
                Box::leak(bytes.into_boxed_slice()),
                path.display().to_string(),
            )
        }
        None => (
            classifier_core::array::default::LATERAL_LINE,
            "embedded lateral-line".to_string(),
        ),
    };
    let table = ArrayTable::decode(bytes).with_context(|| format!("array library {origin}"))?;
    Ok((table, origin))
}

impl ArrayPath {
    /// Opens `NS/layout` and `NS/wake` and loads the array library.
    pub(super) fn open(
        node: &iceoryx2::prelude::Node<pipeline::IoxService>,
        names: &pipeline::ServiceNames,
        library: Option<&Path>,
        hop: Option<u64>,
        keep_latest: bool,
    ) -> anyhow::Result<Self> {
        let (table, origin) = load(library)?;
        Ok(Self {
            layouts: Receiver::open(node, names)?,
            estimates: Sender::open(node, names)?,
            table,
            origin,
            known: HashMap::new(),
            verdicts: HashMap::new(),
            assembler: ArrayAssembler::new(hop),
            scratch: Box::new(ArrayScratch::new()),
            lead_blocks: Box::new([0.0; ARRAY_BLOCKS]),
            keep_latest,
            latest: None,
            dropped_frames: 0,
            refused_streams: 0,
            windows_published: 0,
        })
    }

    /// For the start line; says the array hop when it is not `asked` (`--hop`).
    pub(super) fn describe(&self, asked: Option<u64>) -> String {
        let hop = self.assembler.hop();
        let rounded = match asked {
            Some(h) if h != hop => format!(
                ", array windows every {hop} frames (--hop {h} rounded up to a multiple of the \
                 decimation {})",
                classifier_core::config::ARRAY_DECIMATION
            ),
            _ => String::new(),
        };
        format!(
            "array library {}, {} entries, {} channels{rounded}",
            self.origin,
            self.table.len(),
            self.table.header().channels.len()
        )
    }

    /// Times `runs` classifications of the latest array window classified, as the node
    /// classifies a live one (see [`crate::warm`]); `None` without one.
    pub(super) fn warm_bench(&mut self, runs: usize) -> Option<pipeline::Percentiles> {
        let window = self.latest.as_deref()?;
        let (table, scratch) = (&self.table, &mut *self.scratch);
        crate::warm::time_runs(runs, || classify_array_window(table, window, scratch))
    }

    /// Frames lost in the array streams.
    pub(super) fn lost(&self) -> u64 {
        self.assembler.lost()
    }

    /// Publisher restarts of the array streams.
    pub(super) fn restarts(&self) -> u64 {
        self.assembler.restarts()
    }

    /// Windows cut by a restart.
    pub(super) fn cut_by_restart(&self) -> u64 {
        self.assembler.cut_by_restart()
    }

    /// Takes the announced layouts (checked; a forged one is ignored).
    fn take_layouts(&mut self) -> Result<(), pipeline::IpcError> {
        let known = &mut self.known;
        self.layouts.take(|layout| {
            if layout.is_consistent() {
                known.insert(layout.stream_id, *layout);
            }
        })?;
        // Only recent streams matter; a long-running node sees at most a few per restart.
        if self.known.len() > 64 {
            self.known.clear();
            self.verdicts.clear();
        }
        Ok(())
    }

    /// The verdict on `batch`'s stream, deciding it (one line when refused) on first sight.
    fn verdict(&mut self, batch: &ArrayBatch) -> Option<&Accepted> {
        if !self.verdicts.contains_key(&batch.stream_id) {
            let layout = *self
                .known
                .get(&batch.stream_id)
                .filter(|l| l.layout_id == batch.layout_id)?;
            let verdict = self.judge(&layout);
            self.verdicts.insert(batch.stream_id, verdict);
        }
        self.verdicts.get(&batch.stream_id)
    }

    /// Matches the stream's channels to the library's by name.
    fn judge(&mut self, layout: &ArrayLayout) -> Accepted {
        let have = layout.names();
        let want: Vec<&str> = self
            .table
            .header()
            .channels
            .iter()
            .map(|c| c.name.as_str())
            .collect();
        let order: Option<Vec<usize>> = want
            .iter()
            .map(|w| have.iter().position(|h| h == w))
            .collect();
        match order {
            Some(order) if have.len() == want.len() => Accepted::Yes { order },
            _ => {
                self.refused_streams += 1;
                eprintln!(
                    "classifier: refusing array stream {:016x}: its channels {} are not those of \
                     the array library {} ({}); give --array-library for this layout",
                    layout.stream_id,
                    have.join(","),
                    self.origin,
                    want.join(",")
                );
                Accepted::No
            }
        }
    }

    /// Handles every batch that arrived on `batches`; publishes the windows they complete.
    pub(super) fn on_batches(
        &mut self,
        batches: &Receiver<ArrayBatch>,
        out: &mut ResultPublisher,
        woken_ns: u64,
    ) {
        if let Err(e) = self.take_layouts() {
            out.failure.get_or_insert(e.into());
            return;
        }
        let mut pending = Vec::new();
        let drained = batches.drain(|batch| {
            pending.push((*batch, pipeline::monotonic_ns()));
        });
        if let Err(e) = drained {
            out.failure.get_or_insert(e.into());
        }
        for (batch, received_ns) in pending {
            self.on_batch(&batch, received_ns, woken_ns, out);
        }
    }

    fn on_batch(
        &mut self,
        batch: &ArrayBatch,
        received_ns: u64,
        woken_ns: u64,
        out: &mut ResultPublisher,
    ) {
        if !self.known.contains_key(&batch.stream_id) {
            // The layout is sent before the first batch: look once more.
            let _ = self.take_layouts();
        }
        let order = match self.verdict(batch) {
            Some(Accepted::Yes { order }) => order.clone(),
            _ => {
                self.dropped_frames += batch.frame_count() as u64;
                return;
            }
        };
        out.woken_ns = pipeline::wait::noticed_ns(woken_ns, batch.sent_ns, received_ns);
        let published_before = out.published;
        let Self {
            assembler,
            table,
            scratch,
            lead_blocks,
            estimates,
            windows_published,
            keep_latest,
            latest,
            ..
        } = self;
        assembler.push(batch, received_ns, &order, |due| {
            let mut path = WindowJob {
                table,
                scratch,
                lead_blocks,
                estimates,
                order: &order,
            };
            path.publish(&due, batch.stream_id, out);
            *windows_published += 1;
            if let (true, Some(window)) = (*keep_latest, due.decimated) {
                match latest {
                    Some(kept) => kept.as_mut().clone_from(window),
                    None => *latest = Some(Box::new(window.clone())),
                }
            }
        });
        if out.published == published_before && batch.sent_ns <= woken_ns {
            out.batch_hop_ns = woken_ns - batch.sent_ns;
        }
    }
}

/// What one due window needs.
struct WindowJob<'a> {
    table: &'a ArrayTable<'static>,
    scratch: &'a mut ArrayScratch,
    lead_blocks: &'a mut [f32; ARRAY_BLOCKS],
    estimates: &'a mut Sender<ArrayEstimate>,
    order: &'a [usize],
}

impl WindowJob<'_> {
    /// Classifies the window (when whole) and publishes its estimate, then its result.
    fn publish(&mut self, due: &ArrayDue, stream_id: u64, out: &mut ResultPublisher) {
        let mut result = ClassificationResult::empty();
        fill_identity!(due, &mut result);
        let mut estimate = ArrayEstimate::empty();
        fill_truth(due, &mut estimate);
        // The firmware's path: the window decimated on ingest.
        let mut quiet = None;
        if let Some(window) = due.decimated {
            result.window_ready_ns = pipeline::monotonic_ns();
            let classified = classify_array_window(self.table, window, self.scratch);
            result.classified_ns = pipeline::monotonic_ns();
            match classified {
                Ok(c) => {
                    fill_answer(&c, self.order, &mut result, &mut estimate);
                    quiet = Some(self.lead_is_quiet(window, c.features.lead));
                }
                Err(_) => result.status |= status::CLASSIFY_FAILED,
            }
        }
        result.window_index = due.index;
        result.result_seq = out.published;
        result.node_id = out.node_id;
        result.stream_id = stream_id;
        result.woken_ns = out.woken_ns;
        result.batch_hop_ns = out.batch_hop_ns;
        estimate.result_seq = out.published;
        estimate.node_id = out.node_id;
        estimate.stream_id = stream_id;
        estimate.window_last_seq = due.last_seq;
        // Read by the result's receivers when the result wakes them: no notification of its own.
        if let Err(e) = self.estimates.send_unnotified(&estimate) {
            out.failure.get_or_insert(e.into());
        }
        out.send_result(result, due.first_seq, quiet);
    }

    /// The quiet test on the lead channel's block averages: the channel where the wake was
    /// loudest over the window is the last to fall to the noise.
    fn lead_is_quiet(&mut self, window: &ArrayWindow, lead: usize) -> bool {
        let _ = window.channel(lead, self.lead_blocks);
        crate::quiet::is_quiet_blocks(self.lead_blocks)
    }
}

/// The wake's true side, h, yaw and strength, from its last batch.
fn fill_truth(due: &ArrayDue, estimate: &mut ArrayEstimate) {
    estimate.truth_side = due.last.truth_side;
    estimate.truth_h = due.last.truth_h;
    estimate.truth_yaw = due.last.truth_yaw;
    estimate.truth_strength = due.last.truth_strength;
}

fn interval(e: classifier_core::array::Estimate) -> Interval {
    Interval {
        value: e.value,
        lo: e.lo,
        hi: e.hi,
    }
}

/// The answer into the result (label, votes, distance, leading features) and the estimate.
fn fill_answer(
    c: &ArrayClassification,
    order: &[usize],
    result: &mut ClassificationResult,
    estimate: &mut ArrayEstimate,
) {
    match c.label {
        Some(label) => result.label = label.to_u8(),
        None => result.status |= status::UNKNOWN,
    }
    result.votes[c.voted.vote_class() as usize] = c.votes;
    result.nearest_distance = c.distance;
    let values = c.features.as_slice();
    let n = values.len().min(MAX_FEATURES);
    result.features[..n].copy_from_slice(&values[..n]);
    result.feature_count = n as u8;
    estimate.distance = c.distance;
    estimate.confidence = c.confidence;
    estimate.h = interval(c.h);
    estimate.yaw = interval(c.yaw);
    estimate.strength = interval(c.strength);
    estimate.side = c.side as u8;
    estimate.voted = c.voted.to_u8();
    estimate.votes = c.votes;
    estimate.k = c.k;
    estimate.channels = order.len() as u8;
    // Library order back to the stream's, so a consumer reads them against the layout.
    estimate.lead = order.get(c.features.lead).map_or(u8::MAX, |&s| s as u8);
    for (library_c, fault) in c.features.faults.iter().take(order.len()).enumerate() {
        if let Some(slot) = estimate.faults.get_mut(order[library_c]) {
            *slot = match fault {
                None => FAULT_NONE,
                Some(Fault::Dead) => FAULT_DEAD,
                Some(Fault::Stuck) => FAULT_STUCK,
                Some(Fault::Saturated) => FAULT_SATURATED,
            };
        }
    }
}

impl ResultPublisher {
    /// Publishes a result built by the array path, then its track state (`quiet`: the quiet
    /// test of its lead channel); counts and logs it as [`ResultPublisher::publish`] does.
    fn send_result(
        &mut self,
        mut result: ClassificationResult,
        first_seq: u64,
        quiet: Option<bool>,
    ) {
        result.result_sent_ns = pipeline::monotonic_ns();
        if let Err(e) = self.results.send(&result) {
            self.failure.get_or_insert(e.into());
        }
        if let Err(e) = self
            .track
            .follow(&result, quiet, None, self.node_id, self.quiet)
        {
            self.failure.get_or_insert(e.into());
        }
        self.count(result.status);
        if !self.quiet {
            println!(
                "window seq={first_seq}..={} status={:#x}",
                result.window_last_seq, result.status
            );
        }
        self.published += 1;
    }
}

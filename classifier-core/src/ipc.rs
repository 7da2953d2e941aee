//! The two iceoryx2 channels of the live pipeline and their one message type each.
//!
//! ```text
//!  sim-publisher stream ──SampleBatch──▶ classifier run ──ClassificationResult──▶ inspector
//!            └──────────────────SampleBatch (display, latency baseline)─────────────▲
//! ```
//!
//! Every channel is a publish-subscribe service plus an event service of the same name: the
//! sender publishes, then notifies; receivers sleep in a [`iceoryx2::prelude::WaitSet`] on the
//! event's listener (with a deadline, so they also notice silence) and never spin.
//!
//! Loss policy (iceoryx2's defaults — buffer 2, safe overflow on — would drop the oldest sample
//! silently): safe overflow is off, subscriber buffers hold [`SUBSCRIBER_BUFFER`] messages and
//! publishers use [`BackpressureStrategy::RetryUntilDelivered`], so a slow consumer slows the
//! sender instead of losing data. Only a consumer that stalls for longer than [`STALL_LIMIT`]
//! (stopped, hung) is given up on for that message, so it cannot freeze the whole pipeline; the
//! sender counts those discards and every receiver counts sequence gaps, so a loss is always
//! reported, never silent.
//!
//! Sequence numbers count samples, not batches, from 0 at each publisher start; `stream_id`
//! changes when a publisher restarts, which lets a receiver tell "publisher came back" from
//! "samples were lost".
//!
//! Window alignment: the stream sends every wake for a whole number of windows
//! ([`crate::config::WINDOW_LEN`] samples each, a multiple of [`BATCH_CAPACITY`]), so a window
//! `[j N, (j + 1) N)` aligned to sequence numbers contains exactly one wake and batches never
//! straddle a wake change. With `--hop H` the node also classifies the sliding windows ending at
//! every sequence number `s` with `(s + 1) % H == 0`; those may straddle two wakes and are flagged
//! [`status::MIXED_WAKES`].
//!
//! Timestamps are `CLOCK_MONOTONIC` nanoseconds ([`monotonic_ns`]), comparable between processes
//! on one machine: the latency of a window is "result received" minus
//! [`ClassificationResult::last_sample_sent_ns`].

use core::time::Duration;

use iceoryx2::config::Config;
use iceoryx2::port::BackpressureAction;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use crate::config::{MAX_FEATURES, WINDOW_LEN};

/// The iceoryx2 service flavour of every pipeline port (inter-process, shared memory).
pub type IoxService = iceoryx2::service::ipc::Service;

/// Samples in one [`SampleBatch`].
pub const BATCH_CAPACITY: usize = 64;
const _: () = assert!(
    WINDOW_LEN.is_multiple_of(BATCH_CAPACITY),
    "a batch must never straddle windows"
);

/// Single-sided spectrum bins carried in a result: `k = 1..=SPECTRUM_BINS`, `f_k = k / (N dt)`,
/// which covers the fit band `0 < f <= 5` at the default window (204 bins).
pub const SPECTRUM_BINS: usize = 204;

/// Messages a subscriber buffers before the publisher has to wait (per subscriber).
/// 1024 batches = 16 windows of samples: seconds of slack even at `--max-rate`.
pub const SUBSCRIBER_BUFFER: usize = 1024;

/// How long a publisher retries delivery to a full subscriber before discarding for it.
pub const STALL_LIMIT: Duration = Duration::from_secs(10);

/// Receivers wake at least this often when nothing arrives (to check signals and report silence).
pub const RECEIVE_DEADLINE: Duration = Duration::from_millis(500);

/// Default namespace of the service names.
pub const DEFAULT_NAMESPACE: &str = "lateral-line";

/// Environment variable that overrides iceoryx2's file prefix (`iox2_`). Tests set it so each
/// test's shared-memory and node files are its own and can be checked for leftovers.
pub const IOX2_PREFIX_ENV: &str = "LATERAL_LINE_IOX2_PREFIX";

/// `truth` / `label` byte meaning "no label" (unknown wake, invalid window).
pub const NO_LABEL: u8 = u8::MAX;

/// One batch of consecutive sensor samples `U'`.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
#[type_name("lateral_line::SampleBatch")]
pub struct SampleBatch {
    /// Sequence number of `samples[0]` (samples since the publisher started).
    pub first_seq: u64,
    /// Random per publisher run; changes when a publisher restarts.
    pub stream_id: u64,
    /// Monotonic ns when the batch was handed to iceoryx2.
    pub sent_ns: u64,
    /// Index of the wake these samples belong to (0, 1, 2, ... per publisher run).
    pub wake_id: u64,
    /// Simulation time of `samples[0]`, convective units.
    pub t0: f64,
    /// Sampling interval, convective units.
    pub dt: f32,
    /// Valid samples in `samples` (1..=`BATCH_CAPACITY`).
    pub count: u32,
    /// True regime of the wake ([`crate::WakeLabel`] byte, or [`NO_LABEL`]), for evaluation.
    pub truth: u8,
    /// Reserved, zero.
    pub reserved: [u8; 7],
    /// `U'` samples; only the first `count` are meaningful.
    pub samples: [f32; BATCH_CAPACITY],
}

impl SampleBatch {
    /// An empty batch (count 0).
    pub const fn empty() -> Self {
        Self {
            first_seq: 0,
            stream_id: 0,
            sent_ns: 0,
            wake_id: 0,
            t0: 0.0,
            dt: 0.0,
            count: 0,
            truth: NO_LABEL,
            reserved: [0; 7],
            samples: [0.0; BATCH_CAPACITY],
        }
    }

    /// The valid samples.
    pub fn valid(&self) -> &[f32] {
        &self.samples[..(self.count as usize).min(BATCH_CAPACITY)]
    }
}

/// Bits of [`ClassificationResult::status`]. Zero means a clean, labelled window.
pub mod status {
    /// The window held NaN or infinite samples: not classified.
    pub const NON_FINITE: u32 = 1 << 0;
    /// Samples inside the window were lost (sequence gap): not classified.
    pub const GAP: u32 = 1 << 1;
    /// The window spans two wakes (only sliding `--hop` windows can).
    pub const MIXED_WAKES: u32 = 1 << 2;
    /// The classifier rejected the window (fit or feature failure): no label.
    pub const CLASSIFY_FAILED: u32 = 1 << 3;
    /// The window starts right after a publisher restart.
    pub const STREAM_RESTARTED: u32 = 1 << 4;

    /// Flags that mean the window carries no label.
    pub const NO_LABEL_MASK: u32 = NON_FINITE | GAP | CLASSIFY_FAILED;

    /// Human-readable names of the set bits.
    pub fn names(status: u32) -> impl Iterator<Item = &'static str> {
        [
            (NON_FINITE, "non-finite"),
            (GAP, "gap"),
            (MIXED_WAKES, "mixed-wakes"),
            (CLASSIFY_FAILED, "classify-failed"),
            (STREAM_RESTARTED, "stream-restarted"),
        ]
        .into_iter()
        .filter(move |(bit, _)| status & bit != 0)
        .map(|(_, name)| name)
    }
}

/// The classification of one window.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
#[type_name("lateral_line::ClassificationResult")]
pub struct ClassificationResult {
    /// Results published by this classifier run so far, from 0 (gap detection downstream).
    pub result_seq: u64,
    /// Random per classifier run.
    pub node_id: u64,
    /// `stream_id` of the samples.
    pub stream_id: u64,
    /// Sequence number of the window's first sample.
    pub window_first_seq: u64,
    /// Sequence number of the window's last sample.
    pub window_last_seq: u64,
    /// Wake of the window's last sample.
    pub wake_id: u64,
    /// Publisher's `sent_ns` of the batch holding the window's last sample.
    pub last_sample_sent_ns: u64,
    /// Monotonic ns when the classifier received that batch.
    pub received_ns: u64,
    /// Monotonic ns just before the result was published.
    pub result_sent_ns: u64,
    /// Samples the classifier has lost since it started (all streams).
    pub lost_samples: u64,
    /// Distance to the nearest library entry (NaN without a label).
    pub nearest_distance: f32,
    /// Sample interval of the window.
    pub dt: f32,
    /// Feature vector; the first `feature_count` are meaningful. Paper mode: `(mu, a, sigma)`.
    pub features: [f32; MAX_FEATURES],
    /// The Gaussian fitted to the spectrum, `(mu, a, sigma)` (zero when invalid), whatever the
    /// feature set (for display).
    pub fit: [f32; 3],
    /// Single-sided amplitude spectrum, bins `k = 1..=SPECTRUM_BINS` (zero when invalid).
    pub spectrum: [f32; SPECTRUM_BINS],
    /// `status::*` bits.
    pub status: u32,
    /// kNN votes per [`crate::VoteClass`] (2S, E1, O1, O2).
    pub votes: [u8; 4],
    /// Number of meaningful entries in `features`.
    pub feature_count: u8,
    /// Predicted [`crate::WakeLabel`] byte, or [`NO_LABEL`].
    pub label: u8,
    /// True label of the window's last sample ([`NO_LABEL`] if unknown).
    pub truth: u8,
    /// Reserved, zero.
    pub reserved: [u8; 5],
}

impl ClassificationResult {
    /// A result with no label and everything zero.
    pub const fn empty() -> Self {
        Self {
            result_seq: 0,
            node_id: 0,
            stream_id: 0,
            window_first_seq: 0,
            window_last_seq: 0,
            wake_id: 0,
            last_sample_sent_ns: 0,
            received_ns: 0,
            result_sent_ns: 0,
            lost_samples: 0,
            nearest_distance: f32::NAN,
            dt: 0.0,
            features: [0.0; MAX_FEATURES],
            fit: [0.0; 3],
            spectrum: [0.0; SPECTRUM_BINS],
            status: 0,
            votes: [0; 4],
            feature_count: 0,
            label: NO_LABEL,
            truth: NO_LABEL,
            reserved: [0; 5],
        }
    }

    /// Predicted label, if any.
    pub fn label(&self) -> Option<crate::WakeLabel> {
        crate::WakeLabel::from_u8(self.label)
    }

    /// True label, if known.
    pub fn truth(&self) -> Option<crate::WakeLabel> {
        crate::WakeLabel::from_u8(self.truth)
    }
}

/// `CLOCK_MONOTONIC` in nanoseconds: the same clock in every process of the machine.
pub fn monotonic_ns() -> u64 {
    let ts = rustix::time::clock_gettime(rustix::time::ClockId::Monotonic);
    (ts.tv_sec as u64)
        .wrapping_mul(1_000_000_000)
        .wrapping_add(ts.tv_nsec as u64)
}

/// A random-enough 64-bit id for a process run (stream or node id): time and pid mixed.
pub fn run_id() -> u64 {
    let mut x = monotonic_ns() ^ (u64::from(std::process::id()) << 32);
    // splitmix64 finaliser: nearby inputs give unrelated ids.
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// The service names of one pipeline instance.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceNames {
    /// The namespace, e.g. `lateral-line` or `lateral-line/test-42`.
    pub namespace: String,
}

impl ServiceNames {
    /// Names under `namespace` (must be non-empty).
    pub fn new(namespace: &str) -> Self {
        Self {
            namespace: namespace.trim_end_matches('/').to_string(),
        }
    }

    /// `NS/samples`: the sensor stream.
    pub fn samples(&self) -> String {
        format!("{}/samples", self.namespace)
    }

    /// `NS/results`: the classification results.
    pub fn results(&self) -> String {
        format!("{}/results", self.namespace)
    }
}

impl Default for ServiceNames {
    fn default() -> Self {
        Self::new(DEFAULT_NAMESPACE)
    }
}

/// Errors of setting up or using a channel; each wraps iceoryx2's own error text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum IpcError {
    /// The node could not be created.
    Node(String),
    /// A service could not be opened or created (mismatching settings, bad name, ...).
    Service(String),
    /// A port (publisher, subscriber, notifier, listener) could not be created.
    Port(String),
    /// Sending or receiving failed.
    Transfer(String),
}

impl core::fmt::Display for IpcError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            IpcError::Node(e) => write!(f, "cannot create iceoryx2 node: {e}"),
            IpcError::Service(e) => write!(f, "cannot open iceoryx2 service: {e}"),
            IpcError::Port(e) => write!(f, "cannot create iceoryx2 port: {e}"),
            IpcError::Transfer(e) => write!(f, "iceoryx2 transfer failed: {e}"),
        }
    }
}

impl core::error::Error for IpcError {}

static PREFIX_OVERRIDE: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

/// Makes this process use `prefix` as its iceoryx2 file prefix (before any node is created),
/// overriding [`IOX2_PREFIX_ENV`]. The demo uses it for a private domain it can remove entirely.
pub fn set_iox2_prefix(prefix: &str) {
    if let Ok(mut slot) = PREFIX_OVERRIDE.lock() {
        *slot = Some(prefix.to_string());
    }
}

/// iceoryx2 configuration of every pipeline process: defaults, with the file prefix taken from
/// [`set_iox2_prefix`] or else [`IOX2_PREFIX_ENV`] when set.
pub fn iox2_config() -> Config {
    let mut config = Config::default();
    let chosen = PREFIX_OVERRIDE.lock().ok().and_then(|p| p.clone());
    if let Some(prefix) = chosen.or_else(|| std::env::var(IOX2_PREFIX_ENV).ok())
        && let Ok(name) = FileName::new(prefix.as_bytes())
    {
        config.global.prefix = name;
    }
    config
}

/// The iceoryx2 file prefix in effect (`iox2_` unless overridden).
pub fn iox2_prefix() -> String {
    iox2_config().global.prefix.to_string()
}

/// Creates this process's node and removes what crashed pipeline processes left behind, so a
/// restarted publisher finds free publisher slots.
pub fn create_node(name: &str) -> Result<Node<ipc::Service>, IpcError> {
    let node_name = NodeName::new(name).map_err(|e| IpcError::Node(format!("{e:?}")))?;
    let node = NodeBuilder::new()
        .name(&node_name)
        .config(&iox2_config())
        .create::<ipc::Service>()
        .map_err(|e| IpcError::Node(e.to_string()))?;
    let _ = node.try_cleanup_dead_nodes();
    // iceoryx2 installs its SIGINT/SIGTERM handler on first use: do it now, so a Ctrl-C that
    // arrives before the first wait is reported instead of killing the process uncleanly.
    let _ = node.wait(Duration::ZERO);
    Ok(node)
}

fn service_name(name: &str) -> Result<ServiceName, IpcError> {
    ServiceName::new(name).map_err(|e| IpcError::Service(format!("{name}: {e:?}")))
}

/// Sending end of one channel: publisher plus notifier.
pub struct Sender<T: core::fmt::Debug + ZeroCopySend + 'static> {
    publisher: Publisher<ipc::Service, T, ()>,
    notifier: Notifier<ipc::Service>,
}

/// Receiving end of one channel: subscriber plus the listener to wait on.
pub struct Receiver<T: core::fmt::Debug + ZeroCopySend + 'static> {
    subscriber: Subscriber<ipc::Service, T, ()>,
    listener: Listener<ipc::Service>,
}

macro_rules! open_pubsub {
    ($node:expr, $name:expr, $ty:ty) => {
        $node
            .service_builder(&service_name($name)?)
            .publish_subscribe::<$ty>()
            .enable_safe_overflow(false)
            .subscriber_max_buffer_size(SUBSCRIBER_BUFFER)
            .history_size(0)
            .max_publishers(4)
            .max_subscribers(8)
            .max_nodes(16)
            .open_or_create()
            .map_err(|e| IpcError::Service(format!("{}: {e}", $name)))?
    };
}

fn open_event(
    node: &Node<ipc::Service>,
    name: &str,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, IpcError> {
    node.service_builder(&service_name(name)?)
        .event()
        .max_notifiers(8)
        .max_listeners(8)
        .max_nodes(16)
        .open_or_create()
        .map_err(|e| IpcError::Service(format!("{name} (event): {e}")))
}

/// Which channel a port belongs to; fixes the payload type per service name.
pub trait Channel: core::fmt::Debug + ZeroCopySend + Copy + 'static {
    /// The service name of this channel under `names`.
    fn service(names: &ServiceNames) -> String;
}

impl Channel for SampleBatch {
    fn service(names: &ServiceNames) -> String {
        names.samples()
    }
}

impl Channel for ClassificationResult {
    fn service(names: &ServiceNames) -> String {
        names.results()
    }
}

/// What a [`Sender`] has given up on so far.
#[derive(Debug, Default, Clone, Copy)]
pub struct SendStats {
    /// Messages sent.
    pub sent: u64,
    /// Messages that reached no subscriber at all.
    pub unreceived: u64,
}

impl<T: Channel> Sender<T> {
    /// Opens (or creates) `T`'s channel under `names` and a publisher on it.
    pub fn open(node: &Node<ipc::Service>, names: &ServiceNames) -> Result<Self, IpcError> {
        let name = T::service(names);
        let service = open_pubsub!(node, &name, T);
        let publisher = service
            .publisher_builder()
            .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
            .set_backpressure_handler(|info: &iceoryx2::port::BackpressureInfo| {
                if info.elapsed_time > STALL_LIMIT {
                    BackpressureAction::DiscardData
                } else {
                    BackpressureAction::Retry
                }
            })
            .create()
            .map_err(|e| IpcError::Port(format!("publisher on {name}: {e}")))?;
        let notifier = open_event(node, &name)?
            .notifier_builder()
            .create()
            .map_err(|e| IpcError::Port(format!("notifier on {name}: {e}")))?;
        Ok(Self {
            publisher,
            notifier,
        })
    }

    /// Publishes one message and wakes the receivers. Returns how many subscribers got it.
    pub fn send(&self, message: &T) -> Result<usize, IpcError> {
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(|e| IpcError::Transfer(e.to_string()))?;
        let sample = sample.write_payload(*message);
        let receivers = sample
            .send()
            .map_err(|e| IpcError::Transfer(e.to_string()))?;
        self.notifier
            .notify()
            .map_err(|e| IpcError::Transfer(e.to_string()))?;
        Ok(receivers)
    }

    /// Publishes a message built in place (saves a copy of large payloads), then notifies.
    pub fn send_with(&self, fill: impl FnOnce(&mut T)) -> Result<usize, IpcError>
    where
        T: Default,
    {
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(|e| IpcError::Transfer(e.to_string()))?;
        let mut sample = sample.write_payload(T::default());
        fill(sample.payload_mut());
        let receivers = sample
            .send()
            .map_err(|e| IpcError::Transfer(e.to_string()))?;
        self.notifier
            .notify()
            .map_err(|e| IpcError::Transfer(e.to_string()))?;
        Ok(receivers)
    }

    /// Subscribers currently connected (delivers pending connection updates first).
    pub fn update_connections(&self) -> Result<(), IpcError> {
        use iceoryx2::port::update_connections::UpdateConnections;
        self.publisher
            .update_connections()
            .map_err(|e| IpcError::Transfer(format!("{e:?}")))
    }
}

impl Default for SampleBatch {
    fn default() -> Self {
        Self::empty()
    }
}

impl Default for ClassificationResult {
    fn default() -> Self {
        Self::empty()
    }
}

impl<T: Channel> Receiver<T> {
    /// Opens (or creates) `T`'s channel under `names` with a subscriber and a listener.
    pub fn open(node: &Node<ipc::Service>, names: &ServiceNames) -> Result<Self, IpcError> {
        let name = T::service(names);
        let service = open_pubsub!(node, &name, T);
        let subscriber = service
            .subscriber_builder()
            .buffer_size(SUBSCRIBER_BUFFER)
            .create()
            .map_err(|e| IpcError::Port(format!("subscriber on {name}: {e}")))?;
        let listener = open_event(node, &name)?
            .listener_builder()
            .create()
            .map_err(|e| IpcError::Port(format!("listener on {name}: {e}")))?;
        Ok(Self {
            subscriber,
            listener,
        })
    }

    /// The listener to attach to a [`WaitSet`].
    pub fn listener(&self) -> &Listener<ipc::Service> {
        &self.listener
    }

    /// Consumes pending notifications, then hands every buffered message to `on_message`.
    /// Returns how many messages were handled.
    pub fn drain(&self, mut on_message: impl FnMut(&T)) -> Result<usize, IpcError> {
        self.listener
            .try_wait(|_| {})
            .map_err(|e| IpcError::Transfer(format!("{e:?}")))?;
        let mut handled = 0;
        while let Some(sample) = self
            .subscriber
            .receive()
            .map_err(|e| IpcError::Transfer(e.to_string()))?
        {
            on_message(sample.payload());
            handled += 1;
        }
        Ok(handled)
    }
}

/// Counts lost messages in a sequence-numbered stream that may restart.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct GapCounter {
    expected: Option<(u64, u64)>,
    /// Units (samples or results) known to be lost.
    pub lost: u64,
    /// Times the source restarted (new id).
    pub restarts: u64,
}

/// What [`GapCounter::observe`] found about one message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Continuity {
    /// The message follows the previous one.
    InOrder,
    /// `n` units are missing before this message.
    Gap(u64),
    /// The source restarted (new id) or went backwards: start afresh.
    Restarted,
}

impl GapCounter {
    /// Records a message from source `id` covering sequence numbers `[first, first + len)`.
    pub fn observe(&mut self, id: u64, first: u64, len: u64) -> Continuity {
        let outcome = match self.expected {
            None => Continuity::InOrder,
            Some((expected_id, _)) if expected_id != id => {
                self.restarts += 1;
                Continuity::Restarted
            }
            Some((_, next)) if first == next => Continuity::InOrder,
            Some((_, next)) if first > next => {
                self.lost += first - next;
                Continuity::Gap(first - next)
            }
            Some(_) => {
                self.restarts += 1;
                Continuity::Restarted
            }
        };
        self.expected = Some((id, first + len));
        outcome
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gap_counter_tells_gaps_from_restarts() {
        let mut gaps = GapCounter::default();
        assert_eq!(gaps.observe(7, 0, 64), Continuity::InOrder);
        assert_eq!(gaps.observe(7, 64, 64), Continuity::InOrder);
        assert_eq!(gaps.observe(7, 256, 64), Continuity::Gap(128));
        assert_eq!(gaps.observe(8, 0, 64), Continuity::Restarted);
        assert_eq!(gaps.observe(8, 0, 64), Continuity::Restarted);
        assert_eq!((gaps.lost, gaps.restarts), (128, 2));
    }

    #[test]
    fn status_names_list_set_bits() {
        let names: Vec<_> = status::names(status::GAP | status::MIXED_WAKES).collect();
        assert_eq!(names, ["gap", "mixed-wakes"]);
        assert_eq!(status::names(0).count(), 0);
    }

    #[test]
    fn service_names_are_namespaced() {
        let names = ServiceNames::new("lateral-line/test-1/");
        assert_eq!(names.samples(), "lateral-line/test-1/samples");
        assert_eq!(names.results(), "lateral-line/test-1/results");
    }
}

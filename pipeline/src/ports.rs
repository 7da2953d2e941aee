//! The sending and receiving ends of a channel, and the waiting and loss policy they implement.
//!
//! Every channel is a publish-subscribe service plus an event service of the same name: the
//! sender publishes, then notifies; receivers wait as [`crate::wait`] says (by default they
//! sleep in a [`iceoryx2::prelude::WaitSet`] on the event's listener; they can also poll the
//! subscriber).
//!
//! Loss policy (iceoryx2's defaults — buffer 2, safe overflow on — would drop the oldest sample
//! silently): safe overflow is off, subscriber buffers hold [`SUBSCRIBER_BUFFER`] messages and
//! publishers use [`BackpressureStrategy::RetryUntilDelivered`], so a slow consumer slows the
//! sender instead of losing data. A consumer that takes nothing for [`STALL_LIMIT`] (stopped,
//! hung, or killed and not yet cleaned up) is given up on: the message is discarded for it, and
//! so is every later one while its buffer stays full, without waiting again. The first message
//! it takes ends that, and it gets backpressure again. So a stalled consumer costs a sender one
//! wait of [`STALL_LIMIT`] per stall, not one per message, while a live consumer that is merely
//! slow (it takes a message within the limit) still throttles the sender and loses nothing. The
//! sender counts the discards ([`SendStats`]) and every receiver counts sequence gaps, so a
//! loss is always reported, never silent. Dead consumers' ports are removed by
//! [`crate::service::DeadNodeSweep`], which every process runs about once a second.

use core::time::Duration;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, PoisonError};

use iceoryx2::port::BackpressureAction;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use crate::messages::{ClassificationResult, SampleBatch};
use crate::service::{IpcError, ServiceNames, iox_words};
use iceoryx2::service::messaging_pattern::MessagingPattern;

/// Messages a subscriber buffers before the publisher has to wait (per subscriber).
/// 1024 batches = 16 windows of samples: seconds of slack even at `--max-rate`.
pub const SUBSCRIBER_BUFFER: usize = 1024;

/// How long a publisher waits for a full subscriber that takes nothing before it gives up on it
/// (see the module docs). Two stalled subscribers of one channel cost at most twice this: below
/// a second in total.
pub const STALL_LIMIT: Duration = Duration::from_millis(400);

/// Receivers wake at least this often when nothing arrives (to check signals and report silence).
pub const RECEIVE_DEADLINE: Duration = Duration::from_millis(500);

fn service_name(name: &str) -> Result<ServiceName, IpcError> {
    ServiceName::new(name).map_err(|e| IpcError::Service(format!("{name}: {}", iox_words(&e))))
}

/// Sending end of one channel: publisher plus notifier.
pub struct Sender<T: core::fmt::Debug + ZeroCopySend + 'static> {
    publisher: Publisher<ipc::Service, T, ()>,
    notifier: Notifier<ipc::Service>,
    stalls: Arc<Mutex<StallBook>>,
    stats: SendStats,
}

/// One subscriber whose buffer was full at a recent send.
#[derive(Debug, Clone, Copy)]
struct Stall {
    /// The send during which the backpressure handler last saw it.
    send: u64,
    /// Given up on: discard for it without waiting until it takes a message again.
    given_up: bool,
}

/// What the backpressure handler knows about full subscribers, shared with the [`Sender`].
#[derive(Debug, Default)]
struct StallBook {
    /// Number of the send in progress.
    send: u64,
    stalls: HashMap<u128, Stall>,
    /// Deliveries discarded for stalled subscribers (one per message and subscriber).
    discarded: u64,
    /// Subscribers given up on so far.
    given_up: u64,
}

impl StallBook {
    /// The backpressure handler: wait for a full subscriber until [`STALL_LIMIT`], then give up
    /// on it until it takes a message again.
    fn on_full(&mut self, receiver: u128, waited: Duration) -> BackpressureAction {
        let send = self.send;
        let stall = self.stalls.entry(receiver).or_insert(Stall {
            send,
            given_up: false,
        });
        // Seen at an earlier send and not given up on: that delivery went through, so the
        // subscriber is alive and this is plain backpressure again.
        stall.send = send;
        if stall.given_up || waited >= STALL_LIMIT {
            if !stall.given_up {
                stall.given_up = true;
                self.given_up += 1;
            }
            self.discarded += 1;
            BackpressureAction::DiscardData
        } else {
            BackpressureAction::Retry
        }
    }

    /// After a send: a subscriber the handler did not see had room, so it is no longer stalled.
    fn settle(&mut self) {
        let send = self.send;
        self.stalls.retain(|_, stall| stall.send == send);
        self.send = self.send.wrapping_add(1);
    }
}

/// Receiving end of one channel: subscriber plus the listener to wait on.
pub struct Receiver<T: core::fmt::Debug + ZeroCopySend + 'static> {
    subscriber: Subscriber<ipc::Service, T, ()>,
    listener: Listener<ipc::Service>,
}

macro_rules! open_pubsub {
    ($node:expr, $name:expr, $ty:ty) => {{
        let service_name = service_name($name)?;
        crate::heal::open_or_heal(
            $node,
            &service_name,
            MessagingPattern::PublishSubscribe,
            || {
                $node
                    .service_builder(&service_name)
                    .publish_subscribe::<$ty>()
                    .enable_safe_overflow(false)
                    .subscriber_max_buffer_size(SUBSCRIBER_BUFFER)
                    .history_size(<$ty as Channel>::HISTORY)
                    .max_publishers(if <$ty as Channel>::SINGLE_PUBLISHER {
                        1
                    } else {
                        4
                    })
                    .max_subscribers(8)
                    .max_nodes(16)
                    .open_or_create()
            },
        )
        .map_err(|e| IpcError::Service(format!("{}: {e}", $name)))?
    }};
}

fn open_event(
    node: &Node<ipc::Service>,
    name: &str,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, IpcError> {
    let service_name = service_name(name)?;
    crate::heal::open_or_heal(node, &service_name, MessagingPattern::Event, || {
        node.service_builder(&service_name)
            .event()
            .max_notifiers(8)
            .max_listeners(8)
            .max_nodes(16)
            .open_or_create()
    })
    .map_err(|e| IpcError::Service(format!("{name} (event): {e}")))
}

/// Which channel a port belongs to; fixes the payload type per service name.
pub trait Channel: core::fmt::Debug + ZeroCopySend + Copy + 'static {
    /// At most one publisher: a second one is refused at start ([`IpcError::PublisherBusy`]).
    const SINGLE_PUBLISHER: bool;
    /// Messages kept for a subscriber that connects later (0: it gets only what follows).
    const HISTORY: usize = 0;
    /// The service name of this channel under `names`.
    fn service(names: &ServiceNames) -> String;
}

impl Channel for SampleBatch {
    /// Two interleaved sample streams would look like a restart at every batch: one stream only.
    const SINGLE_PUBLISHER: bool = true;

    fn service(names: &ServiceNames) -> String {
        names.samples()
    }
}

impl Channel for ClassificationResult {
    /// Two classifiers in one namespace would publish every window twice, and the inspector
    /// count each twice: one classifier only.
    const SINGLE_PUBLISHER: bool = true;

    fn service(names: &ServiceNames) -> String {
        names.results()
    }
}

impl Channel for crate::messages::TrackState {
    /// Published by the one classifier, next to its results.
    const SINGLE_PUBLISHER: bool = true;

    fn service(names: &ServiceNames) -> String {
        names.track()
    }
}

impl Channel for crate::array::ArrayBatch {
    /// As the single-sensor stream: one publisher, or batches would look like restarts.
    const SINGLE_PUBLISHER: bool = true;

    fn service(names: &ServiceNames) -> String {
        names.array()
    }
}

impl Channel for crate::array::ArrayLayout {
    /// Written by the one array publisher.
    const SINGLE_PUBLISHER: bool = true;
    /// The current stream's layout, for a consumer that joins after it was announced.
    const HISTORY: usize = 1;

    fn service(names: &ServiceNames) -> String {
        names.layout()
    }
}

impl Channel for crate::array::ArrayEstimate {
    /// Published by the one classifier, next to its results.
    const SINGLE_PUBLISHER: bool = true;

    fn service(names: &ServiceNames) -> String {
        names.wake()
    }
}

/// What a [`Sender`] has given up on so far.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct SendStats {
    /// Messages sent.
    pub sent: u64,
    /// Messages that reached no subscriber at all.
    pub unreceived: u64,
    /// Deliveries discarded for a stalled subscriber (one per message and subscriber).
    pub discarded: u64,
    /// Times a subscriber was given up on (each costs at most one [`STALL_LIMIT`] wait).
    pub stalled_subscribers: u64,
}

impl<T: Channel> Sender<T> {
    /// Opens (or creates) `T`'s channel under `names` and a publisher on it.
    pub fn open(node: &Node<ipc::Service>, names: &ServiceNames) -> Result<Self, IpcError> {
        let name = T::service(names);
        let service = open_pubsub!(node, &name, T);
        let stalls = Arc::new(Mutex::new(StallBook::default()));
        let book = Arc::clone(&stalls);
        let publisher = service
            .publisher_builder()
            .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
            .set_backpressure_handler(move |info: &iceoryx2::port::BackpressureInfo| {
                book.lock()
                    .unwrap_or_else(PoisonError::into_inner)
                    .on_full(info.receiver_port_id, info.elapsed_time)
            })
            .create()
            .map_err(|e| match e {
                PublisherCreateError::ExceedsMaxSupportedPublishers if T::SINGLE_PUBLISHER => {
                    IpcError::PublisherBusy(name.clone())
                }
                e => IpcError::Port(format!("publisher on {name}: {}", iox_words(&e))),
            })?;
        let notifier = open_event(node, &name)?
            .notifier_builder()
            .create()
            .map_err(|e| IpcError::Port(format!("notifier on {name}: {}", iox_words(&e))))?;
        Ok(Self {
            publisher,
            notifier,
            stalls,
            stats: SendStats::default(),
        })
    }

    /// Totals so far.
    pub fn stats(&self) -> SendStats {
        self.stats
    }

    /// Accounts one finished send that reached `receivers` subscribers.
    fn settle(&mut self, receivers: usize) {
        let mut book = self.stalls.lock().unwrap_or_else(PoisonError::into_inner);
        book.settle();
        self.stats.sent += 1;
        self.stats.unreceived += u64::from(receivers == 0);
        self.stats.discarded = book.discarded;
        self.stats.stalled_subscribers = book.given_up;
    }

    /// Publishes one message and wakes the receivers. Returns how many subscribers got it.
    pub fn send(&mut self, message: &T) -> Result<usize, IpcError> {
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(|e| IpcError::Transfer(iox_words(&e)))?;
        self.deliver(sample.write_payload(*message))
    }

    /// Publishes one message without waking the receivers: for a channel whose receivers read it
    /// with [`Receiver::take`] when the message it precedes on another channel arrives (that
    /// one's notification wakes them; a second would cost the sender a system call).
    pub fn send_unnotified(&mut self, message: &T) -> Result<usize, IpcError> {
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(|e| IpcError::Transfer(iox_words(&e)))?;
        let receivers = sample.write_payload(*message).send();
        self.settle(*receivers.as_ref().unwrap_or(&0));
        receivers.map_err(|e| IpcError::Transfer(iox_words(&e)))
    }

    /// Publishes a message built in place (saves a copy of large payloads), then notifies.
    pub fn send_with(&mut self, fill: impl FnOnce(&mut T)) -> Result<usize, IpcError>
    where
        T: Default,
    {
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(|e| IpcError::Transfer(iox_words(&e)))?;
        let mut sample = sample.write_payload(T::default());
        fill(sample.payload_mut());
        self.deliver(sample)
    }

    /// Sends a written sample, settles the stall bookkeeping and wakes the receivers.
    fn deliver(
        &mut self,
        sample: iceoryx2::sample_mut::SampleMut<ipc::Service, T, ()>,
    ) -> Result<usize, IpcError> {
        let receivers = sample.send();
        self.settle(*receivers.as_ref().unwrap_or(&0));
        let receivers = receivers.map_err(|e| IpcError::Transfer(iox_words(&e)))?;
        self.notifier
            .notify()
            .map_err(|e| IpcError::Transfer(iox_words(&e)))?;
        Ok(receivers)
    }

    /// Subscribers currently connected (delivers pending connection updates first).
    pub fn update_connections(&self) -> Result<(), IpcError> {
        use iceoryx2::port::update_connections::UpdateConnections;
        self.publisher
            .update_connections()
            .map_err(|e| IpcError::Transfer(iox_words(&e)))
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
            .map_err(|e| IpcError::Port(format!("subscriber on {name}: {}", iox_words(&e))))?;
        let listener = open_event(node, &name)?
            .listener_builder()
            .create()
            .map_err(|e| IpcError::Port(format!("listener on {name}: {}", iox_words(&e))))?;
        Ok(Self {
            subscriber,
            listener,
        })
    }

    /// The listener to attach to a [`WaitSet`].
    pub fn listener(&self) -> &Listener<ipc::Service> {
        &self.listener
    }

    /// Whether a message is buffered (polling; errors count as pending so that the following
    /// [`Receiver::drain`] reports them).
    pub fn has_pending(&self) -> bool {
        self.subscriber.has_samples().unwrap_or(true)
    }

    /// Hands every buffered message to `on_message`, consumes the pending notifications, then
    /// hands over what arrived meanwhile. Returns how many messages were handled.
    ///
    /// Messages come first so the notification's system call is not on their latency path; the
    /// second pass takes every message whose notification was just consumed (a sender
    /// publishes before it notifies), so an event-driven receiver never sleeps on data.
    pub fn drain(&self, mut on_message: impl FnMut(&T)) -> Result<usize, IpcError> {
        let mut handled = self.receive_all(&mut on_message)?;
        self.listener
            .try_wait(|_| {})
            .map_err(|e| IpcError::Transfer(iox_words(&e)))?;
        handled += self.receive_all(&mut on_message)?;
        Ok(handled)
    }

    /// Hands every buffered message to `on_message` without touching the notifications: for a
    /// channel read beside another one it is published with (no system call on that path).
    pub fn take(&self, mut on_message: impl FnMut(&T)) -> Result<usize, IpcError> {
        self.receive_all(&mut on_message)
    }

    fn receive_all(&self, on_message: &mut impl FnMut(&T)) -> Result<usize, IpcError> {
        let mut handled = 0;
        while let Some(sample) = self
            .subscriber
            .receive()
            .map_err(|e| IpcError::Transfer(iox_words(&e)))?
        {
            on_message(sample.payload());
            handled += 1;
        }
        Ok(handled)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: Duration = Duration::from_millis(1);

    #[test]
    fn a_slow_subscriber_gets_backpressure_every_time_without_being_given_up() {
        let mut book = StallBook::default();
        // Ten sends, each waiting 300 ms for the same subscriber: 3 s in total, but every one
        // went through, so it is never given up on.
        for _ in 0..10 {
            for waited in [0, 100, 300] {
                assert_eq!(book.on_full(7, waited * MS), BackpressureAction::Retry);
            }
            book.settle();
        }
        assert_eq!((book.discarded, book.given_up), (0, 0));
    }

    #[test]
    fn a_stalled_subscriber_costs_one_wait_then_discards_until_it_takes_a_message() {
        let mut book = StallBook::default();
        assert_eq!(book.on_full(7, Duration::ZERO), BackpressureAction::Retry);
        assert_eq!(
            book.on_full(7, STALL_LIMIT),
            BackpressureAction::DiscardData
        );
        book.settle();
        // Later sends: still full, discarded at once (no waiting: the handler is asked at 0 s).
        for _ in 0..5 {
            assert_eq!(
                book.on_full(7, Duration::ZERO),
                BackpressureAction::DiscardData
            );
            book.settle();
        }
        // Another subscriber on the same channel is unaffected.
        assert_eq!(book.on_full(8, 10 * MS), BackpressureAction::Retry);
        book.settle();
        // A send the handler was not asked about: subscriber 7 had room again.
        book.settle();
        assert_eq!(book.on_full(7, 10 * MS), BackpressureAction::Retry);
        assert_eq!((book.discarded, book.given_up), (6, 1));
    }
}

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
//! sender instead of losing data. Only a consumer that stalls for longer than [`STALL_LIMIT`]
//! (stopped, hung) is given up on for that message, so it cannot freeze the whole pipeline; the
//! sender counts those discards and every receiver counts sequence gaps, so a loss is always
//! reported, never silent.

use core::time::Duration;

use iceoryx2::port::BackpressureAction;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use crate::messages::{ClassificationResult, SampleBatch};
use crate::service::{IpcError, ServiceNames};

/// Messages a subscriber buffers before the publisher has to wait (per subscriber).
/// 1024 batches = 16 windows of samples: seconds of slack even at `--max-rate`.
pub const SUBSCRIBER_BUFFER: usize = 1024;

/// How long a publisher retries delivery to a full subscriber before discarding for it.
pub const STALL_LIMIT: Duration = Duration::from_secs(10);

/// Receivers wake at least this often when nothing arrives (to check signals and report silence).
pub const RECEIVE_DEADLINE: Duration = Duration::from_millis(500);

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
            .map_err(|e| IpcError::Transfer(format!("{e:?}")))?;
        handled += self.receive_all(&mut on_message)?;
        Ok(handled)
    }

    fn receive_all(&self, on_message: &mut impl FnMut(&T)) -> Result<usize, IpcError> {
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

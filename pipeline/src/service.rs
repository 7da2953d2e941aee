//! Service naming, the iceoryx2 configuration every process uses, and node creation.

use core::time::Duration;

use iceoryx2::config::Config;
use iceoryx2::prelude::*;

pub use crate::ipc_error::{IpcError, iox_words};

/// The iceoryx2 service flavour of every pipeline port (inter-process, shared memory).
pub type IoxService = iceoryx2::service::ipc::Service;

/// Default namespace of the service names.
pub const DEFAULT_NAMESPACE: &str = "lateral-line";

/// Environment variable that overrides iceoryx2's file prefix (`iox2_`). Tests set it so each
/// test's shared-memory and node files are its own and can be checked for leftovers.
pub const IOX2_PREFIX_ENV: &str = "LATERAL_LINE_IOX2_PREFIX";

/// The service names of one pipeline instance.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceNames {
    /// The namespace, e.g. `lateral-line` or `lateral-line/test-42`.
    pub namespace: String,
}

const SAMPLES_SUFFIX: &str = "/samples";
const RESULTS_SUFFIX: &str = "/results";
/// Shorter than the others: the namespace bound above still holds.
const TRACK_SUFFIX: &str = "/track";
const ARRAY_SUFFIX: &str = "/array";
const LAYOUT_SUFFIX: &str = "/layout";
const WAKE_SUFFIX: &str = "/wake";
const _: () = assert!(
    ARRAY_SUFFIX.len() <= SAMPLES_SUFFIX.len()
        && LAYOUT_SUFFIX.len() <= SAMPLES_SUFFIX.len()
        && WAKE_SUFFIX.len() <= SAMPLES_SUFFIX.len()
        && TRACK_SUFFIX.len() <= SAMPLES_SUFFIX.len(),
    "the namespace bound assumes /samples is the longest suffix"
);

impl ServiceNames {
    /// Longest namespace, bytes, whose service names iceoryx2 can still hold: its service-name
    /// capacity less the longer suffix.
    pub const MAX_NAMESPACE_BYTES: usize = iceoryx2::constants::MAX_SERVICE_NAME_LENGTH
        - if SAMPLES_SUFFIX.len() > RESULTS_SUFFIX.len() {
            SAMPLES_SUFFIX.len()
        } else {
            RESULTS_SUFFIX.len()
        };

    /// Names under `namespace` (must be non-empty, at most [`Self::MAX_NAMESPACE_BYTES`]; the
    /// command lines check both with `cli::namespace`).
    pub fn new(namespace: &str) -> Self {
        Self {
            namespace: namespace.trim_end_matches('/').to_string(),
        }
    }

    /// `NS/samples`: the sensor stream.
    pub fn samples(&self) -> String {
        format!("{}{SAMPLES_SUFFIX}", self.namespace)
    }

    /// `NS/results`: the classification results.
    pub fn results(&self) -> String {
        format!("{}{RESULTS_SUFFIX}", self.namespace)
    }

    /// `NS/track`: the tracker's regime and change events.
    pub fn track(&self) -> String {
        format!("{}{TRACK_SUFFIX}", self.namespace)
    }

    /// `NS/array`: the frames of a lateral line (many channels).
    pub fn array(&self) -> String {
        format!("{}{ARRAY_SUFFIX}", self.namespace)
    }

    /// `NS/layout`: the channel list of the array stream, announced once per stream.
    pub fn layout(&self) -> String {
        format!("{}{LAYOUT_SUFFIX}", self.namespace)
    }

    /// `NS/wake`: where the wake of each array window is (side, distance, yaw, strength).
    pub fn wake(&self) -> String {
        format!("{}{WAKE_SUFFIX}", self.namespace)
    }
}

impl Default for ServiceNames {
    fn default() -> Self {
        Self::new(DEFAULT_NAMESPACE)
    }
}

static PREFIX_OVERRIDE: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

/// Makes this process use `prefix` as its iceoryx2 file prefix (before any node is created),
/// overriding [`IOX2_PREFIX_ENV`]. The demo uses it for a private domain it can remove entirely.
pub fn set_iox2_prefix(prefix: &str) {
    if let Ok(mut slot) = PREFIX_OVERRIDE.lock() {
        *slot = Some(prefix.to_string());
    }
}

/// iceoryx2 configuration of every pipeline process: defaults, with the file prefix taken from
/// [`set_iox2_prefix`] or else [`IOX2_PREFIX_ENV`] when set. Also silences iceoryx2's own log
/// below fatal errors: its warnings (e.g. that no config file was loaded) are not the user's
/// concern, and every failure reaches the user as the binary's one-line error.
pub fn iox2_config() -> Config {
    set_log_level(LogLevel::Fatal);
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

/// Creates this process's node (with iceoryx2's signal handling off: [`crate::stop`] handles
/// the stop signals) and removes what crashed pipeline processes left behind, so a restarted
/// publisher finds free publisher slots.
pub fn create_node(name: &str) -> Result<Node<ipc::Service>, IpcError> {
    crate::stop::install();
    let node_name = NodeName::new(name).map_err(|e| IpcError::Node(iox_words(&e)))?;
    let config = iox2_config();
    let lock = crate::heal::DomainLock::acquire(&config);
    let node = build_node(&node_name, &config)?;
    crate::heal::sweep_dead_nodes(&node, lock.held());
    Ok(node)
}

/// Attempts of [`build_node`] before its error is the answer, and the pause between them.
const NODE_ATTEMPTS: u32 = 10;
const NODE_RETRY_PAUSE: Duration = Duration::from_millis(20);

/// The node, retried for a while when iceoryx2 cannot make its id: the id comes from a
/// system-wide management segment that the first process creates on first use, and a process
/// that opens it while another one is still initializing it (two binaries started at the same
/// moment, or one killed in the middle; the kill-sweep test hit it) is refused until that
/// segment is ready or has been cleaned up, which takes milliseconds.
pub fn build_node(name: &NodeName, config: &Config) -> Result<Node<ipc::Service>, IpcError> {
    let mut attempt = 1;
    loop {
        let built = NodeBuilder::new()
            .name(name)
            .config(config)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>();
        match built {
            Err(iceoryx2::node::NodeCreationFailure::UnableToGenerateUniqueNodeId)
                if attempt < NODE_ATTEMPTS =>
            {
                attempt += 1;
                std::thread::sleep(NODE_RETRY_PAUSE);
            }
            other => return other.map_err(|e| IpcError::Node(iox_words(&e))),
        }
    }
}

/// True once SIGTERM, SIGINT, SIGHUP or SIGQUIT arrived ([`crate::stop::requested`]).
pub fn termination_requested() -> bool {
    crate::stop::requested()
}

/// Sleeps up to `timeout`; false when a stop was requested ([`crate::stop::sleep`]). A sleep
/// cut short by anything else (SIGSTOP/SIGCONT makes Linux end sleeps with EINTR) is not a stop.
pub fn sleep(timeout: Duration) -> bool {
    crate::stop::sleep(timeout)
}

/// Removes the iceoryx2 resources of pipeline processes that died (kill -9, crash) about once
/// per [`DeadNodeSweep::PERIOD`], so a dead subscriber's full buffer stops holding up its
/// publisher and a dead publisher's slot is free for the next one. Call [`DeadNodeSweep::tick`]
/// from every loop.
#[derive(Debug, Default)]
pub struct DeadNodeSweep {
    last: Option<std::time::Instant>,
}

impl DeadNodeSweep {
    /// How often [`DeadNodeSweep::tick`] looks for dead nodes.
    pub const PERIOD: Duration = Duration::from_secs(1);

    /// Cleans up dead nodes if the last sweep is at least [`DeadNodeSweep::PERIOD`] ago.
    pub fn tick(&mut self, node: &Node<ipc::Service>) {
        let now = std::time::Instant::now();
        if self
            .last
            .is_none_or(|last| now.duration_since(last) >= Self::PERIOD)
        {
            self.last = Some(now);
            let lock = crate::heal::DomainLock::try_acquire(node.config());
            crate::heal::sweep_dead_nodes(node, lock.held());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn service_names_are_namespaced() {
        let names = ServiceNames::new("lateral-line/test-1/");
        assert_eq!(names.samples(), "lateral-line/test-1/samples");
        assert_eq!(names.results(), "lateral-line/test-1/results");
    }

    #[test]
    fn iceoryx2_errors_read_as_words() {
        use iceoryx2::service::builder::publish_subscribe::{
            PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
        };
        let e = PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
            PublishSubscribeOpenError::HangsInCreation,
        );
        assert_eq!(iox_words(&e), "hangs in creation");
        assert_eq!(
            iox_words(&PublishSubscribeOpenError::DoesNotSupportRequestedAmountOfPublishers),
            "does not support requested amount of publishers"
        );
    }
}

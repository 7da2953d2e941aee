//! Service naming, the iceoryx2 configuration every process uses, and node creation.

use core::time::Duration;

use iceoryx2::config::Config;
use iceoryx2::prelude::*;
use iceoryx2::waitset::{WaitSetAttachmentId, WaitSetRunError, WaitSetRunResult};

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
    /// The channel (named here) takes one publisher and already has one.
    PublisherBusy(String),
}

impl core::fmt::Display for IpcError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            IpcError::Node(e) => write!(f, "cannot create iceoryx2 node: {e}"),
            IpcError::Service(e) => write!(f, "cannot open iceoryx2 service: {e}"),
            IpcError::Port(e) => write!(f, "cannot create iceoryx2 port: {e}"),
            IpcError::Transfer(e) => write!(f, "iceoryx2 transfer failed: {e}"),
            IpcError::PublisherBusy(name) => {
                write!(f, "another publisher is already streaming on {name}")
            }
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
    forward_sighup_as_sigterm();
    Ok(node)
}

/// True once SIGINT or SIGTERM (or SIGHUP, forwarded as SIGTERM) arrived.
pub fn termination_requested(node: &Node<ipc::Service>) -> bool {
    node.wait(Duration::ZERO).is_err()
}

/// Sleeps up to `timeout` through the node; false when a termination request arrived. A sleep
/// cut short by anything else (SIGSTOP/SIGCONT makes Linux end sleeps with EINTR) is not a stop.
pub fn sleep(node: &Node<ipc::Service>, timeout: Duration) -> bool {
    node.wait(timeout).is_ok() || !termination_requested(node)
}

/// [`WaitSet::wait_and_process`] until `on_event` stops it or a termination request arrives.
/// iceoryx2 reports every EINTR as [`WaitSetRunResult::Interrupt`], including the one after
/// SIGSTOP/SIGCONT; only a real request ends the loop, so a stopped and resumed process carries on.
pub fn wait_and_process<F>(
    node: &Node<ipc::Service>,
    waitset: &WaitSet<ipc::Service>,
    mut on_event: F,
) -> Result<WaitSetRunResult, WaitSetRunError>
where
    F: FnMut(WaitSetAttachmentId<ipc::Service>) -> CallbackProgression,
{
    loop {
        match waitset.wait_and_process(&mut on_event)? {
            WaitSetRunResult::Interrupt if !termination_requested(node) => continue,
            outcome => return Ok(outcome),
        }
    }
}

/// Makes SIGHUP (the terminal closed) the same clean stop as SIGTERM: a thread turns it into a
/// SIGTERM to this process, which iceoryx2's handler (installed by then) reports to every wait,
/// so the process removes its iceoryx2 resources instead of dying with them in place.
fn forward_sighup_as_sigterm() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let Ok(mut signals) = signal_hook::iterator::Signals::new([signal_hook::consts::SIGHUP])
        else {
            return;
        };
        let _ = std::thread::Builder::new()
            .name("sighup".into())
            .spawn(move || {
                for _ in signals.forever() {
                    let _ = rustix::process::kill_process(
                        rustix::process::getpid(),
                        rustix::process::Signal::TERM,
                    );
                }
            });
    });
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
            let _ = node.try_cleanup_dead_nodes();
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
}

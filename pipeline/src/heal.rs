//! Healing an iceoryx2 domain after crashes: whatever a killed pipeline process left behind is
//! removed or reused by the next one to start, so no crash blocks a later run.
//!
//! Four kinds of leftovers, four remedies (see docs/pipeline.md, "Cleanup"):
//! - a dead node with all its files: iceoryx2's own dead-node cleanup removes it and its ports;
//! - a node killed while it was being created (no details file yet): iceoryx2 cannot clean it
//!   (it then looks for it under the default file prefix and warns), so its files are removed
//!   here by name;
//! - an event listener killed while it was being created: its management storage is never
//!   finished nor registered, so it and its socket are removed here by name;
//! - a service killed while it was being created: its static config stays "in creation" for
//!   good and every open fails with "hangs in creation". Pipeline processes create and open
//!   services only while holding [`DomainLock`]; whoever holds it and still finds a service in
//!   that state knows its creator is dead, removes it and creates it again (a few attempts).

use core::time::Duration;
use std::path::{Path, PathBuf};

use iceoryx2::config::Config;
use iceoryx2::node::{NodeState, NodeView};
use iceoryx2::prelude::*;
use iceoryx2::service::messaging_pattern::MessagingPattern;
use iceoryx2::service::service_hash::ServiceHash;

/// How often a service that cannot be opened because a crashed process left it half-made is
/// removed and opened again before the failure is reported.
pub const HEAL_ATTEMPTS: usize = 3;

/// How long a process waits for another one's start-up ([`DomainLock`]) before it goes on
/// without the lock (and without removing half-made services).
const LOCK_PATIENCE: Duration = Duration::from_secs(10);

/// An exclusive `flock` on the iceoryx2 root directory, held by a pipeline process while it
/// creates its node and opens its services. The kernel drops it when the holder dies, so a held
/// lock always means a live holder, and a service still "in creation" while this process holds
/// it was left by a dead one.
pub struct DomainLock {
    file: Option<std::fs::File>,
}

impl DomainLock {
    /// Takes the lock, waiting up to [`LOCK_PATIENCE`] (a stopped holder must not block the
    /// others for ever); without it, [`DomainLock::held`] is false.
    pub fn acquire(config: &Config) -> Self {
        let root = PathBuf::from(config.global.root_path().to_string());
        Self {
            file: lock_dir(&root),
        }
    }

    /// Takes the lock if it is free at once (for the periodic sweeps of running processes).
    pub fn try_acquire(config: &Config) -> Self {
        let root = PathBuf::from(config.global.root_path().to_string());
        let file = std::fs::File::open(root)
            .ok()
            .filter(|dir| dir.try_lock().is_ok());
        Self { file }
    }

    /// Whether this process holds the lock.
    pub fn held(&self) -> bool {
        self.file.is_some()
    }
}

fn lock_dir(root: &Path) -> Option<std::fs::File> {
    use std::os::unix::fs::DirBuilderExt;
    // iceoryx2 creates its root directory with these permissions on first use.
    let _ = std::fs::DirBuilder::new()
        .recursive(true)
        .mode(0o750)
        .create(root);
    let dir = std::fs::File::open(root).ok()?;
    let started = std::time::Instant::now();
    loop {
        match dir.try_lock() {
            Ok(()) => return Some(dir),
            Err(std::fs::TryLockError::WouldBlock) if started.elapsed() < LOCK_PATIENCE => {
                std::thread::sleep(Duration::from_millis(2));
            }
            Err(_) => return None,
        }
    }
}

impl Drop for DomainLock {
    fn drop(&mut self) {
        if let Some(file) = self.file.take() {
            let _ = file.unlock();
        }
    }
}

/// How old the files of a node that is neither alive nor cleanly dead must be before they are
/// taken for the remains of a process killed while creating its node: no creation takes that
/// long, and other iceoryx2 applications sharing the default prefix do not take the lock.
const ABANDONED_AFTER: Duration = Duration::from_secs(1);

/// Removes the resources of dead nodes in `node`'s domain: first, when `locked` (this process
/// holds the [`DomainLock`]), the files of nodes killed while being created, which iceoryx2
/// cannot clean; then iceoryx2's own cleanup of the others.
pub fn sweep_dead_nodes(node: &Node<ipc::Service>, locked: bool) {
    let config = node.config();
    if locked {
        let mut listed = std::collections::HashSet::new();
        let mut half_made = Vec::new();
        let _ = Node::<ipc::Service>::list(config, |state| {
            let id = u128::from_str_radix(&state.node_id().to_string(), 16).ok();
            if let Some(id) = id {
                listed.insert(id);
                let abandoned = match &state {
                    NodeState::Dead(dead) => dead.details().is_none(),
                    NodeState::Undefined(_) => true,
                    NodeState::Alive(_) | NodeState::Inaccessible(_) => false,
                };
                if abandoned {
                    half_made.push(id);
                }
            }
            CallbackProgression::Continue
        });
        half_made.extend(
            unlisted_node_dirs(config)
                .into_iter()
                .filter(|id| !listed.contains(id)),
        );
        for id in half_made {
            remove_node_files(config, id);
        }
        remove_half_made_listeners(config);
    }
    let _ = node.try_cleanup_dead_nodes();
}

/// Where POSIX shared memory, and so iceoryx2's dynamic storages, live on Linux.
const SHM_DIR: &str = "/dev/shm";

/// Suffix of an event listener's management storage; its socket is `<prefix><id>.event` in the
/// iceoryx2 root.
const LISTENER_MGMT_SUFFIX: &str = ".event_mgmt";

/// Removes event listeners killed while being created: their management storage was never
/// finished and never registered with the service, so no dead-node cleanup knows them. A
/// listener's socket still bound by a live process keeps both.
fn remove_half_made_listeners(config: &Config) {
    let prefix = config.global.prefix.to_string();
    let root = PathBuf::from(config.global.root_path().to_string());
    let Ok(entries) = std::fs::read_dir(SHM_DIR) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().to_string();
        let Some(stem) = name
            .strip_prefix(&prefix)
            .and_then(|rest| rest.strip_suffix(LISTENER_MGMT_SUFFIX))
        else {
            continue;
        };
        let mgmt = entry.path();
        if !is_storage_in_creation(&mgmt) || is_young(&mgmt) {
            continue;
        }
        // `<service hash>_<listener id>`
        let Some((_, id)) = stem.rsplit_once('_') else {
            continue;
        };
        let socket = root.join(format!("{prefix}{id}.event"));
        match socket_is_bound(&socket) {
            Some(true) => continue,
            Some(false) => {
                let _ = std::fs::remove_file(&socket);
            }
            None => {}
        }
        let _ = std::fs::remove_file(&mgmt);
    }
}

/// Whether a dynamic storage is still as iceoryx2 creates it (owner write only) rather than
/// finished (owner read and write).
fn is_storage_in_creation(file: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(file).is_ok_and(|m| m.permissions().mode() & 0o777 == 0o200)
}

/// Whether the unix datagram socket at `path` has a live owner (`None`: no socket there).
fn socket_is_bound(path: &Path) -> Option<bool> {
    use std::os::unix::fs::FileTypeExt;
    let is_socket = std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_socket());
    if !is_socket {
        return None;
    }
    let probe = std::os::unix::net::UnixDatagram::unbound().ok()?;
    Some(probe.connect(path).map_or_else(
        |e| e.kind() != std::io::ErrorKind::ConnectionRefused,
        |()| true,
    ))
}

/// Whether `path` changed within [`ABANDONED_AFTER`] (or cannot be read): too young to be the
/// remains of a dead process.
fn is_young(path: &Path) -> bool {
    std::fs::metadata(path)
        .and_then(|m| m.modified())
        .map_or(true, |t| {
            t.elapsed().map_or(true, |age| age < ABANDONED_AFTER)
        })
}

/// Ids of the nodes with files of this domain in the node directory: node directories holding
/// its details, and monitor token files. A node killed before its monitor token was complete
/// leaves files that iceoryx2 does not list.
fn unlisted_node_dirs(config: &Config) -> Vec<u128> {
    let prefix = config.global.prefix.to_string();
    let nodes = PathBuf::from(config.global.node_dir().to_string());
    let Ok(entries) = std::fs::read_dir(&nodes) else {
        return Vec::new();
    };
    let mut ids: Vec<u128> = entries
        .flatten()
        .filter_map(|entry| {
            let name = entry.file_name();
            let name = name.to_str()?;
            if let Some(token) = name.strip_prefix(&prefix) {
                // `<prefix><id>.node_monitor...`
                return token.split_once('.')?.0.parse().ok();
            }
            let id = name.parse::<u128>().ok()?;
            let details = entry.path().join(format!("{prefix}node.details"));
            details.exists().then_some(id)
        })
        .collect();
    ids.sort_unstable();
    ids.dedup();
    ids
}

/// Removes the files of node `id` (its monitor token, and its directory's entries under this
/// domain's prefix) if they are all older than [`ABANDONED_AFTER`].
fn remove_node_files(config: &Config, id: u128) {
    let prefix = config.global.prefix.to_string();
    let nodes = PathBuf::from(config.global.node_dir().to_string());
    let stem = format!("{prefix}{id}.");
    let own = nodes.join(id.to_string());
    let mine = |dir: &Path, name: &str| {
        (dir == nodes && name.starts_with(&stem)) || (dir == own && name.starts_with(&prefix))
    };
    let files: Vec<PathBuf> = [&nodes, &own]
        .into_iter()
        .flat_map(|dir| {
            std::fs::read_dir(dir)
                .into_iter()
                .flatten()
                .flatten()
                .filter(|entry| mine(dir, &entry.file_name().to_string_lossy()))
                .map(|entry| entry.path())
        })
        .collect();
    if files.iter().any(|file| is_young(file)) {
        return;
    }
    for file in files {
        let _ = std::fs::remove_file(file);
    }
    let _ = std::fs::remove_dir(&own);
}

/// Whether an open failed because a crashed process left the service half-made (or a dying
/// one is removing it), so removing it and trying again can succeed.
fn is_stale(error: &impl core::fmt::Debug) -> bool {
    let text = format!("{error:?}");
    [
        "HangsInCreation",
        "ServiceInCorruptedState",
        "IsMarkedForDestruction",
    ]
    .iter()
    .any(|state| text.contains(state))
}

/// Opens (or creates) service `name` with `open`, holding the [`DomainLock`]; a service left
/// half-made by a dead process is removed and `open` tried again, up to [`HEAL_ATTEMPTS`] times.
/// The error is in words ([`crate::ipc_error::iox_words`]).
pub fn open_or_heal<T, E: core::fmt::Debug>(
    node: &Node<ipc::Service>,
    name: &ServiceName,
    pattern: MessagingPattern,
    mut open: impl FnMut() -> Result<T, E>,
) -> Result<T, String> {
    let lock = DomainLock::acquire(node.config());
    let mut attempt = 0;
    loop {
        match open() {
            Ok(service) => return Ok(service),
            Err(e) if attempt < HEAL_ATTEMPTS && lock.held() && is_stale(&e) => {
                attempt += 1;
                remove_half_made(node, name, pattern);
                std::thread::sleep(Duration::from_millis(attempt as u64));
            }
            Err(e) => return Err(crate::ipc_error::iox_words(&e)),
        }
    }
}

/// Removes service `name`, which a dead process left half-made: nobody uses it (it never
/// finished its creation, or its last user is removing it) and no live pipeline process is
/// creating it (that needs the lock this process holds).
#[allow(unsafe_code)]
fn remove_half_made(node: &Node<ipc::Service>, name: &ServiceName, pattern: MessagingPattern) {
    let config = node.config();
    // A static config still in creation: iceoryx2 neither opens nor removes it (it reads as
    // absent), so its file goes by name.
    let hash = ServiceHash::new::<<ipc::Service as iceoryx2::service::Service>::ServiceNameHasher>(
        name, pattern,
    );
    let file = PathBuf::from(config.global.service_dir().to_string()).join(format!(
        "{}{}.service",
        config.global.prefix,
        hash.as_str()
    ));
    if is_in_creation(&file) {
        let _ = std::fs::remove_file(&file);
        return;
    }
    // SAFETY: nobody uses the service (see above), which is what the call requires.
    let _ = unsafe { node.force_remove_service(name, pattern) };
}

/// Whether `file` is a static config iceoryx2 has not finalized: it creates them read-write
/// for the owner only and makes them read-only when the service is complete.
fn is_in_creation(file: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(file).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o777 == 0o600)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_half_made_services_count_as_stale() {
        use iceoryx2::service::builder::publish_subscribe::{
            PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
        };
        let stale = PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
            PublishSubscribeOpenError::HangsInCreation,
        );
        assert!(is_stale(&stale));
        let busy = PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
            PublishSubscribeOpenError::IncompatibleTypes,
        );
        assert!(!is_stale(&busy));
    }
}

//! Stop requests: SIGTERM, SIGINT, SIGHUP and SIGQUIT, caught by this crate for the whole
//! process, each a clean stop.
//!
//! Why not iceoryx2's own signal handling: it keeps one "last signal" slot, shared with every
//! other signal it catches (SIGUSR1, SIGCONT, SIGABRT, ...) and cleared by every look, so a
//! SIGTERM followed by a SIGCONT (what `timeout` and systemd send) or looked at by one wait was
//! lost for the next. Here a stop request is a flag that is only ever set, plus a byte in a
//! socket pair that nobody reads: a sleep or a [`iceoryx2::prelude::WaitSet`] watching the
//! socket ends as soon as a stop arrives, and every later one ends at once.
//!
//! [`install`] runs as the first instruction of every binary's `main`. It first lets iceoryx2
//! install its handlers (it does so lazily, the first time it zeroes shared memory, and would
//! then replace ours), then installs ours on top; iceoryx2's are chained and harmless. Nodes and
//! waitsets are created with iceoryx2's signal handling disabled
//! ([`crate::service::create_node`], [`crate::wait`]).

use core::time::Duration;
use std::os::fd::{AsFd, IntoRawFd};
use std::os::unix::net::UnixStream;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use iceoryx2_bb_posix::file_descriptor::{FileDescriptor, FileDescriptorBased};
use iceoryx2_bb_posix::file_descriptor_set::SynchronousMultiplexing;
use iceoryx2_bb_posix::signal::{NonFatalFetchableSignal, SignalHandler};
use signal_hook::consts::{SIGHUP, SIGINT, SIGQUIT, SIGTERM};

/// The signals that ask a pipeline process to stop.
pub const STOP_SIGNALS: [i32; 4] = [SIGTERM, SIGINT, SIGHUP, SIGQUIT];

/// The read end of the stop socket, to wait on; readable once a stop was requested.
#[derive(Debug)]
pub struct StopWatch {
    readable: UnixStream,
    descriptor: FileDescriptor,
}

impl FileDescriptorBased for StopWatch {
    fn file_descriptor(&self) -> &FileDescriptor {
        &self.descriptor
    }
}

impl SynchronousMultiplexing for StopWatch {}

struct Handlers {
    requested: std::sync::Arc<AtomicBool>,
    watch: Option<StopWatch>,
}

static HANDLERS: OnceLock<Handlers> = OnceLock::new();

/// Installs the stop handlers (once; later calls do nothing).
pub fn install() {
    handlers();
}

fn handlers() -> &'static Handlers {
    HANDLERS.get_or_init(|| {
        // iceoryx2 registers its handlers when its signal handler is first used: now, so that
        // it cannot replace ours later.
        let _ = SignalHandler::last_signal();
        let requested = std::sync::Arc::new(AtomicBool::new(false));
        // The flag first: signal-hook runs a signal's actions in the order they were
        // registered, so the flag is set before the socket becomes readable.
        for signal in STOP_SIGNALS {
            let _ = signal_hook::flag::register(signal, std::sync::Arc::clone(&requested));
        }
        let watch = stop_socket();
        // A stop signal that came between iceoryx2's registration and ours went to iceoryx2's
        // slot only, and one that came between the flag's and the socket's set only the flag:
        // raised again, it reaches both.
        let missed = matches!(
            SignalHandler::last_signal(),
            Some(
                NonFatalFetchableSignal::Terminate
                    | NonFatalFetchableSignal::Interrupt
                    | NonFatalFetchableSignal::TerminalQuit
            )
        );
        if missed || requested.load(Ordering::SeqCst) {
            let _ = signal_hook::low_level::raise(SIGTERM);
        }
        Handlers { requested, watch }
    })
}

/// A socket pair whose write end every stop signal writes a byte to (never read).
fn stop_socket() -> Option<StopWatch> {
    let (readable, writable) = UnixStream::pair().ok()?;
    writable.set_nonblocking(true).ok()?;
    let duplicate = readable.try_clone().ok()?;
    let descriptor = FileDescriptor::new(duplicate.into_raw_fd())?;
    // The write end stays open for the life of the process: the handlers write to it.
    let writable = writable.into_raw_fd();
    for signal in STOP_SIGNALS {
        signal_hook::low_level::pipe::register_raw(signal, writable).ok()?;
    }
    Some(StopWatch {
        readable,
        descriptor,
    })
}

/// True once a stop signal arrived (it stays true).
pub fn requested() -> bool {
    handlers().requested.load(Ordering::SeqCst)
}

/// What a [`iceoryx2::prelude::WaitSet`] can watch to wake on a stop request (`None` if the
/// socket could not be made; the flag still works, looked at after every wake).
pub fn watch() -> Option<&'static StopWatch> {
    handlers().watch.as_ref()
}

/// Sleeps for `timeout`, or less if a stop is requested; false when one was. Other signals
/// (SIGCONT after SIGSTOP, SIGUSR1, ...) do not end it early.
pub fn sleep(timeout: Duration) -> bool {
    let deadline = Instant::now() + timeout;
    loop {
        if requested() {
            return false;
        }
        let now = Instant::now();
        if now >= deadline {
            return true;
        }
        if wait_readable(deadline - now) {
            return false;
        }
    }
}

/// Records a stop that a waitset saw on the [`watch`] socket (the flag is set first anyway).
pub fn seen_on_watch() {
    handlers().requested.store(true, Ordering::SeqCst);
}

/// A command's outcome with an iceoryx2 failure after a stop request counted as the clean stop
/// it is: a stop that lands while a service is being set up can make iceoryx2 fail ("interrupt")
/// before the process gets to look at the flag. A refused second publisher stays refused.
pub fn excuse(outcome: anyhow::Result<()>) -> anyhow::Result<()> {
    use crate::ipc_error::IpcError;
    let from_the_stop = |e: &anyhow::Error| {
        e.chain().any(|cause| {
            cause
                .downcast_ref::<IpcError>()
                .is_some_and(|e| !matches!(e, IpcError::PublisherBusy(_)))
        })
    };
    match outcome {
        Err(e) if requested() && from_the_stop(&e) => Ok(()),
        outcome => outcome,
    }
}

/// Longest sleep without looking at the flag when the stop socket is missing.
const FLAG_LOOK: Duration = Duration::from_millis(20);

/// Waits until the stop socket is readable or `timeout` passed (or a signal interrupted);
/// true when it is readable (a stop was requested).
fn wait_readable(timeout: Duration) -> bool {
    let Some(watch) = watch() else {
        std::thread::sleep(timeout.min(FLAG_LOOK));
        return false;
    };
    let fd = watch.readable.as_fd();
    let mut fds = [rustix::event::PollFd::new(
        &fd,
        rustix::event::PollFlags::IN,
    )];
    let timespec = rustix::time::Timespec {
        tv_sec: timeout.as_secs().min(i64::MAX as u64) as i64,
        tv_nsec: i64::from(timeout.subsec_nanos()),
    };
    // EINTR (another signal) and timeouts both return to the caller, which looks again.
    let readable = matches!(rustix::event::poll(&mut fds, Some(&timespec)), Ok(n) if n > 0);
    if readable {
        seen_on_watch();
    }
    readable
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stop_signal_ends_a_sleep_and_every_later_one() {
        install();
        assert!(sleep(Duration::from_millis(1)), "no stop requested yet");
        let pid = rustix::process::getpid();
        // USR1 and CONT are no stop (iceoryx2's chained handler takes USR1).
        let _ = rustix::process::kill_process(pid, rustix::process::Signal::CONT);
        assert!(sleep(Duration::from_millis(1)));
        let _ = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(50));
            let _ = rustix::process::kill_process(pid, rustix::process::Signal::HUP);
            let _ = rustix::process::kill_process(pid, rustix::process::Signal::CONT);
        });
        assert!(!sleep(Duration::from_secs(600)), "the HUP ended the sleep");
        assert!(requested());
        assert!(!sleep(Duration::from_secs(600)), "and every later one");
    }
}

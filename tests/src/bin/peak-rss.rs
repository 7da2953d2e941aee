//! `peak-rss OUT PROGRAM ARGS...`: runs PROGRAM, writes its peak resident set size in KiB to OUT
//! and exits with its exit code (128 + signal when killed by one).
//!
//! The limits tests measure a binary's memory with this small launcher instead of `wait4` from
//! the test process itself: Linux counts the RSS of the process that spawned a child into the
//! child's `ru_maxrss` (at `exec`, the spawner's address space is the one replaced), so a child
//! of a large multi-threaded test process would report the test's memory, not its own.

use std::process::{Command, ExitCode};

fn main() -> ExitCode {
    let args: Vec<std::ffi::OsString> = std::env::args_os().skip(1).collect();
    let [out, program, rest @ ..] = &args[..] else {
        eprintln!("usage: peak-rss OUT PROGRAM ARGS...");
        return ExitCode::from(2);
    };
    let child = match Command::new(program).args(rest).spawn() {
        Ok(child) => child,
        Err(e) => {
            eprintln!("peak-rss: cannot start {}: {e}", program.to_string_lossy());
            return ExitCode::from(2);
        }
    };
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: an all-zero rusage is valid; wait4 fills both out-parameters.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: plain syscall on our own, not yet reaped child.
    if unsafe { libc::wait4(pid, &mut status, 0, &mut usage) } != pid {
        eprintln!("peak-rss: wait4 failed");
        return ExitCode::from(2);
    }
    if std::fs::write(out, usage.ru_maxrss.to_string()).is_err() {
        return ExitCode::from(2);
    }
    let code = if libc::WIFEXITED(status) {
        libc::WEXITSTATUS(status)
    } else {
        128 + libc::WTERMSIG(status)
    };
    ExitCode::from(code as u8)
}

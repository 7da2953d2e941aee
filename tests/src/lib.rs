//! Helpers for the end-to-end tests in `tests/tests/`: they run the real `sim-publisher`,
//! `classifier` and `inspector` binaries as separate processes over iceoryx2.
//!
//! Isolation: every test gets its own service namespace (`lateral-line/test-<pid>-<n>`) and its
//! own iceoryx2 file prefix (`LATERAL_LINE_IOX2_PREFIX`), so tests can run in parallel and each
//! can check that *its* shared-memory and node files are gone at the end.
//!
//! Robustness on a loaded 2-core machine: every wait has a generous timeout that only turns a
//! hang into a failure; nothing asserts on how long anything took.
//!
//! Binaries: the tests run `target/<profile>/{sim-publisher,classifier,inspector}`. Each of
//! those crates has integration tests, so `cargo test --workspace` builds its binary there, in
//! the same build and with the same features as the tests. They are used as they are when
//! fresh: at least as new as every manifest, build script, `src/` and `data/` file of their
//! package and the workspace crates it depends on, and `Cargo.lock`.
//! Only when one is missing or stale (say `cargo test -p lateral-line-tests` after an edit of
//! the inspector) does the first test run `$CARGO build -p sim-publisher -p classifier-node -p
//! inspector --bins` in the test's profile (cargo has released its build lock by the time test
//! binaries run), and says so: that build's features differ from the test build's, so it
//! recompiles the dependencies they share.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Duration;

pub mod checks;

/// Upper bound for anything a test waits for (only hit when something hangs).
pub const PATIENCE: Duration = Duration::from_secs(240);

/// How long the stderr of an exited process is read for lines still in the pipe.
const STDERR_LINGER: Duration = Duration::from_secs(5);

/// Directory holding the three binaries (built on first use if missing).
pub fn bin_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let exe = std::env::current_exe().expect("test executable path");
        let deps = exe.parent().expect("deps dir");
        let dir = if deps.file_name().is_some_and(|n| n == "deps") {
            deps.parent().expect("profile dir").to_path_buf()
        } else {
            deps.to_path_buf()
        };
        // Stale binaries would test old code; a second build with other features would
        // compile everything again (minutes): build only when needed.
        let stale: Vec<&str> = BINARIES
            .iter()
            .filter(|(_, bin)| !is_fresh(&dir, bin))
            .map(|(_, bin)| *bin)
            .collect();
        if stale.is_empty() {
            eprintln!(
                "lateral-line-tests: using the binaries of this build in {}",
                dir.display()
            );
        } else {
            eprintln!(
                "lateral-line-tests: {} missing or older than their sources: building them",
                stale.join(", ")
            );
            build_binaries(&dir);
        }
        dir
    })
}

/// The binaries the tests start, with their packages.
const BINARIES: [(&str, &str); 3] = [
    ("sim-publisher", "sim-publisher"),
    ("classifier-node", "classifier"),
    ("inspector", "inspector"),
];

/// True when `dir/bin` exists and is at least as new as every input of its package: the
/// manifests, build scripts and `src/` and `data/` files of the package and of the workspace
/// crates it depends on (transitively), and `Cargo.lock`. (Cargo's own dep-info next to the
/// binary is only written by `cargo build`, not when `cargo test` builds it.)
fn is_fresh(dir: &Path, bin: &str) -> bool {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let Some(package) = BINARIES.iter().find(|(_, b)| *b == bin).map(|(p, _)| *p) else {
        return false;
    };
    is_fresh_in(&root, &dir.join(bin), package)
}

fn is_fresh_in(root: &Path, exe: &Path, package: &str) -> bool {
    let Some(built) = modified(exe) else {
        return false;
    };
    let mut inputs = vec![root.join("Cargo.lock"), root.join("Cargo.toml")];
    for crate_dir in crate_closure(root, package) {
        inputs.push(crate_dir.join("Cargo.toml"));
        inputs.push(crate_dir.join("build.rs"));
        files_under(&crate_dir.join("src"), &mut inputs);
        files_under(&crate_dir.join("data"), &mut inputs);
    }
    inputs
        .iter()
        .filter(|f| f.exists())
        .all(|f| modified(f).is_some_and(|t| t <= built))
}

fn modified(path: &Path) -> Option<std::time::SystemTime> {
    std::fs::metadata(path).ok()?.modified().ok()
}

fn files_under(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            files_under(&path, out);
        } else {
            out.push(path);
        }
    }
}

/// `package`'s directory and those of the workspace crates it depends on, transitively: the
/// `[workspace.dependencies]` with a `path`, named in a `[..dependencies]` section.
fn crate_closure(root: &Path, package: &str) -> Vec<PathBuf> {
    let manifest = std::fs::read_to_string(root.join("Cargo.toml")).unwrap_or_default();
    let paths: Vec<(String, PathBuf)> = section_lines(&manifest, "workspace.dependencies")
        .filter_map(|line| {
            let (name, rest) = line.split_once('=')?;
            let path = rest.split("path").nth(1)?.split('"').nth(1)?;
            Some((name.trim().to_string(), root.join(path)))
        })
        .collect();
    let mut out = vec![root.join(package)];
    let mut i = 0;
    while let Some(dir) = out.get(i).cloned() {
        let text = std::fs::read_to_string(dir.join("Cargo.toml")).unwrap_or_default();
        for line in section_lines(&text, "dependencies") {
            let name = line.split(['=', '.', ' ']).next().unwrap_or("");
            if let Some((_, path)) = paths.iter().find(|(n, _)| n == name)
                && !out.contains(path)
            {
                out.push(path.clone());
            }
        }
        i += 1;
    }
    out
}

/// The lines of every `[section]` of a manifest (also `[target.'..'.section]` and
/// `[build-section]`, which name dependencies the same way) whose name ends with `section`.
fn section_lines<'a>(text: &'a str, section: &'a str) -> impl Iterator<Item = &'a str> + 'a {
    let mut inside = false;
    text.lines().filter(move |line| {
        let line = line.trim();
        if let Some(header) = line.strip_prefix('[') {
            let header = header.trim_end_matches(']');
            inside = header == section
                || header.ends_with(&format!(".{section}"))
                || header.ends_with(&format!("-{section}"));
            return false;
        }
        inside && !line.is_empty() && !line.starts_with('#')
    })
}

fn build_binaries(dir: &Path) {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let profile = match dir.file_name().and_then(|n| n.to_str()) {
        Some("debug") => "dev".to_string(),
        Some(other) => other.to_string(),
        None => "dev".to_string(),
    };
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("../Cargo.toml");
    let status = Command::new(cargo)
        .args(["build", "--manifest-path"])
        .arg(&manifest)
        .args(["--profile", &profile])
        .args([
            "-p",
            "sim-publisher",
            "-p",
            "classifier-node",
            "-p",
            "inspector",
            "--bins",
        ])
        .status()
        .expect("running cargo build");
    assert!(
        status.success(),
        "building the pipeline binaries failed: {status}"
    );
}

/// Path of one of the binaries.
pub fn bin(name: &str) -> PathBuf {
    bin_dir().join(name)
}

/// One test's private pipeline namespace.
pub struct Namespace {
    /// Service namespace passed as `--services`.
    pub services: String,
    /// iceoryx2 file prefix passed via `LATERAL_LINE_IOX2_PREFIX`.
    pub prefix: String,
}

impl Namespace {
    /// A fresh namespace; `tag` names the test in the service name.
    pub fn new(tag: &str) -> Self {
        static COUNTER: AtomicU32 = AtomicU32::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let pid = std::process::id();
        Self {
            services: format!("lateral-line/test-{tag}-{pid}-{n}"),
            prefix: format!("iox2_llt{pid}x{n}_"),
        }
    }

    /// A command for binary `name` with this namespace's environment and `--services`.
    pub fn command(&self, name: &str, args: &[&str]) -> Command {
        let mut cmd = Command::new(bin(name));
        cmd.args(args)
            .args(["--services", &self.services])
            .env("LATERAL_LINE_IOX2_PREFIX", &self.prefix)
            .env_remove("CARGO")
            .env("LATERAL_LINE_BIN_DIR", bin_dir())
            .stdin(Stdio::null());
        cmd
    }

    /// Files of this namespace's iceoryx2 prefix that still exist, except the per-domain
    /// `*.global_mgmt` node counter, which iceoryx2 0.10 keeps by design (see docs/pipeline.md).
    pub fn leftover_files(&self) -> Vec<PathBuf> {
        let mut found = Vec::new();
        for root in ["/dev/shm", "/tmp/iceoryx2", "/tmp"] {
            collect(Path::new(root), &self.prefix, root != "/tmp", &mut found);
        }
        found.retain(|p| !p.to_string_lossy().ends_with(".global_mgmt"));
        found.sort();
        found.dedup();
        found
    }

    /// Removes the per-domain node counter of this test's private prefix.
    pub fn remove_domain_counter(&self) {
        if let Ok(entries) = std::fs::read_dir("/dev/shm") {
            for entry in entries.flatten() {
                let name = entry.file_name().to_string_lossy().to_string();
                if name.starts_with(&self.prefix) && name.ends_with(".global_mgmt") {
                    let _ = std::fs::remove_file(entry.path());
                }
            }
        }
    }
}

fn collect(dir: &Path, prefix: &str, recurse: bool, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if entry.file_name().to_string_lossy().contains(prefix) {
            out.push(path.clone());
        }
        if recurse && path.is_dir() {
            collect(&path, prefix, true, out);
        }
    }
}

/// A spawned binary whose stdout and stderr lines are collected by reader threads.
pub struct Proc {
    name: String,
    child: Option<Child>,
    stdout: Receiver<String>,
    stderr: Receiver<String>,
    /// Every stdout line read so far.
    pub out_lines: Vec<String>,
    /// Every stderr line read so far.
    pub err_lines: Arc<Mutex<Vec<String>>>,
}

fn pump(stream: impl std::io::Read + Send + 'static) -> Receiver<String> {
    let (tx, rx) = channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stream).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    rx
}

impl Proc {
    /// Starts `cmd` with piped output.
    pub fn spawn(name: &str, mut cmd: Command) -> Self {
        let mut child = cmd
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("starting {name}: {e}"));
        let stdout = pump(child.stdout.take().expect("stdout"));
        let stderr = pump(child.stderr.take().expect("stderr"));
        Self {
            name: name.to_string(),
            child: Some(child),
            stdout,
            stderr,
            out_lines: Vec::new(),
            err_lines: Arc::new(Mutex::new(Vec::new())),
        }
    }

    /// Moves the stderr lines read so far into `err_lines`.
    fn drain_stderr(&self) {
        self.drain_stderr_for(Duration::ZERO);
    }

    /// Moves stderr lines into `err_lines` until the pipe closes or `linger` has passed (zero:
    /// only the lines already read).
    fn drain_stderr_for(&self, linger: Duration) {
        let mut lines = self.err_lines.lock().expect("stderr lines");
        let until = std::time::Instant::now() + linger;
        loop {
            let left = until.saturating_duration_since(std::time::Instant::now());
            match self.stderr.recv_timeout(left) {
                Ok(line) => lines.push(line),
                Err(_) => break,
            }
        }
    }

    /// All stderr so far, joined.
    pub fn stderr_text(&self) -> String {
        self.drain_stderr();
        self.err_lines.lock().expect("stderr lines").join("\n")
    }

    /// Waits for the next stdout line (panics after [`PATIENCE`] or if stdout closed).
    pub fn next_line(&mut self) -> String {
        match self.stdout.recv_timeout(PATIENCE) {
            Ok(line) => {
                self.out_lines.push(line.clone());
                line
            }
            Err(RecvTimeoutError::Timeout) => {
                panic!(
                    "{}: no output within {PATIENCE:?}; stderr:\n{}",
                    self.name,
                    self.stderr_text()
                )
            }
            Err(RecvTimeoutError::Disconnected) => {
                panic!(
                    "{}: stdout closed; stderr:\n{}",
                    self.name,
                    self.stderr_text()
                )
            }
        }
    }

    /// Reads stdout lines until one satisfies `pred`; returns it.
    pub fn wait_line(&mut self, pred: impl Fn(&str) -> bool) -> String {
        loop {
            let line = self.next_line();
            if pred(&line) {
                return line;
            }
        }
    }

    /// Waits for a stderr line satisfying `pred`.
    pub fn wait_err_line(&mut self, pred: impl Fn(&str) -> bool) -> String {
        loop {
            match self.stderr.recv_timeout(PATIENCE) {
                Ok(line) => {
                    self.err_lines
                        .lock()
                        .expect("stderr lines")
                        .push(line.clone());
                    if pred(&line) {
                        return line;
                    }
                }
                Err(e) => panic!(
                    "{}: waiting for stderr line: {e:?}; stderr so far:\n{}",
                    self.name,
                    self.stderr_text()
                ),
            }
        }
    }

    /// Waits for the process to exit by itself, collecting the rest of its stdout.
    pub fn wait(&mut self) -> ExitStatus {
        let mut child = self.child.take().expect("process already waited for");
        // stdout closes when the process exits: read it all (bounded by PATIENCE per line).
        loop {
            match self.stdout.recv_timeout(PATIENCE) {
                Ok(line) => self.out_lines.push(line),
                Err(RecvTimeoutError::Disconnected) => break,
                Err(RecvTimeoutError::Timeout) => {
                    let _ = child.kill();
                    panic!(
                        "{}: did not exit within {PATIENCE:?}; stderr:\n{}",
                        self.name,
                        self.stderr_text()
                    );
                }
            }
        }
        let status = child.wait().expect("waiting for child");
        // The reader thread may not have passed on the last lines yet: read until the pipe
        // closes (bounded: a child of the process may still hold it open).
        self.drain_stderr_for(STDERR_LINGER);
        status
    }

    /// Sends SIGTERM, then waits for the exit.
    pub fn terminate(&mut self) -> ExitStatus {
        if let Some(child) = &self.child
            && let Some(pid) = rustix::process::Pid::from_raw(child.id() as i32)
        {
            let _ = rustix::process::kill_process(pid, rustix::process::Signal::TERM);
        }
        self.wait()
    }
}

impl Proc {
    /// Sends `signal` to the process (if it still runs).
    pub fn signal(&self, signal: rustix::process::Signal) {
        if let Some(child) = &self.child
            && let Some(pid) = rustix::process::Pid::from_raw(child.id() as i32)
        {
            let _ = rustix::process::kill_process(pid, signal);
        }
    }

    /// Process id.
    pub fn pid(&self) -> Option<u32> {
        self.child.as_ref().map(Child::id)
    }

    /// [`Proc::wait`], asserting a successful exit; the failure message carries its stderr.
    pub fn wait_ok(&mut self) {
        let status = self.wait();
        assert!(
            status.success(),
            "{} failed ({status}):\n{}",
            self.name,
            self.stderr_text()
        );
    }

    /// [`Proc::terminate`], asserting a clean exit on SIGTERM.
    pub fn terminate_ok(&mut self) {
        let status = self.terminate();
        assert!(
            status.success(),
            "{} failed ({status}):\n{}",
            self.name,
            self.stderr_text()
        );
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if let Some(mut child) = self.child.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// Starts `classifier run EXTRA...` and waits for its ready line.
pub fn start_classifier(ns: &Namespace, extra: &[&str]) -> Proc {
    let mut args = vec!["run"];
    args.extend_from_slice(extra);
    let mut classifier = Proc::spawn("classifier", ns.command("classifier", &args));
    classifier.wait_line(|l| l.starts_with("classifying"));
    classifier
}

/// Starts `inspector ARGS...` and waits until it subscribes.
pub fn start_inspector(ns: &Namespace, args: &[&str]) -> Proc {
    let mut inspector = Proc::spawn("inspector", ns.command("inspector", args));
    inspector.wait_err_line(|l| l.contains("watching"));
    inspector
}

/// Runs a `sim-publisher` stream to its end, asserting a clean exit.
pub fn run_stream(ns: &Namespace, args: &[&str]) {
    Proc::spawn("sim-publisher", ns.command("sim-publisher", args)).wait_ok();
}

/// The JSON result objects an `inspector --json` printed.
pub fn json_results(inspector: &Proc) -> Vec<serde_json::Value> {
    inspector
        .out_lines
        .iter()
        .filter(|l| l.starts_with('{'))
        .map(|l| json(l))
        .collect()
}

/// Asserts that the namespace's iceoryx2 files are gone (and removes the node counter).
pub fn assert_clean(ns: &Namespace) {
    let left = ns.leftover_files();
    ns.remove_domain_counter();
    assert!(left.is_empty(), "iceoryx2 files left behind: {left:#?}");
}

/// The first stdout line of `proc` starting with `prefix`.
pub fn summary_line(proc: &Proc, prefix: &str) -> String {
    proc.out_lines
        .iter()
        .find(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no {prefix:?} line in {:#?}", proc.out_lines))
        .clone()
}

/// The number after `key=` (or `key ` ... ) in `line`.
pub fn field(line: &str, key: &str) -> u64 {
    let start = line
        .find(key)
        .unwrap_or_else(|| panic!("no {key:?} in {line}"))
        + key.len();
    line[start..]
        .chars()
        .take_while(char::is_ascii_digit)
        .collect::<String>()
        .parse()
        .unwrap_or_else(|_| panic!("no number after {key:?} in {line}"))
}

/// Parses a JSON line.
pub fn json(line: &str) -> serde_json::Value {
    serde_json::from_str(line).unwrap_or_else(|e| panic!("not JSON ({e}): {line}"))
}

/// Whether process `pid` catches `signal` (its `SigCgt` mask in `/proc/PID/status` has it).
/// False once the process is gone.
pub fn catches(pid: u32, signal: rustix::process::Signal) -> bool {
    let Ok(status) = std::fs::read_to_string(format!("/proc/{pid}/status")) else {
        return false;
    };
    status
        .lines()
        .find_map(|l| l.strip_prefix("SigCgt:"))
        .and_then(|mask| u64::from_str_radix(mask.trim(), 16).ok())
        .is_some_and(|mask| mask & (1 << (signal.as_raw() - 1)) != 0)
}

/// Waits (at most [`PATIENCE`]) until `child` catches SIGHUP, which only the pipeline's own stop
/// handlers do (iceoryx2 does not): from then on a stop signal must be a clean stop. False if
/// the child exited first.
pub fn wait_until_catching_stops(child: &mut Child) -> bool {
    let started = std::time::Instant::now();
    while started.elapsed() < PATIENCE {
        if catches(child.id(), rustix::process::Signal::HUP) {
            return true;
        }
        if child.try_wait().ok().flatten().is_some() {
            return false;
        }
        std::thread::sleep(Duration::from_micros(200));
    }
    false
}

/// Waits for `child` to exit, killing it (and panicking) after [`PATIENCE`].
pub fn exit_within_patience(child: &mut Child, what: &str) -> ExitStatus {
    let started = std::time::Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("waiting for child") {
            return status;
        }
        if started.elapsed() > PATIENCE {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: did not exit within {PATIENCE:?}");
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The inputs of classifier-node are its own and those of the workspace crates it depends
    /// on, transitively (pipeline depends on classifier-core too), not the others.
    #[test]
    fn the_node_depends_on_the_core_and_the_pipeline_only() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let names: Vec<String> = crate_closure(&root, "classifier-node")
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["classifier-node", "classifier-core", "pipeline"]);
        let publisher = crate_closure(&root, "sim-publisher");
        assert_eq!(publisher.len(), 5, "{publisher:?}");
    }

    /// A binary is fresh only while no input of its package is newer.
    #[test]
    fn a_source_newer_than_the_binary_makes_it_stale() {
        let dir = tempfile::tempdir().expect("temp dir");
        let root = dir.path();
        std::fs::write(
            root.join("Cargo.toml"),
            "[workspace.dependencies]\ncore = { path = \"core\" }\n",
        )
        .expect("workspace");
        for (krate, manifest) in [
            ("app", "[dependencies]\ncore.workspace = true\n"),
            ("core", ""),
        ] {
            std::fs::create_dir_all(root.join(krate).join("src")).expect("src");
            std::fs::write(root.join(krate).join("Cargo.toml"), manifest).expect("manifest");
            std::fs::write(root.join(krate).join("src/lib.rs"), "").expect("source");
        }
        std::thread::sleep(Duration::from_millis(20));
        let exe = root.join("app-bin");
        std::fs::write(&exe, "").expect("binary");
        assert!(is_fresh_in(root, &exe, "app"));
        std::thread::sleep(Duration::from_millis(20));
        // An edit of a dependency's source makes the binary stale.
        std::fs::write(root.join("core/src/lib.rs"), "//").expect("edit");
        assert!(!is_fresh_in(root, &exe, "app"));
        assert!(!is_fresh_in(root, &root.join("missing"), "app"));
    }
}

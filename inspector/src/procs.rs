//! Finding, building and supervising the other two pipeline binaries.
//!
//! `cargo run -p inspector` builds only the inspector, so on a fresh clone `sim-publisher` and
//! `classifier` do not exist yet. The inspector therefore:
//! 1. uses `$LATERAL_LINE_BIN_DIR` if set (tests and installed setups point it at the binaries);
//! 2. otherwise, when started by cargo (`$CARGO` is set), runs
//!    `$CARGO build --profile <ours> -p sim-publisher -p classifier-core
//!    --features classifier-core/node --bins` against this workspace — a no-op when they are up
//!    to date, and it keeps them in step with the sources the inspector was built from;
//! 3. then looks for them next to its own executable (same target directory and profile).
//!
//! Children are stopped with SIGTERM (they exit cleanly and remove their iceoryx2 resources);
//! only one that ignores it for [`STOP_GRACE`] is killed, after which its stale iceoryx2 files are
//! removed by the next node's dead-node cleanup.

use pipeline::ServiceNames;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};

/// Environment variable naming the directory that holds `sim-publisher` and `classifier`.
pub const BIN_DIR_ENV: &str = "LATERAL_LINE_BIN_DIR";
/// How long a child gets to exit after SIGTERM before it is killed.
pub const STOP_GRACE: Duration = Duration::from_secs(10);
/// How long a child gets to print its ready line (generous: loaded CI machines).
pub const READY_TIMEOUT: Duration = Duration::from_secs(120);

/// Paths of the two other binaries.
#[derive(Debug, Clone)]
pub struct Binaries {
    /// `sim-publisher`.
    pub sim_publisher: PathBuf,
    /// `classifier`.
    pub classifier: PathBuf,
}

fn exe_name(name: &str) -> String {
    format!("{name}{}", std::env::consts::EXE_SUFFIX)
}

/// Locates (building first when run by cargo) the `sim-publisher` and `classifier` binaries.
pub fn ensure_binaries() -> anyhow::Result<Binaries> {
    let dir = if let Some(dir) = std::env::var_os(BIN_DIR_ENV) {
        PathBuf::from(dir)
    } else {
        let exe = std::env::current_exe().context("locating the inspector executable")?;
        let dir = exe
            .parent()
            .context("inspector executable has no directory")?
            .to_path_buf();
        if let Some(cargo) = std::env::var_os("CARGO") {
            build_siblings(Path::new(&cargo), &dir)?;
        }
        dir
    };
    let binaries = Binaries {
        sim_publisher: dir.join(exe_name("sim-publisher")),
        classifier: dir.join(exe_name("classifier")),
    };
    for path in [&binaries.sim_publisher, &binaries.classifier] {
        if !path.is_file() {
            bail!(
                "{} not found. Build it with `cargo build --release -p sim-publisher -p \
                 classifier-core --features classifier-core/node --bins`, run the inspector \
                 through `cargo run --release -p inspector -- ...`, or set {BIN_DIR_ENV}",
                path.display()
            );
        }
    }
    Ok(binaries)
}

/// `cargo build` of the sibling binaries in the profile whose directory `dir` is.
fn build_siblings(cargo: &Path, dir: &Path) -> anyhow::Result<()> {
    let profile = match dir.file_name().and_then(|n| n.to_str()) {
        Some("debug") => "dev".to_string(),
        Some(name) => name.to_string(),
        None => "release".to_string(),
    };
    // The workspace root this inspector was compiled in.
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("../Cargo.toml");
    eprintln!(
        "inspector: making sure sim-publisher and classifier are built ({profile}; the first \
         time this compiles them) ..."
    );
    let status = Command::new(cargo)
        .arg("build")
        .arg("--manifest-path")
        .arg(&manifest)
        .args(["--profile", &profile])
        .args(["-p", "sim-publisher", "-p", "classifier-node", "--bins"])
        .stdin(Stdio::null())
        .status()
        .with_context(|| format!("running {} build", cargo.display()))?;
    if !status.success() {
        bail!("building sim-publisher and classifier failed ({status})");
    }
    Ok(())
}

/// An iceoryx2 domain (file prefix) private to this inspector run and its children, removed
/// completely when dropped — including the per-domain node counter that iceoryx2 keeps
/// persistently by design, which is why a shared domain can never be left empty.
///
/// When the user has set [`pipeline::IOX2_PREFIX_ENV`], that shared domain is used
/// instead (so other inspectors can join) and nothing is removed.
pub struct Domain {
    private_prefix: Option<String>,
}

impl Domain {
    /// Chooses the domain for this process; children get it through [`Domain::env`].
    pub fn new() -> Self {
        if std::env::var_os(pipeline::IOX2_PREFIX_ENV).is_some() {
            return Self {
                private_prefix: None,
            };
        }
        remove_orphaned_domains();
        let prefix = format!("{DOMAIN_PREFIX}{}_", std::process::id());
        pipeline::set_iox2_prefix(&prefix);
        Self {
            private_prefix: Some(prefix),
        }
    }

    /// Environment for the children: the same domain.
    pub fn env(&self) -> Option<(&'static str, String)> {
        self.private_prefix
            .as_ref()
            .map(|p| (pipeline::IOX2_PREFIX_ENV, p.clone()))
    }

    /// Human-readable description (how to join it from another terminal).
    pub fn describe(&self) -> String {
        match &self.private_prefix {
            Some(p) => format!(
                "private iceoryx2 domain {p} (join with {}={p})",
                pipeline::IOX2_PREFIX_ENV
            ),
            None => format!("iceoryx2 domain {}", pipeline::iox2_prefix()),
        }
    }
}

/// File-name start of the private domains: `iox2_lldemo<inspector pid>_`.
const DOMAIN_PREFIX: &str = "iox2_lldemo";
const DOMAIN_ROOTS: [&str; 5] = [
    "/dev/shm",
    "/tmp/iceoryx2",
    NODE_DIRS,
    "/tmp/iceoryx2/services",
    "/tmp",
];

/// iceoryx2's per-node directories (named by node id, not by prefix) hold files named with
/// the prefix.
const NODE_DIRS: &str = "/tmp/iceoryx2/nodes";

/// Removes every entry of the iceoryx2 locations whose file name `belongs`, and such files in
/// the per-node directories (then the directories, once empty).
fn remove_domain_files(mut belongs: impl FnMut(&str) -> bool) {
    for root in DOMAIN_ROOTS {
        let Ok(entries) = std::fs::read_dir(root) else {
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if belongs(&entry.file_name().to_string_lossy()) {
                let _ = if path.is_dir() {
                    std::fs::remove_dir_all(&path)
                } else {
                    std::fs::remove_file(&path)
                };
            } else if root == NODE_DIRS && path.is_dir() {
                remove_node_dir_files(&path, &mut belongs);
            }
        }
    }
}

/// Removes the files of node directory `dir` whose name `belongs`, then `dir` if that left it
/// empty (a directory holding other domains' files stays).
fn remove_node_dir_files(dir: &Path, belongs: &mut impl FnMut(&str) -> bool) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut removed = false;
    for entry in entries.flatten() {
        if belongs(&entry.file_name().to_string_lossy()) {
            removed |= std::fs::remove_file(entry.path()).is_ok();
        }
    }
    if removed {
        let _ = std::fs::remove_dir(dir);
    }
}

/// Removes the private domains of inspectors that no longer run (killed before they could
/// clean up; their children got SIGTERM from the kernel and exited), so nothing accumulates.
fn remove_orphaned_domains() {
    remove_domain_files(|name| {
        let Some(rest) = name.strip_prefix(DOMAIN_PREFIX) else {
            return false;
        };
        let Some((pid, _)) = rest.split_once('_') else {
            return false;
        };
        pid.parse::<u32>()
            .is_ok_and(|pid| !Path::new(&format!("/proc/{pid}")).exists())
    });
}

impl Drop for Domain {
    fn drop(&mut self) {
        let Some(prefix) = &self.private_prefix else {
            return;
        };
        // Everything under the private prefix is ours and every user of it has stopped.
        remove_domain_files(|name| name.starts_with(prefix.as_str()));
    }
}

/// `classifier run --quiet --services NS` plus `extra` (hop, wait strategy, ...), started and
/// ready (its subscriber exists); later stdout lines go to `on_line`. What `latency` and
/// `throughput` run.
pub fn start_classifier(
    binaries: &Binaries,
    domain: &Domain,
    names: &ServiceNames,
    extra: &[String],
    on_line: Option<Box<dyn FnMut(String) + Send>>,
) -> anyhow::Result<Supervised> {
    let mut args = vec![
        "run".to_string(),
        "--quiet".into(),
        "--services".into(),
        names.namespace.clone(),
    ];
    args.extend_from_slice(extra);
    let (classifier, _) =
        Supervised::start("classifier", &binaries.classifier, &args, domain, on_line)?;
    Ok(classifier)
}

/// A running child process that is stopped (SIGTERM, then kill) when dropped.
pub struct Supervised {
    name: &'static str,
    child: Option<Child>,
    /// Last lines the child wrote to stderr (shown when it fails).
    pub stderr_tail: Arc<Mutex<Vec<String>>>,
}

impl Supervised {
    /// Starts `program args`, waits until it printed its first stdout line (its "ready" line,
    /// printed once its iceoryx2 ports exist) and returns that line. Later stdout lines go to
    /// `on_line` (or nowhere).
    pub fn start(
        name: &'static str,
        program: &Path,
        args: &[String],
        domain: &Domain,
        on_line: Option<Box<dyn FnMut(String) + Send>>,
    ) -> anyhow::Result<(Self, String)> {
        let mut command = Command::new(program);
        if let Some((key, value)) = domain.env() {
            command.env(key, value);
        }
        // If the inspector dies without stopping its children (SIGKILL, crash), the kernel sends
        // them SIGTERM, so they exit cleanly instead of running on as orphans.
        #[cfg(target_os = "linux")]
        {
            use std::os::unix::process::CommandExt;
            // SAFETY: runs in the forked child before exec; it only makes one prctl system
            // call (async-signal-safe): no allocation, no locks, no shared state.
            unsafe {
                command.pre_exec(|| {
                    rustix::process::set_parent_process_death_signal(Some(
                        rustix::process::Signal::TERM,
                    ))
                    .map_err(std::io::Error::from)
                });
            }
        }
        let mut child = command
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .with_context(|| format!("starting {}", program.display()))?;
        let stdout = child.stdout.take().context("child stdout")?;
        let stderr = child.stderr.take().context("child stderr")?;
        let stderr_tail = Arc::new(Mutex::new(Vec::new()));
        let tail = Arc::clone(&stderr_tail);
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                if let Ok(mut tail) = tail.lock() {
                    if tail.len() >= 20 {
                        tail.remove(0);
                    }
                    tail.push(line);
                }
            }
        });
        let (ready_tx, ready_rx) = mpsc::channel();
        std::thread::spawn(move || {
            let mut lines = BufReader::new(stdout).lines().map_while(Result::ok);
            let first = lines.next();
            let _ = ready_tx.send(first);
            let mut on_line = on_line;
            for line in lines {
                if let Some(f) = on_line.as_mut() {
                    f(line);
                }
            }
        });
        let mut supervised = Self {
            name,
            child: Some(child),
            stderr_tail,
        };
        match ready_rx.recv_timeout(READY_TIMEOUT) {
            Ok(Some(line)) => Ok((supervised, line)),
            Ok(None) => {
                let status = supervised.stop();
                bail!(
                    "{name} exited before it was ready ({status}){}",
                    supervised.tail_text()
                )
            }
            Err(_) => {
                supervised.stop();
                bail!(
                    "{name} was not ready within {READY_TIMEOUT:?}{}",
                    supervised.tail_text()
                )
            }
        }
    }

    /// The child's stderr tail, formatted for a one-line error message: its lines joined by
    /// " | " (a child's own error is one line, so this usually quotes it whole).
    pub fn tail_text(&self) -> String {
        let tail = self
            .stderr_tail
            .lock()
            .map(|t| {
                t.iter()
                    .map(|line| line.trim())
                    .filter(|line| !line.is_empty())
                    .collect::<Vec<_>>()
                    .join(" | ")
            })
            .unwrap_or_default();
        if tail.is_empty() {
            String::new()
        } else {
            format!(": {tail}")
        }
    }

    /// The child's process id while it runs.
    pub fn pid(&self) -> Option<u32> {
        self.child.as_ref().map(Child::id)
    }

    /// `Some(status)` once the child has exited.
    pub fn exited(&mut self) -> Option<std::process::ExitStatus> {
        self.child
            .as_mut()
            .and_then(|c| c.try_wait().ok().flatten())
    }

    /// Asks the child to exit (SIGTERM), kills it after [`STOP_GRACE`]; returns how it ended.
    pub fn stop(&mut self) -> String {
        let Some(mut child) = self.child.take() else {
            return "already stopped".into();
        };
        if let Ok(Some(status)) = child.try_wait() {
            return status.to_string();
        }
        if let Some(pid) = rustix::process::Pid::from_raw(child.id() as i32) {
            let _ = rustix::process::kill_process(pid, rustix::process::Signal::TERM);
        }
        let start = Instant::now();
        while start.elapsed() < STOP_GRACE {
            if let Ok(Some(status)) = child.try_wait() {
                return status.to_string();
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = child.kill();
        let _ = child.wait();
        format!(
            "{} killed after ignoring SIGTERM for {STOP_GRACE:?}",
            self.name
        )
    }
}

impl Drop for Supervised {
    fn drop(&mut self) {
        self.stop();
    }
}

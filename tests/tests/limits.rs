//! The limits of the three binaries, tried as a hostile but fair user would, with the real
//! binaries: every input file is bounded before it is read (oversized, sparse and endless files;
//! the peak RSS of each run is measured with `wait4`), the numeric arguments work at both ends of
//! their documented ranges and are refused one step beyond, namespaces iceoryx2 cannot take are
//! refused at parse time, and outputs are atomic (a full disk, on a small tmpfs, leaves the
//! previous file and no staging name; an unusable path is refused before any work).
//!
//! Nothing here asserts on time: a hang is caught by the watchdog of [`run`], which only turns it
//! into a failure.

use std::os::unix::process::CommandExt as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use lateral_line_tests::{Namespace, PATIENCE, assert_clean, bin};

/// The memory bound of issue 20: no file may take a command above this peak RSS.
const RSS_LIMIT_KIB: i64 = 64 * 1024;

/// What one finished run of a binary left.
#[derive(Debug)]
struct Outcome {
    code: Option<i32>,
    stdout: String,
    stderr: String,
    /// Peak resident set size, KiB (`ru_maxrss` of exactly this child).
    max_rss_kib: i64,
}

impl Outcome {
    fn stderr_lines(&self) -> usize {
        self.stderr.lines().count()
    }

    /// Exit code `code`, at most `lines` lines on stderr, no panic, within the memory bound.
    fn expect(&self, what: &str, code: i32, lines: usize) {
        assert_eq!(self.code, Some(code), "{what}: {self:#?}");
        assert!(self.stderr_lines() <= lines, "{what}: {self:#?}");
        assert!(!self.stderr.contains("panicked"), "{what}: {self:#?}");
        assert!(self.max_rss_kib < RSS_LIMIT_KIB, "{what}: {self:#?}");
    }
}

/// Runs `cmd` to its end (killing it after [`PATIENCE`], which only a hang reaches) under the
/// `peak-rss` launcher, which measures its peak RSS (see that binary for why not `wait4` here).
fn run(cmd: Command) -> Outcome {
    let dir = tempfile::tempdir().expect("tempdir");
    let (out, err, rss) = (
        dir.path().join("out"),
        dir.path().join("err"),
        dir.path().join("rss"),
    );
    let mut launcher = Command::new(env!("CARGO_BIN_EXE_peak-rss"));
    launcher
        .arg(&rss)
        .arg(cmd.get_program())
        .args(cmd.get_args());
    for (key, value) in cmd.get_envs() {
        match value {
            Some(value) => launcher.env(key, value),
            None => launcher.env_remove(key),
        };
    }
    let mut child = launcher
        .process_group(0)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out).expect("stdout file"))
        .stderr(std::fs::File::create(&err).expect("stderr file"))
        .spawn()
        .expect("launcher starts");
    let group = rustix::process::Pid::from_child(&child);
    let done = Arc::new(AtomicBool::new(false));
    let watchdog = {
        let done = Arc::clone(&done);
        std::thread::spawn(move || {
            let deadline = std::time::Instant::now() + PATIENCE;
            while !done.load(Ordering::Acquire) && std::time::Instant::now() < deadline {
                std::thread::sleep(std::time::Duration::from_millis(50));
            }
            if !done.load(Ordering::Acquire) {
                let _ = rustix::process::kill_process_group(group, rustix::process::Signal::KILL);
            }
        })
    };
    let status = child.wait().expect("launcher ends");
    done.store(true, Ordering::Release);
    watchdog.join().expect("watchdog");
    Outcome {
        code: status.code(),
        stdout: std::fs::read_to_string(out).unwrap_or_default(),
        stderr: std::fs::read_to_string(err).unwrap_or_default(),
        max_rss_kib: std::fs::read_to_string(rss)
            .ok()
            .and_then(|t| t.trim().parse().ok())
            .unwrap_or(i64::MAX),
    }
}

fn command(name: &str, args: &[&str]) -> Command {
    let mut cmd = Command::new(bin(name));
    cmd.args(args);
    cmd
}

fn s(path: &Path) -> &str {
    path.to_str().expect("UTF-8 temp path")
}

/// A valid window (`t,u`, 4096 rows at dt = 0.01) of a 1.1 Hz cosine.
fn write_window(path: &Path) {
    let mut text = String::from("t,u\n");
    for i in 0..4096 {
        let t = i as f64 * 0.01;
        text.push_str(&format!(
            "{t},{}\n",
            (2.0 * std::f64::consts::PI * 1.1 * t).cos()
        ));
    }
    std::fs::write(path, text).unwrap();
}

fn mkfifo(path: &Path) {
    let c = std::ffi::CString::new(s(path)).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0, "mkfifo");
}

/// A FIFO whose writer sends zeros until the reader closes it (never, if nobody reads).
fn endless_fifo(path: &Path) {
    mkfifo(path);
    let path = path.to_path_buf();
    std::thread::spawn(move || {
        use std::io::Write as _;
        if let Ok(mut f) = std::fs::OpenOptions::new().write(true).open(path) {
            let zeros = [0u8; 65536];
            while f.write_all(&zeros).is_ok() {}
        }
    });
}

#[test]
fn oversized_endless_and_special_files_are_refused_within_the_memory_bound() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.csv");
    write_window(&good);
    let sparse = dir.path().join("sparse");
    std::fs::File::create(&sparse)
        .unwrap()
        .set_len(1 << 30)
        .unwrap();
    let silent_fifo = dir.path().join("silent");
    mkfifo(&silent_fifo);
    let (good, sparse, silent) = (s(&good), s(&sparse), s(&silent_fifo));
    let too_large = "more than the";

    // CSV windows: the other file is still classified, the run exits 2 for the refused one.
    for (input, says) in [
        ("/dev/zero", too_large),
        (sparse, "1073741824 bytes"),
        (s(dir.path()), "is a directory"),
    ] {
        let out = run(command("classifier", &["file", input, good]));
        out.expect(input, 2, 2);
        assert_eq!(out.stdout.lines().count(), 1, "{input}: {out:#?}");
        let first = out.stderr.lines().next().unwrap_or_default();
        assert!(first.starts_with(input) && first.contains(says), "{out:#?}");
    }
    let endless = dir.path().join("endless.csv");
    endless_fifo(&endless);
    let out = run(command("classifier", &["file", s(&endless)]));
    out.expect("endless FIFO window", 2, 2);
    assert!(out.stderr.contains(too_large), "{out:#?}");
    // A FIFO nobody writes to reads as empty instead of blocking the open.
    let out = run(command("classifier", &["file", silent]));
    out.expect("silent FIFO window", 1, 2);
    assert!(out.stderr.contains("empty file"), "{out:#?}");

    // Libraries, for both subcommands.
    let endless_lib = dir.path().join("endless.lib");
    endless_fifo(&endless_lib);
    for (library, says) in [
        ("/dev/zero", too_large),
        (sparse, "1073741824 bytes"),
        (s(&endless_lib), too_large),
    ] {
        let out = run(command("classifier", &["file", "--library", library, good]));
        out.expect(library, 2, 1);
        assert!(out.stderr.contains(says), "{out:#?}");
    }
    for library in ["/dev/zero", sparse, good] {
        let out = run(command("inspector", &["demo", "--library", library]));
        out.expect("demo --library", 2, 1);
        assert_eq!(out.stderr.matches(library).count(), 1, "{out:#?}");
    }
    let ns = Namespace::new("limits-lib");
    let cmd = ns.command("classifier", &["run", "--library", "/dev/zero"]);
    let out = run(cmd);
    out.expect("run --library /dev/zero", 2, 1);
    assert!(out.stderr.contains(too_large), "{out:#?}");
    assert_clean(&ns);
}

#[test]
fn rates_work_at_both_ends_of_their_range_and_are_refused_beyond() {
    // The fastest rate ends by itself; the slowest one runs (no Duration overflow) until the
    // demo's duration stops it.
    let ns = Namespace::new("limits-rate-max");
    let out = run(ns.command(
        "sim-publisher",
        &["stream", "--rate", "1e4", "--wakes", "1", "--quiet"],
    ));
    out.expect("stream --rate 1e4", 0, 0);
    assert_clean(&ns);
    for rate in ["1e-6", "0.5", "1e4"] {
        let ns = Namespace::new("limits-rate-demo");
        let args = ["demo", "--plain", "--rate", rate, "--duration", "1"];
        let out = run(ns.command("inspector", &args));
        assert_eq!(out.code, Some(0), "demo --rate {rate}: {out:#?}");
        assert!(!out.stderr.contains("panicked"), "{out:#?}");
        assert_clean(&ns);
    }
    for (binary, sub) in [
        ("sim-publisher", "stream"),
        ("inspector", "demo"),
        ("inspector", "latency"),
    ] {
        for rate in [
            "9.9e-7", "1e-20", "1e-300", "0", "-1", "10000.1", "nan", "inf",
        ] {
            let out = run(command(binary, &[sub, &format!("--rate={rate}")]));
            out.expect(&format!("{binary} {sub} --rate {rate}"), 2, 1);
            assert!(out.stderr.contains("--rate"), "{out:#?}");
        }
        // The help text states the range the parser enforces.
        let help = run(command(binary, &[sub, "--help"]));
        assert!(
            help.stdout.contains("[10^-6, 10^4]"),
            "{binary} {sub}: {help:#?}"
        );
        assert_eq!(pipeline::cli::limits::MIN_RATE, 1e-6);
        assert_eq!(pipeline::cli::limits::MAX_RATE, 1e4);
    }
}

#[test]
fn numeric_arguments_work_at_both_ends_of_their_ranges() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.csv");
    write_window(&good);
    let set = dir.path().join("set.bin");
    // Both ends of each range (and points inside), as a user types them.
    let pi = std::f64::consts::PI;
    let set = s(&set);
    let works = [
        "signal --wake vk --gamma 1e-300 --samples 1".to_string(),
        "signal --wake rvk --gamma 100 --phase -1000".into(),
        "signal --wake vk --gamma 1 --phase 1000 --dt 1e-300".into(),
        "signal --wake vk --gamma 1 --dt 1 --samples 8".into(),
        "signal --wake vk --gamma 1 --h 0.1 --panels 4".into(),
        "signal --wake vk --gamma 1 --h 5 --noise-snr -40".into(),
        "signal --wake vk --gamma 1 --noise-snr 120 --sensor-x 0".into(),
        "signal --wake vk --gamma 1 --sensor-x 1 --side upper".into(),
        "signal --wake vk --gamma 1 --samples 1 --panels 1000".into(),
        format!("signal --wake 2p --samples 4 --p -0.95 --x0 {pi} --y0 10 --s 10"),
        "signal --wake 2p --samples 4 --p 0 --x0 -3.14 --y0 -10 --s 1e-300".into(),
        "signal --wake 2p --samples 4 --p -0.55 --x0 1 --y0 1 --s 1 --gamma 0.5".into(),
        "signal --wake 2p --samples 4 --p -0.71 --x0 1 --y0 2 --s 1 --warmup 1000".into(),
        format!("regime --p -1 --x0 {pi} --y0 10"),
        format!("regime --p 1 --x0 -{pi} --y0 -10"),
        "body --panels 4 --alpha -90 --thickness 1e-6".into(),
        "body --panels 1000 --alpha 90 --thickness 0.999".into(),
        format!("dataset --per-regime 1 --samples 1 --panels 4 --sensor-x 1 --out {set}"),
    ];
    for line in &works {
        let args: Vec<&str> = line.split_whitespace().collect();
        run(command("sim-publisher", &args)).expect(&format!("sim-publisher {line}"), 0, 1);
    }
    // One step beyond an end: refused with one line, exit 2.
    let refused = [
        "signal --wake vk --gamma 100.0001".to_string(),
        "signal --wake vk --gamma 1 --samples 1048577".into(),
        "signal --wake vk --gamma 1 --dt 0".into(),
        "signal --wake vk --gamma 1 --h 0.0999".into(),
        "body --panels 1002".into(),
        "body --thickness 9.9e-7".into(),
        "body --thickness 1".into(),
        "body --alpha -90.01".into(),
        format!("dataset --per-regime 10001 --out {set}"),
        format!("sensors --per-regime 3 --out {set}"),
        format!("sensors --per-regime 1001 --out {set}"),
        format!("sensors --tests 4 --out {set}"),
        format!("sensors --tests 5001 --out {set}"),
        "stream --wakes 0".into(),
        "stream --wakes 1000000001".into(),
    ];
    for line in &refused {
        let args: Vec<&str> = line.split_whitespace().collect();
        run(command("sim-publisher", &args)).expect(&format!("sim-publisher {line}"), 2, 1);
    }
    // A negative value is a value, not an unknown flag (`--snr-sweep -40` is in its range).
    let out = run(command(
        "sim-publisher",
        &["evaluate", "--snr-sweep", "-40,120", "--tests", "4"],
    ));
    out.expect("evaluate --snr-sweep -40,120 --tests 4", 2, 1);
    assert!(out.stderr.contains("--tests"), "{out:#?}");
    for k in ["0", "1", "15"] {
        let out = run(command("classifier", &["file", "--k", k, s(&good)]));
        out.expect(&format!("classifier file --k {k}"), 0, 0);
    }
    for args in [["--k", "16"], ["--sensor-x", "1.01"]] {
        let out = run(command(
            "classifier",
            &[&["file"][..], &args, &[s(&good)]].concat(),
        ));
        out.expect(&format!("classifier file {args:?}"), 2, 1);
    }
}

#[test]
fn namespaces_iceoryx2_cannot_take_are_refused_at_parse_time() {
    let too_long = "n".repeat(pipeline::service::ServiceNames::MAX_NAMESPACE_BYTES + 1);
    let odd = [
        "é",
        "🐟 fish",
        "line\nbreak",
        "tab\there",
        "bell\u{7}",
        "iox2://mine",
        "",
        "//",
        too_long.as_str(),
    ];
    for (binary, sub) in [
        ("sim-publisher", &["stream"][..]),
        ("classifier", &["run"]),
        ("inspector", &[]),
        ("inspector", &["demo"]),
    ] {
        for ns in odd {
            let out = run(command(binary, &[sub, &["--services", ns]].concat()));
            out.expect(&format!("{binary} {sub:?} --services {ns:?}"), 2, 1);
            assert!(out.stderr.contains("--services"), "{out:#?}");
        }
    }
    // Every printable ASCII character is a namespace that works end to end.
    let ns = Namespace::new("limits-ns");
    let services = format!("{} !\"#$%&'()*+,-.:;<=>?@[\\]^_`{{|}}~", ns.services);
    let mut cmd = command(
        "sim-publisher",
        &["stream", "--rate", "1e4", "--wakes", "1", "--quiet"],
    );
    cmd.args(["--services", &services])
        .env("LATERAL_LINE_IOX2_PREFIX", &ns.prefix);
    run(cmd).expect("printable namespace", 0, 0);
    assert_clean(&ns);
}

/// A 64 KiB tmpfs mounted on a fresh folder, unmounted when dropped; `None` (the test is then
/// skipped) where mounting is not allowed.
struct SmallDisk {
    dir: tempfile::TempDir,
}

impl SmallDisk {
    fn mount() -> Option<Self> {
        let dir = tempfile::tempdir().ok()?;
        let status = Command::new("mount")
            .args(["-t", "tmpfs", "-o", "size=64k", "tmpfs"])
            .arg(dir.path())
            .stderr(Stdio::null())
            .status()
            .ok()?;
        status.success().then_some(SmallDisk { dir })
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }

    /// Writes a filler file until the disk is full.
    fn fill(&self) {
        use std::io::Write as _;
        let mut f = std::fs::File::create(self.path().join("filler")).unwrap();
        while f.write_all(&[0u8; 1024]).is_ok() {}
        while f.write_all(&[0u8; 1]).is_ok() {}
    }

    fn names(&self) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(self.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(self.dir.path()).status();
    }
}

#[test]
fn a_full_disk_leaves_the_previous_output_and_no_staging_file() {
    let Some(disk) = SmallDisk::mount() else {
        eprintln!("skipped: cannot mount a tmpfs here (needs root)");
        return;
    };
    let set = disk.path().join("set.bin");
    let small = ["dataset", "--per-regime", "1", "--samples", "16", "--quiet"];
    run(command(
        "sim-publisher",
        &[&small[..], &["--out", s(&set)]].concat(),
    ))
    .expect("small dataset", 0, 1);
    let before = std::fs::read(&set).unwrap();
    // 5 x 4096 f32 samples are 80 KiB: more than the disk holds.
    let large = [
        "dataset",
        "--per-regime",
        "1",
        "--samples",
        "4096",
        "--quiet",
    ];
    let out = run(command(
        "sim-publisher",
        &[&large[..], &["--out", s(&set)]].concat(),
    ));
    out.expect("dataset on a full disk", 1, 1);
    assert!(out.stderr.contains("set.bin"), "{out:#?}");
    assert_eq!(
        std::fs::read(&set).unwrap(),
        before,
        "previous dataset changed"
    );
    assert_eq!(disk.names(), ["set.bin"]);

    let (lib, csv) = (disk.path().join("lib.bin"), disk.path().join("lib.csv"));
    let build = |per_regime: &str| {
        run(command(
            "sim-publisher",
            &[
                "build-library",
                "--per-regime",
                per_regime,
                "--quiet",
                "--out",
                s(&lib),
                "--csv",
                s(&csv),
            ],
        ))
    };
    build("1").expect("library", 0, 1);
    let (lib_before, csv_before) = (std::fs::read(&lib).unwrap(), std::fs::read(&csv).unwrap());
    disk.fill();
    let out = build("2");
    out.expect("library on a full disk", 1, 1);
    assert_eq!(
        std::fs::read(&lib).unwrap(),
        lib_before,
        "previous library changed"
    );
    assert_eq!(
        std::fs::read(&csv).unwrap(),
        csv_before,
        "previous CSV changed"
    );
    assert_eq!(disk.names(), ["filler", "lib.bin", "lib.csv", "set.bin"]);
}

#[test]
fn unusable_output_paths_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("existing");
    std::fs::write(&file, b"keep").unwrap();
    let missing: PathBuf = dir.path().join("no/such/folder/out.bin");
    let (file_s, missing_s, dir_s) = (s(&file), s(&missing), s(dir.path()));
    for args in [
        vec!["report", "--out", file_s],
        vec!["sensors", "--out", file_s],
        vec!["dataset", "--out", dir_s],
        vec!["dataset", "--out", missing_s],
        vec!["build-library", "--per-regime", "1", "--out", dir_s],
        vec!["build-library", "--per-regime", "1", "--out", missing_s],
        vec!["dataset", "--out", file_s, "--csv", missing_s],
    ] {
        let out = run(command("sim-publisher", &args));
        out.expect(&format!("sim-publisher {args:?}"), 2, 1);
        assert!(out.stderr.contains("--"), "{out:#?}");
    }
    assert_eq!(std::fs::read(&file).unwrap(), b"keep");
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().flatten().collect();
    assert_eq!(names.len(), 1, "leftovers: {names:?}");
}

//! The firmware on an emulated Cortex-M4F against the host, bit for bit.
//!
//! `classifier-core/firmware/qemu.sh` builds the firmware with a library and CSV windows
//! embedded and runs it under `qemu-system-arm -M mps2-an386`. For every library in
//! `classifier-core/data/` and the shipped window of every regime
//! (`classifier-core/firmware/windows/`), its `--bits` output (label, votes, k, nearest index and
//! the f32 bits of dist, mu, a, sigma, rms, sign statistic and every feature) must equal what the
//! host computes from the same files, and its text lines must equal `classifier file`'s. A bad
//! file must fail on both sides with the other lines unchanged. The oracle is the host build of
//! the same code: any divergence of the MCU build (codegen, libm, FPU flags) shows as the first
//! differing field.
//!
//! The array firmware (`qemu.sh --array`) is held to the host the same way on the committed
//! lateral-line windows (`classifier-core/firmware/windows/array/`): its `--bits` lines to
//! `classify_array`'s, its text lines to `classifier file --array`'s (one firmware build).
//!
//! Needs `qemu-system-arm` and the `thumbv7em-none-eabihf` target (`.ci/run` installs both).
//! Without qemu the test says so and passes, unless `CI` is set.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use classifier_core::array::{ArrayTable, HostArrayScratch, classify_array};
use classifier_core::classify::classify_window;
use classifier_core::config::WINDOW_LEN;
use classifier_core::csv::parse_window;
use classifier_core::library::Table;
use classifier_core::summary::{write_array_bits, write_bits};

fn firmware_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../classifier-core/firmware")
}

/// The shipped windows, as names relative to the firmware directory (both sides print them).
fn windows() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(firmware_dir().join("windows"))
        .expect("shipped windows")
        .map(|e| {
            e.expect("dir entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .filter(|n| n.ends_with(".csv"))
        .map(|n| format!("windows/{n}"))
        .collect();
    names.sort();
    names
}

/// Every library shipped with classifier-core, by name.
fn libraries() -> Vec<String> {
    let data = firmware_dir().join("../data");
    let mut names: Vec<String> = std::fs::read_dir(data)
        .expect("classifier-core/data")
        .filter_map(|e| {
            let n = e.ok()?.file_name().to_string_lossy().into_owned();
            n.strip_suffix(".lib").map(str::to_owned)
        })
        .collect();
    names.sort();
    names
}

fn run(mut cmd: Command) -> Output {
    let out = cmd
        .current_dir(firmware_dir())
        .output()
        .expect("command runs");
    assert!(
        out.status.code().is_some(),
        "{cmd:?} was killed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn qemu(args: &[&str], files: &[String]) -> Output {
    let mut cmd = Command::new(firmware_dir().join("qemu.sh"));
    cmd.args(args).args(files);
    run(cmd)
}

fn host_text(args: &[&str], files: &[String]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_classifier"));
    cmd.arg("file").args(args).args(files);
    run(cmd)
}

fn stdout(out: &Output) -> String {
    String::from_utf8(out.stdout.clone()).expect("UTF-8 output")
}

/// The host's `bits` lines for `files` against `library`.
fn host_bits(library: &str, files: &[String]) -> Vec<String> {
    let bytes = std::fs::read(firmware_dir().join(format!("../data/{library}.lib"))).unwrap();
    let table = Table::decode(&bytes).unwrap();
    let mut window = Box::new([0.0f32; WINDOW_LEN]);
    files
        .iter()
        .map(|f| {
            let text = std::fs::read_to_string(firmware_dir().join(f)).unwrap();
            parse_window(&text, &mut window).unwrap();
            let c = classify_window(&table, &window, 0).unwrap();
            let mut line = String::from("bits ");
            write_bits(&mut line, f, &c).unwrap();
            line
        })
        .collect()
}

/// Panics naming the first field (space-separated `key=value`) where the lines differ.
fn assert_same_fields(context: &str, qemu: &str, host: &str) {
    let (q, h): (Vec<&str>, Vec<&str>) = (qemu.split(' ').collect(), host.split(' ').collect());
    for (a, b) in q.iter().zip(&h) {
        assert!(
            a == b,
            "{context}: first differing field: QEMU `{a}`, host `{b}`\n  QEMU: {qemu}\n  host: {host}"
        );
    }
    assert_eq!(
        q.len(),
        h.len(),
        "{context}: field count\n  QEMU: {qemu}\n  host: {host}"
    );
}

fn qemu_available() -> bool {
    let found = Command::new("qemu-system-arm")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !found && std::env::var_os("CI").is_some() {
        panic!("qemu-system-arm is not installed; .ci/run installs it");
    }
    if !found {
        eprintln!("skipped: qemu-system-arm is not installed (apt-get install qemu-system-arm)");
    }
    found
}

#[test]
fn every_library_and_regime_classifies_to_the_same_bits_on_the_mcu() {
    if !qemu_available() {
        return;
    }
    let files = windows();
    assert!(files.len() >= 5, "one window per regime: {files:?}");
    let libraries = libraries();
    assert!(libraries.len() >= 2, "{libraries:?}");
    for library in &libraries {
        let out = qemu(&["--bits", "--library", library], &files);
        let text = stdout(&out);
        assert!(
            out.status.success(),
            "{library}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let lines: Vec<&str> = text.lines().collect();
        let (text_lines, bits_lines): (Vec<&str>, Vec<&str>) =
            lines.iter().partition(|l| !l.starts_with("bits "));
        let want_bits = host_bits(library, &files);
        assert_eq!(bits_lines.len(), files.len(), "{library}: {text}");
        for (q, h) in bits_lines.iter().zip(&want_bits) {
            assert_same_fields(&format!("library {library}"), q, h);
        }
        let lib_file = format!("../data/{library}.lib");
        let host = host_text(&["--library", &lib_file], &files);
        assert!(host.status.success());
        let host = stdout(&host);
        assert_eq!(text_lines.len(), files.len(), "{library}: {text}");
        for (q, h) in text_lines.iter().zip(host.lines()) {
            assert_same_fields(&format!("library {library}, text"), q, h);
        }
    }
}

#[test]
fn default_text_output_and_bad_files_match_classifier_file() {
    if !qemu_available() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("firmware-qemu-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A shipped window with one sample made NaN, and one cut short: both sides must refuse them
    // and still classify the others.
    let good = std::fs::read_to_string(firmware_dir().join("windows/vK.csv")).unwrap();
    let mut rows: Vec<String> = good.lines().map(str::to_owned).collect();
    rows[100] = format!("{},NaN", rows[100].split(',').next().unwrap());
    let nan = dir.join("nan.csv");
    std::fs::write(&nan, rows.join("\n")).unwrap();
    let short = dir.join("short.csv");
    std::fs::write(&short, rows[..2000].join("\n")).unwrap();
    let mut files = windows();
    files.insert(1, nan.display().to_string());
    files.push(short.display().to_string());

    let q = qemu(&[], &files);
    let h = host_text(&[], &files);
    assert_eq!(
        q.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&q.stderr)
    );
    assert!(!h.status.success());
    assert_eq!(stdout(&q), stdout(&h));
    assert_eq!(stdout(&q).lines().count(), files.len() - 2);
    let stderr = String::from_utf8_lossy(&q.stderr);
    assert!(
        stderr.contains("nan.csv: ") && stderr.contains("not finite"),
        "{stderr}"
    );
    assert!(stderr.contains("short.csv: 1999 samples"), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The committed array windows, as names relative to the firmware directory.
fn array_windows() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(firmware_dir().join("windows/array"))
        .expect("shipped array windows")
        .map(|e| {
            e.expect("dir entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .filter(|n| n.ends_with(".csv"))
        .map(|n| format!("windows/array/{n}"))
        .collect();
    names.sort();
    names
}

/// The host's `bits` lines for array `files` against the embedded lateral-line library: the
/// columns put in the library's channel order, every value through `str::parse::<f32>`, as
/// `classifier file --array` reads them.
fn host_array_bits(files: &[String]) -> Vec<String> {
    let table = classifier_core::array::default::lateral_line().unwrap();
    let mut scratch = HostArrayScratch::new();
    files
        .iter()
        .map(|f| {
            let windows = read_array_csv(&table, &firmware_dir().join(f));
            let c = classify_array(&table, &windows, &mut scratch).unwrap();
            let mut line = String::from("bits ");
            write_array_bits(&mut line, f, &c).unwrap();
            line
        })
        .collect()
}

fn read_array_csv(table: &ArrayTable<'_>, path: &Path) -> Vec<[f32; WINDOW_LEN]> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let names: Vec<&str> = lines.next().unwrap().split(',').map(str::trim).collect();
    let column: Vec<usize> = table
        .header()
        .channels
        .iter()
        .map(|ch| names.iter().position(|n| *n == ch.name.as_str()).unwrap())
        .collect();
    let mut windows = vec![[0.0f32; WINDOW_LEN]; column.len()];
    let mut rows = 0;
    for (row, line) in lines.enumerate() {
        let values: Vec<&str> = line.split(',').map(str::trim).collect();
        for (c, &col) in column.iter().enumerate() {
            windows[c][row] = values[col].parse().unwrap();
        }
        rows += 1;
    }
    assert_eq!(rows, WINDOW_LEN, "{}", path.display());
    windows
}

#[test]
fn the_array_firmware_classifies_to_the_same_bits_and_lines_as_the_host() {
    if !qemu_available() {
        return;
    }
    let files = array_windows();
    assert!(files.len() >= 3, "a few array windows: {files:?}");
    let out = qemu(&["--array", "--bits"], &files);
    let text = stdout(&out);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (text_lines, bits_lines): (Vec<&str>, Vec<&str>) =
        text.lines().partition(|l| !l.starts_with("bits "));
    let want_bits = host_array_bits(&files);
    assert_eq!(bits_lines.len(), files.len(), "{text}");
    for (q, h) in bits_lines.iter().zip(&want_bits) {
        assert_same_fields("array", q, h);
    }
    let host = host_text(&["--array"], &files);
    assert!(
        host.status.success(),
        "{}",
        String::from_utf8_lossy(&host.stderr)
    );
    let host = stdout(&host);
    assert_eq!(text_lines.len(), files.len(), "{text}");
    for (q, h) in text_lines.iter().zip(host.lines()) {
        assert_same_fields("array, text", q, h);
    }
}

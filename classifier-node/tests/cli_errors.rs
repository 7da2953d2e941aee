//! Error messages of `classifier file` say each thing once: every layer's Display names its own
//! part and the cause comes from `source()`, so the printed chain `a: b: c` never repeats a cause.

use std::path::Path;
use std::process::Command;

fn write_window(path: &Path, nan_at: Option<usize>) {
    let mut s = String::from("t,u\n");
    for i in 0..4096 {
        let t = i as f64 * 0.01;
        let u = if Some(i) == nan_at {
            f64::NAN
        } else {
            (2.0 * std::f64::consts::PI * 1.1 * t).cos()
        };
        s.push_str(&format!("{t},{u}\n"));
    }
    std::fs::write(path, s).unwrap();
}

fn stderr_of(args: &[&std::ffi::OsStr]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_classifier"))
        .args(args)
        .output()
        .unwrap();
    assert!(!out.status.success());
    String::from_utf8(out.stderr).unwrap()
}

#[test]
fn a_non_finite_sample_is_named_once() {
    let dir = tempfile::tempdir().unwrap();
    let nan = dir.path().join("nan.csv");
    write_window(&nan, Some(2000));
    let stderr = stderr_of(&["file".as_ref(), nan.as_os_str()]);
    // One line for the file, then the run's summary line.
    assert_eq!(stderr.lines().count(), 2, "{stderr}");
    assert_eq!(stderr.matches("nan.csv").count(), 1, "{stderr}");
    assert_eq!(stderr.matches("2000").count(), 1, "{stderr}");
    assert_eq!(stderr.matches("not finite").count(), 1, "{stderr}");
    assert!(
        !stderr.contains('{') && !stderr.contains("Fit("),
        "Debug form: {stderr}"
    );
}

#[test]
fn a_corrupt_library_is_reported_once() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.csv");
    write_window(&good, None);
    let lib = dir.path().join("flipped.lib");
    let mut bytes = std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../classifier-core/data/paper.lib"),
    )
    .unwrap();
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0x10;
    std::fs::write(&lib, bytes).unwrap();
    let stderr = stderr_of(&[
        "file".as_ref(),
        "--library".as_ref(),
        lib.as_os_str(),
        good.as_os_str(),
    ]);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert_eq!(stderr.matches("flipped.lib").count(), 1, "{stderr}");
    assert_eq!(stderr.matches("CRC").count(), 1, "{stderr}");
}

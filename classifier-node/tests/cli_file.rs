//! The `classifier file` command-line contract: `classifier file [--library L] [--json]
//! FILE...` prints `FILE label=<vK|rvK|E1|O1|O2> votes=V/K dist=D mu=.. a=.. sigma=..` per file
//! (or one JSON
//! object per line); bad files get a line on stderr and a non-zero exit, the others still run.

use std::path::{Path, PathBuf};
use std::process::Command;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("classifier-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write_csv(path: &Path, dt: f64, n: usize, poison: bool) {
    let mut s = String::from("t,u\n");
    for i in 0..n {
        let t = i as f64 * dt;
        let tc = t - 20.48;
        let mut u = (-0.5 * tc * tc / 9.0).exp() * (2.0 * std::f64::consts::PI * 1.1 * t).cos();
        if poison && i == 10 {
            u = f64::NAN;
        }
        s.push_str(&format!("{t},{u}\n"));
    }
    std::fs::write(path, s).unwrap();
}

fn classifier() -> Command {
    Command::new(env!("CARGO_BIN_EXE_classifier"))
}

#[test]
fn text_and_json_lines_and_per_file_errors() {
    let d = dir();
    let good = d.join("good.csv");
    let slow = d.join("slow.csv");
    let nan = d.join("nan.csv");
    write_csv(&good, 0.01, 4096, false);
    write_csv(&slow, 0.02, 4096, false);
    write_csv(&nan, 0.01, 4096, true);

    // A Gaussian wave packet is no wake: the default (field) library answers unknown, exit 0,
    // and still reports the votes, the distance and the fit.
    let out = classifier().args(["file"]).arg(&good).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let line = String::from_utf8(out.stdout).unwrap();
    assert!(line.contains(" label=unknown votes="), "{line}");
    let dist: f32 = line
        .split(' ')
        .find_map(|f| f.strip_prefix("dist="))
        .unwrap()
        .parse()
        .unwrap();
    assert!(dist > 2.0, "{line}");
    // A library built for x/c = 0.5 refuses a sensor at the nose, with one line.
    let out = classifier()
        .args(["file", "--sensor-x", "0"])
        .arg(&good)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("x/c = 0.5") && err.contains("x/c = 0"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");

    // The paper library labels every window (it has no rejection distance).
    let out = classifier()
        .args(["file", "--feature-set", "paper"])
        .arg(&good)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let line = String::from_utf8(out.stdout).unwrap();
    let fields: Vec<&str> = line.trim().split(' ').collect();
    assert_eq!(fields[0], good.display().to_string());
    assert!(["label=vK", "label=rvK", "label=E1", "label=O1", "label=O2"].contains(&fields[1]));
    let (votes, k) = fields[2]
        .strip_prefix("votes=")
        .and_then(|v| v.split_once('/'))
        .unwrap();
    let (votes, k): (u8, u8) = (votes.parse().unwrap(), k.parse().unwrap());
    // A majority of 4 classes among k neighbours has at least ceil(k / 4) votes.
    assert!(k >= 1 && votes <= k && 4 * votes >= k, "{line}");
    let dist: f32 = fields[3].strip_prefix("dist=").unwrap().parse().unwrap();
    assert!(dist.is_finite() && dist >= 0.0, "{line}");
    let mu: f32 = fields[4].strip_prefix("mu=").unwrap().parse().unwrap();
    assert!((mu - 1.1).abs() < 0.01, "{line}");
    assert!(fields[5].starts_with("a=") && fields[6].starts_with("sigma="));
    assert_eq!(fields.len(), 7, "{line}");

    let out = classifier()
        .args(["file", "--json", "--feature-set", "paper"])
        .arg(&good)
        .arg(&slow)
        .arg(&nan)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stdout = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 1, "{stdout}");
    let v: serde_json::Value = serde_json::from_str(lines[0]).unwrap();
    assert_eq!(v["file"], good.display().to_string());
    assert!((v["mu"].as_f64().unwrap() - 1.1).abs() < 0.01);
    // The JSON carries the text line's votes, k and dist.
    assert_eq!(v["votes"].as_u64(), Some(votes as u64), "{}", lines[0]);
    assert_eq!(v["k"].as_u64(), Some(k as u64), "{}", lines[0]);
    assert_eq!(
        v["dist"].as_f64().map(|d| d as f32),
        Some(dist),
        "{}",
        lines[0]
    );
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(stderr.contains("wrong sample rate"), "{stderr}");
    assert!(stderr.contains("not finite"), "{stderr}");

    let bogus = d.join("bogus.lib");
    std::fs::write(&bogus, b"LLWK\x01\x00").unwrap();
    let out = classifier()
        .args(["file", "--library"])
        .arg(&bogus)
        .arg(&good)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("truncated"));
    std::fs::remove_dir_all(&d).ok();
}

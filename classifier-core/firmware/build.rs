//! Host side of the firmware build: picks the memory layout, embeds the library and the windows.
//!
//! Environment (all optional; `qemu.sh` sets them):
//! - `FIRMWARE_MEMORY`: `mps2-an386` (default, QEMU) or `stm32f4`: `memory/<name>.x` becomes
//!   cortex-m-rt's `memory.x`.
//! - `FIRMWARE_LIBRARY`: `paper`, `enhanced`, `field` (the committed `../data/<name>.lib`) or the
//!   path of a library file; default: the library `classifier file` uses without options
//!   (`default_library::DEFAULT`). It is decoded here too, so a bad file fails the build.
//! - `FIRMWARE_WINDOWS`: a file naming one CSV window per line (`PATH<TAB>NAME`, or a path that
//!   is also the name). Each is parsed by
//!   `classifier_core::csv::parse_window`, the parser of `classifier file`, so the embedded
//!   `f32` bits are the ones the host classifies; a file that does not parse is embedded as its
//!   error message. Default: none.
//! - `FIRMWARE_MODE`: `text` (default: the lines of `classifier file`), `bits` (each text line
//!   followed by the exact bits, for the host comparison) or `bench` (one JSON line of costs).
//! - `FIRMWARE_ARRAY`: `1` for the array classifier (the lines of `classifier file --array`):
//!   `FIRMWARE_LIBRARY` is then an array library file (default: the embedded lateral line,
//!   `classifier_core::array::default::LATERAL_LINE`), and each window a multi-column CSV
//!   (`t,<channel>...`, as `sim-publisher signal --channels` writes it), read as `classifier
//!   file --array` reads it (columns matched to the library's channels by name, every value
//!   through `str::parse::<f32>`) and embedded as interleaved frames in the library's channel
//!   order.

use std::error::Error;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use classifier_core::array::ArrayTable;
use classifier_core::config::{DT, DT_TOLERANCE, WINDOW_LEN};
use classifier_core::csv::parse_window;
use classifier_core::default_library;
use classifier_core::library::Table;

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets it"));
    for var in [
        "FIRMWARE_MEMORY",
        "FIRMWARE_LIBRARY",
        "FIRMWARE_WINDOWS",
        "FIRMWARE_MODE",
        "FIRMWARE_ARRAY",
    ] {
        println!("cargo:rerun-if-env-changed={var}");
    }
    if let Err(e) = build(&manifest, &out) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn build(manifest: &Path, out: &Path) -> Result<(), String> {
    memory_layout(manifest, out)?;
    let array = match std::env::var("FIRMWARE_ARRAY").as_deref() {
        Ok("1") => true,
        Ok("0") | Ok("") | Err(_) => false,
        Ok(other) => return Err(format!("FIRMWARE_ARRAY={other:?}: expected 1 or 0")),
    };
    let (library, channels) = if array {
        array_library(out)?
    } else {
        (library(manifest, out)?, Vec::new())
    };
    let mode = std::env::var("FIRMWARE_MODE").unwrap_or_else(|_| "text".into());
    let mode = match mode.as_str() {
        "text" => "Mode::Text",
        "bits" => "Mode::Bits",
        "bench" => "Mode::Bench",
        other => {
            return Err(format!(
                "FIRMWARE_MODE={other:?}: expected text, bits or bench"
            ));
        }
    };
    let mut rs = format!(
        "pub const MODE: Mode = {mode};\npub const LIBRARY_NAME: &str = {library:?};\n\
         pub const ARRAY: bool = {array};\npub const ARRAY_CHANNELS: usize = {};\n",
        channels.len()
    );
    if array {
        array_windows(out, &channels, &mut rs)?;
    } else {
        windows(out, &mut rs)?;
    }
    write(&out.join("embedded.rs"), rs.as_bytes())
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), String> {
    std::fs::write(path, bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

fn read(path: &Path) -> Result<Vec<u8>, String> {
    println!("cargo:rerun-if-changed={}", path.display());
    std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))
}

fn memory_layout(manifest: &Path, out: &Path) -> Result<(), String> {
    let name = std::env::var("FIRMWARE_MEMORY").unwrap_or_else(|_| "mps2-an386".into());
    let layout = read(&manifest.join("memory").join(format!("{name}.x")))?;
    write(&out.join("memory.x"), &layout)?;
    println!("cargo:rustc-link-search={}", out.display());
    Ok(())
}

/// Copies the library to `OUT_DIR/library.lib` and returns the name it goes by.
fn library(manifest: &Path, out: &Path) -> Result<String, String> {
    let name = std::env::var("FIRMWARE_LIBRARY")
        .unwrap_or_else(|_| default_library::DEFAULT.name().to_string());
    let path = match name.as_str() {
        "paper" | "enhanced" | "field" => manifest.join(format!("../data/{name}.lib")),
        file => PathBuf::from(file),
    };
    let bytes = read(&path)?;
    Table::decode(&bytes).map_err(|e| format!("{}: {}", path.display(), chain(&e)))?;
    write(&out.join("library.lib"), &bytes)?;
    Ok(name)
}

/// `e: its source: ...`, the way `classifier file` prints an error.
fn chain(e: &dyn Error) -> String {
    let mut s = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let _ = write!(s, ": {c}");
        cause = c.source();
    }
    s
}

/// `OUT_DIR/windows.bin`: the samples of every window that parsed, little-endian `f32`;
/// `INPUTS` in the generated source: each file's name and its window index or error.
fn windows(out: &Path, rs: &mut String) -> Result<(), String> {
    let mut samples = Vec::new();
    rs.push_str("pub static INPUTS: &[Input] = &[\n");
    if let Ok(list) = std::env::var("FIRMWARE_WINDOWS") {
        let list =
            String::from_utf8(read(Path::new(&list))?).map_err(|_| format!("{list}: not UTF-8"))?;
        let mut window = Box::new([0.0f32; WINDOW_LEN]);
        // Each line is `PATH<TAB>NAME` (NAME as given on the command line) or just a path.
        for line in list.lines().filter(|l| !l.is_empty()) {
            let (path, name) = line.split_once('\t').unwrap_or((line, line));
            let parsed = match std::fs::read(path) {
                Err(e) => Err(format!("cannot read: {e}")),
                Ok(bytes) => match std::str::from_utf8(&bytes) {
                    Err(e) => Err(format!("cannot read: {e}")),
                    Ok(text) => parse_window(text, &mut window).map_err(|e| chain(&e)),
                },
            };
            println!("cargo:rerun-if-changed={path}");
            match parsed {
                Ok(()) => {
                    let index = samples.len() / (4 * WINDOW_LEN);
                    samples.extend(window.iter().flat_map(|x| x.to_le_bytes()));
                    let _ = writeln!(rs, "    Input {{ name: {name:?}, window: Ok({index}) }},");
                }
                Err(e) => {
                    let _ = writeln!(rs, "    Input {{ name: {name:?}, window: Err({e:?}) }},");
                }
            }
        }
    }
    rs.push_str("];\n");
    write(&out.join("windows.bin"), &samples)
}

/// Copies the array library to `OUT_DIR/library.lib`; returns the name it goes by and its
/// channels' names, in its order.
fn array_library(out: &Path) -> Result<(String, Vec<String>), String> {
    let (name, bytes) = match std::env::var("FIRMWARE_LIBRARY") {
        Ok(file) => (file.clone(), read(Path::new(&file))?),
        Err(_) => (
            "lateral-line".to_string(),
            classifier_core::array::default::LATERAL_LINE.to_vec(),
        ),
    };
    let table = ArrayTable::decode(&bytes).map_err(|e| format!("{name}: {}", chain(&e)))?;
    let channels = table
        .header()
        .channels
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    write(&out.join("library.lib"), &bytes)?;
    Ok((name, channels))
}

/// Like [`windows`] for array CSVs: `OUT_DIR/windows.bin` holds each parsed window's frames
/// (`WINDOW_LEN` rows of one `f32` per library channel, in the library's order).
fn array_windows(out: &Path, channels: &[String], rs: &mut String) -> Result<(), String> {
    let mut samples = Vec::new();
    rs.push_str("pub static INPUTS: &[Input] = &[\n");
    if let Ok(list) = std::env::var("FIRMWARE_WINDOWS") {
        let list =
            String::from_utf8(read(Path::new(&list))?).map_err(|_| format!("{list}: not UTF-8"))?;
        let mut index = 0usize;
        for line in list.lines().filter(|l| !l.is_empty()) {
            let (path, name) = line.split_once('\t').unwrap_or((line, line));
            println!("cargo:rerun-if-changed={path}");
            let parsed = match std::fs::read(path) {
                Err(e) => Err(format!("cannot read: {e}")),
                Ok(bytes) => match String::from_utf8(bytes) {
                    Err(e) => Err(format!("cannot read: {e}")),
                    Ok(text) => parse_array_frames(&text, channels),
                },
            };
            match parsed {
                Ok(frames) => {
                    samples.extend(frames.iter().flat_map(|x| x.to_le_bytes()));
                    let _ = writeln!(rs, "    Input {{ name: {name:?}, window: Ok({index}) }},");
                    index += 1;
                }
                Err(e) => {
                    let _ = writeln!(rs, "    Input {{ name: {name:?}, window: Err({e:?}) }},");
                }
            }
        }
    }
    rs.push_str("];\n");
    write(&out.join("windows.bin"), &samples)
}

/// The frames of an array CSV (header `t,<names>`, the library's channels in any order),
/// refused where `classifier file --array` refuses it (classifier-node's `parse_array_csv`:
/// the same header, field-count, `t` step and row-count checks, every value through
/// `str::parse::<f32>` after `trim`, so the same `f32` bits).
fn parse_array_frames(text: &str, channels: &[String]) -> Result<Vec<f32>, String> {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header = lines.next().ok_or("empty file")?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let mut have: Vec<&str> = names.iter().skip(1).copied().collect();
    let mut want: Vec<&str> = channels.iter().map(String::as_str).collect();
    have.sort_unstable();
    want.sort_unstable();
    if names.first() != Some(&"t") || have != want {
        return Err(format!(
            "header {header:?}: the library's channels are t,{}",
            channels.join(",")
        ));
    }
    let column: Vec<usize> = channels
        .iter()
        .map(|w| names.iter().position(|n| n == w).unwrap_or(0))
        .collect();
    let mut frames = Vec::with_capacity(WINDOW_LEN * channels.len());
    let mut t_prev: Option<f64> = None;
    let mut rows = 0usize;
    for (i, line) in lines.enumerate() {
        let lineno = i + 2;
        if rows == WINDOW_LEN {
            return Err(format!("line {lineno}: more than {WINDOW_LEN} rows"));
        }
        let values: Vec<&str> = line.split(',').map(str::trim).collect();
        if values.len() != names.len() {
            return Err(format!(
                "line {lineno}: {} fields, the header has {}",
                values.len(),
                names.len()
            ));
        }
        let t: f64 = values[0]
            .parse()
            .map_err(|e| format!("line {lineno}: bad t: {e}"))?;
        if let Some(prev) = t_prev {
            let step = t - prev;
            let off = (step - DT as f64).abs();
            if off.is_nan() || off > 10.0 * DT_TOLERANCE as f64 * DT as f64 {
                return Err(format!(
                    "line {lineno}: t steps by {step}, the library's dt is {DT}"
                ));
            }
        }
        t_prev = Some(t);
        for &col in &column {
            let x: f32 = values[col]
                .parse()
                .map_err(|e| format!("line {lineno}: bad {}: {e}", names[col]))?;
            frames.push(x);
        }
        rows += 1;
    }
    if rows != WINDOW_LEN {
        return Err(format!("{rows} rows, a window has {WINDOW_LEN}"));
    }
    Ok(frames)
}

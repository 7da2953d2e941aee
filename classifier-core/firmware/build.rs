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

use std::error::Error;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use classifier_core::config::WINDOW_LEN;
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
    let library = library(manifest, out)?;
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
    let mut rs =
        format!("pub const MODE: Mode = {mode};\npub const LIBRARY_NAME: &str = {library:?};\n");
    windows(out, &mut rs)?;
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

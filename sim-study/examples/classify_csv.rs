//! Load a library file and classify a CSV window, as `classifier file` does.
//!
//! The window is `t,u` rows (the sensor's velocity, one row per step; the format of
//! `classifier-core/firmware/windows/*.csv`); the library any file `build-library` wrote.
//!
//! `cargo run --release -p sim-study --example classify_csv -- [LIBRARY [WINDOW.csv]]`
//! (default: the committed field library and the vK window).

use classifier_core::classify::classify_window;
use classifier_core::config::WINDOW_LEN;
use classifier_core::csv::parse_window;
use classifier_core::library::OwnedLibrary;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let mut args = std::env::args().skip(1);
    let library_path = args
        .next()
        .unwrap_or_else(|| format!("{root}/classifier-core/data/field.lib"));
    let window_path = args
        .next()
        .unwrap_or_else(|| format!("{root}/classifier-core/firmware/windows/vK.csv"));

    // Reads and validates the file (format version, header, checksum).
    let library = OwnedLibrary::load(&library_path)?;
    let mut window = Box::new([0f32; WINDOW_LEN]);
    parse_window(&std::fs::read_to_string(&window_path)?, &mut window)?;

    let answer = classify_window(&library.table(), &window, 0)?;
    println!(
        "{window_path}: {} ({} library, {} entries)",
        answer.answer_name(),
        library.header().feature_set.name(),
        library.labels().len()
    );
    Ok(())
}

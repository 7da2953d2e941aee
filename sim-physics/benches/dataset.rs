//! Paper-size dataset benchmark: 180 labelled realizations x 4096 samples (conventions §7).
//!
//! `cargo bench -p sim-publisher --bench dataset` prints the JSON report of
//! `sim_physics::dataset::benchmark` (the same as `sim-publisher dataset --bench`): time to
//! draw (with labels) and simulate the set on the rayon pool, a one-thread peer run, and the
//! precomputed sensor functional against a direct panel solve.

use sim_physics::bench::benchmark;
use sim_physics::signal::SensorConfig;

fn main() {
    // `cargo bench` passes `--bench`; a test run (`cargo test --benches`) only checks it links.
    if !std::env::args().any(|a| a == "--bench") {
        return;
    }
    match benchmark(&SensorConfig::default(), 36, 0) {
        Ok(report) => match serde_json::to_string_pretty(&report) {
            Ok(json) => println!("{json}"),
            Err(e) => eprintln!("dataset bench: {e}"),
        },
        Err(e) => {
            eprintln!("dataset bench: {e}");
            std::process::exit(1);
        }
    }
}

//! The committed default libraries in `classifier-core/data/` are exactly what one
//! `sim-publisher build-library` command per file makes (`library::build::DEFAULT_LIBRARIES`).
//! Regenerates each and compares the bytes; one test per library, so the test harness builds
//! them side by side.

use std::path::Path;

use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::library::build::{BuildSpec, DEFAULT_LIBRARIES, build};
use sim_study::progress::Progress;
use sim_study::seeds;

fn regenerates_byte_for_byte(file: &str) {
    let committed_library = DEFAULT_LIBRARIES
        .iter()
        .find(|l| l.0 == file)
        .expect("a committed library");
    let (_, set, envelope, per_regime) = *committed_library;
    let model = SensorModel::new(&SensorConfig::default()).expect("sensor model");
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../classifier-core/data");
    let committed = std::fs::read(data.join(file)).expect("committed library");
    let spec = BuildSpec::committed(committed_library);
    let built = build(&model, &spec, &Progress::HIDDEN).expect("build");
    let bytes = built.library.encode().expect("encode");
    assert!(
        committed == bytes,
        "classifier-core/data/{file} is stale: regenerate with\n  sim-publisher build-library --per-regime {per_regime} \
         --seed {} --mode {} --envelope {} --out classifier-core/data/{file}",
        seeds::LIBRARY,
        set.name(),
        envelope.name()
    );
}

#[test]
fn committed_paper_library_regenerates_byte_for_byte() {
    regenerates_byte_for_byte("paper.lib");
}

#[test]
fn committed_enhanced_library_regenerates_byte_for_byte() {
    regenerates_byte_for_byte("enhanced.lib");
}

#[test]
fn committed_field_library_regenerates_byte_for_byte() {
    regenerates_byte_for_byte("field.lib");
}

/// Every committed library has its test above.
#[test]
fn every_committed_library_is_regenerated() {
    let files: Vec<&str> = DEFAULT_LIBRARIES.iter().map(|l| l.0).collect();
    assert_eq!(files, ["paper.lib", "enhanced.lib", "field.lib"]);
}

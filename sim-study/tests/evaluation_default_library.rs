//! The committed default libraries in `classifier-core/data/` are exactly what one
//! `sim-publisher build-library` command per file makes (`library_build::DEFAULT_LIBRARIES`).
//! Regenerates each and compares the bytes.

use std::path::Path;

use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::library_build::{DEFAULT_LIBRARIES, DEFAULT_SEED, build};

#[test]
fn committed_default_libraries_regenerate_byte_for_byte() {
    let model = SensorModel::new(&SensorConfig::default()).expect("sensor model");
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../classifier-core/data");
    for (file, set, envelope, per_regime) in DEFAULT_LIBRARIES {
        let committed = std::fs::read(data.join(file)).expect("committed library");
        let built = build(&model, envelope, per_regime, DEFAULT_SEED, set, false).expect("build");
        let bytes = built.library.encode().expect("encode");
        assert!(
            committed == bytes,
            "classifier-core/data/{file} is stale: regenerate with\n  sim-publisher build-library --per-regime {per_regime} \
             --seed {DEFAULT_SEED} --mode {} --envelope {} --out classifier-core/data/{file}",
            set.name(),
            envelope.name()
        );
    }
}

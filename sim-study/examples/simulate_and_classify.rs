//! Simulate one wake and classify it: the whole method in a few lines.
//!
//! A 2P wake of the E1 regime passes the sensor; the simulator gives the sensor's window, and
//! classifier-core (the code the MCU runs) extracts the features and answers with the field
//! library every binary embeds.
//!
//! `cargo run --release -p sim-study --example simulate_and_classify`

use classifier_core::classify::classify_window;
use classifier_core::default_library;
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_physics::wake::WakeSpec;
use sim_study::samples::sample::to_window;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The sensor of the protocol: x/c = 0.5, the classifier's window length and step.
    let model = SensorModel::new(&SensorConfig::default())?;
    // A 2P wake: impulse P, initial separation (x0, y0), strength S (conventions §6).
    let spec = WakeSpec::two_p(-0.55, 0.3, 0.9, 0.8);
    let signal = model.simulate(&spec, 0.0)?;
    let window = to_window(&signal.samples)?;

    let library = default_library::field()?;
    // k = 0: the library's own k.
    let answer = classify_window(&library, &window, 0)?;
    println!(
        "{spec:?}\n  -> {} (nearest entry at distance {:.3})",
        answer.answer_name(),
        answer.nearest_distance
    );
    Ok(())
}

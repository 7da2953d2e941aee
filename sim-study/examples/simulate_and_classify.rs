//! Simulate wakes and classify them: the whole method in a few lines.
//!
//! One protocol wake of each regime passes the sensor (conventions §7); the simulator gives
//! the sensor's window, and classifier-core (the code the MCU runs) extracts the features and
//! answers with the field library every binary embeds.
//!
//! `cargo run --release -p sim-study --example simulate_and_classify`

use classifier_core::classify::classify_window;
use classifier_core::default_library;
use sim_physics::dataset::protocol_draws;
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::samples::sample::to_window;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The protocol's sensor: x/c = 0.5, the classifier's window length and step.
    let model = SensorModel::new(&SensorConfig::default())?;
    let library = default_library::field()?;
    // One draw per regime (vK, rvK, E1, O1, O2); any seed but the library's.
    for draw in protocol_draws(1, 7) {
        let signal = draw.simulate(&model)?;
        let window = to_window(&signal.samples)?;
        // k = 0: the library's own k.
        let answer = classify_window(&library, &window, 0)?;
        println!(
            "{:>3} wake -> {} (nearest entry at distance {:.3})",
            draw.label,
            answer.answer_name(),
            answer.nearest_distance
        );
    }
    Ok(())
}

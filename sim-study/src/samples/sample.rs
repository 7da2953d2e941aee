//! One simulated, feature-extracted wake, and the window the classifier reads.

use classifier_core::WakeLabel;
use classifier_core::config::WINDOW_LEN;
use classifier_core::features::{Extraction, FeatureError};
use sim_physics::dataset::Noise;
use sim_physics::wake::WakeSpec;

use super::error::BuildError;

/// Why one wake has no feature vector.
#[derive(Clone, Debug)]
pub enum Failure {
    /// The simulator could not produce the window (for example its step budget ran out on a
    /// near-collision); the message is the simulator's.
    Simulation(String),
    /// classifier-core could not extract features (for example no Gaussian fit).
    Features(FeatureError),
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Simulation(m) => write!(f, "simulation failed: {m}"),
            Failure::Features(_) => f.write_str("feature extraction failed"),
        }
    }
}

impl std::error::Error for Failure {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Failure::Simulation(_) => None,
            Failure::Features(e) => Some(e),
        }
    }
}

/// One simulated, feature-extracted wake.
#[derive(Clone, Debug)]
pub struct Sample {
    /// Draw id within its protocol set.
    pub id: u32,
    /// Position among the draws of its label (0 = first draw of that label for the seed).
    pub rank: usize,
    /// True label.
    pub label: WakeLabel,
    /// Wake parameters.
    pub spec: WakeSpec,
    /// Warm-up before the window, time units.
    pub warmup: f64,
    /// Closest-vortex distance h / L (`None`: the protocol's 0.2).
    pub h_over_l: Option<f64>,
    /// Sensor noise of the window (`None`: clean).
    pub noise: Option<Noise>,
    /// Features, spectrum fit and sign statistic, exactly as the classifier computes them; or
    /// why this wake has none.
    pub extraction: Result<Extraction, Failure>,
}

/// Converts a simulated window to the classifier's input type.
pub fn to_window(samples: &[f64]) -> Result<Box<[f32; WINDOW_LEN]>, BuildError> {
    if samples.len() != WINDOW_LEN {
        return Err(BuildError::WindowLength {
            expected: WINDOW_LEN,
            found: samples.len(),
        });
    }
    let mut window = Box::new([0f32; WINDOW_LEN]);
    for (w, s) in window.iter_mut().zip(samples) {
        *w = *s as f32;
    }
    Ok(window)
}

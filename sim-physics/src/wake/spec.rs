//! [`WakeSpec`]: the parameters of one wake, and its truth label.

use super::pair::GAMMA_RATIO;
use super::regime::{Classification, Regime, RegimeError, cached_classifier};
use super::street::StreetKind;
use classifier_core::WakeLabel;
use serde::{Deserialize, Serialize};

/// One wake of the benchmark (conventions §5-6).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum WakeSpec {
    /// A 2S street.
    TwoS {
        /// vK or rvK.
        kind: StreetKind,
        /// `|Gamma|` of both rows.
        gamma_abs: f64,
        /// x of the near-row vortex at window time 0, in units of L (periodic in [0, 1)).
        phase: f64,
    },
    /// A glide-reflective 2P wake.
    TwoP {
        /// Strength ratio `Gamma_1 / S`, in (0, 1/2] (regimes need < 1/2).
        gamma: f64,
        /// Vertical impulse P.
        impulse_p: f64,
        /// Initial X (at the start of the warm-up).
        x0: f64,
        /// Initial Y.
        y0: f64,
        /// Total strength `S = Gamma_1 + Gamma_2`.
        strength_s: f64,
    },
}

/// Why a [`WakeSpec`] cannot be simulated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpecError {
    /// `|Gamma|` of a street must be finite and positive.
    StreetStrength(f64),
    /// The street phase must be finite.
    Phase(f64),
    /// `gamma` must be in (0, 1/2].
    GammaRatio(f64),
    /// P must be finite.
    Impulse(f64),
    /// X0 and Y0 must be finite.
    Separation(f64, f64),
    /// S must be finite and positive.
    Strength(f64),
}

impl std::fmt::Display for SpecError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SpecError::StreetStrength(g) => {
                write!(f, "street strength |Gamma| = {g} must be finite and > 0")
            }
            SpecError::Phase(p) => write!(f, "phase {p} must be finite"),
            SpecError::GammaRatio(g) => write!(f, "gamma {g} must be in (0, 1/2]"),
            SpecError::Impulse(p) => write!(f, "impulse P = {p} must be finite"),
            SpecError::Separation(x, y) => write!(f, "separation ({x}, {y}) must be finite"),
            SpecError::Strength(s) => write!(f, "strength S = {s} must be finite and > 0"),
        }
    }
}

impl std::error::Error for SpecError {}

impl WakeSpec {
    /// A 2S street.
    pub fn two_s(kind: StreetKind, gamma_abs: f64, phase: f64) -> Self {
        WakeSpec::TwoS {
            kind,
            gamma_abs,
            phase,
        }
    }

    /// A 2P wake with the paper's `gamma = 3/7`.
    pub fn two_p(impulse_p: f64, x0: f64, y0: f64, strength_s: f64) -> Self {
        WakeSpec::TwoP {
            gamma: GAMMA_RATIO,
            impulse_p,
            x0,
            y0,
            strength_s,
        }
    }

    /// Checks every parameter is usable.
    pub fn validate(&self) -> Result<(), SpecError> {
        match *self {
            WakeSpec::TwoS {
                gamma_abs, phase, ..
            } => {
                if !(gamma_abs.is_finite() && gamma_abs > 0.0) {
                    return Err(SpecError::StreetStrength(gamma_abs));
                }
                if !phase.is_finite() {
                    return Err(SpecError::Phase(phase));
                }
            }
            WakeSpec::TwoP {
                gamma,
                impulse_p,
                x0,
                y0,
                strength_s,
            } => {
                if !(gamma > 0.0 && gamma <= 0.5) {
                    return Err(SpecError::GammaRatio(gamma));
                }
                if !impulse_p.is_finite() {
                    return Err(SpecError::Impulse(impulse_p));
                }
                if !(x0.is_finite() && y0.is_finite()) {
                    return Err(SpecError::Separation(x0, y0));
                }
                if !(strength_s.is_finite() && strength_s > 0.0) {
                    return Err(SpecError::Strength(strength_s));
                }
            }
        }
        Ok(())
    }

    /// Number of vortices in the base strip (2 or 4).
    pub fn vortex_count(&self) -> usize {
        match self {
            WakeSpec::TwoS { .. } => 2,
            WakeSpec::TwoP { .. } => 4,
        }
    }

    /// Topological classification of a 2P wake (`None` for 2S).
    pub fn classification(&self) -> Option<Result<Classification, RegimeError>> {
        match *self {
            WakeSpec::TwoS { .. } => None,
            WakeSpec::TwoP {
                gamma,
                impulse_p,
                x0,
                y0,
                ..
            } => Some(cached_classifier(gamma, impulse_p).map(|c| c.classify(x0, y0))),
        }
    }

    /// The truth label: vK/rvK for 2S; E1/O1/O2 for 2P, `None` for any other 2P regime.
    pub fn truth_label(&self) -> Option<WakeLabel> {
        match *self {
            WakeSpec::TwoS {
                kind: StreetKind::Vk,
                ..
            } => Some(WakeLabel::Vk),
            WakeSpec::TwoS {
                kind: StreetKind::Rvk,
                ..
            } => Some(WakeLabel::Rvk),
            WakeSpec::TwoP { .. } => match self.classification() {
                Some(Ok(c)) => c.regime.to_label(),
                _ => None,
            },
        }
    }

    /// The 2P regime (`None` for 2S).
    pub fn regime(&self) -> Option<Regime> {
        self.classification()
            .map(|c| c.map(|c| c.regime).unwrap_or(Regime::Other))
    }
}

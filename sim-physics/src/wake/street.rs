//! 2S streets (conventions §5): two staggered rows, offset `L/2`, spacing `b = (L/pi) asinh 1`.
//!
//! The separation of a 2S pair is a constant of motion (paper section 3.1.1), so the street
//! translates rigidly and is evaluated in closed form: no time stepping, no integration error.

use super::C64;
use super::strip::Vortex;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Which 2S street: drag (von Kármán) or thrust (reverse von Kármán).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum StreetKind {
    /// Drag wake: the row nearer the body turns clockwise; the street drifts upstream.
    Vk,
    /// Thrust wake: mirror of vK; the street drifts downstream.
    Rvk,
}

impl StreetKind {
    /// Circulation of the near row (index 0) for strength `|Gamma|`.
    pub fn near_row_gamma(self, gamma_abs: f64) -> f64 {
        match self {
            StreetKind::Vk => -gamma_abs,
            StreetKind::Rvk => gamma_abs,
        }
    }
}

/// Vertical spacing of the stable staggered street, `b = (L/pi) asinh(1) = 0.2805 L`.
pub fn row_spacing(l: f64) -> f64 {
    l / PI * 1f64.asinh()
}

/// Drift speed of the street relative to the fluid (signed, +x downstream):
/// `-(|Gamma|/2L) tanh(pi b/L)` for vK, `+` for rvK.
pub fn drift_speed(kind: StreetKind, gamma_abs: f64, l: f64) -> f64 {
    // u_near = -Gamma_far tanh(pi b / L) / (2L) with Gamma_far = -Gamma_near.
    kind.near_row_gamma(gamma_abs) * (PI * row_spacing(l) / l).tanh() / (2.0 * l)
}

/// The two base vortices in the body frame at window time `t`: index 0 is the near row at
/// `y = -h` whose x is `phase L` at `t = 0`; index 1 is the far row at `y = -h - b`, `L/2` behind.
/// Both move with `U_inf + drift` (`U_inf = 1`).
pub fn street_vortices(
    kind: StreetKind,
    gamma_abs: f64,
    phase: f64,
    h: f64,
    l: f64,
    t: f64,
) -> [Vortex; 2] {
    let x = phase * l + (1.0 + drift_speed(kind, gamma_abs, l)) * t;
    let g = kind.near_row_gamma(gamma_abs);
    [
        Vortex {
            z: C64::new(x, -h),
            gamma: g,
        },
        Vortex {
            z: C64::new(x + l / 2.0, -h - row_spacing(l)),
            gamma: -g,
        },
    ]
}

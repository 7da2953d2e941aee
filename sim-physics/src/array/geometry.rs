//! Where the wake passes relative to the body: its side and its yaw (conventions §10).
//!
//! A wake is first placed in its own frame (below the chord line, travelling along +x, the
//! closest vortex `h` below). [`WakeSide::Above`] mirrors it in the chord line (`y -> -y`,
//! `Gamma -> -Gamma`); then the yaw `beta` rotates it counter-clockwise about the mid-chord point
//! `(0.5, 0)`, together with its direction of travel and the freestream,
//! `U_inf = (cos beta, sin beta)`.

use crate::wake::C64;
use serde::{Deserialize, Serialize};

/// The centre of the yaw rotation: the mid-chord point.
pub const MID_CHORD: C64 = C64::new(0.5, 0.0);

/// Largest accepted |yaw|, degrees.
pub const YAW_MAX_DEG: f64 = 45.0;

/// Half thickness margin of the closeness rule (0.1 c: the NACA 0020's half thickness).
pub const REACH_MARGIN: f64 = 0.1;

/// Which side of the chord line the wake passes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum WakeSide {
    /// `y < 0` (the paper's case).
    #[default]
    Below,
    /// The mirror image in the chord line.
    Above,
}

impl WakeSide {
    /// `below` or `above`.
    pub const fn name(self) -> &'static str {
        match self {
            WakeSide::Below => "below",
            WakeSide::Above => "above",
        }
    }

    /// Parses `below` / `above`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "below" => Some(WakeSide::Below),
            "above" => Some(WakeSide::Above),
            _ => None,
        }
    }
}

/// Side and yaw of a wake relative to the body.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Geometry {
    /// Side of the chord line.
    pub side: WakeSide,
    /// Yaw, degrees, counter-clockwise positive, about [`MID_CHORD`].
    pub yaw_deg: f64,
}

/// Why a geometry cannot be used.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GeometryError {
    /// |yaw| must be finite and at most [`YAW_MAX_DEG`].
    Yaw(f64),
    /// The wake would reach the body: `h < 0.1 + 0.5 |sin beta|` (chord units).
    Reaches {
        /// Closest-vortex distance, chord units.
        h: f64,
        /// The smallest distance allowed at this yaw.
        limit: f64,
    },
}

impl std::fmt::Display for GeometryError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GeometryError::Yaw(y) => {
                write!(
                    f,
                    "yaw {y} degrees is outside [-{YAW_MAX_DEG}, {YAW_MAX_DEG}]"
                )
            }
            GeometryError::Reaches { h, limit } => write!(
                f,
                "the wake reaches the body: h = {h} c is closer than 0.1 + 0.5 |sin yaw| = {limit:.4} c"
            ),
        }
    }
}

impl std::error::Error for GeometryError {}

impl Geometry {
    /// The paper's geometry: below, no yaw.
    pub const fn paper() -> Self {
        Self {
            side: WakeSide::Below,
            yaw_deg: 0.0,
        }
    }

    /// True for below with no yaw (where the single-sensor path is exact bit for bit).
    pub fn is_paper(&self) -> bool {
        self.side == WakeSide::Below && self.yaw_deg == 0.0
    }

    /// `e^{i beta}`.
    pub fn rotation(&self) -> C64 {
        C64::from_polar(1.0, self.yaw_deg.to_radians())
    }

    /// Checks |yaw| <= 45 degrees and that a wake whose closest vortex is `h` (chord units)
    /// from the mid-chord point stays clear of the chord's ends: `h >= 0.1 + 0.5 |sin beta|`.
    pub fn validate(&self, h: f64) -> Result<(), GeometryError> {
        if !(self.yaw_deg.is_finite() && self.yaw_deg.abs() <= YAW_MAX_DEG) {
            return Err(GeometryError::Yaw(self.yaw_deg));
        }
        let limit = REACH_MARGIN + 0.5 * self.yaw_deg.to_radians().sin().abs();
        if h < limit {
            return Err(GeometryError::Reaches { h, limit });
        }
        Ok(())
    }

    /// A position of the wake's own frame in the body frame: mirror (above), then yaw.
    pub fn to_body(&self, z: C64) -> C64 {
        MID_CHORD + self.rotation() * (self.mirror(z) - MID_CHORD)
    }

    /// The mirror of the side (identity below).
    pub fn mirror(&self, z: C64) -> C64 {
        match self.side {
            WakeSide::Below => z,
            WakeSide::Above => z.conj(),
        }
    }

    /// The circulation after the mirror (sign flipped above).
    pub fn mirror_gamma(&self, gamma: f64) -> f64 {
        match self.side {
            WakeSide::Below => gamma,
            WakeSide::Above => -gamma,
        }
    }

    /// A body-frame point in the (mirrored) wake frame, where the strip is periodic along x:
    /// the counter-rotation about the mid-chord point.
    pub fn body_to_wake_frame(&self, z: C64) -> C64 {
        MID_CHORD + self.rotation().conj() * (z - MID_CHORD)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_and_mirror_round_trip() {
        let g = Geometry {
            side: WakeSide::Above,
            yaw_deg: 17.0,
        };
        let z = C64::new(0.3, -0.4);
        let b = g.to_body(z);
        let back = g.body_to_wake_frame(b);
        assert!((back - z.conj()).norm() < 1e-15);
        assert!(((b - MID_CHORD).norm() - (z - MID_CHORD).norm()).abs() < 1e-15);
    }

    #[test]
    fn closeness_rule() {
        let g = Geometry {
            side: WakeSide::Below,
            yaw_deg: 30.0,
        };
        assert!(g.validate(0.34).is_err());
        assert!(g.validate(0.36).is_ok());
        assert!(Geometry::paper().validate(0.1).is_ok());
        assert!(Geometry { yaw_deg: 46.0, ..g }.validate(1.0).is_err());
    }
}

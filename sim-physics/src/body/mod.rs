//! NACA 00xx body modelled by lumped-vortex panels (conventions §2).
//!
//! - [`geometry`]: nodes, panels, bound-vortex and collocation points, normals, sides.
//! - [`panels`]: the influence matrix (factored once: the body never moves), panel strengths and
//!   the fluid-side tangential surface speed.

pub mod geometry;
pub mod panels;

pub use geometry::{BodyGeometry, Panel, Side, naca_half_thickness};
pub use panels::PanelBody;

/// Why a body cannot be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BodyError {
    /// The panel count must be even and at least 4.
    PanelCount(usize),
    /// The thickness ratio must be finite and in (0, 1).
    Thickness(f64),
    /// The influence matrix is singular (degenerate geometry).
    Singular,
}

impl std::fmt::Display for BodyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BodyError::PanelCount(p) => write!(f, "panel count {p} must be even and >= 4"),
            BodyError::Thickness(t) => write!(f, "thickness ratio {t} must be in (0, 1)"),
            BodyError::Singular => write!(f, "the panel influence matrix is singular"),
        }
    }
}

impl std::error::Error for BodyError {}

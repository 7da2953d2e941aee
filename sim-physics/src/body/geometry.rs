//! NACA 00xx geometry and its lumped-vortex panels.

use super::BodyError;
use crate::wake::C64;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Which surface a panel lies on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Side {
    /// `y < 0`: the wake side in the benchmark.
    Lower,
    /// `y > 0`.
    Upper,
}

impl Side {
    /// `lower` or `upper`.
    pub fn name(self) -> &'static str {
        match self {
            Side::Lower => "lower",
            Side::Upper => "upper",
        }
    }
}

/// NACA 00xx half thickness with the closed trailing edge (`-0.1036 x^4`).
pub fn naca_half_thickness(x: f64, thickness: f64) -> f64 {
    5.0 * thickness
        * (0.2969 * x.max(0.0).sqrt() - 0.1260 * x - 0.3516 * x * x + 0.2843 * x * x * x
            - 0.1036 * x * x * x * x)
}

/// One lumped-vortex panel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Panel {
    /// First node (in node order).
    pub start: C64,
    /// Second node.
    pub end: C64,
    /// Bound vortex: quarter point from the end nearer the leading edge.
    pub vortex: C64,
    /// Collocation point: three-quarter point from the end nearer the leading edge.
    pub collocation: C64,
    /// Outward unit normal.
    pub normal: C64,
    /// Unit tangent from the leading-edge end to the trailing-edge end.
    pub tangent: C64,
    /// Panel length.
    pub length: f64,
    /// Surface.
    pub side: Side,
}

impl Panel {
    /// `s = n_x t_y - n_y t_x`: +1 on the lower surface, -1 on the upper (conventions §3).
    pub fn sheet_sign(&self) -> f64 {
        self.normal.re * self.tangent.im - self.normal.im * self.tangent.re
    }
}

/// Nodes and panels of a NACA 00xx section, chord 1, leading edge at the origin.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyGeometry {
    /// `P + 1` nodes: trailing edge, lower surface to the leading edge, upper surface back.
    pub nodes: Vec<C64>,
    /// `P` panels; panel `p` joins nodes `p` and `p + 1` (the first `P/2` are on the lower side).
    pub panels: Vec<Panel>,
    /// Thickness ratio (0.20 for NACA 0020).
    pub thickness: f64,
}

impl BodyGeometry {
    /// Cosine-spaced NACA 00xx with `panels` panels (even, >= 4).
    pub fn naca(thickness: f64, panels: usize) -> Result<Self, BodyError> {
        if panels < 4 || !panels.is_multiple_of(2) {
            return Err(BodyError::PanelCount(panels));
        }
        if !(thickness.is_finite() && thickness > 0.0 && thickness < 1.0) {
            return Err(BodyError::Thickness(thickness));
        }
        Ok(Self::symmetric(
            panels,
            |x| naca_half_thickness(x, thickness),
            thickness,
        ))
    }

    /// The circle of diameter 1 through the leading and trailing edges (centre `(0.5, 0)`), with
    /// the NACA's node layout: the body of the cylinder oracle.
    pub fn circle(panels: usize) -> Result<Self, BodyError> {
        if panels < 4 || !panels.is_multiple_of(2) {
            return Err(BodyError::PanelCount(panels));
        }
        Ok(Self::symmetric(
            panels,
            |x| (x * (1.0 - x)).max(0.0).sqrt(),
            1.0,
        ))
    }

    /// A body symmetric about the chord line with half thickness `half_thickness(x)`, cosine
    /// spaced, nodes and panels in the order documented on [`BodyGeometry`].
    fn symmetric(panels: usize, half_thickness: impl Fn(f64) -> f64, thickness: f64) -> Self {
        let half = panels / 2;
        let x_of = |i: usize| (1.0 - (PI * i as f64 / half as f64).cos()) / 2.0;
        let mut nodes = Vec::with_capacity(panels + 1);
        for i in (0..=half).rev() {
            let x = x_of(i);
            nodes.push(C64::new(x, -half_thickness(x)));
        }
        for i in 1..=half {
            let x = x_of(i);
            nodes.push(C64::new(x, half_thickness(x)));
        }
        // Exact closure at the trailing edge and the leading edge.
        nodes[0] = C64::new(1.0, 0.0);
        nodes[panels] = C64::new(1.0, 0.0);
        nodes[half] = C64::new(0.0, 0.0);
        let panels = (0..panels)
            .map(|p| {
                let (a, b) = (nodes[p], nodes[p + 1]);
                let d = b - a;
                let length = d.norm();
                let tau = d / length;
                // Node order is clockwise, so the outward normal is tau turned +90 degrees.
                let normal = C64::new(-tau.im, tau.re);
                let (side, le_end, tangent) = if p < half {
                    (Side::Lower, b, -tau)
                } else {
                    (Side::Upper, a, tau)
                };
                Panel {
                    start: a,
                    end: b,
                    vortex: le_end + tangent * (0.25 * length),
                    collocation: le_end + tangent * (0.75 * length),
                    normal,
                    tangent,
                    length,
                    side,
                }
            })
            .collect();
        Self {
            nodes,
            panels,
            thickness,
        }
    }
}

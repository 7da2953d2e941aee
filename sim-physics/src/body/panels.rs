//! Lumped-vortex panel solution: `A Gamma = -(U_inf + U_wake) . n` at the collocation points.
//!
//! `A` depends on the geometry only, so it is LU-factored once. The fluid-side tangential speed
//! at a collocation point is the mean velocity there (onset flow plus all bound vortices) along
//! the panel plus half the local sheet strength, `s Gamma_p / (2 l_p)` (conventions §3).

use super::{BodyError, BodyGeometry, Side};
use crate::wake::C64;
use nalgebra::{DMatrix, DVector, LU};
use std::f64::consts::PI;

/// Dot product of two plane vectors stored as complex numbers.
#[inline]
pub fn dot(a: C64, b: C64) -> f64 {
    a.re * b.re + a.im * b.im
}

/// Velocity at `at` induced by a unit counter-clockwise point vortex at `from`:
/// `u + i v = i / (2 pi conj(at - from))`.
#[inline]
pub fn unit_vortex_velocity(at: C64, from: C64) -> C64 {
    C64::new(0.0, 1.0) / ((at - from).conj() * (2.0 * PI))
}

/// A body with its factored influence matrix.
#[derive(Clone, Debug)]
pub struct PanelBody {
    geometry: BodyGeometry,
    /// `K[c][p]`: velocity at collocation point c from a unit vortex on panel p (row-major).
    kernel: Vec<C64>,
    lu: LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
    lu_transpose: LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
    matrix: DMatrix<f64>,
}

impl PanelBody {
    /// Builds the influence matrix `a_cp = K(c, p) . n_c` and factors it.
    pub fn new(geometry: BodyGeometry) -> Result<Self, BodyError> {
        let n = geometry.panels.len();
        let mut kernel = Vec::with_capacity(n * n);
        for c in &geometry.panels {
            for p in &geometry.panels {
                kernel.push(unit_vortex_velocity(c.collocation, p.vortex));
            }
        }
        let matrix = DMatrix::from_fn(n, n, |c, p| {
            dot(kernel[c * n + p], geometry.panels[c].normal)
        });
        let lu = matrix.clone().lu();
        if !lu.is_invertible() {
            return Err(BodyError::Singular);
        }
        let lu_transpose = matrix.transpose().lu();
        Ok(Self {
            geometry,
            kernel,
            lu,
            lu_transpose,
            matrix,
        })
    }

    /// NACA 00xx with `panels` panels, factored.
    pub fn naca(thickness: f64, panels: usize) -> Result<Self, BodyError> {
        Self::new(BodyGeometry::naca(thickness, panels)?)
    }

    /// The geometry.
    pub fn geometry(&self) -> &BodyGeometry {
        &self.geometry
    }

    /// Number of panels.
    pub fn panel_count(&self) -> usize {
        self.geometry.panels.len()
    }

    /// Velocity at collocation point `c` from a unit vortex on panel `p`.
    pub fn influence(&self, c: usize, p: usize) -> C64 {
        self.kernel[c * self.panel_count() + p]
    }

    /// The influence matrix `A` (normal velocity at c per unit strength on p).
    pub fn matrix(&self) -> &DMatrix<f64> {
        &self.matrix
    }

    /// Solves `A Gamma = rhs`.
    pub fn solve(&self, rhs: &[f64]) -> Vec<f64> {
        let b = DVector::from_column_slice(rhs);
        // The factorisation was checked invertible in `new`.
        self.lu
            .solve(&b)
            .map(|v| v.as_slice().to_vec())
            .unwrap_or_else(|| vec![f64::NAN; rhs.len()])
    }

    /// Solves `A^T w = rhs` (adjoint solve, for linear functionals of the strengths).
    pub fn solve_transpose(&self, rhs: &[f64]) -> Vec<f64> {
        let b = DVector::from_column_slice(rhs);
        self.lu_transpose
            .solve(&b)
            .map(|v| v.as_slice().to_vec())
            .unwrap_or_else(|| vec![f64::NAN; rhs.len()])
    }

    /// Panel strengths for an onset velocity given at every collocation point
    /// (`A Gamma = -onset . n`).
    pub fn strengths(&self, onset: &[C64]) -> Vec<f64> {
        let rhs: Vec<f64> = self
            .geometry
            .panels
            .iter()
            .zip(onset)
            .map(|(p, u)| -dot(*u, p.normal))
            .collect();
        self.solve(&rhs)
    }

    /// Uniform freestream of unit speed at angle of attack `alpha` (radians).
    pub fn freestream(&self, alpha: f64) -> Vec<C64> {
        vec![C64::from_polar(1.0, alpha); self.panel_count()]
    }

    /// Fluid-side tangential speed (along `tangent`, leading edge to trailing edge) at every
    /// collocation point, given the onset velocity there and the panel strengths.
    pub fn surface_speed(&self, strengths: &[f64], onset: &[C64]) -> Vec<f64> {
        (0..self.panel_count())
            .map(|c| self.surface_speed_at(c, strengths, onset[c]))
            .collect()
    }

    /// [`Self::surface_speed`] at one collocation point.
    pub fn surface_speed_at(&self, c: usize, strengths: &[f64], onset: C64) -> f64 {
        let n = self.panel_count();
        let panel = &self.geometry.panels[c];
        let mut u = onset;
        for (p, g) in strengths.iter().enumerate() {
            u += self.kernel[c * n + p] * *g;
        }
        dot(u, panel.tangent) + panel.sheet_sign() * strengths[c] / (2.0 * panel.length)
    }

    /// Fluid-side tangential speed in the freestream alone (unit speed, angle `alpha`).
    pub fn freestream_surface_speed(&self, alpha: f64) -> Vec<f64> {
        let onset = self.freestream(alpha);
        let g = self.strengths(&onset);
        self.surface_speed(&g, &onset)
    }

    /// The sensor panel: the collocation point on `side` whose x is nearest `x_over_c`.
    pub fn sensor_panel(&self, x_over_c: f64, side: Side) -> usize {
        let mut best = 0;
        let mut best_d = f64::INFINITY;
        for (i, p) in self.geometry.panels.iter().enumerate() {
            let d = (p.collocation.re - x_over_c).abs();
            if p.side == side && d < best_d {
                best = i;
                best_d = d;
            }
        }
        best
    }
}

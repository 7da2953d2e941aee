//! Glide-reflective 2P wakes (conventions §6).
//!
//! `Gamma_1 = gamma S`, `Gamma_2 = (1 - gamma) S`, `Gamma_3 = -Gamma_1`, `Gamma_4 = -Gamma_2`,
//! `z_3 = conj(z_1) - L/2`, `z_4 = conj(z_2) + L/2` (glide axis `y = 0`). The glide symmetry is
//! preserved by the dynamics, so only `z_1, z_2` are integrated: of the six pair interactions
//! only four are distinct, two of them a real `tanh` (the glide partners sit at `L/2` offset).

use super::C64;
use super::strip::{Vortex, cot};
use std::f64::consts::PI;

/// The strength ratio used throughout the paper, `gamma = 3/7`.
pub const GAMMA_RATIO: f64 = 3.0 / 7.0;

/// The vertical impulses `P` of the benchmark protocol (conventions §6).
pub const IMPULSE_SET: [f64; 8] = [0.0, -0.55, -0.605, -0.71, -0.803, -0.85, -0.9, -0.95];

/// Whether `p` is one of [`IMPULSE_SET`] (to 1e-9, so a value written out and read back in
/// decimal still counts): the libraries were built from these impulses only.
pub fn impulse_in_set(p: f64) -> bool {
    IMPULSE_SET.iter().any(|&q| (q - p).abs() <= 1e-9)
}

/// Base positions `(z_1, z_2)` from the separation `Z = X + iY = pi (z_1 - z_2)/L` and the
/// impulse `P = (2 pi / L)(gamma y_1 + (1 - gamma) y_2)`, with `x_2 = 0` (glide axis `y = 0`).
pub fn base_positions(gamma: f64, impulse_p: f64, x0: f64, y0: f64, l: f64) -> [C64; 2] {
    let y2 = impulse_p * l / (2.0 * PI) - gamma * l * y0 / PI;
    let y1 = y2 + l * y0 / PI;
    [C64::new(l * x0 / PI, y1), C64::new(0.0, y2)]
}

/// The glide images `(z_3, z_4)` of `(z_1, z_2)` about the axis `y = 0`.
pub fn glide_images(z: [C64; 2], l: f64) -> [C64; 2] {
    [z[0].conj() - l / 2.0, z[1].conj() + l / 2.0]
}

/// All four vortices of a 2P strip from `(z_1, z_2)` (axis `y = 0`).
pub fn vortices_of(z: [C64; 2], gamma: f64, s: f64, l: f64) -> [Vortex; 4] {
    let [z3, z4] = glide_images(z, l);
    let (g1, g2) = (gamma * s, (1.0 - gamma) * s);
    [
        Vortex { z: z[0], gamma: g1 },
        Vortex { z: z[1], gamma: g2 },
        Vortex { z: z3, gamma: -g1 },
        Vortex { z: z4, gamma: -g2 },
    ]
}

/// The four base vortices for `(gamma, P, X0, Y0, S)`.
pub fn base_vortices(gamma: f64, impulse_p: f64, x0: f64, y0: f64, s: f64, l: f64) -> [Vortex; 4] {
    vortices_of(base_positions(gamma, impulse_p, x0, y0, l), gamma, s, l)
}

/// Normalised separation `(X, Y)` of `pi (z_1 - z_2)/L`.
pub fn separation(z1: C64, z2: C64, l: f64) -> (f64, f64) {
    let zz = (z1 - z2) * (PI / l);
    (zz.re, zz.im)
}

/// Normalised vertical impulse `P = (2 pi / L)(gamma y_1 + (1 - gamma) y_2)` (axis `y = 0`).
pub fn impulse_of(z1: C64, z2: C64, gamma: f64, l: f64) -> f64 {
    2.0 * PI / l * (gamma * z1.im + (1.0 - gamma) * z2.im)
}

/// Fluid-frame velocities of vortices 1 and 2 under the glide symmetry (paper eq. 3).
#[inline]
pub fn glide_velocity(z1: C64, z2: C64, gamma: f64, s: f64, l: f64) -> (C64, C64) {
    let k = PI / l;
    let (g1, g2) = (gamma * s, (1.0 - gamma) * s);
    let k12 = cot((z1 - z2) * k);
    // z_1 - z_3 = 2 i y_1 + L/2: cot(pi/2 + i theta) = -i tanh(theta).
    let k13 = C64::new(0.0, -(2.0 * k * z1.im).tanh());
    // z_2 - z_4 = 2 i y_2 - L/2: same, cot has period pi.
    let k24 = C64::new(0.0, -(2.0 * k * z2.im).tanh());
    let k14 = cot((z1 - z2.conj()) * k - PI / 2.0);
    // z_2 - z_3 = -conj(z_1 - z_4).
    let k23 = -k14.conj();
    let sum1 = k12 * g2 - k13 * g1 - k14 * g2;
    let sum2 = -k12 * g1 - k23 * g1 - k24 * g2;
    let scale = C64::new(0.0, 1.0 / (2.0 * l));
    (sum1.conj() * scale, sum2.conj() * scale)
}

/// One RK4 step of `(z_1, z_2)` in the fluid frame.
#[inline]
pub fn glide_rk4_step(z: &mut [C64; 2], gamma: f64, s: f64, l: f64, h: f64) {
    glide_rk4_step_k1(z, gamma, s, l, h);
}

/// [`glide_rk4_step`], returning its first stage: the velocities of vortices 1 and 2 at the
/// step's start (what the array's exact dPhi/dt needs at every sample, for free).
#[inline]
pub fn glide_rk4_step_k1(z: &mut [C64; 2], gamma: f64, s: f64, l: f64, h: f64) -> [C64; 2] {
    let (a1, a2) = glide_velocity(z[0], z[1], gamma, s, l);
    let (b1, b2) = glide_velocity(z[0] + a1 * (h / 2.0), z[1] + a2 * (h / 2.0), gamma, s, l);
    let (c1, c2) = glide_velocity(z[0] + b1 * (h / 2.0), z[1] + b2 * (h / 2.0), gamma, s, l);
    let (d1, d2) = glide_velocity(z[0] + c1 * h, z[1] + c2 * h, gamma, s, l);
    z[0] += (a1 + b1 * 2.0 + c1 * 2.0 + d1) * (h / 6.0);
    z[1] += (a2 + b2 * 2.0 + c2 * 2.0 + d2) * (h / 6.0);
    [a1, a2]
}

/// Strip Hamiltonian of the glide-symmetric 2P state (same value as
/// [`super::strip::hamiltonian`] on [`vortices_of`]).
pub fn glide_hamiltonian(z: [C64; 2], gamma: f64, s: f64, l: f64) -> f64 {
    super::strip::hamiltonian(&vortices_of(z, gamma, s, l), l)
}

/// Smallest distance between any two vortices of the 2P strip, periodic images included.
pub fn min_separation(z: [C64; 2], l: f64) -> f64 {
    let [z3, z4] = glide_images(z, l);
    let all = [z[0], z[1], z3, z4];
    let mut d = f64::INFINITY;
    for a in 0..4 {
        for b in (a + 1)..4 {
            let dz = all[a] - all[b];
            let dx = dz.re - l * (dz.re / l).round();
            d = d.min(dx.hypot(dz.im));
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wake::strip::velocities;

    #[test]
    fn glide_velocity_matches_full_strip() {
        let l = 1.0;
        for &(x0, y0, p) in &[(0.2, 0.3, -0.803), (1.2, -2.0, -0.55), (-0.7, 4.0, 0.0)] {
            let z = base_positions(GAMMA_RATIO, p, x0, y0, l);
            let v = vortices_of(z, GAMMA_RATIO, 0.8, l);
            let mut out = [C64::new(0.0, 0.0); 4];
            velocities(&v, l, &mut out);
            let (w1, w2) = glide_velocity(z[0], z[1], GAMMA_RATIO, 0.8, l);
            assert!((w1 - out[0]).norm() < 1e-13, "{w1} {}", out[0]);
            assert!((w2 - out[1]).norm() < 1e-13, "{w2} {}", out[1]);
            // Glide symmetry of the velocity field: w_3 = conj(w_1), w_4 = conj(w_2).
            assert!((out[2] - out[0].conj()).norm() < 1e-13);
            assert!((out[3] - out[1].conj()).norm() < 1e-13);
        }
    }

    #[test]
    fn base_positions_reproduce_separation_and_impulse() {
        let z = base_positions(GAMMA_RATIO, -0.71, 0.4, -1.3, 2.0);
        let (x, y) = separation(z[0], z[1], 2.0);
        assert!((x - 0.4).abs() < 1e-14 && (y + 1.3).abs() < 1e-14);
        assert!((impulse_of(z[0], z[1], GAMMA_RATIO, 2.0) + 0.71).abs() < 1e-14);
        assert_eq!(z[1].re, 0.0);
    }
}

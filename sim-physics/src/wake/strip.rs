//! The singly periodic strip of point vortices (paper eq. 3 and eq. hami).
//!
//! All functions work in the frame moving with the fluid at infinity; the body frame adds
//! `U_inf` to every velocity.

use super::C64;
use std::f64::consts::PI;

/// One point vortex of the base strip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vortex {
    /// Position `x + i y`.
    pub z: C64,
    /// Circulation, positive counter-clockwise.
    pub gamma: f64,
}

/// `cot(w)` for complex `w`, written so that large imaginary parts neither overflow nor lose
/// the sign: `cot(a + ib) = (sin 2a - i sinh 2b) / (cosh 2b - cos 2a)`.
#[inline]
pub fn cot(w: C64) -> C64 {
    let (s2a, c2a) = (2.0 * w.re).sin_cos();
    let b2 = 2.0 * w.im;
    if b2.abs() > 40.0 {
        // cosh 2b - cos 2a ~ cosh 2b: the ratio sinh/cosh is +-1 to double precision.
        let e = (-b2.abs()).exp();
        return C64::new(2.0 * s2a * e, -b2.signum());
    }
    // cosh and sinh from one exponential.
    let e = b2.exp();
    let ei = 1.0 / e;
    let d = 0.5 * (e + ei) - c2a;
    C64::new(s2a / d, -0.5 * (e - ei) / d)
}

/// `ln |sin(w)|` for complex `w`, from `|sin(a+ib)|^2 = (cosh 2b - cos 2a)/2`.
#[inline]
pub fn ln_abs_sin(w: C64) -> f64 {
    let b2 = 2.0 * w.im.abs();
    if b2 > 40.0 {
        return b2 / 2.0 - std::f64::consts::LN_2;
    }
    0.5 * ((b2.cosh() - (2.0 * w.re).cos()) / 2.0).ln()
}

/// Velocity `u + i v` induced on vortex `a` by all others (and all periodic images), paper
/// eq. (3): `d z_a^* / dt = 1/(2 L i) sum_b Gamma_b cot(pi (z_a - z_b)/L)`.
pub fn velocities(vortices: &[Vortex], l: f64, out: &mut [C64]) {
    debug_assert_eq!(vortices.len(), out.len());
    out.iter_mut().for_each(|w| *w = C64::new(0.0, 0.0));
    let k = PI / l;
    for a in 0..vortices.len() {
        for b in (a + 1)..vortices.len() {
            let c = cot((vortices[a].z - vortices[b].z) * k);
            // cot is odd: the pair term for b on a is minus the one for a on b.
            out[a] += c * vortices[b].gamma;
            out[b] -= c * vortices[a].gamma;
        }
    }
    // conj( sum / (2 L i) ) = conj(sum) * i / (2 L).
    let scale = 1.0 / (2.0 * l);
    out.iter_mut()
        .for_each(|w| *w = w.conj() * C64::new(0.0, scale));
}

/// Strip Hamiltonian, paper eq. (hami):
/// `H = -(1/4 pi) sum_{a != b} Gamma_a Gamma_b ln |sin(pi (z_a - z_b)/L)|`.
pub fn hamiltonian(vortices: &[Vortex], l: f64) -> f64 {
    let k = PI / l;
    let mut sum = 0.0;
    for a in 0..vortices.len() {
        for b in (a + 1)..vortices.len() {
            sum += vortices[a].gamma
                * vortices[b].gamma
                * ln_abs_sin((vortices[a].z - vortices[b].z) * k);
        }
    }
    // Each unordered pair appears twice in the double sum.
    -sum / (2.0 * PI)
}

/// Linear impulse `sum Gamma z` (conserved; its imaginary part is the vertical impulse).
pub fn impulse(vortices: &[Vortex]) -> C64 {
    vortices.iter().map(|v| v.z * v.gamma).sum()
}

/// One classical RK4 step of length `h` in the fluid frame.
pub fn rk4_step(vortices: &mut [Vortex], l: f64, h: f64) {
    let n = vortices.len();
    let mut k1 = vec![C64::new(0.0, 0.0); n];
    let mut k2 = k1.clone();
    let mut k3 = k1.clone();
    let mut k4 = k1.clone();
    let mut tmp = vortices.to_vec();
    velocities(vortices, l, &mut k1);
    for i in 0..n {
        tmp[i].z = vortices[i].z + k1[i] * (h / 2.0);
    }
    velocities(&tmp, l, &mut k2);
    for i in 0..n {
        tmp[i].z = vortices[i].z + k2[i] * (h / 2.0);
    }
    velocities(&tmp, l, &mut k3);
    for i in 0..n {
        tmp[i].z = vortices[i].z + k3[i] * h;
    }
    velocities(&tmp, l, &mut k4);
    for i in 0..n {
        vortices[i].z += (k1[i] + k2[i] * 2.0 + k3[i] * 2.0 + k4[i]) * (h / 6.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cot_matches_direct_formula() {
        for &(a, b) in &[(0.3, 0.1), (-1.2, 2.5), (0.7, -25.0), (2.0, 30.0)] {
            let w = C64::new(a, b);
            let direct = w.cos() / w.sin();
            let ours = cot(w);
            assert!(
                (ours - direct).norm() < 1e-12 * direct.norm().max(1.0),
                "{w}: {ours} vs {direct}"
            );
            let lns = w.sin().norm().ln();
            assert!((ln_abs_sin(w) - lns).abs() < 1e-12 * lns.abs().max(1.0));
        }
    }

    #[test]
    fn periodic_sum_matches_truncated_image_sum() {
        // Brute force over images: u - i v = 1/(2 pi i) sum_b sum_k Gamma_b / (z_a - z_b - k L).
        let l = 1.3;
        let v = [
            Vortex {
                z: C64::new(0.1, 0.2),
                gamma: 0.7,
            },
            Vortex {
                z: C64::new(0.5, -0.3),
                gamma: -0.4,
            },
            Vortex {
                z: C64::new(-0.2, 0.05),
                gamma: 0.25,
            },
        ];
        let mut out = [C64::new(0.0, 0.0); 3];
        velocities(&v, l, &mut out);
        for a in 0..3 {
            let mut s = C64::new(0.0, 0.0);
            for (b, vb) in v.iter().enumerate() {
                for k in -200_000i64..=200_000 {
                    if a == b && k == 0 {
                        continue;
                    }
                    if a == b {
                        continue; // self images cancel pairwise (k and -k)
                    }
                    s += vb.gamma / (v[a].z - vb.z - C64::new(k as f64 * l, 0.0));
                }
            }
            let w = (s / C64::new(0.0, 2.0 * PI)).conj();
            assert!((w - out[a]).norm() < 1e-5, "{a}: {w} vs {}", out[a]);
        }
    }
}

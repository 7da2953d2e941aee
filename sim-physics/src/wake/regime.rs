//! 2P regime topology: the reduced Hamiltonian H(X, Y; gamma, P), its critical points and the
//! regime of a level curve (conventions §6).
//!
//! The relative motion of a glide-reflective 2P wake is one degree of freedom: the separation
//! `Z = X + iY = pi (z_1 - z_2)/L` moves along a level curve of `H` on the cylinder `X mod pi`.
//! The regime is the topological class of that curve:
//! - **E1** the curve winds around the cylinder;
//! - **O1** it is closed around the (1,4) singular point `(pi/2, -P/(1 - 2 gamma))`;
//! - **O2** it is closed around the (1,2) singular point `(0, 0)`;
//! - **other** anything else (around an elliptic centre, around several special points, on a
//!   separatrix).
//!
//! [`RegimeClassifier::classify`] follows the level curve by arc length (RK4 along the unit
//! tangent of the level set, Newton projection back onto `H = H_0`) for one full traverse and
//! counts windings of `zeta = exp(2(-Y + iX))`, which maps the cylinder onto the punctured plane,
//! about 0 (equivalently: the net change of X over pi) and about the images of the singular and
//! critical points. Because `1/A + 1/B > 0` in `dH/dX = -(gamma(1-gamma)/pi) sin 2X (1/A + 1/B)`,
//! every critical point lies on `X = 0` or `X = pi/2`; they are found by bracketing the roots of
//! `dH/dY` on those two lines.
//!
//! ```
//! use sim_physics::wake::regime::{Regime, RegimeClassifier};
//! use std::f64::consts::FRAC_PI_2;
//!
//! let classifier = RegimeClassifier::new(3.0 / 7.0, -0.803)?;
//! assert_eq!(classifier.classify(0.2, 0.3).regime, Regime::O2);
//! assert_eq!(classifier.classify(FRAC_PI_2, 3.0).regime, Regime::O1);
//! assert_eq!(classifier.classify(0.0, -4.0).regime, Regime::E1);
//! assert_eq!(classifier.critical_points().len(), 4); // three saddles and a centre
//! # Ok::<(), sim_physics::wake::RegimeError>(())
//! ```

use super::C64;
use super::pair;
use classifier_core::WakeLabel;
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::{Arc, Mutex, OnceLock};

/// Regime of a 2P wake.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Regime {
    /// Exchanging: the level curve winds around the cylinder.
    E1,
    /// Orbiting around the (1,4) opposite-signed pair.
    O1,
    /// Orbiting of the like-signed pair (1,2).
    O2,
    /// Any other topology (not in the library).
    Other,
}

impl Regime {
    /// The library label, `None` for [`Regime::Other`].
    pub fn to_label(self) -> Option<WakeLabel> {
        match self {
            Regime::E1 => Some(WakeLabel::E1),
            Regime::O1 => Some(WakeLabel::O1),
            Regime::O2 => Some(WakeLabel::O2),
            Regime::Other => None,
        }
    }

    /// `E1`, `O1`, `O2` or `other` (the `regime` command's output).
    pub fn name(self) -> &'static str {
        match self {
            Regime::E1 => "E1",
            Regime::O1 => "O1",
            Regime::O2 => "O2",
            Regime::Other => "other",
        }
    }
}

/// Why a regime question cannot be answered.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RegimeError {
    /// `gamma` must lie in `(0, 1/2)`: at 1/2 the (1,4) singular point is at infinity.
    GammaOutOfRange(f64),
    /// The impulse `P` is not finite.
    ImpulseNotFinite,
}

impl std::fmt::Display for RegimeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RegimeError::GammaOutOfRange(g) => write!(f, "gamma {g} is outside (0, 1/2)"),
            RegimeError::ImpulseNotFinite => write!(f, "impulse P is not finite"),
        }
    }
}

impl std::error::Error for RegimeError {}

/// `ln cosh u` without overflow.
#[inline]
fn ln_cosh(u: f64) -> f64 {
    let a = u.abs();
    a + (-2.0 * a).exp().ln_1p() - std::f64::consts::LN_2
}

/// Reduced Hamiltonian of conventions §6 (strip Hamiltonian with `S = 1`, `L = 1`).
pub fn reduced_hamiltonian(x: f64, y: f64, gamma: f64, impulse_p: f64) -> f64 {
    let g = gamma;
    let p = impulse_p;
    let c2x = (2.0 * x).cos();
    // ln(cosh 2Y - cos 2X) and ln(cosh(2P + 2(1-2g)Y) + cos 2X), both without overflow.
    let ln_a = ln_cosh_minus(2.0 * y, c2x);
    let ln_b = ln_cosh_minus(2.0 * p + 2.0 * (1.0 - 2.0 * g) * y, -c2x);
    -(1.0 / (2.0 * PI))
        * (g * (1.0 - g) * (ln_a - ln_b)
            - g * g * ln_cosh(p + 2.0 * (1.0 - g) * y)
            - (1.0 - g) * (1.0 - g) * ln_cosh(p - 2.0 * g * y))
}

/// `ln(cosh u - c)` for `|c| <= 1`, stable for large `|u|`.
#[inline]
fn ln_cosh_minus(u: f64, c: f64) -> f64 {
    let a = u.abs();
    if a > 20.0 {
        // cosh u - c = (e^a / 2)(1 + e^{-2a} - 2 c e^{-a}).
        a - std::f64::consts::LN_2 + ((-2.0 * a).exp() - 2.0 * c * (-a).exp()).ln_1p()
    } else {
        (u.cosh() - c).ln()
    }
}

/// Analytic gradient `(dH/dX, dH/dY)` of [`reduced_hamiltonian`].
pub fn reduced_gradient(x: f64, y: f64, gamma: f64, impulse_p: f64) -> (f64, f64) {
    let g = gamma;
    let p = impulse_p;
    let (s2x, c2x) = (2.0 * x).sin_cos();
    let k = 1.0 - 2.0 * g;
    let ua = 2.0 * y;
    let ub = 2.0 * p + 2.0 * k * y;
    // sinh u / (cosh u - c) and sin 2X / (cosh u - c), written with e^{-|u|} for large |u|.
    let (ra_sh, ra_inv) = ratio(ua, c2x);
    let (rb_sh, rb_inv) = ratio(ub, -c2x);
    let dhx = -(1.0 / (2.0 * PI)) * g * (1.0 - g) * (2.0 * s2x * ra_inv + 2.0 * s2x * rb_inv);
    let dhy = -(1.0 / (2.0 * PI))
        * (g * (1.0 - g) * (2.0 * ra_sh - 2.0 * k * rb_sh)
            - g * g * 2.0 * (1.0 - g) * (p + 2.0 * (1.0 - g) * y).tanh()
            + (1.0 - g) * (1.0 - g) * 2.0 * g * (p - 2.0 * g * y).tanh());
    (dhx, dhy)
}

/// `(sinh u / (cosh u - c), 1 / (cosh u - c))` without overflow.
#[inline]
fn ratio(u: f64, c: f64) -> (f64, f64) {
    let a = u.abs();
    if a > 20.0 {
        let e = (-a).exp();
        let den = 1.0 + e * e - 2.0 * c * e;
        (u.signum() * (1.0 - e * e) / den, 2.0 * e / den)
    } else {
        let d = u.cosh() - c;
        (u.sinh() / d, 1.0 / d)
    }
}

/// The two singular points: `(0, 0)` (vortices 1 and 2 meet, `H -> +inf`) and
/// `(pi/2, -P/(1 - 2 gamma))` (vortices 1 and 4 meet, `H -> -inf`).
pub fn singular_points(gamma: f64, impulse_p: f64) -> [(f64, f64); 2] {
    [(0.0, 0.0), (FRAC_PI_2, -impulse_p / (1.0 - 2.0 * gamma))]
}

/// Physical rate of change `dZ/dt = (dX/dt, dY/dt)` of the separation for `S = 1`, `L = 1`
/// (for strength S and period L multiply by `S / L^2`).
pub fn relative_velocity(x: f64, y: f64, gamma: f64, impulse_p: f64) -> (f64, f64) {
    let z = pair::base_positions(gamma, impulse_p, x, y, 1.0);
    let (w1, w2) = pair::glide_velocity(z[0], z[1], gamma, 1.0, 1.0);
    let dz = (w1 - w2) * PI;
    (dz.re, dz.im)
}

/// Kind of a critical point of H.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum CriticalKind {
    /// Hyperbolic point: separatrices cross here.
    Saddle,
    /// Elliptic point (local extremum of H).
    Centre,
}

/// A critical point of the reduced Hamiltonian.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CriticalPoint {
    /// X (0 or pi/2).
    pub x: f64,
    /// Y.
    pub y: f64,
    /// Saddle or centre.
    pub kind: CriticalKind,
    /// H at the point (the separatrix level for a saddle).
    pub h: f64,
}

/// Search range of the critical-point scan in Y (the protocol draws |Y0| <= 6).
const Y_SCAN: f64 = 40.0;
const Y_SCAN_STEP: f64 = 0.005;

fn check(gamma: f64, impulse_p: f64) -> Result<(), RegimeError> {
    if !(gamma > 0.0 && gamma < 0.5) {
        return Err(RegimeError::GammaOutOfRange(gamma));
    }
    if !impulse_p.is_finite() {
        return Err(RegimeError::ImpulseNotFinite);
    }
    Ok(())
}

/// All critical points with `|Y| <= 40`, sorted by (X, Y). Y is refined by bisection to
/// ~1e-13; the kind comes from the sign of the Hessian determinant (H_XY = 0 on both lines).
pub fn critical_points(gamma: f64, impulse_p: f64) -> Result<Vec<CriticalPoint>, RegimeError> {
    check(gamma, impulse_p)?;
    let mut out = Vec::new();
    let sing = singular_points(gamma, impulse_p);
    for (line, &x) in [0.0, FRAC_PI_2].iter().enumerate() {
        let y_sing = sing[line].1;
        let dhy = |y: f64| reduced_gradient(x, y, gamma, impulse_p).1;
        let n = (2.0 * Y_SCAN / Y_SCAN_STEP) as usize;
        let mut ya = -Y_SCAN;
        let mut fa = dhy(ya);
        for i in 1..=n {
            let yb = -Y_SCAN + i as f64 * Y_SCAN_STEP;
            let fb = dhy(yb);
            let has_pole = ya <= y_sing && y_sing <= yb;
            if fa.signum() != fb.signum() && !has_pole {
                let (mut lo, mut hi, mut flo) = (ya, yb, fa);
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if mid <= lo || mid >= hi {
                        break;
                    }
                    let fm = dhy(mid);
                    if fm.signum() == flo.signum() {
                        lo = mid;
                        flo = fm;
                    } else {
                        hi = mid;
                    }
                }
                let y = 0.5 * (lo + hi);
                let d = 1e-4;
                let hxx = (reduced_gradient(x + d, y, gamma, impulse_p).0
                    - reduced_gradient(x - d, y, gamma, impulse_p).0)
                    / (2.0 * d);
                let hyy = (dhy(y + d) - dhy(y - d)) / (2.0 * d);
                let kind = if hxx * hyy < 0.0 {
                    CriticalKind::Saddle
                } else {
                    CriticalKind::Centre
                };
                out.push(CriticalPoint {
                    x,
                    y,
                    kind,
                    h: reduced_hamiltonian(x, y, gamma, impulse_p),
                });
            }
            ya = yb;
            fa = fb;
        }
    }
    Ok(out)
}

/// Result of labelling one initial separation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Classification {
    /// The regime.
    pub regime: Regime,
    /// H at the initial separation.
    pub h: f64,
    /// Net windings around the cylinder (net change of X over pi).
    pub winding_axis: i32,
    /// Windings (in the zeta plane) about the (1,2) singular point `(0, 0)`.
    pub winding_o2: i32,
    /// Windings about the (1,4) singular point `(pi/2, -P/(1 - 2 gamma))`.
    pub winding_o1: i32,
    /// Number of centres the (closed) curve encloses.
    pub centres_enclosed: u32,
    /// Number of saddles the (closed) curve encloses.
    pub saddles_enclosed: u32,
    /// Relative period for `S = 1`, `L = 1` (scale by `L^2 / S`); `None` if the curve could not
    /// be followed for a full traverse (separatrix, critical point, singular point).
    pub period: Option<f64>,
}

impl Classification {
    /// A curve at level `h` not (yet) followed to its closure: regime `Other`, no period.
    fn unfinished(h: f64) -> Self {
        Classification {
            regime: Regime::Other,
            h,
            winding_axis: 0,
            winding_o2: 0,
            winding_o1: 0,
            centres_enclosed: 0,
            saddles_enclosed: 0,
            period: None,
        }
    }
}

/// Labels initial separations for one `(gamma, P)`, caching the critical points.
#[derive(Clone, Debug)]
pub struct RegimeClassifier {
    gamma: f64,
    impulse_p: f64,
    critical: Vec<CriticalPoint>,
    /// Special points in the cylinder, (x, y): 0 = (1,2) singular, 1 = (1,4) singular, then the
    /// critical points in order.
    special: Vec<(f64, f64)>,
}

/// Largest arc-length step of the level-curve tracer.
const DS_MAX: f64 = 0.05;
/// Step budget of one traverse.
const MAX_STEPS: usize = 400_000;

/// One walk along a level curve of the reduced Hamiltonian, from its start until it closes.
struct Walk {
    /// Where the walk began (it closes when it passes this point on the cylinder).
    start: (f64, f64),
    /// The curve's level `H(start)`.
    h0: f64,
    /// Current point and unit tangent.
    at: (f64, f64),
    tangent: (f64, f64),
    /// `zeta` of the special points and the angle swept about each so far.
    zeta_special: Vec<C64>,
    angle: Vec<f64>,
    /// `zeta` and `1 / |dZ/dt|` at the current point.
    zeta_prev: C64,
    inv_speed: f64,
    /// Arc-length step, arc length walked, relative time elapsed.
    ds: f64,
    travelled: f64,
    period: f64,
}

impl Walk {
    /// Whether the chord to `next` passes the start (on the cylinder) after a real excursion,
    /// with the shift along the cylinder at which it does.
    fn closure(&self, next: (f64, f64)) -> (f64, bool) {
        let (x, y) = self.at;
        let seg = (next.0 - x).hypot(next.1 - y);
        let shift = PI * ((x - self.start.0) / PI).round();
        let (sx, sy) = (self.start.0 + shift, self.start.1);
        let (ex, ey) = (next.0 - x, next.1 - y);
        let tau = ((sx - x) * ex + (sy - y) * ey) / (seg * seg);
        let closest = (x + tau * ex - sx).hypot(y + tau * ey - sy);
        let closes =
            self.travelled > 2.0 * seg && (0.0..=1.0).contains(&tau) && closest < 0.1 * seg;
        (shift, closes)
    }
}

impl RegimeClassifier {
    /// Prepares the classifier (finds the critical points).
    pub fn new(gamma: f64, impulse_p: f64) -> Result<Self, RegimeError> {
        let critical = critical_points(gamma, impulse_p)?;
        let mut special: Vec<(f64, f64)> = singular_points(gamma, impulse_p).to_vec();
        special.extend(critical.iter().map(|c| (c.x, c.y)));
        Ok(Self {
            gamma,
            impulse_p,
            critical,
            special,
        })
    }

    /// The strength ratio.
    pub fn gamma(&self) -> f64 {
        self.gamma
    }

    /// The impulse P.
    pub fn impulse_p(&self) -> f64 {
        self.impulse_p
    }

    /// The critical points (sorted by X, then Y).
    pub fn critical_points(&self) -> &[CriticalPoint] {
        &self.critical
    }

    fn h(&self, x: f64, y: f64) -> f64 {
        reduced_hamiltonian(x, y, self.gamma, self.impulse_p)
    }

    fn grad(&self, x: f64, y: f64) -> (f64, f64) {
        reduced_gradient(x, y, self.gamma, self.impulse_p)
    }

    /// Unit tangent of the level set (direction of the Hamiltonian flow `(H_Y, -H_X)`).
    fn tangent(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        let (gx, gy) = self.grad(x, y);
        let n = gx.hypot(gy);
        if n.is_nan() || n <= 1e-300 || n.is_infinite() {
            return None;
        }
        Some((gy / n, -gx / n))
    }

    /// Distance on the cylinder to the nearest special point.
    fn nearest_special(&self, x: f64, y: f64) -> f64 {
        self.special
            .iter()
            .map(|&(sx, sy)| {
                let dx = x - sx - PI * ((x - sx) / PI).round();
                dx.hypot(y - sy)
            })
            .fold(f64::INFINITY, f64::min)
    }

    fn zeta(x: f64, y: f64) -> C64 {
        C64::from_polar((-2.0 * y).exp(), 2.0 * x)
    }

    /// Labels the level curve through `(x0, y0)`.
    pub fn classify(&self, x0: f64, y0: f64) -> Classification {
        let h0 = self.h(x0, y0);
        let mut out = Classification::unfinished(h0);
        if !h0.is_finite() || !x0.is_finite() || !y0.is_finite() {
            return out;
        }
        let Some(mut walk) = self.start_walk(x0, y0, h0) else {
            return out;
        };
        for _ in 0..MAX_STEPS {
            let Some((next, tangent)) = self.advance(&mut walk) else {
                return out;
            };
            if let Some(shift) = self.record_step(&mut walk, next, tangent) {
                self.finish(&mut out, &walk, shift);
                return out;
            }
        }
        out
    }

    /// The walk's state at `(x0, y0)`, or `None` where the level set has no tangent.
    fn start_walk(&self, x0: f64, y0: f64, h0: f64) -> Option<Walk> {
        let tangent = self.tangent(x0, y0)?;
        Some(Walk {
            start: (x0, y0),
            h0,
            at: (x0, y0),
            tangent,
            zeta_special: self
                .special
                .iter()
                .map(|&(x, y)| Self::zeta(x, y))
                .collect(),
            angle: vec![0.0; self.special.len()],
            zeta_prev: Self::zeta(x0, y0),
            inv_speed: self.inverse_speed(x0, y0),
            ds: (0.2 * self.nearest_special(x0, y0)).min(DS_MAX),
            travelled: 0.0,
            period: 0.0,
        })
    }

    /// One accepted arc-length step (halved until the tangent turns by < ~0.3 rad): the next
    /// point and its tangent, or `None` when the curve cannot be followed (a critical point,
    /// a step that vanishes, a curve escaping to large |Y|).
    fn advance(&self, walk: &mut Walk) -> Option<((f64, f64), (f64, f64))> {
        let (x, y) = walk.at;
        let ds_limit = (0.2 * self.nearest_special(x, y)).min(DS_MAX);
        walk.ds = (walk.ds * 2.0).min(ds_limit);
        if walk.ds.is_nan() || walk.ds <= 1e-12 {
            return None;
        }
        for _ in 0..40 {
            if let Some(p) = self.step(x, y, walk.ds, walk.h0)
                && let Some(t_new) = self.tangent(p.0, p.1)
                && t_new.0 * walk.tangent.0 + t_new.1 * walk.tangent.1 > 0.955
            {
                return (p.1.abs() <= 2.0 * Y_SCAN).then_some((p, t_new));
            }
            walk.ds *= 0.5;
        }
        None
    }

    /// Adds the step to `next` to the windings and the period; on closure returns the shift
    /// along the cylinder at which the curve met its start (the walk then stops at the start).
    fn record_step(&self, walk: &mut Walk, next: (f64, f64), tangent: (f64, f64)) -> Option<f64> {
        let (x, y) = walk.at;
        let (shift, closes) = walk.closure(next);
        let inv_new = self.inverse_speed(next.0, next.1);
        let end = if closes {
            (walk.start.0 + shift, walk.start.1)
        } else {
            next
        };
        let zeta_new = Self::zeta(end.0, end.1);
        for (a, zs) in walk.angle.iter_mut().zip(&walk.zeta_special) {
            *a += ((zeta_new - zs) / (walk.zeta_prev - zs)).arg();
        }
        // Relative period: Simpson's rule in arc length over this step (or, on closure, over
        // the part of it up to the start).
        let inv_end = if closes {
            self.inverse_speed(end.0, end.1)
        } else {
            inv_new
        };
        walk.period += self.segment_time(walk.h0, (x, y), end, walk.inv_speed, inv_end);
        if closes {
            return Some(shift);
        }
        walk.travelled += (next.0 - x).hypot(next.1 - y);
        walk.at = next;
        walk.tangent = tangent;
        walk.zeta_prev = zeta_new;
        walk.inv_speed = inv_new;
        None
    }

    /// Windings, enclosed critical points, period and regime of a closed walk.
    fn finish(&self, out: &mut Classification, walk: &Walk, shift: f64) {
        out.winding_axis = (shift / PI).round() as i32;
        let w: Vec<i32> = walk
            .angle
            .iter()
            .map(|a| (a / (2.0 * PI)).round() as i32)
            .collect();
        out.winding_o2 = w[0];
        out.winding_o1 = w[1];
        for (cp, wk) in self.critical.iter().zip(&w[2..]) {
            if *wk != 0 {
                match cp.kind {
                    CriticalKind::Centre => out.centres_enclosed += 1,
                    CriticalKind::Saddle => out.saddles_enclosed += 1,
                }
            }
        }
        out.period = Some(walk.period);
        out.regime = self.regime_of(out);
    }

    fn regime_of(&self, c: &Classification) -> Regime {
        if c.winding_axis != 0 {
            return Regime::E1;
        }
        let clean = c.centres_enclosed == 0 && c.saddles_enclosed == 0;
        match (c.winding_o2.abs(), c.winding_o1.abs(), clean) {
            (1, 0, true) => Regime::O2,
            (0, 1, true) => Regime::O1,
            _ => Regime::Other,
        }
    }

    /// `1 / |dZ/dt|` for `S = L = 1`, from `|dZ/dt| = pi^2 |grad H| / (2 gamma (1 - gamma))`
    /// (the reduced flow is Hamiltonian in (X, Y); a test checks the constant against
    /// [`relative_velocity`]).
    fn inverse_speed(&self, x: f64, y: f64) -> f64 {
        let (gx, gy) = self.grad(x, y);
        2.0 * self.gamma * (1.0 - self.gamma) / (PI * PI * gx.hypot(gy))
    }

    /// Time to run along the level curve from `a` to `b` (a short piece): Simpson's rule in arc
    /// length with the midpoint projected onto the curve, and the arc length from the two
    /// half-chords Richardson-extrapolated against the chord (error O(ds^5)).
    fn segment_time(&self, h0: f64, a: (f64, f64), b: (f64, f64), inv_a: f64, inv_b: f64) -> f64 {
        let m = self
            .project(0.5 * (a.0 + b.0), 0.5 * (a.1 + b.1), h0)
            .unwrap_or((0.5 * (a.0 + b.0), 0.5 * (a.1 + b.1)));
        let chord = (b.0 - a.0).hypot(b.1 - a.1);
        let halves = (m.0 - a.0).hypot(m.1 - a.1) + (b.0 - m.0).hypot(b.1 - m.1);
        let arc = (4.0 * halves - chord) / 3.0;
        arc * (inv_a + 4.0 * self.inverse_speed(m.0, m.1) + inv_b) / 6.0
    }

    /// Newton steps along the gradient back onto `H = h0`.
    fn project(&self, mut xn: f64, mut yn: f64, h0: f64) -> Option<(f64, f64)> {
        for _ in 0..4 {
            let dh = self.h(xn, yn) - h0;
            if !dh.is_finite() {
                return None;
            }
            if dh.abs() <= 1e-14 * h0.abs().max(1.0) {
                break;
            }
            let (gx, gy) = self.grad(xn, yn);
            let g2 = gx * gx + gy * gy;
            xn -= dh * gx / g2;
            yn -= dh * gy / g2;
        }
        Some((xn, yn))
    }

    /// RK4 in arc length along the unit tangent, then Newton back onto `H = h0`.
    fn step(&self, x: f64, y: f64, ds: f64, h0: f64) -> Option<(f64, f64)> {
        let k1 = self.tangent(x, y)?;
        let k2 = self.tangent(x + 0.5 * ds * k1.0, y + 0.5 * ds * k1.1)?;
        let k3 = self.tangent(x + 0.5 * ds * k2.0, y + 0.5 * ds * k2.1)?;
        let k4 = self.tangent(x + ds * k3.0, y + ds * k3.1)?;
        let xn = x + ds * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0) / 6.0;
        let yn = y + ds * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1) / 6.0;
        self.project(xn, yn, h0)
    }
}

/// Labels `(x0, y0)` for `(gamma, P)` using the shared [`cached_classifier`].
pub fn classify(
    x0: f64,
    y0: f64,
    gamma: f64,
    impulse_p: f64,
) -> Result<Classification, RegimeError> {
    Ok(cached_classifier(gamma, impulse_p)?.classify(x0, y0))
}

/// Cached classifiers keyed by the bits of (gamma, P).
type CacheList = Vec<((u64, u64), Arc<RegimeClassifier>)>;

/// Most classifiers kept by [`cached_classifier`] (the protocol uses 8 values of P).
const CACHE_CAPACITY: usize = 64;

/// A process-wide classifier for `(gamma, P)`, built once (the critical-point scan costs ~2 ms;
/// one label ~0.3 ms). Thread-safe; the oldest entry is dropped when the cache is full.
pub fn cached_classifier(gamma: f64, impulse_p: f64) -> Result<Arc<RegimeClassifier>, RegimeError> {
    static CACHE: OnceLock<Mutex<CacheList>> = OnceLock::new();
    let key = (gamma.to_bits(), impulse_p.to_bits());
    let cache = CACHE.get_or_init(|| Mutex::new(Vec::new()));
    // A poisoned lock only means another thread panicked mid-insert; the list is still valid.
    if let Some(hit) = cache
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .iter()
        .find(|(k, _)| *k == key)
    {
        return Ok(hit.1.clone());
    }
    let built = Arc::new(RegimeClassifier::new(gamma, impulse_p)?);
    let mut list = cache.lock().unwrap_or_else(|e| e.into_inner());
    if list.len() >= CACHE_CAPACITY {
        list.remove(0);
    }
    list.push((key, built.clone()));
    Ok(built)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradient_matches_finite_differences() {
        let g = pair::GAMMA_RATIO;
        for &(x, y, p) in &[
            (0.3, 0.7, -0.803),
            (1.1, -2.0, -0.55),
            (-0.4, 25.0, 0.0),
            (0.9, -30.0, -0.9),
        ] {
            let (gx, gy) = reduced_gradient(x, y, g, p);
            let d = 1e-6;
            let fx = (reduced_hamiltonian(x + d, y, g, p) - reduced_hamiltonian(x - d, y, g, p))
                / (2.0 * d);
            let fy = (reduced_hamiltonian(x, y + d, g, p) - reduced_hamiltonian(x, y - d, g, p))
                / (2.0 * d);
            assert!(
                (gx - fx).abs() < 1e-7 && (gy - fy).abs() < 1e-7,
                "({x},{y}): {gx},{gy} vs {fx},{fy}"
            );
        }
    }

    #[test]
    fn relative_velocity_is_tangent_to_level_curves() {
        let g = pair::GAMMA_RATIO;
        for &(x, y, p) in &[(0.3, 0.7, -0.803), (1.1, -2.0, -0.55), (0.2, 3.0, 0.0)] {
            let (u, v) = relative_velocity(x, y, g, p);
            let (gx, gy) = reduced_gradient(x, y, g, p);
            let cos = (u * gx + v * gy) / (u.hypot(v) * gx.hypot(gy));
            assert!(cos.abs() < 1e-12, "{cos}");
            // The speed constant used for the relative period.
            let k = u.hypot(v) / gx.hypot(gy);
            assert!(
                (k - PI * PI / (2.0 * g * (1.0 - g))).abs() < 1e-10 * k,
                "{k}"
            );
        }
    }
}

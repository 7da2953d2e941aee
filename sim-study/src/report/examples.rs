//! The example wakes of the paper's figures 3, 5-8.

use std::f64::consts::FRAC_PI_2;

use classifier_core::WakeLabel;

use sim_physics::wake::regime::{Regime, RegimeClassifier, reduced_hamiltonian};
use sim_physics::wake::{StreetKind, WakeSpec};

/// Impulse of figures 5-8 (the paper: gamma = 3/7, P = -0.803).
pub const SIGNAL_IMPULSE: f64 = -0.803;
/// 2P strength S of the examples (middle of the protocol range [0.7, 0.9]).
pub const EXAMPLE_STRENGTH: f64 = 0.8;
/// |Gamma| of the 2S examples (figure 5: Gamma = +-0.4).
pub const EXAMPLE_GAMMA_2S: f64 = 0.4;

/// The regime a library label stands for.
pub fn regime_of(label: WakeLabel) -> Option<Regime> {
    match label {
        WakeLabel::E1 => Some(Regime::E1),
        WakeLabel::O1 => Some(Regime::O1),
        WakeLabel::O2 => Some(Regime::O2),
        _ => None,
    }
}

/// An initial separation `(X0, Y0)` of regime `regime` at impulse `p` (gamma = 3/7).
///
/// With `target_h` (the paper's H of figure 5) the point lies on that level curve if the level
/// has a curve of the wanted regime on the lines X = pi/2, 0 or +-pi/4; otherwise (or without a
/// target) it is the candidate of that regime on those lines whose H lies about 0.05 from the
/// nearest saddle level: a typical member of the regime, clear of the separatrices.
pub fn initial_separation(p: f64, regime: Regime, target_h: Option<f64>) -> Option<(f64, f64)> {
    let gamma = sim_physics::wake::pair::GAMMA_RATIO;
    let classifier = RegimeClassifier::new(gamma, p).ok()?;
    let saddles: Vec<f64> = classifier
        .critical_points()
        .iter()
        .filter(|c| matches!(c.kind, sim_physics::wake::CriticalKind::Saddle))
        .map(|c| c.h)
        .collect();
    let lines = [FRAC_PI_2, 0.0, FRAC_PI_2 / 2.0, -FRAC_PI_2 / 2.0];
    if let Some(target) = target_h {
        for &x in &lines {
            let f = |y: f64| reduced_hamiltonian(x, y, gamma, p) - target;
            let n = 1200;
            for i in 0..n {
                let (ya, yb) = (
                    -6.0 + 12.0 * i as f64 / n as f64,
                    -6.0 + 12.0 * (i + 1) as f64 / n as f64,
                );
                let (fa, fb) = (f(ya), f(yb));
                if !(fa.is_finite() && fb.is_finite()) || fa.signum() == fb.signum() {
                    continue;
                }
                let (mut lo, mut hi) = (ya, yb);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if f(mid).signum() == fa.signum() {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
                let y = 0.5 * (lo + hi);
                if classifier.classify(x, y).regime == regime {
                    return Some((x, y));
                }
            }
        }
    }
    let mut best: Option<(f64, (f64, f64))> = None;
    for &x in &lines {
        for i in 0..=240 {
            let y = -6.0 + 0.05 * i as f64;
            let c = classifier.classify(x, y);
            if c.regime != regime || c.period.is_none() {
                continue;
            }
            let d = saddles
                .iter()
                .map(|s| (c.h - s).abs())
                .fold(f64::INFINITY, f64::min);
            // A typical member: H a moderate distance (0.05) from the nearest separatrix level,
            // neither grazing a separatrix nor collapsed onto a singular point.
            let score = -(d.max(1e-12) / 0.05).ln().abs();
            if best.is_none_or(|(b, _)| score > b) {
                best = Some((score, (x, y)));
            }
        }
    }
    best.map(|(_, xy)| xy)
}

/// The example wake of each label (figure 5): 2S with |Gamma| = 0.4 and phase 0; 2P at
/// P = -0.803 on the paper's levels H = -0.2 (E1), 0.4 (O1), 0.13 (O2) where our normalization
/// of H has such a curve, else a typical member of the regime.
pub fn example_spec(label: WakeLabel, impulse_p: f64, paper_levels: bool) -> Option<WakeSpec> {
    let target = |h: f64| if paper_levels { Some(h) } else { None };
    let (regime, h) = match label {
        WakeLabel::Vk => return Some(WakeSpec::two_s(StreetKind::Vk, EXAMPLE_GAMMA_2S, 0.0)),
        WakeLabel::Rvk => return Some(WakeSpec::two_s(StreetKind::Rvk, EXAMPLE_GAMMA_2S, 0.0)),
        WakeLabel::E1 => (Regime::E1, target(-0.2)),
        WakeLabel::O1 => (Regime::O1, target(0.4)),
        WakeLabel::O2 => (Regime::O2, target(0.13)),
    };
    let (x0, y0) = initial_separation(impulse_p, regime, h)?;
    Some(WakeSpec::two_p(impulse_p, x0, y0, EXAMPLE_STRENGTH))
}

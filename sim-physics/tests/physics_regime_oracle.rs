//! An independent oracle for the 2P regime labels: follow the *physical* relative motion
//! dZ/dt (strip equations, S = L = 1) in time, in the unwrapped Z plane, and count windings about
//! every periodic image of the singular points and centres. The library's classifier instead
//! traces the level curve of H in arc length and counts windings in the zeta plane; the two must
//! agree on every point that is not within a whisker of a separatrix.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim_physics::wake::pair::{GAMMA_RATIO, IMPULSE_SET};
use sim_physics::wake::regime::{
    CriticalKind, Regime, RegimeClassifier, reduced_hamiltonian, relative_velocity, singular_points,
};
use std::f64::consts::{FRAC_PI_2, PI};

const G: f64 = GAMMA_RATIO;

/// Brute-force regime by time stepping; `None` if undecided within the time budget.
fn brute_force(x0: f64, y0: f64, p: f64, centres: &[(f64, f64)]) -> Option<Regime> {
    let sing = singular_points(G, p);
    let rk4 = |x: f64, y: f64, h: f64| {
        let f = |x, y| relative_velocity(x, y, G, p);
        let k1 = f(x, y);
        let k2 = f(x + 0.5 * h * k1.0, y + 0.5 * h * k1.1);
        let k3 = f(x + 0.5 * h * k2.0, y + 0.5 * h * k2.1);
        let k4 = f(x + h * k3.0, y + h * k3.1);
        (
            x + h * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0) / 6.0,
            y + h * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1) / 6.0,
        )
    };
    let images = |pt: (f64, f64)| (-4..=4).map(move |k| (pt.0 + k as f64 * PI, pt.1));
    let mut specials: Vec<(usize, (f64, f64))> = Vec::new();
    for (kind, pt) in [(0usize, sing[0]), (1, sing[1])] {
        specials.extend(images(pt).map(|q| (kind, q)));
    }
    for c in centres {
        specials.extend(images(*c).map(|q| (2, q)));
    }
    let mut angle = vec![0.0f64; specials.len()];
    let (mut x, mut y) = (x0, y0);
    let mut t = 0.0;
    let mut left = false;
    while t < 400.0 {
        let r = specials
            .iter()
            .filter(|s| s.0 < 2)
            .map(|s| (x - s.1.0).hypot(y - s.1.1))
            .fold(f64::INFINITY, f64::min);
        let (u, v) = relative_velocity(x, y, G, p);
        let speed = u.hypot(v).max(1e-12);
        let h = (0.01 * r.min(1.0) / speed).min(0.05);
        let (xn, yn) = rk4(x, y, h);
        for (a, s) in angle.iter_mut().zip(&specials) {
            let before = (y - s.1.1).atan2(x - s.1.0);
            let after = (yn - s.1.1).atan2(xn - s.1.0);
            let mut d = after - before;
            d -= 2.0 * PI * (d / (2.0 * PI)).round();
            *a += d;
        }
        t += h;
        if (xn - x0).abs() > 1.2 * PI {
            return Some(Regime::E1);
        }
        let dist = (xn - x0).hypot(yn - y0);
        let step = (xn - x).hypot(yn - y);
        if dist > 20.0 * step {
            left = true;
        }
        if left && dist < 2.0 * step {
            let wind = |kind: usize| -> i64 {
                let total: f64 = angle
                    .iter()
                    .zip(&specials)
                    .filter(|(_, s)| s.0 == kind)
                    .map(|(a, _)| *a)
                    .sum();
                (total / (2.0 * PI)).round() as i64
            };
            return Some(match (wind(0).abs(), wind(1).abs(), wind(2)) {
                (1, 0, 0) => Regime::O2,
                (0, 1, 0) => Regime::O1,
                _ => Regime::Other,
            });
        }
        x = xn;
        y = yn;
    }
    None
}

fn centres_of(classifier: &RegimeClassifier) -> Vec<(f64, f64)> {
    classifier
        .critical_points()
        .iter()
        .filter(|c| c.kind == CriticalKind::Centre)
        .map(|c| (c.x, c.y))
        .collect()
}

/// The dataset's labels come from rejection sampling with the library's regime classifier; this
/// checks the labelled 2P draws of a protocol seed against the independent time-stepping oracle.
#[test]
fn protocol_draw_labels_agree_with_brute_force_time_stepping() {
    use sim_physics::dataset::protocol_draws;
    use sim_physics::wake::WakeSpec;
    let mut compared = 0;
    for draw in protocol_draws(12, 31) {
        let WakeSpec::TwoP {
            impulse_p, x0, y0, ..
        } = draw.spec
        else {
            continue;
        };
        let classifier = RegimeClassifier::new(G, impulse_p).unwrap();
        let Some(oracle) = brute_force(x0, y0, impulse_p, &centres_of(&classifier)) else {
            continue;
        };
        let expected = match draw.label {
            classifier_core::WakeLabel::E1 => Regime::E1,
            classifier_core::WakeLabel::O1 => Regime::O1,
            classifier_core::WakeLabel::O2 => Regime::O2,
            other => panic!("2P draw labelled {other}"),
        };
        assert_eq!(oracle, expected, "draw {}: {:?}", draw.id, draw.spec);
        compared += 1;
    }
    assert!(
        compared >= 30,
        "only {compared} of 36 2P draws decided by the oracle"
    );
}

#[test]
fn classifier_agrees_with_brute_force_time_stepping() {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let mut compared = 0;
    let mut per_regime = std::collections::HashMap::new();
    while compared < 120 {
        let p = IMPULSE_SET[rng.random_range(0..IMPULSE_SET.len())];
        let x0 = FRAC_PI_2 - PI * rng.random::<f64>();
        let y0 = -6.0 + 12.0 * rng.random::<f64>();
        let classifier = RegimeClassifier::new(G, p).unwrap();
        let h0 = reduced_hamiltonian(x0, y0, G, p);
        let near_separatrix = classifier
            .critical_points()
            .iter()
            .any(|c| c.kind == CriticalKind::Saddle && (c.h - h0).abs() < 1e-3);
        let sing = singular_points(G, p);
        let near_singular = [sing[0], sing[1]].iter().any(|s| {
            let dx = x0 - s.0 - PI * ((x0 - s.0) / PI).round();
            dx.hypot(y0 - s.1) < 0.15
        });
        if near_separatrix || near_singular {
            continue;
        }
        let Some(oracle) = brute_force(x0, y0, p, &centres_of(&classifier)) else {
            continue;
        };
        let ours = classifier.classify(x0, y0);
        assert_eq!(ours.regime, oracle, "({x0}, {y0}, P = {p}): {ours:?}");
        compared += 1;
        *per_regime.entry(oracle).or_insert(0) += 1;
    }
    for r in [Regime::E1, Regime::O1, Regime::O2, Regime::Other] {
        assert!(
            per_regime.get(&r).copied().unwrap_or(0) >= 3,
            "{r:?} under-sampled: {per_regime:?}"
        );
    }
}

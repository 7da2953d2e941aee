//! Physics oracles for the simulator: analytic 2S drift, conservation laws of the 2P
//! strip, the reduced Hamiltonian and its critical points (conventions §6 values), the topological
//! regime labels, the panel body against XFOIL, and the sensor functional against a direct solve.
//!
//! Every test compares against an independent oracle with a stated tolerance; randomness is
//! seeded (ChaCha8), so a failure reproduces exactly.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim_physics::body::{PanelBody, Side, panels::dot};
use sim_physics::signal::{
    ENERGY_TOLERANCE, SensorConfig, SensorModel, integrate_two_p, wake_velocity,
};
use sim_physics::wake::pair::{self, GAMMA_RATIO, IMPULSE_SET};
use sim_physics::wake::regime::{self, CriticalKind, Regime, RegimeClassifier};
use sim_physics::wake::street::{self, StreetKind};
use sim_physics::wake::strip::{self, Vortex};
use sim_physics::wake::{C64, WakeSpec};
use std::f64::consts::{FRAC_PI_2, PI};

const G: f64 = GAMMA_RATIO;

// ---------------------------------------------------------------- 2S streets

#[test]
fn street_translates_rigidly_at_the_analytic_drift() {
    for (kind, sign) in [(StreetKind::Vk, -1.0), (StreetKind::Rvk, 1.0)] {
        for &(gamma_abs, l) in &[(0.3, 1.0), (0.5, 1.0), (0.4, 1.7)] {
            let b = street::row_spacing(l);
            assert!((b - 0.2805 * l).abs() < 1e-4 * l);
            let expected = sign * gamma_abs / (2.0 * l) * (PI * b / l).tanh();
            assert!((street::drift_speed(kind, gamma_abs, l) - expected).abs() < 1e-15);
            // Integrate the general strip (fluid frame) and measure the translation.
            let mut v = street::street_vortices(kind, gamma_abs, 0.0, 0.2 * l, l, 0.0);
            let start = v;
            let (h, steps) = (0.01, 4096);
            for _ in 0..steps {
                strip::rk4_step(&mut v, l, h);
            }
            let t = h * steps as f64;
            for a in 0..2 {
                let d = v[a].z - start[a].z;
                assert!(
                    (d.re / t - expected).abs() < 1e-10,
                    "{kind:?} drift {} vs {expected}",
                    d.re / t
                );
                assert!(d.im.abs() < 1e-10, "{kind:?} moved vertically by {}", d.im);
            }
            // The analytic body-frame street equals the integrated one plus U_inf t.
            let exact = street::street_vortices(kind, gamma_abs, 0.0, 0.2 * l, l, t);
            for a in 0..2 {
                assert!((exact[a].z - (v[a].z + C64::new(t, 0.0))).norm() < 1e-9);
            }
        }
    }
    // vK: near row clockwise; drifts upstream.
    let v = street::street_vortices(StreetKind::Vk, 0.4, 0.0, 0.2, 1.0, 0.0);
    assert!(v[0].gamma < 0.0 && v[1].gamma > 0.0 && v[0].z.im == -0.2);
    assert!(street::drift_speed(StreetKind::Vk, 0.4, 1.0) < 0.0);
}

// ---------------------------------------------------------------- 2P conservation

/// Initial separations in E1, O1, O2 and other regimes at P = -0.803 and -0.55.
const REGIME_POINTS: [(f64, f64, f64, Regime); 6] = [
    (0.2, 0.3, -0.803, Regime::O2),
    (FRAC_PI_2, 3.0, -0.803, Regime::O1),
    (0.0, -4.0, -0.803, Regime::E1),
    (FRAC_PI_2, -1.5, -0.803, Regime::Other),
    (0.6, 1.0, -0.55, Regime::O2),
    (0.5, -4.0, -0.55, Regime::E1),
];

#[test]
fn full_strip_conserves_energy_impulse_and_glide_symmetry() {
    let (l, s) = (1.0, 0.8);
    for &(x0, y0, p, regime) in &REGIME_POINTS {
        // The full 4-vortex strip, no symmetry imposed: 4096 samples, 4 RK4 sub-steps each.
        let mut v = pair::base_vortices(G, p, x0, y0, s, l);
        let h0 = strip::hamiltonian(&v, l);
        let i0 = strip::impulse(&v);
        let scale = h0.abs().max(s * s / (2.0 * PI));
        let mut worst_h: f64 = 0.0;
        let mut worst_glide: f64 = 0.0;
        let mut glide_quarter: f64 = 0.0;
        let mut quarter_full = v;
        let mut worst_impulse: f64 = 0.0;
        for i in 0..4095 {
            for _ in 0..4 {
                strip::rk4_step(&mut v, l, 0.0025);
            }
            worst_h = worst_h.max((strip::hamiltonian(&v, l) - h0).abs() / scale);
            worst_impulse = worst_impulse.max((strip::impulse(&v) - i0).norm() / i0.norm().max(s));
            let g3 = v[2].z - (v[0].z.conj() - l / 2.0);
            let g4 = v[3].z - (v[1].z.conj() + l / 2.0);
            worst_glide = worst_glide.max(g3.norm()).max(g4.norm());
            if i < 1024 {
                glide_quarter = worst_glide;
            }
            if i == 1022 {
                quarter_full = v;
            }
        }
        assert!(
            worst_h < 1e-8,
            "{regime:?} ({x0},{y0},{p}): energy drift {worst_h:e}"
        );
        assert!(
            worst_impulse < 1e-8,
            "{regime:?}: impulse drift {worst_impulse:e}"
        );
        // The glide-symmetric O2 motion is transversally unstable in the full 4-vortex strip:
        // rounding errors grow ~45-fold every 5 time units (measured), so over the whole window
        // the symmetry holds only to ~1e-2, while E1, O1 and other keep it to ~1e-13. The
        // production integrator imposes the symmetry (conventions §6 defines the wake by it).
        if regime == Regime::O2 {
            assert!(
                glide_quarter < 1e-9,
                "O2: glide broken early: {glide_quarter:e}"
            );
            assert!(
                worst_glide > 1e3 * glide_quarter,
                "O2 symmetry expected to be unstable"
            );
        } else {
            assert!(
                worst_glide < 1e-9,
                "{regime:?}: glide broken by {worst_glide:e}"
            );
        }
        // The production integrator (glide-reduced, adaptive) agrees and reports its drift.
        let run = integrate_two_p(G, p, x0, y0, s, l, 0.0, 0.01, 4096).expect("integrates");
        let quarter_state = run.states[1023];
        assert!(
            run.drift < ENERGY_TOLERANCE,
            "{regime:?}: reported drift {:e}",
            run.drift
        );
        let last = if regime == Regime::O2 {
            quarter_state
        } else {
            run.states[4095]
        };
        let v = if regime == Regime::O2 {
            quarter_full
        } else {
            v
        };
        assert!((last[0] - v[0].z).norm() < 1e-7 && (last[1] - v[1].z).norm() < 1e-7);
        let p_end = pair::impulse_of(last[0], last[1], G, l);
        assert!((p_end - p).abs() < 1e-9, "impulse P {p} -> {p_end}");
    }
}

// ---------------------------------------------------------------- reduced Hamiltonian

#[test]
fn reduced_hamiltonian_equals_the_strip_hamiltonian() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..2000 {
        let p = IMPULSE_SET[rng.random_range(0..IMPULSE_SET.len())];
        let x = FRAC_PI_2 - PI * rng.random::<f64>();
        let y = -6.0 + 12.0 * rng.random::<f64>();
        let reduced = regime::reduced_hamiltonian(x, y, G, p);
        let full = strip::hamiltonian(&pair::base_vortices(G, p, x, y, 1.0, 1.0), 1.0);
        assert!(
            (reduced - full).abs() < 1e-12 * full.abs().max(1.0),
            "({x},{y},{p}): {reduced} vs {full}"
        );
    }
}

#[test]
fn critical_points_match_the_spec() {
    let check = |p: f64, expected: &[(f64, f64, CriticalKind)]| {
        let found = regime::critical_points(G, p).expect("valid gamma, P");
        assert_eq!(found.len(), expected.len(), "P = {p}: {found:?}");
        for &(x, y, kind) in expected {
            let hit = found
                .iter()
                .find(|c| (c.x - x).abs() < 1e-12 && (c.y - y).abs() < 5e-4)
                .unwrap_or_else(|| {
                    panic!("P = {p}: no critical point near ({x}, {y}) in {found:?}")
                });
            assert_eq!(hit.kind, kind, "P = {p}, ({x}, {y})");
            let (gx, gy) = regime::reduced_gradient(hit.x, hit.y, G, p);
            assert!(gx.abs() < 1e-10 && gy.abs() < 1e-10);
        }
    };
    use CriticalKind::{Centre, Saddle};
    check(-0.55, &[(0.0, -2.205, Saddle), (0.0, 3.926, Saddle)]);
    check(
        -0.803,
        &[
            (0.0, -2.329, Saddle),
            (0.0, 5.624, Saddle),
            (FRAC_PI_2, -0.256, Saddle),
            (FRAC_PI_2, -1.695, Centre),
        ],
    );
    let centres = |p: f64| {
        regime::critical_points(G, p)
            .unwrap()
            .iter()
            .filter(|c| c.kind == CriticalKind::Centre)
            .count()
    };
    assert_eq!(centres(-0.605), 0);
    assert_eq!(centres(-0.71), 1);
}

// ---------------------------------------------------------------- regime labels

#[test]
fn regime_labels_deep_inside_each_class() {
    for &(x0, y0, p, regime) in &REGIME_POINTS {
        let c = regime::classify(x0, y0, G, p).unwrap();
        assert_eq!(c.regime, regime, "({x0}, {y0}, P = {p}): {c:?}");
    }
    // Periodicity in X and the winding counts behind the labels.
    let c = regime::classify(0.2 + PI, 0.3, G, -0.803).unwrap();
    assert_eq!(
        (c.regime, c.winding_o2.abs(), c.winding_axis),
        (Regime::O2, 1, 0)
    );
    let c = regime::classify(0.0, -4.0, G, -0.803).unwrap();
    assert_eq!(c.winding_axis.abs(), 1);
    let c = regime::classify(FRAC_PI_2, -1.5, G, -0.803).unwrap();
    assert_eq!(c.centres_enclosed, 1, "closed around the elliptic centre");
    // Singular and critical points themselves are not a regime.
    assert_eq!(
        regime::classify(0.0, 0.0, G, -0.803).unwrap().regime,
        Regime::Other
    );
    assert_eq!(
        regime::classify(FRAC_PI_2, -0.2561481649253371, G, -0.803)
            .unwrap()
            .regime,
        Regime::Other
    );
    // WakeSpec carries the same truth.
    assert_eq!(
        WakeSpec::two_p(-0.803, 0.2, 0.3, 0.8).truth_label(),
        Some(classifier_core::WakeLabel::O2)
    );
    assert_eq!(
        WakeSpec::two_p(-0.803, FRAC_PI_2, -1.5, 0.8).truth_label(),
        None
    );
}

#[test]
fn labels_are_invariant_along_trajectories() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut seen = std::collections::HashMap::new();
    let mut tested = 0;
    while tested < 40 {
        let p = IMPULSE_SET[rng.random_range(0..IMPULSE_SET.len())];
        let x0 = FRAC_PI_2 - PI * rng.random::<f64>();
        let y0 = -6.0 + 12.0 * rng.random::<f64>();
        let classifier = RegimeClassifier::new(G, p).unwrap();
        let c0 = classifier.classify(x0, y0);
        // Stay off separatrices (where the label is not robust by definition) and off the
        // fastest close pairs (to keep the test quick).
        let near_sep = classifier
            .critical_points()
            .iter()
            .any(|cp| cp.kind == CriticalKind::Saddle && (cp.h - c0.h).abs() < 1e-4);
        if near_sep || x0.hypot(y0) < 0.3 {
            continue;
        }
        tested += 1;
        *seen.entry(c0.regime).or_insert(0) += 1;
        let run = integrate_two_p(G, p, x0, y0, 0.8, 1.0, 0.0, 0.01, 4096).unwrap();
        for i in [700, 2100, 4095] {
            let [z1, z2] = run.states[i];
            let (x, y) = pair::separation(z1, z2, 1.0);
            let x = x - PI * (x / PI).round();
            let c = classifier.classify(x, y);
            assert_eq!(
                c.regime, c0.regime,
                "({x0},{y0},P={p}) at sample {i}: ({x},{y}) {c:?} vs {c0:?}"
            );
            assert!((c.h - c0.h).abs() < 1e-9);
        }
    }
    for r in [Regime::E1, Regime::O1, Regime::O2] {
        assert!(
            seen.get(&r).copied().unwrap_or(0) > 0,
            "no {r:?} among {seen:?}"
        );
    }
}

#[test]
fn relative_period_returns_the_separation() {
    for &(x0, y0, p, _) in &REGIME_POINTS[..3] {
        let c = regime::classify(x0, y0, G, p).unwrap();
        let period = c.period.expect("closed traverse");
        // With S = L = 1 the separation must come back (X modulo pi) after one period
        // (1e-4 in Z is a relative period error of ~1e-5).
        let n = 20_000;
        let mut z = pair::base_positions(G, p, x0, y0, 1.0);
        for _ in 0..n {
            pair::glide_rk4_step(&mut z, G, 1.0, 1.0, period / n as f64);
        }
        let (x, y) = pair::separation(z[0], z[1], 1.0);
        let dx = x - x0 - PI * ((x - x0) / PI).round();
        assert!(
            dx.hypot(y - y0) < 1e-4,
            "({x0},{y0}): after T = {period}: ({x},{y})"
        );
    }
}

// ---------------------------------------------------------------- body

fn xfoil_speed(x: f64) -> f64 {
    // Rows run TE -> upper -> LE -> lower -> TE; alpha = 0 is symmetric, use the lower half.
    let rows: Vec<(f64, f64)> = include_str!("physics_data/xfoil_naca0020_alfa0_cp.txt")
        .lines()
        .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let mut it = l.split_whitespace().map(|v| v.parse::<f64>().unwrap());
            (it.next().unwrap(), it.next().unwrap())
        })
        .collect();
    let le = rows
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.0.total_cmp(&b.1.0))
        .unwrap()
        .0;
    let lower = &rows[le..];
    let k = lower
        .windows(2)
        .position(|w| w[0].0 <= x && x <= w[1].0)
        .expect("x inside");
    let ((xa, ca), (xb, cb)) = (lower[k], lower[k + 1]);
    let cp = ca + (cb - ca) * (x - xa) / (xb - xa);
    (1.0 - cp).sqrt()
}

#[test]
fn body_satisfies_no_penetration_symmetry_and_zero_circulation() {
    let body = PanelBody::naca(0.20, 40).unwrap();
    let n = body.panel_count();
    let wake = pair::base_vortices(G, -0.803, 0.3, 0.5, 0.8, 1.0).map(|v| Vortex {
        z: v.z + C64::new(0.4, -1.2),
        gamma: v.gamma,
    });
    for (alpha, with_wake) in [(0.0, false), (5f64.to_radians(), false), (0.0, true)] {
        let onset: Vec<C64> = body
            .geometry()
            .panels
            .iter()
            .map(|p| {
                let w = if with_wake {
                    wake_velocity(p.collocation, &wake, 1.0, 1e-3)
                } else {
                    C64::new(0.0, 0.0)
                };
                C64::from_polar(1.0, alpha) + w
            })
            .collect();
        let g = body.strengths(&onset);
        for (c, &onset_c) in onset.iter().enumerate() {
            let mut u = onset_c;
            for (p, gp) in g.iter().enumerate() {
                u += body.influence(c, p) * *gp;
            }
            let residual = dot(u, body.geometry().panels[c].normal);
            assert!(
                residual.abs() < 1e-12,
                "alpha {alpha}, wake {with_wake}: residual {residual:e} at {c}"
            );
        }
    }
    let g = body.strengths(&body.freestream(0.0));
    assert!(
        g.iter().sum::<f64>().abs() < 1e-12,
        "circulation at alpha = 0"
    );
    // Lift at 5 degrees: positive counter-clockwise panel circulation sums to a clockwise
    // (negative) bound circulation for lift upward.
    let g5: f64 = body
        .strengths(&body.freestream(5f64.to_radians()))
        .iter()
        .sum();
    assert!(g5 < -0.1, "bound circulation at 5 degrees {g5}");
    // Panel p on the lower side mirrors panel P - 1 - p on the upper side.
    let u = body.freestream_surface_speed(0.0);
    for p in 0..n / 2 {
        let (a, b) = (
            &body.geometry().panels[p],
            &body.geometry().panels[n - 1 - p],
        );
        assert_eq!((a.side, b.side), (Side::Lower, Side::Upper));
        assert!((a.collocation - b.collocation.conj()).norm() < 1e-15);
        assert!((u[p] - u[n - 1 - p]).abs() < 1e-12);
        assert!((g[p] + g[n - 1 - p]).abs() < 1e-12);
        assert_eq!(a.sheet_sign().round(), 1.0);
        assert_eq!(b.sheet_sign().round(), -1.0);
    }
}

#[test]
fn surface_speed_converges_to_xfoil() {
    let mut errors = Vec::new();
    for panels in [20, 40, 80, 160, 320] {
        let body = PanelBody::naca(0.20, panels).unwrap();
        let s = body.sensor_panel(0.48, Side::Lower);
        let x = body.geometry().panels[s].collocation.re;
        let u = body.freestream_surface_speed(0.0)[s];
        let rel = (u / xfoil_speed(x) - 1.0).abs();
        errors.push((panels, rel));
        assert!(
            (u - 1.18).abs() < 0.03,
            "P = {panels}: Ue/V = {u} at x/c = {x}"
        );
    }
    let err = |p: usize| errors.iter().find(|e| e.0 == p).unwrap().1;
    assert!(err(40) < 0.02, "{errors:?}");
    assert!(err(160) < 0.005, "{errors:?}");
    assert!(
        err(320) < err(160) && err(160) < err(40) && err(40) < err(20),
        "not convergent: {errors:?}"
    );
}

// ---------------------------------------------------------------- sensor signal

#[test]
fn wake_kernel_is_the_periodic_row_velocity() {
    let l = 1.3;
    let v = [
        Vortex {
            z: C64::new(0.2, -0.7),
            gamma: 0.6,
        },
        Vortex {
            z: C64::new(0.9, -1.1),
            gamma: -0.35,
        },
    ];
    for at in [C64::new(0.5, 0.05), C64::new(-0.3, -0.1)] {
        let w = wake_velocity(at, &v, l, 0.0);
        // u - i v = 1/(2 L i) sum Gamma cot(pi (z - z_a) / L).
        let mut s = C64::new(0.0, 0.0);
        for vv in &v {
            s += strip::cot((at - vv.z) * (PI / l)) * vv.gamma;
        }
        let oracle = (s / C64::new(0.0, 2.0 * l)).conj();
        assert!((w - oracle).norm() < 1e-13, "{w} vs {oracle}");
    }
}

#[test]
fn u_prime_is_zero_without_wake_and_linear_in_strengths() {
    for (sensor_x, side) in [
        (0.5, Side::Lower),
        (0.2, Side::Lower),
        (0.0, Side::Lower),
        (0.5, Side::Upper),
    ] {
        let model = SensorModel::new(&SensorConfig {
            sensor_x,
            side,
            ..SensorConfig::default()
        })
        .unwrap();
        assert_eq!(model.u_prime(&[]), 0.0);
        assert!(model.u_prime_direct(&[]).abs() < 1e-14);
        let a = pair::base_vortices(G, -0.71, 0.4, 1.0, 0.8, 1.0).map(|v| Vortex {
            z: v.z - C64::new(0.0, 0.75),
            ..v
        });
        let b = street::street_vortices(StreetKind::Vk, 0.4, 0.3, 0.2, 1.0, 0.0);
        let (ua, ub) = (model.u_prime(&a), model.u_prime(&b));
        let both: Vec<Vortex> = a.iter().chain(b.iter()).copied().collect();
        assert!((model.u_prime(&both) - (ua + ub)).abs() < 1e-13 * (ua.abs() + ub.abs()).max(1.0));
        let scaled = a.map(|v| Vortex {
            gamma: 2.5 * v.gamma,
            ..v
        });
        assert!((model.u_prime(&scaled) - 2.5 * ua).abs() < 1e-13 * ua.abs().max(1.0));
        assert!(
            ua.abs() > 1e-3 && ub.abs() > 1e-3,
            "the wake must be felt: {ua} {ub}"
        );
    }
}

#[test]
fn precomputed_functional_equals_a_direct_panel_solve() {
    for (sensor_x, side) in [
        (0.5, Side::Lower),
        (0.2, Side::Lower),
        (0.0, Side::Lower),
        (0.5, Side::Upper),
    ] {
        let config = SensorConfig {
            samples: 300,
            sensor_x,
            side,
            ..SensorConfig::default()
        };
        let model = SensorModel::new(&config).unwrap();
        for spec in [
            WakeSpec::two_s(StreetKind::Vk, 0.4, 0.1),
            WakeSpec::two_s(StreetKind::Rvk, 0.35, 0.7),
            WakeSpec::two_p(-0.803, 0.2, 0.3, 0.8),
            WakeSpec::two_p(-0.55, 0.5, -4.0, 0.75),
        ] {
            let rec = model.simulate_recorded(&spec, 3.0).unwrap();
            for i in 0..config.samples {
                let v: Vec<Vortex> = rec
                    .trajectory
                    .at(i)
                    .iter()
                    .zip(&rec.trajectory.strengths)
                    .map(|(z, g)| Vortex { z: *z, gamma: *g })
                    .collect();
                let direct = model.u_prime_direct(&v);
                let fast = rec.signal.samples[i];
                assert!(
                    (fast - direct).abs() < 1e-12,
                    "{spec:?} sample {i}: {fast} vs {direct}"
                );
            }
        }
    }
}

#[test]
fn placement_puts_the_highest_vortex_at_minus_h() {
    let model = SensorModel::new(&SensorConfig {
        samples: 2000,
        ..SensorConfig::default()
    })
    .unwrap();
    for spec in [
        WakeSpec::two_p(-0.803, 0.2, 0.3, 0.8),
        WakeSpec::two_p(-0.803, FRAC_PI_2, 3.0, 0.8),
        WakeSpec::two_s(StreetKind::Vk, 0.4, 0.0),
    ] {
        let rec = model.simulate_recorded(&spec, 7.5).unwrap();
        let top = rec
            .trajectory
            .positions
            .iter()
            .map(|z| z.im)
            .fold(f64::MIN, f64::max);
        assert!(
            (top + 0.2).abs() < 1e-12,
            "{spec:?}: highest vortex at {top}"
        );
        assert_eq!(rec.trajectory.len(), 2000);
        assert_eq!(rec.signal.to_f32().len(), 2000);
    }
    // One trajectory serves every sensor position.
    let other = SensorModel::new(&SensorConfig {
        samples: 2000,
        sensor_x: 0.2,
        ..SensorConfig::default()
    })
    .unwrap();
    let spec = WakeSpec::two_p(-0.71, 0.9, -2.0, 0.8);
    let rec = model.simulate_recorded(&spec, 3.0).unwrap();
    assert_eq!(
        other.u_prime_series(&rec.trajectory),
        other.simulate(&spec, 3.0).unwrap().samples
    );
    assert_eq!(model.u_prime_series(&rec.trajectory), rec.signal.samples);
    // 2P: vortex 2 starts at x = 0 at the start of the warm-up; body-frame x grows with U_inf.
    let rec = model
        .simulate_recorded(&WakeSpec::two_p(-0.803, FRAC_PI_2, 3.0, 0.8), 0.0)
        .unwrap();
    assert!(rec.trajectory.at(0)[1].re.abs() < 1e-15);
}

#[test]
fn simulation_is_deterministic_and_rejects_bad_input() {
    let model = SensorModel::new(&SensorConfig {
        samples: 500,
        ..SensorConfig::default()
    })
    .unwrap();
    let spec = WakeSpec::two_p(-0.9, 0.7, 2.0, 0.85);
    let a = model.simulate(&spec, 4.2).unwrap();
    let b = model.simulate(&spec, 4.2).unwrap();
    assert_eq!(
        a.samples.iter().map(|u| u.to_bits()).collect::<Vec<_>>(),
        b.samples.iter().map(|u| u.to_bits()).collect::<Vec<_>>()
    );
    assert!(
        model
            .simulate(&WakeSpec::two_p(f64::NAN, 0.0, 1.0, 0.8), 0.0)
            .is_err()
    );
    assert!(
        model
            .simulate(&WakeSpec::two_p(-0.5, 0.0, 1.0, f64::INFINITY), 0.0)
            .is_err()
    );
    assert!(model.simulate(&spec, -1.0).is_err());
    // An absurd warm-up fails fast with a clear error instead of running for hours.
    assert_eq!(
        model.simulate(&spec, 1e300),
        Err(sim_physics::signal::SignalError::StepBudget)
    );
    // Vortices 1 and 2 meet at X = Y = 0, vortices 1 and 4 at (pi/2, -P/(1 - 2 gamma)): refused
    // at once, where the integration used to run its whole budget on NaN states.
    use sim_physics::signal::SignalError;
    let p = -0.55;
    let meets_4 = -p / (1.0 - 2.0 * 3.0 / 7.0);
    for (x0, y0) in [
        (0.0, 0.0),
        (std::f64::consts::PI, 0.0),
        (std::f64::consts::FRAC_PI_2, meets_4),
    ] {
        assert_eq!(
            model.simulate(&WakeSpec::two_p(p, x0, y0, 1.0), 0.0),
            Err(SignalError::VorticesMeet),
            "({x0}, {y0})"
        );
    }
    // A pair so close that its first sub-step already predicts more than the budget.
    assert_eq!(
        model.simulate(&WakeSpec::two_p(p, 1e-5, 0.0, 1.0), 0.0),
        Err(SignalError::StepBudget)
    );
    assert!(
        model
            .simulate(&WakeSpec::two_s(StreetKind::Vk, 0.0, 0.0), 0.0)
            .is_err()
    );
    assert!(
        SensorModel::new(&SensorConfig {
            samples: 0,
            ..SensorConfig::default()
        })
        .is_err()
    );
    assert!(
        SensorModel::new(&SensorConfig {
            panels: 41,
            ..SensorConfig::default()
        })
        .is_err()
    );
    assert!(
        SensorModel::new(&SensorConfig {
            dt: f64::NAN,
            ..SensorConfig::default()
        })
        .is_err()
    );
}

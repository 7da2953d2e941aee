//! Oracles for the array physics (conventions §10): side and yaw, velocity and canal-pressure
//! channels, the exact time derivative of the potential, the far-field decay.
//!
//! The independent paths: the yawed strip evaluated directly in the body frame with the complex
//! cotangent of the rotated period (no wake-frame trigonometry), panel strengths by direct LU
//! solves (no adjoint functional), the surface path of each canal re-derived by sorting the
//! collocation points by x, and dPhi/dt by central differences of directly solved potentials.

use sim_physics::array::envelope::{ArrayDataset, array_draws};
use sim_physics::array::{ArrayModel, Channel, ChannelList, Geometry, WakeSide};
use sim_physics::body::{PanelBody, Side};
use sim_physics::dataset::Dataset;
use sim_physics::signal::{SensorConfig, SensorModel, wake_velocity, walk_wake};
use sim_physics::wake::pair::{self, GAMMA_RATIO};
use sim_physics::wake::street::{self, StreetKind};
use sim_physics::wake::strip::{Vortex, cot};
use sim_physics::wake::{C64, WakeSpec};
use std::f64::consts::PI;

fn lateral_line() -> ChannelList {
    ChannelList::lateral_line()
}

/// Lateral line plus channels at the nose and the tail and a reversed canal.
fn wide_list() -> ChannelList {
    ChannelList::parse("lateral-line")
        .map(|mut l| {
            let extra =
                ChannelList::parse("u:0:lower,u:0.97:upper,p:0.9:0.05:lower,p:0.02:0.95:upper")
                    .unwrap();
            l.names.extend(extra.names);
            l.channels.extend(extra.channels);
            l
        })
        .unwrap()
}

/// A 2S street at window time t, its own frame: vortices and velocities.
fn street_at(kind: StreetKind, gamma: f64, phase: f64, h: f64, t: f64) -> (Vec<Vortex>, Vec<C64>) {
    let v = street::street_vortices(kind, gamma, phase, h, 1.0, t);
    let u = C64::new(1.0 + street::drift_speed(kind, gamma, 1.0), 0.0);
    (v.to_vec(), vec![u; 2])
}

/// A 2P strip (fluid-frame state z) shifted by `offset`: vortices and body-frame velocities.
fn pair_at(z: [C64; 2], s: f64, offset: C64) -> (Vec<Vortex>, Vec<C64>) {
    let mut v = pair::vortices_of(z, GAMMA_RATIO, s, 1.0);
    v.iter_mut().for_each(|v| v.z += offset);
    let (w1, w2) = pair::glide_velocity(z[0], z[1], GAMMA_RATIO, s, 1.0);
    let one = C64::new(1.0, 0.0);
    (
        v.to_vec(),
        vec![one + w1, one + w2, one + w1.conj(), one + w2.conj()],
    )
}

/// A 2P state whose highest vortex is `h` below the chord line.
fn pair_state(h: f64) -> ([C64; 2], C64) {
    let z = pair::base_positions(GAMMA_RATIO, -0.803, 0.3, 0.5, 1.0);
    let top = z[0].im.abs().max(z[1].im.abs());
    (z, C64::new(0.37, -h - top))
}

/// Wake velocity and its rate in the body frame by the complex cotangent of the rotated strip
/// (period vector L e^{i beta}), epsilon = 0: `conj(w) = sum Gamma / (2 i Lambda) cot(pi (z - z_v) / Lambda)`.
fn body_frame_wake(g: &Geometry, v: &[Vortex], vel: &[C64], at: C64) -> (C64, C64) {
    let rot = g.rotation();
    let lambda = rot; // L = 1
    let i2 = C64::new(0.0, 2.0);
    let (mut w, mut dw) = (C64::new(0.0, 0.0), C64::new(0.0, 0.0));
    for (vortex, u) in v.iter().zip(vel) {
        let zb = g.to_body(vortex.z);
        let gamma = g.mirror_gamma(vortex.gamma);
        let ub = rot * g.mirror(*u);
        let arg = (at - zb) * PI / lambda;
        w += cot(arg) * gamma / (i2 * lambda);
        let s = arg.sin();
        dw += ub * gamma * PI / (i2 * lambda * lambda * s * s);
    }
    (w.conj(), dw.conj())
}

/// Collocation panels of a side sorted from the leading edge (by x).
fn side_path(body: &PanelBody, side: Side) -> Vec<usize> {
    let panels = &body.geometry().panels;
    let mut idx: Vec<usize> = (0..panels.len())
        .filter(|&p| panels[p].side == side)
        .collect();
    idx.sort_by(|&a, &b| {
        panels[a]
            .collocation
            .re
            .total_cmp(&panels[b].collocation.re)
    });
    idx
}

/// The nearest collocation point to x on a side (ties: the lower index).
fn nearest(body: &PanelBody, x: f64, side: Side) -> usize {
    let panels = &body.geometry().panels;
    (0..panels.len())
        .filter(|&p| panels[p].side == side)
        .min_by(|&a, &b| {
            (panels[a].collocation.re - x)
                .abs()
                .total_cmp(&(panels[b].collocation.re - x).abs())
                .then(a.cmp(&b))
        })
        .unwrap()
}

/// Trapezoid `Phi(j) - Phi(i)` of a surface speed along the side.
fn potential(body: &PanelBody, speed: &[f64], i: usize, j: usize) -> f64 {
    let side = body.geometry().panels[i].side;
    let path = side_path(body, side);
    let (a, b) = (
        path.iter().position(|&p| p == i).unwrap(),
        path.iter().position(|&p| p == j).unwrap(),
    );
    let (lo, hi, sign) = if a < b { (a, b, 1.0) } else { (b, a, -1.0) };
    let c = |p: usize| body.geometry().panels[p].collocation;
    (lo..hi)
        .map(|k| {
            let (p, q) = (path[k], path[k + 1]);
            0.5 * (speed[p] + speed[q]) * (c(q) - c(p)).norm()
        })
        .sum::<f64>()
        * sign
}

/// Channels from a full speed, its rate and the freestream speed (unsteady Bernoulli).
fn channels_from(
    body: &PanelBody,
    list: &ChannelList,
    u: &[f64],
    du_phi: &dyn Fn(usize, usize) -> f64,
    fs: &[f64],
) -> Vec<f64> {
    list.channels
        .iter()
        .map(|ch| match *ch {
            Channel::Velocity { x, side } => {
                let p = nearest(body, x, side);
                u[p] - fs[p]
            }
            Channel::Pressure { x1, x2, side } => {
                let (i, j) = (nearest(body, x1, side), nearest(body, x2, side));
                let dp = -(du_phi(i, j) + 0.5 * (u[j] * u[j] - u[i] * u[i]));
                let dp_fs = -0.5 * (fs[j] * fs[j] - fs[i] * fs[i]);
                2.0 * (dp - dp_fs)
            }
        })
        .collect()
}

/// The body-frame oracle of every channel (epsilon = 0, exact rates by direct solves).
fn body_frame_channels(
    body: &PanelBody,
    g: &Geometry,
    list: &ChannelList,
    v: &[Vortex],
    vel: &[C64],
) -> Vec<f64> {
    let panels = &body.geometry().panels;
    let free = C64::from_polar(1.0, g.yaw_deg.to_radians());
    let (mut onset, mut rate) = (Vec::new(), Vec::new());
    for p in panels {
        let (w, dw) = body_frame_wake(g, v, vel, p.collocation);
        onset.push(free + w);
        rate.push(dw);
    }
    let u = body.surface_speed(&body.strengths(&onset), &onset);
    let du = body.surface_speed(&body.strengths(&rate), &rate);
    let fs = body.freestream_surface_speed(g.yaw_deg.to_radians());
    channels_from(body, list, &u, &|i, j| potential(body, &du, i, j), &fs)
}

/// Full surface speed with the regularised kernel evaluated in the wake frame (the model's
/// kernel), by a direct solve.
fn regularised_speed(body: &PanelBody, g: &Geometry, v: &[Vortex], eps: f64) -> Vec<f64> {
    let mirrored: Vec<Vortex> = v
        .iter()
        .map(|x| Vortex {
            z: g.mirror(x.z),
            gamma: g.mirror_gamma(x.gamma),
        })
        .collect();
    let free = C64::from_polar(1.0, g.yaw_deg.to_radians());
    let onset: Vec<C64> = body
        .geometry()
        .panels
        .iter()
        .map(|p| {
            let at = g.body_to_wake_frame(p.collocation);
            free + g.rotation() * wake_velocity(at, &mirrored, 1.0, eps)
        })
        .collect();
    body.surface_speed(&body.strengths(&onset), &onset)
}

fn model_channels(model: &ArrayModel, v: &[Vortex], vel: &[C64]) -> Vec<f64> {
    let mut out = vec![0.0; model.channels().len()];
    model.evaluate(v, vel, &mut Default::default(), &mut out);
    out
}

fn geometries() -> Vec<Geometry> {
    let mut out = Vec::new();
    for side in [WakeSide::Below, WakeSide::Above] {
        for yaw_deg in [0.0, 12.5, -20.0, 37.0] {
            out.push(Geometry { side, yaw_deg });
        }
    }
    out
}

#[test]
fn paper_geometry_velocity_channel_is_todays_signal_bit_for_bit() {
    let config = SensorConfig {
        samples: 600,
        ..SensorConfig::default()
    };
    let list = ChannelList::parse("u:0.5:lower,u:0.2:lower,p:0.2:0.5:lower,u:0.5:upper").unwrap();
    let model = ArrayModel::new(&config, Geometry::paper(), &list).unwrap();
    for spec in [
        WakeSpec::two_s(StreetKind::Vk, 0.4, 0.1),
        WakeSpec::two_p(-0.803, 0.2, 0.3, 0.8),
    ] {
        let array = model.simulate(&spec, 3.0, None, 0.2).unwrap();
        for (c, (x, side)) in [
            (0, (0.5, Side::Lower)),
            (1, (0.2, Side::Lower)),
            (3, (0.5, Side::Upper)),
        ] {
            let single = SensorModel::new(&SensorConfig {
                sensor_x: x,
                side,
                ..config
            })
            .unwrap()
            .simulate_placed(&spec, 3.0, None, 0.2)
            .unwrap();
            assert_eq!(array.channels[c], single.samples, "{spec:?} channel {c}");
        }
    }
}

#[test]
fn freestream_alone_gives_exactly_zero_on_every_channel() {
    let config = SensorConfig::default();
    for g in geometries() {
        let model = ArrayModel::new(&config, g, &wide_list()).unwrap();
        let out = model_channels(&model, &[], &[]);
        assert!(out.iter().all(|&x| x == 0.0), "{g:?}: {out:?}");
    }
}

#[test]
fn yawed_wake_on_the_body_equals_the_wake_on_the_counter_rotated_body() {
    // epsilon = 0 so that the body-frame oracle can use the complex cotangent of the rotated
    // strip; the wake stays well clear of the body.
    let config = SensorConfig {
        epsilon: 0.0,
        ..SensorConfig::default()
    };
    let body = PanelBody::naca(0.2, 40).unwrap();
    let list = wide_list();
    let (z, offset) = pair_state(0.35);
    for g in geometries() {
        let model = ArrayModel::new(&config, g, &list).unwrap();
        for (v, vel) in [
            street_at(StreetKind::Vk, 0.5, 0.3, 0.45, 0.0),
            street_at(StreetKind::Rvk, 0.8, 0.7, 0.6, 1.3),
            pair_at(z, 0.9, offset),
        ] {
            let fast = model_channels(&model, &v, &vel);
            let oracle = body_frame_channels(&body, &g, &list, &v, &vel);
            for (c, (a, b)) in fast.iter().zip(&oracle).enumerate() {
                assert!(
                    (a - b).abs() < 1e-12 * b.abs().max(1.0),
                    "{g:?} {}: {a} vs {b}",
                    list.names[c]
                );
            }
        }
    }
}

#[test]
fn a_wake_above_at_upper_equals_the_wake_below_at_lower() {
    // Mirror symmetry of the symmetric NACA 0020: reflecting the whole flow in the chord line
    // maps the lower surface's leading-to-trailing-edge tangent onto the upper one's, so the
    // channels are equal with sign +1; the mirror also reverses the yaw.
    let config = SensorConfig {
        samples: 400,
        ..SensorConfig::default()
    };
    let below_list = lateral_line();
    let upper_list = ChannelList::of(
        &below_list
            .channels
            .iter()
            .map(Channel::mirrored)
            .collect::<Vec<_>>(),
    );
    for yaw in [0.0, 15.0] {
        let below = ArrayModel::new(
            &config,
            Geometry {
                side: WakeSide::Below,
                yaw_deg: yaw,
            },
            &below_list,
        )
        .unwrap();
        let above = ArrayModel::new(
            &config,
            Geometry {
                side: WakeSide::Above,
                yaw_deg: -yaw,
            },
            &upper_list,
        )
        .unwrap();
        for spec in [
            WakeSpec::two_s(StreetKind::Vk, 0.4, 0.1),
            WakeSpec::two_p(-0.55, 0.5, -4.0, 0.75),
        ] {
            let a = below.simulate(&spec, 2.0, None, 0.4).unwrap();
            let b = above.simulate(&spec, 2.0, None, 0.4).unwrap();
            for c in 0..below_list.len() {
                let amp = a.channels[c].iter().fold(0.0f64, |m, x| m.max(x.abs()));
                assert!(amp > 1e-4, "{}: no signal", below_list.names[c]);
                for (x, y) in a.channels[c].iter().zip(&b.channels[c]) {
                    assert!(
                        (x - y).abs() < 1e-12 * amp,
                        "{} yaw {yaw}: {x} vs {y}",
                        below_list.names[c]
                    );
                }
            }
        }
    }
}

#[test]
fn exact_potential_rate_equals_a_central_difference_of_direct_solves() {
    let config = SensorConfig::default();
    let body = PanelBody::naca(0.2, 40).unwrap();
    let list = wide_list();
    let delta = 1e-4;
    // Both wakes clear of the chord's ends at every yaw probed (0.1 + 0.5 sin 37 deg = 0.40).
    let (z, offset) = pair_state(0.55);
    for g in geometries() {
        let model = ArrayModel::new(&config, g, &list).unwrap();
        let fs = body.freestream_surface_speed(g.yaw_deg.to_radians());
        // (now, minus, plus) states of a street and a pair.
        let cases: Vec<[(Vec<Vortex>, Vec<C64>); 3]> = vec![
            [
                street_at(StreetKind::Vk, 0.6, 0.2, 0.55, 0.0),
                street_at(StreetKind::Vk, 0.6, 0.2, 0.55, -delta),
                street_at(StreetKind::Vk, 0.6, 0.2, 0.55, delta),
            ],
            {
                let shifted = |h: f64| {
                    let mut zz = z;
                    if h != 0.0 {
                        pair::glide_rk4_step(&mut zz, GAMMA_RATIO, 0.9, 1.0, h);
                    }
                    pair_at(zz, 0.9, offset + C64::new(h, 0.0))
                };
                [shifted(0.0), shifted(-delta), shifted(delta)]
            },
        ];
        let mut pairs = Vec::new();
        for [(v, vel), (vm, _), (vp, _)] in cases {
            let fast = model_channels(&model, &v, &vel);
            let u = regularised_speed(&body, &g, &v, config.epsilon);
            let um = regularised_speed(&body, &g, &vm, config.epsilon);
            let up = regularised_speed(&body, &g, &vp, config.epsilon);
            let rate =
                |i, j| (potential(&body, &up, i, j) - potential(&body, &um, i, j)) / (2.0 * delta);
            pairs.push((fast, channels_from(&body, &list, &u, &rate, &fs)));
        }
        for c in 0..list.len() {
            // The channel's amplitude: its largest |value| over the probed instants.
            let amp = pairs.iter().fold(0.0f64, |m, (_, fd)| m.max(fd[c].abs()));
            for (fast, fd) in &pairs {
                let (a, b) = (fast[c], fd[c]);
                assert!(
                    (a - b).abs() < 1e-6 * amp,
                    "{g:?} {}: exact {a} vs central difference {b} (amplitude {amp})",
                    list.names[c]
                );
            }
        }
    }
}

/// Amplitude of the street's fundamental in a channel: the single-frequency DFT over whole
/// periods.
fn fundamental(model: &ArrayModel, h: f64, c: usize) -> f64 {
    let spec = WakeSpec::two_s(StreetKind::Vk, 0.4, 0.0);
    let period = 1.0 / (1.0 + street::drift_speed(StreetKind::Vk, 0.4, 1.0));
    let s = model.simulate(&spec, 0.0, None, h).unwrap();
    let n = s.channels[c].len();
    let dt = model.config().dt;
    debug_assert!((n as f64 * dt / period - (n as f64 * dt / period).round()).abs() < 1e-9);
    let mut acc = C64::new(0.0, 0.0);
    for (i, x) in s.channels[c].iter().enumerate() {
        acc += C64::from_polar(*x, -2.0 * PI * i as f64 * dt / period);
    }
    2.0 * acc.norm() / n as f64
}

#[test]
fn far_field_fundamental_decays_as_exp_minus_two_pi_h_over_l() {
    let period = 1.0 / (1.0 + street::drift_speed(StreetKind::Vk, 0.4, 1.0));
    let config = SensorConfig {
        samples: 64 * 8,
        dt: period / 64.0,
        ..SensorConfig::default()
    };
    let list = ChannelList::parse("u:0.5:lower,p:0.2:0.8:lower,u:0.2:upper").unwrap();
    for yaw in [0.0, 10.0] {
        let model = ArrayModel::new(
            &config,
            Geometry {
                side: WakeSide::Below,
                yaw_deg: yaw,
            },
            &list,
        )
        .unwrap();
        for c in 0..list.len() {
            let hs: Vec<f64> = (0..=10).map(|i| 0.5 + 0.1 * i as f64).collect();
            let ln_a: Vec<f64> = hs.iter().map(|&h| fundamental(&model, h, c).ln()).collect();
            let (mh, ma) = (
                hs.iter().sum::<f64>() / hs.len() as f64,
                ln_a.iter().sum::<f64>() / hs.len() as f64,
            );
            let slope = hs
                .iter()
                .zip(&ln_a)
                .map(|(h, a)| (h - mh) * (a - ma))
                .sum::<f64>()
                / hs.iter().map(|h| (h - mh) * (h - mh)).sum::<f64>();
            let want = -2.0 * PI;
            eprintln!(
                "{} yaw {yaw}: fitted slope {slope:.5} (want {want:.5})",
                list.names[c]
            );
            assert!(
                ((slope - want) / want).abs() < 0.02,
                "{} yaw {yaw}: slope {slope}, want {want}",
                list.names[c]
            );
        }
    }
}

#[test]
fn same_pore_reaching_wake_and_bad_yaw_are_refused() {
    let config = SensorConfig::default();
    let same = ChannelList::parse("p:0.5:0.51:lower").unwrap();
    assert!(ArrayModel::new(&config, Geometry::paper(), &same).is_err());
    let list = lateral_line();
    let yawed = Geometry {
        side: WakeSide::Above,
        yaw_deg: 30.0,
    };
    let model = ArrayModel::new(&config, yawed, &list).unwrap();
    let spec = WakeSpec::two_s(StreetKind::Vk, 0.4, 0.0);
    assert!(model.simulate(&spec, 0.0, None, 0.3).is_err());
    assert!(model.simulate(&spec, 0.0, None, 0.4).is_ok());
    let bad = Geometry {
        yaw_deg: 50.0,
        ..yawed
    };
    assert!(ArrayModel::new(&config, bad, &list).is_err());
}

#[test]
fn walk_velocities_are_the_time_derivative_of_the_positions() {
    // The exact dPhi/dt uses the vortex velocities the walk reports: check them against a
    // central difference of the recorded positions of a 2P wake.
    let config = SensorConfig {
        samples: 50,
        dt: 1e-3,
        ..SensorConfig::default()
    };
    let spec = WakeSpec::two_p(-0.803, 0.2, 0.3, 0.8);
    let mut pos = Vec::new();
    let mut vel = Vec::new();
    walk_wake(&config, &spec, 1.0, 0.2, true, &mut |v, w| {
        pos.push(v.iter().map(|v| v.z).collect::<Vec<_>>());
        vel.push(w.to_vec());
    })
    .unwrap();
    for i in 1..pos.len() - 1 {
        for a in 0..4 {
            let fd = (pos[i + 1][a] - pos[i - 1][a]) / (2.0 * config.dt);
            assert!(
                (fd - vel[i][a]).norm() < 1e-5,
                "sample {i} vortex {a}: {fd} vs {}",
                vel[i][a]
            );
        }
    }
}

#[test]
fn array_sets_round_trip_and_single_sensor_files_still_read() {
    let config = SensorConfig {
        samples: 64,
        ..SensorConfig::default()
    };
    let set = ArrayDataset::build(&config, &lateral_line(), 1, 5, false).unwrap();
    assert_eq!(set.realizations.len(), 5);
    assert_eq!(
        ArrayDataset::from_bytes(&set.to_bytes().unwrap()).unwrap(),
        set
    );
    // A file written by the single-sensor code (format 2; `main` wrote this one).
    let bytes = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/physics_data/main_v2_seed3_64.lldset"
    ))
    .unwrap();
    let old = ArrayDataset::from_bytes(&bytes).unwrap();
    let single = Dataset::from_bytes(&bytes).unwrap();
    assert_eq!(old.channels.names, ["u:0.5:lower"]);
    assert_eq!(old.realizations.len(), single.realizations.len());
    for (a, b) in old.realizations.iter().zip(&single.realizations) {
        assert_eq!(a.channels[0], b.samples);
        assert_eq!(a.geometry, Geometry::paper());
    }
    // The same wakes regenerate: the old file's samples are today's single-sensor signal.
    let again = Dataset::build(&single.config, single.envelope, 1, 3, false).unwrap();
    assert_eq!(again, single);
}

#[test]
fn array_draws_follow_the_envelope() {
    let draws = array_draws(60, 9, 1.0);
    assert_eq!(draws, array_draws(60, 9, 1.0));
    let above = draws
        .iter()
        .filter(|d| d.geometry.side == WakeSide::Above)
        .count();
    assert!((100..200).contains(&above), "{above} of 300 above");
    for d in &draws {
        let h = d.h_over_l();
        let yaw = d.geometry.yaw_deg;
        assert!((0.1..1.0).contains(&h) && (-20.0..20.0).contains(&yaw));
        assert!(h >= 0.1 + 0.5 * yaw.to_radians().sin().abs());
        let snr = d.draw.noise.unwrap().snr_db;
        assert!((10.0..40.0).contains(&snr));
    }
}

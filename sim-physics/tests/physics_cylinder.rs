//! The cylinder oracle (conventions §10): a row of point vortices (period L, one per period)
//! convected past a circular cylinder, in a yawed freestream. Milne-Thomson's circle theorem
//! gives the exact flow: the freestream about the circle, the row, its image inside the circle,
//! and a bound circulation at the centre. The panel code (lumped vortices, the NACA's node
//! layout on a circle) converges to its surface speed and canal pressure as P grows.
//!
//! The bound circulation: the panels' layout flips at the trailing-edge point (1, 0), where two
//! collocation points meet with no bound vortex between them, which acts as a Kutta condition
//! there: the exact flow is the one whose surface speed vanishes at (1, 0). (A zero net
//! circulation is not what the discrete problem converges to; the test shows the Kutta flow is.)

use sim_physics::array::{ArrayModel, Channel, ChannelList, Geometry, WakeSide};
use sim_physics::body::{BodyGeometry, PanelBody, Side};
use sim_physics::signal::SensorConfig;
use sim_physics::wake::C64;
use sim_physics::wake::strip::{Vortex, cot};
use std::f64::consts::PI;

const L: f64 = 2.0;
const A: f64 = 0.5;
const Z0: C64 = C64::new(0.5, 0.0);

/// Conjugate velocity `u - i v` of the exact flow at `zeta` (relative to the centre), without the
/// bound circulation.
fn conj_velocity(zeta: C64, beta: f64, row: &[Vortex]) -> C64 {
    let e = C64::from_polar(1.0, beta);
    let a2 = A * A;
    // The row is periodic along its own direction: period vector Lambda = L e^{i beta}.
    let lambda = e * L;
    let f1 = |s: C64| -> C64 {
        row.iter()
            .map(|v| cot((s - (v.z - Z0)) * PI / lambda) * v.gamma / (C64::new(0.0, 2.0) * lambda))
            .sum()
    };
    e.conj() - e * a2 / (zeta * zeta) + f1(zeta)
        - (f1(a2 / zeta.conj())).conj() * a2 / (zeta * zeta)
}

/// Exact surface speed (leading to trailing edge) at angle `theta` on the circle, with the
/// Kutta circulation.
fn exact_speed(theta: f64, beta: f64, row: &[Vortex]) -> f64 {
    let ccw = |th: f64| {
        let zeta = C64::from_polar(A, th);
        let vel = conj_velocity(zeta, beta, row).conj();
        let t = C64::new(0.0, 1.0) * C64::from_polar(1.0, th);
        vel.re * t.re + vel.im * t.im
    };
    // Kutta: the counter-clockwise speed at theta = 0 vanishes; the centre's circulation adds
    // Gamma_c / (2 pi a) everywhere.
    let q = ccw(theta) - ccw(0.0);
    // Lower surface (theta < 0) runs counter-clockwise from the leading edge, upper clockwise.
    if theta < 0.0 { q } else { -q }
}

/// Exact `Phi(j) - Phi(i)` along the surface (composite Simpson in theta), LE-to-TE positive.
fn exact_potential(ti: f64, tj: f64, beta: f64, row: &[Vortex]) -> f64 {
    // Arc length grows towards the trailing edge as |theta| decreases.
    let n = 2000;
    let h = (tj - ti) / n as f64;
    let mut s = 0.0;
    for k in 0..=n {
        let w = if k == 0 || k == n {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        };
        s += w * exact_speed(ti + h * k as f64, beta, row);
    }
    // ds = A |dtheta|, positive towards the trailing edge (|theta| decreasing).
    let sign = if tj.abs() < ti.abs() { 1.0 } else { -1.0 };
    sign * (s * h.abs() / 3.0) * A
}

fn exact_channels(
    body: &PanelBody,
    model: &ArrayModel,
    beta: f64,
    row: &[Vortex],
    velocity: C64,
) -> Vec<f64> {
    let theta = |p: usize| {
        let c = body.geometry().panels[p].collocation - Z0;
        c.im.atan2(c.re)
    };
    let delta = 1e-5;
    let shifted = |d: f64| -> Vec<Vortex> {
        row.iter()
            .map(|v| Vortex {
                z: v.z + velocity * d,
                gamma: v.gamma,
            })
            .collect()
    };
    let (rp, rm) = (shifted(delta), shifted(-delta));
    (0..model.channels().len())
        .map(|c| match model.channel_panels(c) {
            (p, None) => exact_speed(theta(p), beta, row) - exact_speed(theta(p), beta, &[]),
            (i, Some(j)) => {
                let (ti, tj) = (theta(i), theta(j));
                let rate = (exact_potential(ti, tj, beta, &rp)
                    - exact_potential(ti, tj, beta, &rm))
                    / (2.0 * delta);
                let q = |t: f64, r: &[Vortex]| exact_speed(t, beta, r);
                let dp = -(rate + 0.5 * (q(tj, row).powi(2) - q(ti, row).powi(2)));
                let dp_fs = -0.5 * (q(tj, &[]).powi(2) - q(ti, &[]).powi(2));
                2.0 * (dp - dp_fs)
            }
        })
        .collect()
}

#[test]
fn panel_circle_converges_to_the_circle_theorem() {
    let list = ChannelList::of(&[
        Channel::Velocity {
            x: 0.3,
            side: Side::Lower,
        },
        Channel::Velocity {
            x: 0.6,
            side: Side::Upper,
        },
        Channel::Pressure {
            x1: 0.2,
            x2: 0.7,
            side: Side::Lower,
        },
        Channel::Pressure {
            x1: 0.7,
            x2: 0.3,
            side: Side::Upper,
        },
    ]);
    let gamma = -0.6;
    let velocity = C64::new(1.0, 0.0);
    let mut errors = Vec::new();
    let counts = [40usize, 80, 160, 320];
    for &p in &counts {
        let config = SensorConfig {
            panels: p,
            epsilon: 0.0,
            strip_period: L,
            ..SensorConfig::default()
        };
        let body = PanelBody::new(BodyGeometry::circle(p).unwrap()).unwrap();
        let mut worst = vec![0.0f64; list.len()];
        let mut amp = vec![0.0f64; list.len()];
        for (yaw, side) in [(0.0, WakeSide::Below), (10.0, WakeSide::Above)] {
            let g = Geometry { side, yaw_deg: yaw };
            let model = ArrayModel::with_body(&config, body.clone(), g, &list).unwrap();
            for x in [-0.6, 0.1, 0.5, 0.9, 1.4] {
                // The wake's own frame: one vortex per period at 0.45 below the chord line.
                let row = [Vortex {
                    z: C64::new(x, -0.45 - A),
                    gamma,
                }];
                let mut out = vec![0.0; list.len()];
                model.evaluate(&row, &[velocity], &mut Default::default(), &mut out);
                // The exact flow in the body frame: the row mirrored and yawed.
                let body_row: Vec<Vortex> = row
                    .iter()
                    .map(|v| Vortex {
                        z: g.to_body(v.z),
                        gamma: g.mirror_gamma(v.gamma),
                    })
                    .collect();
                let body_velocity = g.rotation() * g.mirror(velocity);
                let exact =
                    exact_channels(&body, &model, yaw.to_radians(), &body_row, body_velocity);
                for c in 0..list.len() {
                    worst[c] = worst[c].max((out[c] - exact[c]).abs());
                    amp[c] = amp[c].max(exact[c].abs());
                }
            }
        }
        let rel: Vec<f64> = worst.iter().zip(&amp).map(|(w, a)| w / a).collect();
        eprintln!("P = {p}: relative errors {rel:?}");
        errors.push(rel);
    }
    for c in 0..list.len() {
        // Least-squares slope of log(error) against log(P).
        let xs: Vec<f64> = counts.iter().map(|&p| (p as f64).ln()).collect();
        let ys: Vec<f64> = errors.iter().map(|e| e[c].ln()).collect();
        let (mx, my) = (xs.iter().sum::<f64>() / 4.0, ys.iter().sum::<f64>() / 4.0);
        let order = -xs
            .iter()
            .zip(&ys)
            .map(|(x, y)| (x - mx) * (y - my))
            .sum::<f64>()
            / xs.iter().map(|x| (x - mx) * (x - mx)).sum::<f64>();
        eprintln!("{}: fitted order {order:.3}", list.names[c]);
        assert!(order > 0.85, "{}: order {order}", list.names[c]);
        let last = errors[counts.len() - 1][c];
        let limit = if list.channels[c].is_pressure() {
            0.05
        } else {
            0.015
        };
        assert!(
            last < limit,
            "{}: relative error {last} at P = 320",
            list.names[c]
        );
    }
}

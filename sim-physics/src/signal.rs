//! The sensor signal U'(t) (conventions §3) and the reusable [`SensorModel`].
//!
//! Because the panel model is linear and the body never moves, U' is a fixed linear functional
//! of the wake velocity at the collocation points:
//! `U' = t_s . U_wake(s) + g^T Gamma_wake`, `Gamma_wake = -A^{-1} (n . U_wake)`, with
//! `g_p = t_s . K(s, p) + delta_ps s_s / (2 l_s)`. One adjoint solve `A^T w = g` at construction
//! turns this into two weights per collocation point, `U' = sum_c W_u[c] u_c + W_v[c] v_c`.
//! The wake velocity at a collocation point is paper eq. (velo_total); its transcendental
//! parts that depend on the point only (`sin`, `cos` of `2 pi x_c / L`, `exp(+-2 pi y_c / L)`)
//! are precomputed, so one vortex-point pair costs a few multiplications and one division.
//!
//! A simulation integrates the wake over warm-up and window (2S exactly, 2P by RK4 with
//! adaptive sub-steps until the strip energy drifts by < 1e-8), applies the placement rule
//! (2S: near row at `y = -h`; 2P: the highest vortex over the sample instants at `y = -h`) and
//! evaluates U' at every sample instant.
//!
//! ```
//! use sim_physics::signal::{SensorConfig, SensorModel};
//! use sim_physics::wake::{StreetKind, WakeSpec};
//!
//! let model = SensorModel::new(&SensorConfig { samples: 256, ..SensorConfig::default() })?;
//! let vk = model.simulate(&WakeSpec::two_s(StreetKind::Vk, 0.4, 0.0), 0.0)?;
//! let o2 = model.simulate(&WakeSpec::two_p(-0.803, 0.2, 0.3, 0.8), 5.0)?;
//! assert_eq!(vk.samples.len(), 256);
//! assert_eq!(o2.label, Some(classifier_core::WakeLabel::O2));
//! assert!(o2.energy_drift < 1e-8);
//! # Ok::<(), sim_physics::signal::SignalError>(())
//! ```

use crate::body::{BodyError, PanelBody, Side, panels::dot};
use crate::wake::pair;
use crate::wake::street::street_vortices;
use crate::wake::{C64, SpecError, StreetKind, Vortex, WakeSpec};
use classifier_core::WakeLabel;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Parameters of the body, the sensor and the observation window.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorConfig {
    /// Samples per window, N (4096).
    pub samples: usize,
    /// Sampling interval (0.01 convective units).
    pub dt: f64,
    /// Requested sensor position x/c (0.5; also 0.2 and 0 in the paper).
    pub sensor_x: f64,
    /// Sensor side (the wake side, lower).
    pub side: Side,
    /// Panel count P (even, 40).
    pub panels: usize,
    /// Thickness ratio (0.20: NACA 0020).
    pub thickness: f64,
    /// Wake strip period L (1).
    pub strip_period: f64,
    /// Regularisation of the wake-on-body kernel (1e-3).
    pub epsilon: f64,
    /// Minimal lateral separation of the wake from the body axis, as a fraction of L (0.2).
    pub h_over_l: f64,
}

impl Default for SensorConfig {
    fn default() -> Self {
        Self {
            samples: 4096,
            dt: 0.01,
            sensor_x: 0.5,
            side: Side::Lower,
            panels: 40,
            thickness: 0.20,
            strip_period: 1.0,
            epsilon: 1e-3,
            h_over_l: 0.2,
        }
    }
}

impl SensorConfig {
    /// Checks the window, the sensor position, L, h and epsilon (the body's own checks come
    /// when it is built).
    pub fn validate(&self) -> Result<(), SignalError> {
        let c = self;
        if c.samples == 0 {
            return Err(SignalError::NoSamples);
        }
        if !(c.dt.is_finite() && c.dt > 0.0) {
            return Err(SignalError::Dt(c.dt));
        }
        if !(c.sensor_x.is_finite() && (0.0..=1.0).contains(&c.sensor_x)) {
            return Err(SignalError::SensorX(c.sensor_x));
        }
        if !(c.strip_period.is_finite()
            && c.strip_period > 0.0
            && c.h_over_l.is_finite()
            && c.h_over_l > 0.0
            && c.epsilon.is_finite()
            && c.epsilon >= 0.0)
        {
            return Err(SignalError::Config);
        }
        Ok(())
    }
}

/// Why a signal cannot be made.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SignalError {
    /// The wake parameters are unusable.
    Spec(SpecError),
    /// The body cannot be built.
    Body(BodyError),
    /// The window must hold at least one sample.
    NoSamples,
    /// `dt` must be finite and positive.
    Dt(f64),
    /// The warm-up must be finite and non-negative.
    Warmup(f64),
    /// The sensor x/c must be finite and in [0, 1].
    SensorX(f64),
    /// L, epsilon and h must be finite and positive (epsilon may be 0).
    Config,
    /// The 2P integration would need more than 2e8 RK4 steps (a window far longer than dt
    /// allows, or a pair so close that its rotation cannot be resolved in that budget).
    StepBudget,
    /// Two vortices of the 2P pair start at the same point (a singular point of the reduced
    /// Hamiltonian, e.g. X0 = Y0 = 0), where the wake's velocity is undefined.
    VorticesMeet,
    /// RK4 sub-stepping could not keep the energy drift below 1e-8 within the step budget
    /// (a pair passing extremely close).
    EnergyDrift {
        /// Best relative drift reached.
        drift: f64,
    },
}

impl std::fmt::Display for SignalError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SignalError::Spec(e) => write!(f, "wake: {e}"),
            SignalError::Body(e) => write!(f, "body: {e}"),
            SignalError::NoSamples => write!(f, "the window must hold at least one sample"),
            SignalError::Dt(dt) => write!(f, "dt = {dt} must be finite and > 0"),
            SignalError::Warmup(w) => write!(f, "warm-up {w} must be finite and >= 0"),
            SignalError::SensorX(x) => write!(f, "sensor x/c = {x} must be in [0, 1]"),
            SignalError::Config => {
                write!(f, "L and h must be finite and > 0, epsilon finite and >= 0")
            }
            SignalError::StepBudget => {
                write!(f, "the 2P integration would exceed {STEP_BUDGET} RK4 steps")
            }
            SignalError::VorticesMeet => {
                write!(f, "two vortices of the 2P wake start at the same point")
            }
            SignalError::EnergyDrift { drift } => {
                write!(
                    f,
                    "energy drift {drift:e} stays above 1e-8 within the step budget"
                )
            }
        }
    }
}

impl std::error::Error for SignalError {}

impl From<SpecError> for SignalError {
    fn from(e: SpecError) -> Self {
        SignalError::Spec(e)
    }
}

impl From<BodyError> for SignalError {
    fn from(e: BodyError) -> Self {
        SignalError::Body(e)
    }
}

/// Width of the partial-sum vector in [`SensorModel::u_prime`].
const LANES: usize = 8;

/// Largest allowed relative energy drift of a 2P window (conventions §6).
pub const ENERGY_TOLERANCE: f64 = 1e-8;

/// U' over one window.
#[derive(Clone, Debug, PartialEq)]
pub struct Signal {
    /// U' at `t = i dt`, `i = 0..N`.
    pub samples: Vec<f64>,
    /// Sampling interval.
    pub dt: f64,
    /// Truth label (`None` for a 2P wake outside E1/O1/O2).
    pub label: Option<WakeLabel>,
    /// Max relative drift of the strip Hamiltonian over warm-up and window,
    /// `|H(t) - H(0)| / max(|H(0)|, S^2 / 2 pi)` (checked every 8 samples and at the end; 0 for 2S).
    pub energy_drift: f64,
    /// Largest number of RK4 sub-steps used per sample interval (0 for 2S).
    pub substeps: u32,
}

impl Signal {
    /// The samples as f32 (what the classifier consumes).
    pub fn to_f32(&self) -> Vec<f32> {
        self.samples.iter().map(|&u| u as f32).collect()
    }
}

/// Placed vortex positions (body frame) at every sample instant.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// Circulation of each vortex (2S: near row, far row; 2P: vortices 1-4).
    pub strengths: Vec<f64>,
    /// Positions, sample-major: `positions[i * n + a]` is vortex `a` at sample `i`. x is not
    /// wrapped (it grows with the advection); take it modulo L for a periodic picture.
    pub positions: Vec<C64>,
}

impl Trajectory {
    /// Number of vortices in the strip.
    pub fn vortex_count(&self) -> usize {
        self.strengths.len()
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.positions.len() / self.strengths.len().max(1)
    }

    /// True when no samples are stored.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Positions of all vortices at one sample.
    pub fn at(&self, sample: usize) -> &[C64] {
        let n = self.vortex_count();
        &self.positions[sample * n..(sample + 1) * n]
    }
}

/// A signal with the vortex positions that made it.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedSignal {
    /// U'.
    pub signal: Signal,
    /// Placed positions at the sample instants.
    pub trajectory: Trajectory,
}

/// Wake velocity at `at` from a periodic strip (paper eq. velo_total, regularised by `epsilon`).
pub fn wake_velocity(at: C64, vortices: &[Vortex], l: f64, epsilon: f64) -> C64 {
    let k = 2.0 * PI / l;
    let mut w = C64::new(0.0, 0.0);
    for v in vortices {
        let dx = k * (at.re - v.z.re);
        let dy = k * (at.im - v.z.im);
        let den = 2.0 * l * (dy.cosh() - dx.cos() + epsilon);
        w += C64::new(-dy.sinh(), dx.sin()) * (v.gamma / den);
    }
    w
}

/// Precomputed per-point terms of [`LANES`] collocation points.
#[derive(Clone, Copy, Debug)]
struct PointChunk {
    cos_x: [f64; LANES],
    sin_x: [f64; LANES],
    exp_y: [f64; LANES],
    exp_my: [f64; LANES],
    w_u: [f64; LANES],
    w_v: [f64; LANES],
}

impl PointChunk {
    const PADDING: Self = Self {
        cos_x: [0.0; LANES],
        sin_x: [0.0; LANES],
        exp_y: [1.0; LANES],
        exp_my: [1.0; LANES],
        w_u: [0.0; LANES],
        w_v: [0.0; LANES],
    };
}

/// Body + sensor functional, built once and shared by any number of simulations (it is `Sync`).
#[derive(Clone, Debug)]
pub struct SensorModel {
    config: SensorConfig,
    body: PanelBody,
    sensor: usize,
    /// Per collocation point, in SIMD-sized chunks: cos, sin of `k x_c`, `exp(+-k y_c)`, weights.
    chunks: Vec<PointChunk>,
    w_u: Vec<f64>,
    w_v: Vec<f64>,
    /// Fluid-side speed at the sensor in the freestream alone.
    freestream_speed: f64,
}

impl SensorModel {
    /// Builds and factors the body and the sensor functional.
    pub fn new(config: &SensorConfig) -> Result<Self, SignalError> {
        let c = *config;
        c.validate()?;
        let body = PanelBody::naca(c.thickness, c.panels)?;
        let sensor = body.sensor_panel(c.sensor_x, c.side);
        let panels = &body.geometry().panels;
        let n = panels.len();
        let (w_u, w_v) = sensor_weights(&body, sensor);
        let k = 2.0 * PI / c.strip_period;
        // Pad to whole SIMD chunks with weightless points (numerator 0, denominator 2 + 2 eps).
        let mut chunks = vec![PointChunk::PADDING; n.div_ceil(LANES)];
        for (i, p) in panels.iter().enumerate() {
            let ch = &mut chunks[i / LANES];
            let j = i % LANES;
            ch.cos_x[j] = (k * p.collocation.re).cos();
            ch.sin_x[j] = (k * p.collocation.re).sin();
            ch.exp_y[j] = (k * p.collocation.im).exp();
            ch.exp_my[j] = (-k * p.collocation.im).exp();
            ch.w_u[j] = w_u[i];
            ch.w_v[j] = w_v[i];
        }
        let freestream_speed = body.freestream_surface_speed(0.0)[sensor];
        Ok(Self {
            config: c,
            body,
            sensor,
            chunks,
            w_u,
            w_v,
            freestream_speed,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SensorConfig {
        &self.config
    }

    /// The factored body.
    pub fn body(&self) -> &PanelBody {
        &self.body
    }

    /// Index of the sensor panel.
    pub fn sensor_panel(&self) -> usize {
        self.sensor
    }

    /// Fluid-side tangential speed at the sensor in the freestream alone.
    pub fn freestream_speed(&self) -> f64 {
        self.freestream_speed
    }

    /// The sensor functional's weights `(W_u, W_v)` per collocation point.
    pub fn weights(&self) -> (&[f64], &[f64]) {
        (&self.w_u, &self.w_v)
    }

    /// U' for vortices at the given body-frame positions (one instant).
    pub fn u_prime(&self, vortices: &[Vortex]) -> f64 {
        let l = self.config.strip_period;
        let k = 2.0 * PI / l;
        let two_eps = 2.0 * self.config.epsilon;
        let mut total = 0.0;
        for v in vortices {
            let (sa, ca) = (k * v.z.re).sin_cos();
            let ep = (-k * v.z.im).exp();
            let em = 1.0 / ep;
            // LANES independent partial sums so the compiler can vectorise the loop (a single
            // float accumulator is a serial dependency it may not reorder).
            let mut acc = [0.0f64; LANES];
            for ch in &self.chunks {
                // Six per-point arrays indexed in lock-step: an index loop reads clearest.
                #[allow(clippy::needless_range_loop)]
                for j in 0..LANES {
                    let sin_dx = ch.sin_x[j] * ca - ch.cos_x[j] * sa;
                    let cos_dx = ch.cos_x[j] * ca + ch.sin_x[j] * sa;
                    let e_plus = ch.exp_y[j] * ep;
                    let e_minus = ch.exp_my[j] * em;
                    let num = 2.0 * ch.w_v[j] * sin_dx - ch.w_u[j] * (e_plus - e_minus);
                    acc[j] += num / (e_plus + e_minus - 2.0 * cos_dx + two_eps);
                }
            }
            total += v.gamma * acc.iter().sum::<f64>();
        }
        total / (2.0 * l)
    }

    /// U' at every sample of a recorded trajectory (for instance one simulated with another
    /// sensor position: the trajectory and its placement do not depend on the sensor).
    pub fn u_prime_series(&self, trajectory: &Trajectory) -> Vec<f64> {
        let mut v: Vec<Vortex> = trajectory
            .strengths
            .iter()
            .map(|&gamma| Vortex {
                z: C64::new(0.0, 0.0),
                gamma,
            })
            .collect();
        (0..trajectory.len())
            .map(|i| {
                for (vortex, z) in v.iter_mut().zip(trajectory.at(i)) {
                    vortex.z = *z;
                }
                self.u_prime(&v)
            })
            .collect()
    }

    /// U' by a direct panel solve at this instant (the reference the functional is tested
    /// against; O(P^2) per call).
    pub fn u_prime_direct(&self, vortices: &[Vortex]) -> f64 {
        let l = self.config.strip_period;
        let panels = &self.body.geometry().panels;
        let onset: Vec<C64> = panels
            .iter()
            .map(|p| {
                C64::new(1.0, 0.0) + wake_velocity(p.collocation, vortices, l, self.config.epsilon)
            })
            .collect();
        let g = self.body.strengths(&onset);
        self.body
            .surface_speed_at(self.sensor, &g, onset[self.sensor])
            - self.freestream_speed
    }

    /// U' of one wake over the window. `warmup` (time units before the window) applies to 2P;
    /// a 2S street's state at window time 0 is fixed by its phase.
    pub fn simulate(&self, spec: &WakeSpec, warmup: f64) -> Result<Signal, SignalError> {
        self.run(spec, warmup, false, None).map(|r| r.signal)
    }

    /// [`Self::simulate`] with the truth label supplied by the caller (a protocol draw already
    /// knows it), which skips the level-curve trace. Samples are identical.
    pub fn simulate_labelled(
        &self,
        spec: &WakeSpec,
        warmup: f64,
        label: Option<WakeLabel>,
    ) -> Result<Signal, SignalError> {
        self.run(spec, warmup, false, Some(label)).map(|r| r.signal)
    }

    /// [`Self::simulate_labelled`] with the closest vortex placed at `h_over_l` L below the
    /// body instead of the configuration's distance (the field envelope varies it per wake).
    pub fn simulate_placed(
        &self,
        spec: &WakeSpec,
        warmup: f64,
        label: Option<WakeLabel>,
        h_over_l: f64,
    ) -> Result<Signal, SignalError> {
        if !(h_over_l.is_finite() && h_over_l > 0.0) {
            return Err(SignalError::Config);
        }
        self.run_at(spec, warmup, false, Some(label), h_over_l)
            .map(|r| r.signal)
    }

    /// [`Self::simulate`] plus the placed vortex positions at the sample instants.
    pub fn simulate_recorded(
        &self,
        spec: &WakeSpec,
        warmup: f64,
    ) -> Result<RecordedSignal, SignalError> {
        self.run(spec, warmup, true, None)
    }

    fn run(
        &self,
        spec: &WakeSpec,
        warmup: f64,
        record: bool,
        known_label: Option<Option<WakeLabel>>,
    ) -> Result<RecordedSignal, SignalError> {
        self.run_at(spec, warmup, record, known_label, self.config.h_over_l)
    }

    fn run_at(
        &self,
        spec: &WakeSpec,
        warmup: f64,
        record: bool,
        known_label: Option<Option<WakeLabel>>,
        h_over_l: f64,
    ) -> Result<RecordedSignal, SignalError> {
        let c = &self.config;
        let mut samples = Vec::with_capacity(c.samples);
        let mut positions = Vec::new();
        let mut strengths = Vec::new();
        let walk = walk_wake(c, spec, warmup, h_over_l, false, &mut |v, _| {
            samples.push(self.u_prime(v));
            if record {
                positions.extend(v.iter().map(|v| v.z));
            }
            if strengths.is_empty() {
                strengths = v.iter().map(|v| v.gamma).collect();
            }
        })?;
        Ok(RecordedSignal {
            signal: Signal {
                samples,
                dt: c.dt,
                label: known_label.unwrap_or_else(|| spec.truth_label()),
                energy_drift: walk.energy_drift,
                substeps: walk.substeps,
            },
            trajectory: Trajectory {
                strengths,
                positions,
            },
        })
    }
}

/// What [`walk_wake`] reports besides the instants it visits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Walk {
    /// See [`Signal::energy_drift`].
    pub energy_drift: f64,
    /// See [`Signal::substeps`].
    pub substeps: u32,
}

/// Walks one wake over the window of `config`: calls `visit(vortices, velocities)` at every
/// sample instant, in order, with the wake placed in its own frame (travelling along +x, the
/// closest vortex `h_over_l` L below the chord line, conventions §5-6). `velocities` (the
/// body-frame velocity of each vortex: `U_inf` plus its induced velocity) is filled only when
/// `with_velocity` is set, and is empty otherwise. `warmup` applies to 2P.
///
/// This is the one place wakes are advanced and placed: the single sensor and the array both
/// read their instants from it, so they see the same vortices bit for bit.
pub fn walk_wake(
    config: &SensorConfig,
    spec: &WakeSpec,
    warmup: f64,
    h_over_l: f64,
    with_velocity: bool,
    visit: &mut dyn FnMut(&[Vortex], &[C64]),
) -> Result<Walk, SignalError> {
    spec.validate()?;
    if !(warmup.is_finite() && warmup >= 0.0) {
        return Err(SignalError::Warmup(warmup));
    }
    let h = h_over_l * config.strip_period;
    match *spec {
        WakeSpec::TwoS {
            kind,
            gamma_abs,
            phase,
        } => Ok(walk_two_s(
            config,
            kind,
            gamma_abs,
            phase,
            h,
            with_velocity,
            visit,
        )),
        WakeSpec::TwoP {
            gamma,
            impulse_p,
            x0,
            y0,
            strength_s,
        } => walk_two_p(
            config,
            TwoPStart {
                gamma,
                impulse_p,
                x0,
                y0,
                strength_s,
            },
            h,
            warmup,
            with_velocity,
            visit,
        ),
    }
}

/// A 2S street translating rigidly, its closest vortex `h` below the body.
fn walk_two_s(
    c: &SensorConfig,
    kind: StreetKind,
    gamma_abs: f64,
    phase: f64,
    h: f64,
    with_velocity: bool,
    visit: &mut dyn FnMut(&[Vortex], &[C64]),
) -> Walk {
    let l = c.strip_period;
    // Both rows move with U_inf + drift.
    let u = C64::new(
        1.0 + crate::wake::street::drift_speed(kind, gamma_abs, l),
        0.0,
    );
    let velocities = if with_velocity {
        vec![u; 2]
    } else {
        Vec::new()
    };
    for i in 0..c.samples {
        let v = street_vortices(kind, gamma_abs, phase, h, l, i as f64 * c.dt);
        visit(&v, &velocities);
    }
    Walk {
        energy_drift: 0.0,
        substeps: 0,
    }
}

/// A 2P wake integrated in its reduced form, placed so that its highest vortex over the window
/// is `h` below the body.
fn walk_two_p(
    c: &SensorConfig,
    start: TwoPStart,
    h: f64,
    warmup: f64,
    with_velocity: bool,
    visit: &mut dyn FnMut(&[Vortex], &[C64]),
) -> Result<Walk, SignalError> {
    let l = c.strip_period;
    let TwoPStart {
        gamma,
        impulse_p,
        x0,
        y0,
        strength_s,
    } = start;
    let run = integrate_two_p(
        gamma, impulse_p, x0, y0, strength_s, l, warmup, c.dt, c.samples,
    )?;
    // Placement: glide axis at y = 0, so the highest vortex is max |y_1|, |y_2|.
    let top = run
        .states
        .iter()
        .map(|z| z[0].im.abs().max(z[1].im.abs()))
        .fold(f64::MIN, f64::max);
    let shift = -h - top;
    let mut velocities = Vec::new();
    for (i, z) in run.states.iter().enumerate() {
        let offset = C64::new(warmup + i as f64 * c.dt, shift);
        let mut v = pair::vortices_of(*z, gamma, strength_s, l);
        v.iter_mut().for_each(|v| v.z += offset);
        if with_velocity {
            // The glide symmetry carries over to the velocities: w_3 = conj(w_1), w_4 = conj(w_2).
            let [w1, w2] = run.velocities[i];
            let one = C64::new(1.0, 0.0);
            velocities = vec![one + w1, one + w2, one + w1.conj(), one + w2.conj()];
        }
        visit(&v, &velocities);
    }
    Ok(Walk {
        energy_drift: run.drift,
        substeps: run.substeps,
    })
}

/// The weights `(W_u, W_v)` of the U' functional of the collocation point `sensor`:
/// `U' = sum_c W_u[c] u_c + W_v[c] v_c` over the body-frame wake velocity at the collocation
/// points (one adjoint solve `A^T w = g`, see the module documentation).
pub fn sensor_weights(body: &PanelBody, sensor: usize) -> (Vec<f64>, Vec<f64>) {
    let panels = &body.geometry().panels;
    let n = panels.len();
    let ps = &panels[sensor];
    let g: Vec<f64> = (0..n)
        .map(|p| {
            let own = if p == sensor {
                ps.sheet_sign() / (2.0 * ps.length)
            } else {
                0.0
            };
            dot(body.influence(sensor, p), ps.tangent) + own
        })
        .collect();
    let w = body.solve_transpose(&g);
    let mut w_u: Vec<f64> = (0..n).map(|i| -w[i] * panels[i].normal.re).collect();
    let mut w_v: Vec<f64> = (0..n).map(|i| -w[i] * panels[i].normal.im).collect();
    w_u[sensor] += ps.tangent.re;
    w_v[sensor] += ps.tangent.im;
    (w_u, w_v)
}

/// The parameters of a 2P wake's reduced problem ([`WakeSpec::TwoP`]'s fields).
#[derive(Clone, Copy)]
struct TwoPStart {
    gamma: f64,
    impulse_p: f64,
    x0: f64,
    y0: f64,
    strength_s: f64,
}

/// Adds white Gaussian sensor noise at `snr_db` relative to the window's own U' standard
/// deviation (population): noise std = `std(U') / 10^(snr_db / 20)`. The noise is seeded, so a
/// draw's noisy window is reproducible. A constant window gets no noise (its std is 0).
pub fn add_sensor_noise(samples: &mut [f64], snr_db: f64, seed: u64) {
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};
    if samples.is_empty() || !snr_db.is_finite() {
        return;
    }
    let n = samples.len() as f64;
    let mean = samples.iter().sum::<f64>() / n;
    let var = samples.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
    let sigma = var.sqrt() / 10f64.powf(snr_db / 20.0);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    for x in samples.iter_mut() {
        let z: f64 = StandardNormal.sample(&mut rng);
        *x += sigma * z;
    }
}

/// Fluid-frame states `(z_1, z_2)` of a 2P wake at the sample instants (glide axis `y = 0`).
#[derive(Clone, Debug, PartialEq)]
pub struct TwoPRun {
    /// `(z_1, z_2)` at `t = warmup + i dt` after the start, fluid frame.
    pub states: Vec<[C64; 2]>,
    /// Their fluid-frame velocities at the same instants (the first RK4 stage of the next
    /// step; the last one evaluated).
    pub velocities: Vec<[C64; 2]>,
    /// Max relative energy drift (see [`Signal::energy_drift`]).
    pub drift: f64,
    /// Largest number of sub-steps per interval.
    pub substeps: u32,
    /// RK4 steps this run took.
    pub steps: u64,
}

/// Total RK4 step budget of one 2P simulation (guards against pathological close passes).
const STEP_BUDGET: u64 = 200_000_000;

/// Integrates a 2P wake through warm-up and window, refining the sub-step until the relative
/// energy drift is below [`ENERGY_TOLERANCE`].
///
/// The sub-step of each interval is `h <= c_h d_min^2 / S`, `d_min` the closest distance between
/// vortices at the interval start (the fastest local time scale of a close pair is
/// `~ 2 pi d^2 / Gamma`); `c_h` starts at 0.5 (a close pair turns by ~0.08 rad per sub-step) and is halved until the
/// drift passes.
#[allow(clippy::too_many_arguments)]
pub fn integrate_two_p(
    gamma: f64,
    impulse_p: f64,
    x0: f64,
    y0: f64,
    s: f64,
    l: f64,
    warmup: f64,
    dt: f64,
    samples: usize,
) -> Result<TwoPRun, SignalError> {
    // Fail fast when even one step per interval is over budget.
    if (warmup / dt).ceil() + samples as f64 > STEP_BUDGET as f64 {
        return Err(SignalError::StepBudget);
    }
    let start = pair::base_positions(gamma, impulse_p, x0, y0, l);
    // A pair that starts too close would spend the whole budget before failing (minutes of
    // RK4 steps, or NaN ones where two vortices coincide): estimate the first attempt's cost
    // from the first sub-step and refuse it at once.
    let d0 = pair::min_separation(start, l);
    if !(d0.is_finite() && d0 > 0.0) {
        return Err(SignalError::VorticesMeet);
    }
    let per_interval = (dt / (0.5 * d0 * d0 / s)).ceil().max(1.0);
    if per_interval * ((warmup / dt).ceil() + samples as f64) > STEP_BUDGET as f64 {
        return Err(SignalError::StepBudget);
    }
    let walk = PairIntegration {
        gamma,
        s,
        l,
        start,
        h0: pair::glide_hamiltonian(start, gamma, s, l),
    };
    let mut c_h = 0.5;
    let mut best = f64::INFINITY;
    // The budget bounds all attempts together: each halving of the sub-step about doubles the
    // next attempt's steps, so an attempt that cannot fit what is left is refused before it runs
    // (a close pass used to spend the budget once per attempt, minutes in all).
    let mut left = STEP_BUDGET;
    let mut last_steps = 0u64;
    for _attempt in 0..8 {
        if 2 * last_steps > left {
            return Err(SignalError::StepBudget);
        }
        let run = walk.attempt(c_h, warmup, dt, samples, left)?;
        if run.drift < ENERGY_TOLERANCE {
            return Ok(run);
        }
        best = best.min(run.drift);
        last_steps = run.steps;
        left -= run.steps;
        c_h /= 2.0;
    }
    Err(SignalError::EnergyDrift { drift: best })
}

/// One 2P integration problem: the pair's parameters, its start and its invariant `H`.
struct PairIntegration {
    gamma: f64,
    s: f64,
    l: f64,
    start: [C64; 2],
    h0: f64,
}

impl PairIntegration {
    /// Integrates through warm-up and window with sub-step factor `c_h`, tracking the relative
    /// energy drift (every 8th sample and the last).
    fn attempt(
        &self,
        c_h: f64,
        warmup: f64,
        dt: f64,
        samples: usize,
        budget: u64,
    ) -> Result<TwoPRun, SignalError> {
        let scale = self.h0.abs().max(self.s * self.s / (2.0 * PI));
        let mut z = self.start;
        let mut steps: u64 = 0;
        let mut max_sub = 0u32;
        let mut drift = 0.0f64;
        // Warm-up in intervals of at most dt.
        let n_warm = (warmup / dt).ceil() as usize;
        let mut k1 = [C64::new(0.0, 0.0); 2];
        for _ in 0..n_warm {
            max_sub = max_sub.max(self.advance(
                &mut z,
                warmup / n_warm as f64,
                c_h,
                (&mut steps, budget),
                &mut k1,
            )?);
        }
        let mut states = Vec::with_capacity(samples);
        let mut velocities = Vec::with_capacity(samples);
        for i in 0..samples {
            if i > 0 {
                max_sub =
                    max_sub.max(self.advance(&mut z, dt, c_h, (&mut steps, budget), &mut k1)?);
                velocities.push(k1);
            }
            states.push(z);
            if i % 8 == 0 || i + 1 == samples {
                let e = (pair::glide_hamiltonian(z, self.gamma, self.s, self.l) - self.h0).abs()
                    / scale;
                drift = drift.max(e);
            }
        }
        let (w1, w2) = pair::glide_velocity(z[0], z[1], self.gamma, self.s, self.l);
        velocities.push([w1, w2]);
        Ok(TwoPRun {
            states,
            velocities,
            drift,
            substeps: max_sub,
            steps,
        })
    }

    /// Advances `z` by `span` in equal RK4 sub-steps of at most `c_h d_min^2 / S`; returns how
    /// many it took, and in `k1` the velocities at the start. `(steps, budget)`: the steps taken
    /// so far and how many this attempt may take.
    fn advance(
        &self,
        z: &mut [C64; 2],
        span: f64,
        c_h: f64,
        (steps, budget): (&mut u64, u64),
        k1: &mut [C64; 2],
    ) -> Result<u32, SignalError> {
        if span <= 0.0 {
            return Ok(0);
        }
        let d = pair::min_separation(*z, self.l);
        let h_max = c_h * d * d / self.s;
        let n_sub = (span / h_max).ceil().clamp(1.0, STEP_BUDGET as f64) as u64;
        // Refining the sub-step only adds steps, so running out of budget is final.
        if *steps + n_sub > budget {
            return Err(SignalError::StepBudget);
        }
        let h = span / n_sub as f64;
        *k1 = pair::glide_rk4_step_k1(z, self.gamma, self.s, self.l, h);
        for _ in 1..n_sub {
            pair::glide_rk4_step(z, self.gamma, self.s, self.l, h);
        }
        *steps += n_sub;
        Ok(n_sub as u32)
    }
}

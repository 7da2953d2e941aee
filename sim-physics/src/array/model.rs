//! The array model: every channel of a list as a precomputed linear functional of the wake
//! velocity (and its time derivative) at the collocation points (conventions §10).
//!
//! The panel problem is linear, so the fluid-side speed at collocation point k is
//! `u_k = u_k^fs + sum_c W_k[c] . w_c`, `w_c` the wake velocity at collocation point c (the
//! weights of [`crate::signal::sensor_weights`]). A velocity channel is `U'_k = W_k . w`. A canal
//! needs the potential difference of the trapezoid rule, `Phi_ij = sum (u_a + u_b)/2 |c_b - c_a|`
//! over consecutive collocation points from pore i to pore j, whose wake part is the functional
//! `D_ij . w`; its time derivative is `D_ij . dw/dt`, and `dw/dt` is exact: the regularised
//! kernel is differentiated along the vortices' own velocities. Unsteady Bernoulli on the fixed
//! body then gives
//! `Cp' = -2 D_ij . dw/dt - [U'_j (2 u_j^fs + U'_j) - U'_i (2 u_i^fs + U'_i)]`,
//! which is exactly 0 without a wake.
//!
//! The strip is periodic along its own direction of travel, so the kernel is evaluated in the
//! wake's frame: the collocation points are counter-rotated about the mid-chord point once, at
//! construction, and the weights are rotated with them (`W e^{-i beta}`). All channels share the
//! kernel evaluations of one instant: per vortex and collocation point one division.

use super::channel::{Channel, ChannelList};
use super::geometry::{Geometry, GeometryError, WakeSide};
use crate::body::{BodyError, PanelBody, Side};
use crate::signal::{SensorConfig, SensorModel, SignalError, sensor_weights, walk_wake};
use crate::wake::street::StreetKind;
use crate::wake::{C64, Vortex, WakeSpec};
use classifier_core::WakeLabel;
use std::f64::consts::PI;

/// Why an array signal cannot be made.
#[derive(Clone, Debug, PartialEq)]
pub enum ArrayError {
    /// The wake, the window or the body.
    Signal(SignalError),
    /// The side/yaw, or the wake reaches the body.
    Geometry(GeometryError),
    /// A canal whose two pores are the same collocation point.
    SamePore(String),
    /// The channel list is empty.
    NoChannels,
}

impl std::fmt::Display for ArrayError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ArrayError::Signal(e) => write!(f, "{e}"),
            ArrayError::Geometry(e) => write!(f, "{e}"),
            ArrayError::SamePore(name) => write!(
                f,
                "channel '{name}': both pores are the same collocation point (move them apart)"
            ),
            ArrayError::NoChannels => write!(f, "the channel list is empty"),
        }
    }
}

impl std::error::Error for ArrayError {}

impl From<SignalError> for ArrayError {
    fn from(e: SignalError) -> Self {
        ArrayError::Signal(e)
    }
}

impl From<BodyError> for ArrayError {
    fn from(e: BodyError) -> Self {
        ArrayError::Signal(SignalError::Body(e))
    }
}

impl From<GeometryError> for ArrayError {
    fn from(e: GeometryError) -> Self {
        ArrayError::Geometry(e)
    }
}

/// The channels of one window, channel-major.
#[derive(Clone, Debug, PartialEq)]
pub struct ArraySignal {
    /// `channels[c][i]`: channel c at `t = i dt`.
    pub channels: Vec<Vec<f64>>,
    /// Sampling interval.
    pub dt: f64,
    /// Truth label (`None` for a 2P wake outside E1/O1/O2).
    pub label: Option<WakeLabel>,
    /// See [`crate::signal::Signal::energy_drift`].
    pub energy_drift: f64,
}

/// A weight per collocation point (`W_u + i W_v`, in the wake frame).
type Weights = Vec<C64>;

/// Points per chunk: the kernel and the functionals run over fixed-size chunks, which the
/// compiler vectorises (padding points carry zero weight).
const LANES: usize = 8;

/// A per-point quantity in chunks.
type Lanes = Vec<[f64; LANES]>;

/// Weights split into chunked real and imaginary parts.
#[derive(Clone, Debug)]
struct Packed {
    wu: Lanes,
    wv: Lanes,
}

impl Packed {
    fn of(w: &Weights) -> Self {
        let chunks = w.len().div_ceil(LANES);
        let mut wu = vec![[0.0; LANES]; chunks];
        let mut wv = vec![[0.0; LANES]; chunks];
        for (i, x) in w.iter().enumerate() {
            wu[i / LANES][i % LANES] = x.re;
            wv[i / LANES][i % LANES] = x.im;
        }
        Self { wu, wv }
    }

    /// `sum_c W_u[c] a[c] + W_v[c] b[c]`.
    #[inline]
    fn apply(&self, a: &Lanes, b: &Lanes) -> f64 {
        let mut acc = [0.0f64; LANES];
        for (((wu, wv), a), b) in self.wu.iter().zip(&self.wv).zip(a).zip(b) {
            for j in 0..LANES {
                acc[j] += wu[j] * a[j] + wv[j] * b[j];
            }
        }
        acc.iter().sum()
    }
}

/// Wake-frame collocation points' terms in chunks: cos, sin of `k x_c`, `exp(+-k y_c) / 2`.
#[derive(Clone, Copy, Debug)]
struct PointChunk {
    cos_x: [f64; LANES],
    sin_x: [f64; LANES],
    exp_y: [f64; LANES],
    exp_my: [f64; LANES],
}

impl PointChunk {
    /// Point j's offsets from vortex `src` as the kernel needs them: `sin` and `cos` of
    /// `k (x_c - x_v)`, and the half exponentials `exp(+-k (y_c - y_v)) / 2`, whose sum and
    /// difference are the cosh and sinh of `k (y_c - y_v)`.
    #[inline(always)]
    fn offsets(&self, j: usize, src: &Source) -> (f64, f64, f64, f64) {
        (
            self.sin_x[j] * src.ca - self.cos_x[j] * src.sa,
            self.cos_x[j] * src.ca + self.sin_x[j] * src.sa,
            self.exp_y[j] * src.ep,
            self.exp_my[j] * src.em,
        )
    }
}

/// What one output column is made of.
#[derive(Clone, Copy, Debug)]
enum Output {
    /// Index into the velocity functionals.
    Velocity(usize),
    /// Canal: velocity functionals of pores i and j, and the potential functional.
    Pressure { i: usize, j: usize, phi: usize },
}

/// One velocity functional: the panel, its weights and its freestream speed.
#[derive(Clone, Debug)]
struct VelocityFunctional {
    panel: usize,
    weights: Packed,
    freestream: f64,
    /// Today's single-sensor functional, for the paper geometry (bit for bit).
    exact: Option<SensorModel>,
}

/// One vortex's own terms of the kernel at one instant (mirrored, in the wake frame): its
/// strength over `2 L`, `sin` and `cos` of `k x_v`, `exp(-+k y_v)` and the rates of the
/// scaled offsets (`-k w`, zero without `rate`).
#[derive(Clone, Copy, Debug)]
struct Source {
    g: f64,
    sa: f64,
    ca: f64,
    ep: f64,
    em: f64,
    ddx: f64,
    ddy: f64,
}

/// Wake velocity and its time derivative at every collocation point of one instant, and the
/// buffers they are made with (kept between instants: nothing is allocated per sample).
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    u: Lanes,
    v: Lanes,
    du: Lanes,
    dv: Lanes,
    velocity: Vec<f64>,
    sources: Vec<Source>,
}

/// A body, a geometry and a channel list, with all functionals precomputed. `Sync`: one model
/// serves any number of wakes in parallel.
#[derive(Clone, Debug)]
pub struct ArrayModel {
    config: SensorConfig,
    geometry: Geometry,
    list: ChannelList,
    body: PanelBody,
    points: Vec<PointChunk>,
    velocity: Vec<VelocityFunctional>,
    potential: Vec<Packed>,
    outputs: Vec<Output>,
}

impl ArrayModel {
    /// The NACA body of `config` (its `sensor_x` and `side` are unused: the list says where).
    pub fn new(
        config: &SensorConfig,
        geometry: Geometry,
        list: &ChannelList,
    ) -> Result<Self, ArrayError> {
        config.validate()?;
        let body = PanelBody::naca(config.thickness, config.panels)?;
        Self::build(config, body, geometry, list, true)
    }

    /// Any body (a circle for the cylinder oracle): panels ordered as the NACA's, trailing edge,
    /// lower side to the leading edge, upper side back.
    pub fn with_body(
        config: &SensorConfig,
        body: PanelBody,
        geometry: Geometry,
        list: &ChannelList,
    ) -> Result<Self, ArrayError> {
        Self::build(config, body, geometry, list, false)
    }

    /// `naca`: the body is `config`'s NACA section, so the paper geometry's velocity channels
    /// can use today's single-sensor functional (same float operations, bit for bit).
    fn build(
        config: &SensorConfig,
        body: PanelBody,
        geometry: Geometry,
        list: &ChannelList,
        naca: bool,
    ) -> Result<Self, ArrayError> {
        if list.is_empty() {
            return Err(ArrayError::NoChannels);
        }
        if !(geometry.yaw_deg.is_finite() && geometry.yaw_deg.abs() <= super::geometry::YAW_MAX_DEG)
        {
            return Err(GeometryError::Yaw(geometry.yaw_deg).into());
        }
        let rot_back = geometry.rotation().conj();
        let freestream = body.freestream_surface_speed(geometry.yaw_deg.to_radians());
        let panels = body.geometry().panels.clone();
        let n = panels.len();
        let k = 2.0 * PI / config.strip_period;
        let wake_points: Vec<C64> = panels
            .iter()
            .map(|p| {
                if geometry.yaw_deg == 0.0 {
                    p.collocation
                } else {
                    geometry.body_to_wake_frame(p.collocation)
                }
            })
            .collect();
        let mut model = Self {
            config: *config,
            geometry,
            list: list.clone(),
            points: pack_points(&wake_points, k),
            body,
            velocity: Vec::new(),
            potential: Vec::new(),
            outputs: Vec::new(),
        };
        let body_weights = |body: &PanelBody, panel: usize| -> Weights {
            let (wu, wv) = sensor_weights(body, panel);
            wu.iter().zip(&wv).map(|(&a, &b)| C64::new(a, b)).collect()
        };
        let velocity_of = |model: &mut Self, panel: usize, x: f64, side: Side| {
            if let Some(i) = model.velocity.iter().position(|f| f.panel == panel) {
                return Ok::<usize, ArrayError>(i);
            }
            let body_w = body_weights(&model.body, panel);
            let weights = Packed::of(&rotate(&body_w, rot_back, geometry.yaw_deg == 0.0));
            let exact = if naca && geometry.is_paper() {
                Some(SensorModel::new(&SensorConfig {
                    sensor_x: x,
                    side,
                    ..*config
                })?)
            } else {
                None
            };
            model.velocity.push(VelocityFunctional {
                panel,
                weights,
                freestream: freestream[panel],
                exact: exact.filter(|m| m.sensor_panel() == panel),
            });
            Ok(model.velocity.len() - 1)
        };
        for (name, channel) in list.names.iter().zip(&list.channels) {
            let output = match *channel {
                Channel::Velocity { x, side } => {
                    let panel = model.body.sensor_panel(x, side);
                    Output::Velocity(velocity_of(&mut model, panel, x, side)?)
                }
                Channel::Pressure { x1, x2, side } => {
                    let (pi, pj) = (
                        model.body.sensor_panel(x1, side),
                        model.body.sensor_panel(x2, side),
                    );
                    if pi == pj {
                        return Err(ArrayError::SamePore(name.clone()));
                    }
                    let i = velocity_of(&mut model, pi, x1, side)?;
                    let j = velocity_of(&mut model, pj, x2, side)?;
                    let d = potential_weights(&model.body, pi, pj, &body_weights);
                    model.potential.push(Packed::of(&rotate(
                        &d,
                        rot_back,
                        geometry.yaw_deg == 0.0,
                    )));
                    Output::Pressure {
                        i,
                        j,
                        phi: model.potential.len() - 1,
                    }
                }
            };
            model.outputs.push(output);
        }
        debug_assert_eq!(model.points.len(), n.div_ceil(LANES));
        Ok(model)
    }

    /// The configuration (window, body, L, epsilon).
    pub fn config(&self) -> &SensorConfig {
        &self.config
    }

    /// The geometry.
    pub fn geometry(&self) -> Geometry {
        self.geometry
    }

    /// The channel list.
    pub fn channels(&self) -> &ChannelList {
        &self.list
    }

    /// The body.
    pub fn body(&self) -> &PanelBody {
        &self.body
    }

    /// True when some channel needs the time derivative of the wake velocity (a canal).
    pub fn needs_rate(&self) -> bool {
        !self.potential.is_empty()
    }

    /// The collocation panels of channel `c`: `(panel, None)` for a velocity channel,
    /// `(pore i, Some(pore j))` for a canal.
    pub fn channel_panels(&self, c: usize) -> (usize, Option<usize>) {
        match self.outputs[c] {
            Output::Velocity(i) => (self.velocity[i].panel, None),
            Output::Pressure { i, j, .. } => (self.velocity[i].panel, Some(self.velocity[j].panel)),
        }
    }

    /// Every channel at one instant. `vortices` and `velocities` are the wake in its own frame
    /// (below, travelling along +x; velocities as [`walk_wake`] gives them, needed only when
    /// [`Self::needs_rate`]); the model applies the side and the yaw. `out` has one slot per
    /// channel.
    pub fn evaluate(
        &self,
        vortices: &[Vortex],
        velocities: &[C64],
        scratch: &mut Scratch,
        out: &mut [f64],
    ) {
        let rate = self.needs_rate();
        self.accumulate(vortices, velocities, rate, scratch);
        let mut velocity = std::mem::take(&mut scratch.velocity);
        let s = &*scratch;
        velocity.clear();
        velocity.extend(self.velocity.iter().map(|f| match &f.exact {
            Some(m) => m.u_prime(vortices),
            None => f.weights.apply(&s.u, &s.v),
        }));
        for (slot, output) in out.iter_mut().zip(&self.outputs) {
            *slot = match *output {
                Output::Velocity(i) => velocity[i],
                Output::Pressure { i, j, phi } => {
                    let dphi = self.potential[phi].apply(&s.du, &s.dv);
                    let (ui, uj) = (velocity[i], velocity[j]);
                    let (fi, fj) = (self.velocity[i].freestream, self.velocity[j].freestream);
                    -2.0 * dphi - (uj * (2.0 * fj + uj) - ui * (2.0 * fi + ui))
                }
            };
        }
        scratch.velocity = velocity;
    }

    /// Wake velocity (and, with `rate`, its time derivative) at the collocation points, in the
    /// wake frame.
    ///
    /// Each chunk of points sums over the vortices with its sums in registers, and each vortex's
    /// own terms (its phase, exponentials and motion) are computed once per instant, not once per
    /// chunk: every sum sees the same operations in the same order as one vortex after another
    /// over all points, so the result is that bit for bit, at a fraction of the loads and stores.
    fn accumulate(&self, vortices: &[Vortex], velocities: &[C64], rate: bool, s: &mut Scratch) {
        let l = self.config.strip_period;
        let k = 2.0 * PI / l;
        let eps = self.config.epsilon;
        let above = self.geometry.side == WakeSide::Above;
        s.sources.clear();
        s.sources.extend(vortices.iter().enumerate().map(|(a, v)| {
            let z = self.geometry.mirror(v.z);
            let (sa, ca) = (k * z.re).sin_cos();
            let ep = (-k * z.im).exp();
            // d(dx)/dt, d(dy)/dt of the kernel's scaled offsets k (z_c - z_v).
            let (ddx, ddy) = if rate {
                let w = if above {
                    velocities[a].conj()
                } else {
                    velocities[a]
                };
                (-k * w.re, -k * w.im)
            } else {
                (0.0, 0.0)
            };
            Source {
                g: self.geometry.mirror_gamma(v.gamma) / (2.0 * l),
                sa,
                ca,
                ep,
                em: 1.0 / ep,
                ddx,
                ddy,
            }
        }));
        let chunks = self.points.len();
        for buf in [&mut s.u, &mut s.v, &mut s.du, &mut s.dv] {
            buf.clear();
            buf.resize(chunks, [0.0; LANES]);
        }
        let rows = s.u.iter_mut().zip(&mut s.v).zip(&mut s.du).zip(&mut s.dv);
        for (p, (((u_out, v_out), du_out), dv_out)) in self.points.iter().zip(rows) {
            let (mut u, mut v) = ([0.0f64; LANES], [0.0f64; LANES]);
            let (mut du, mut dv) = ([0.0f64; LANES], [0.0f64; LANES]);
            for src in &s.sources {
                let Source { g, ddx, ddy, .. } = *src;
                if !rate {
                    for j in 0..LANES {
                        let (sin_dx, cos_dx, e_plus, e_minus) = p.offsets(j, src);
                        let gi = g / (e_plus + e_minus - cos_dx + eps);
                        u[j] -= gi * (e_plus - e_minus);
                        v[j] += gi * sin_dx;
                    }
                } else if ddy == 0.0 {
                    // A 2S street: every vortex moves along the strip, so d(dy)/dt = 0.
                    for j in 0..LANES {
                        let (sin_dx, cos_dx, e_plus, e_minus) = p.offsets(j, src);
                        let sh = e_plus - e_minus;
                        let inv = 1.0 / (e_plus + e_minus - cos_dx + eps);
                        let gi = g * inv;
                        u[j] -= gi * sh;
                        v[j] += gi * sin_dx;
                        let q = sin_dx * ddx * inv;
                        du[j] += gi * sh * q;
                        dv[j] += gi * (cos_dx * ddx - sin_dx * q);
                    }
                } else {
                    for j in 0..LANES {
                        let (sin_dx, cos_dx, e_plus, e_minus) = p.offsets(j, src);
                        let sh = e_plus - e_minus;
                        let ch = e_plus + e_minus;
                        let inv = 1.0 / (ch - cos_dx + eps);
                        let gi = g * inv;
                        u[j] -= gi * sh;
                        v[j] += gi * sin_dx;
                        // dD/dt / D, D = cosh dy - cos dx + eps.
                        let q = (sh * ddy + sin_dx * ddx) * inv;
                        du[j] -= gi * (ch * ddy - sh * q);
                        dv[j] += gi * (cos_dx * ddx - sin_dx * q);
                    }
                }
            }
            (*u_out, *v_out, *du_out, *dv_out) = (u, v, du, dv);
        }
    }

    /// Every channel of one wake over the window: placed at `h_over_l` L in its own frame,
    /// then mirrored and yawed by the model's geometry.
    pub fn simulate(
        &self,
        spec: &WakeSpec,
        warmup: f64,
        label: Option<WakeLabel>,
        h_over_l: f64,
    ) -> Result<ArraySignal, ArrayError> {
        if !(h_over_l.is_finite() && h_over_l > 0.0) {
            return Err(SignalError::Config.into());
        }
        self.geometry
            .validate(h_over_l * self.config.strip_period)?;
        let m = self.outputs.len();
        let mut channels = vec![Vec::with_capacity(self.config.samples); m];
        let mut scratch = Scratch::default();
        let mut row = vec![0.0; m];
        let walk = walk_wake(
            &self.config,
            spec,
            warmup,
            h_over_l,
            self.needs_rate(),
            &mut |v, w| {
                self.evaluate(v, w, &mut scratch, &mut row);
                for (ch, x) in channels.iter_mut().zip(&row) {
                    ch.push(*x);
                }
            },
        )?;
        Ok(ArraySignal {
            channels,
            dt: self.config.dt,
            label,
            energy_drift: walk.energy_drift,
        })
    }

    /// The noise floor's reference: each channel's standard deviation (population) for a vK
    /// street of `|Gamma| = 0.4`, phase 0, at h = 0.2 L, no yaw, below for `lower` channels and
    /// above (its mirror) for `upper` channels, over the standard window (4096 samples of this
    /// model's dt).
    pub fn reference_std(&self) -> Result<Vec<f64>, ArrayError> {
        let spec = WakeSpec::two_s(StreetKind::Vk, 0.4, 0.0);
        let config = SensorConfig {
            samples: 4096,
            ..self.config
        };
        let mut out = vec![0.0; self.list.len()];
        for side in [WakeSide::Below, WakeSide::Above] {
            let geometry = Geometry { side, yaw_deg: 0.0 };
            let model = Self::with_body(&config, self.body.clone(), geometry, &self.list)?;
            let signal = model.simulate(&spec, 0.0, None, 0.2)?;
            let wanted = match side {
                WakeSide::Below => Side::Lower,
                WakeSide::Above => Side::Upper,
            };
            for (c, ch) in self.list.channels.iter().enumerate() {
                if ch.side() == wanted {
                    out[c] = std_dev(&signal.channels[c]);
                }
            }
        }
        Ok(out)
    }
}

/// Population standard deviation.
pub fn std_dev(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    (x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n).sqrt()
}

/// The wake-frame collocation points' terms, padded to whole chunks with weightless points
/// (their kernel denominator is `1 + eps`, never 0).
fn pack_points(points: &[C64], k: f64) -> Vec<PointChunk> {
    let pad = PointChunk {
        cos_x: [0.0; LANES],
        sin_x: [0.0; LANES],
        exp_y: [0.5; LANES],
        exp_my: [0.5; LANES],
    };
    let mut out = vec![pad; points.len().div_ceil(LANES)];
    for (i, z) in points.iter().enumerate() {
        let c = &mut out[i / LANES];
        let j = i % LANES;
        c.cos_x[j] = (k * z.re).cos();
        c.sin_x[j] = (k * z.re).sin();
        c.exp_y[j] = 0.5 * (k * z.im).exp();
        c.exp_my[j] = 0.5 * (-k * z.im).exp();
    }
    out
}

/// Weights in the wake frame: `W e^{-i beta}` (none at zero yaw, so nothing changes there).
fn rotate(w: &Weights, rot_back: C64, identity: bool) -> Weights {
    if identity {
        w.clone()
    } else {
        w.iter().map(|w| w * rot_back).collect()
    }
}

/// Rank of a panel from the leading edge along its side (lower panels run from the trailing
/// edge to the leading edge in node order, upper ones back).
fn rank_from_leading_edge(body: &PanelBody, panel: usize) -> usize {
    let half = body.panel_count() / 2;
    if panel < half {
        half - 1 - panel
    } else {
        panel - half
    }
}

/// The panel of rank `r` on `side`.
fn panel_of_rank(body: &PanelBody, side: Side, r: usize) -> usize {
    let half = body.panel_count() / 2;
    match side {
        Side::Lower => half - 1 - r,
        Side::Upper => half + r,
    }
}

/// The wake part of `Phi_ij` as weights on the wake velocity (body frame): the trapezoid rule
/// over consecutive collocation points from pore i to pore j, signed so that
/// `Phi_ij = Phi(j) - Phi(i)` with the speed positive from leading to trailing edge.
fn potential_weights(
    body: &PanelBody,
    pi: usize,
    pj: usize,
    weights_of: &dyn Fn(&PanelBody, usize) -> Weights,
) -> Weights {
    let side = body.geometry().panels[pi].side;
    let (ri, rj) = (
        rank_from_leading_edge(body, pi),
        rank_from_leading_edge(body, pj),
    );
    let sign = if ri < rj { 1.0 } else { -1.0 };
    let (lo, hi) = (ri.min(rj), ri.max(rj));
    let n = body.panel_count();
    let mut d = vec![C64::new(0.0, 0.0); n];
    let mut prev = weights_of(body, panel_of_rank(body, side, lo));
    for r in lo..hi {
        let (a, b) = (
            panel_of_rank(body, side, r),
            panel_of_rank(body, side, r + 1),
        );
        let next = weights_of(body, b);
        let ca = body.geometry().panels[a].collocation;
        let cb = body.geometry().panels[b].collocation;
        let len = (cb - ca).norm();
        for c in 0..n {
            d[c] += (prev[c] + next[c]) * (0.5 * len * sign);
        }
        prev = next;
    }
    d
}

/// The fluid-side speed at every collocation point by a direct panel solve, for an onset
/// velocity (freestream plus wake) given at each: the reference the functionals are tested
/// against.
pub fn direct_surface_speed(body: &PanelBody, onset: &[C64]) -> Vec<f64> {
    let g = body.strengths(onset);
    body.surface_speed(&g, onset)
}

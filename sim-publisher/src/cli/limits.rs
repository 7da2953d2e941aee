//! The documented ranges of sim-publisher's numeric arguments, checked by clap before any work
//! starts (see `pipeline::cli::range`). Physical ranges cover the benchmark protocol with room to
//! explore; resource ranges keep memory and time reasonable (the panel matrix is `P^2` f64s, the
//! simulation time grows with samples x panels).

use pipeline::cli::BadArgument;

/// Panels of the body: 4..=1000 (and even).
pub const PANELS: (usize, usize) = (4, 1000);
/// Samples of one signal or dataset window: 1..=2^20.
pub const SAMPLES: (usize, usize) = (1, 1 << 20);
/// Realizations (or library entries) per regime: 1..=10^4.
pub const PER_REGIME: (usize, usize) = (1, 10_000);
/// Samples a dataset may hold in memory, all realizations together: 2^27 (512 MiB of f32).
pub const DATASET_SAMPLES_MAX: usize = 1 << 27;
/// Library sizes (all regimes together) of an evaluation: 5..=5 x 10^4.
pub const LIBRARY_SIZE: (usize, usize) = (5, 50_000);
/// Test wakes of an evaluation: 5..=10^5.
pub const TESTS: (usize, usize) = (5, 100_000);
/// 2S street strength |Gamma|: (0, 100].
pub const GAMMA_ABS_MAX: f64 = 100.0;
/// 2S phase x/L: [-1000, 1000].
pub const PHASE: (f64, f64) = (-1000.0, 1000.0);
/// Impulse P: the protocol's set, all in [-1, 0].
pub const IMPULSE: (f64, f64) = (-1.0, 1.0);
/// Separation X0: one period, [-pi, pi].
pub const X0: (f64, f64) = (-core::f64::consts::PI, core::f64::consts::PI);
/// Separation Y0: [-10, 10] (the protocol draws [-6, 6)).
pub const Y0: (f64, f64) = (-10.0, 10.0);
/// Total 2P strength S: (0, 10].
pub const STRENGTH_S_MAX: f64 = 10.0;
/// Warm-up before the window, time units: [0, 1000].
pub const WARMUP: (f64, f64) = (0.0, 1000.0);
/// Sampling interval: (0, 1].
pub const DT_MAX: f64 = 1.0;
/// Angle of attack, degrees: [-90, 90].
pub const ALPHA_DEG: (f64, f64) = (-90.0, 90.0);
/// Thickness ratio: [10^-6, 0.999]. The body must have a thickness (thinner than about 10^-8
/// the panel influence matrix is singular) and be thinner than its chord.
pub const THICKNESS: (f64, f64) = (1e-6, 0.999);
/// Closest-vortex distance below the body, h / L: [0.1, 5]. Closer than 0.1 L the near row
/// would cross the NACA 0020 (half thickness 0.1 c at x/c = 0.3, with L = c); at 5 L the
/// signal is about 1e-14 and beyond that it underflows.
pub const H_OVER_L: (f64, f64) = (0.1, 5.0);
/// Sensor SNR, dB: [-40, 120] (noise 100 times the signal's standard deviation down to one
/// millionth of it).
pub const SNR_DB: (f64, f64) = (-40.0, 120.0);
/// Non-wake inputs per kind of an evaluation: 0..=10^4.
pub const NON_WAKES: (usize, usize) = (0, 10_000);

/// `--panels` must be even (the body is symmetric, half the panels on each side).
pub fn even_panels(panels: usize) -> Result<(), BadArgument> {
    pipeline::cli::require(panels.is_multiple_of(2), || {
        format!("--panels {panels}: the panel count must be even")
    })
}

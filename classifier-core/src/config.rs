//! Compile-time capacities and paper-mode constants (conventions §1 and §9).
//!
//! Everything that sizes a buffer lives here so that the RAM footprint of a firmware build can be
//! read off one file: a [`crate::window::Window`] is `4 * WINDOW_LEN` bytes, a
//! [`crate::spectrum::Spectrum`] another `4 * WINDOW_LEN` (the FFT runs in place in it).

/// Samples in one observation window (conventions §1): 40.96 time units at `DT`.
pub const WINDOW_LEN: usize = 4096;
/// Sensor samples per convective time unit.
pub const SAMPLES_PER_TIME_UNIT: usize = 100;
/// Sampling interval of the sensor, convective time units: `1 / SAMPLES_PER_TIME_UNIT`.
pub const DT: f32 = 1.0 / SAMPLES_PER_TIME_UNIT as f32;
/// Upper end of the Gaussian fit band, `0 < f <= F_MAX` (conventions §9).
pub const F_MAX: f32 = 5.0;
/// Largest `k` a kNN query may ask for.
pub const K_MAX: usize = 15;
/// Largest feature-vector length of any feature set.
pub const MAX_FEATURES: usize = 16;
/// The `k` used when neither the caller nor the library header chooses one.
pub const DEFAULT_K: usize = 5;
/// Amplitude bins of a real spectrum of `WINDOW_LEN` samples: `k = 0..=WINDOW_LEN / 2`.
pub const SPECTRUM_LEN: usize = WINDOW_LEN / 2 + 1;
/// Bins inside the paper's fit band: `k = 1..=FIT_BINS` have `f_k = k / (WINDOW_LEN * DT) <= F_MAX`.
pub const FIT_BINS: usize = 204;
/// Feature-vector length of the paper's `V = (mu, a, sigma)`.
pub const PAPER_DIM: usize = 3;
/// Levenberg–Marquardt iteration limit of the Gaussian fit.
pub const FIT_MAX_ITER: usize = 100;
/// Relative tolerance of a frequency or sample interval read from a file against `DT`.
pub const DT_TOLERANCE: f32 = 1e-4;

/// Most channels of an array window (the default lateral line's 10): sizes every per-channel
/// buffer of [`crate::array`].
pub const ARRAY_MAX_CHANNELS: usize = 10;
/// Samples averaged into one block before the array's cross-channel demodulation: the wake
/// band ends near `F_MAX`, far below the block rate's Nyquist frequency `1 / (2 * 8 * DT)`.
pub const ARRAY_DECIMATION: usize = 8;
/// Blocks of one decimated array channel.
pub const ARRAY_BLOCKS: usize = WINDOW_LEN / ARRAY_DECIMATION;
/// Largest array feature vector: the lead channel's field set (10) plus two amplitudes per
/// channel and two phase components per consecutive pair.
pub const ARRAY_MAX_FEATURES: usize = 10 + 4 * ARRAY_MAX_CHANNELS - 2;
/// Coefficients of an array library's linear estimate: one per feature and an intercept.
pub const ARRAY_MODEL_LEN: usize = ARRAY_MAX_FEATURES + 1;
/// Most hidden units of an array library's trained regime model ([`crate::array::model`]):
/// sizes its activations buffer.
pub const ARRAY_MODEL_MAX_HIDDEN: usize = 64;
/// Longest channel name an array library stores (`p:0.25:0.75:lower` is 17 bytes).
pub const ARRAY_CHANNEL_NAME_LEN: usize = 24;

const _: () = assert!(WINDOW_LEN.is_power_of_two());
const _: () = assert!(WINDOW_LEN.is_multiple_of(ARRAY_DECIMATION));
const _: () = assert!(K_MAX > 0 && K_MAX <= u8::MAX as usize);
const _: () = assert!(PAPER_DIM <= MAX_FEATURES);
// FIT_BINS is written out for readability; this keeps it equal to floor(F_MAX * N * DT).
const _: () = assert!(FIT_BINS == (F_MAX as usize) * WINDOW_LEN / SAMPLES_PER_TIME_UNIT);

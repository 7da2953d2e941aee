//! # classifier-core
//!
//! The part of the artificial lateral line that would run on the sensor's microcontroller
//! (a Cortex-M4F, `thumbv7em-none-eabihf`): it turns one window of sensor samples `U'(t)` into a
//! wake label. `no_std`, no allocation, no panics; the same code runs on the host and gives the
//! same bits (f32 throughout, libm for every transcendental function, correctly rounded square
//! roots ([`math`]), fixed summation order).
//!
//! "No panics" is checked on the firmware ELF (`firmware/check-no-panic.py`, in CI): no call
//! to a panic entry point is linked, and the check's allow-list is empty.
//!
//! The main entry point is [`classify::classify_window_with`], which takes the spectrum scratch
//! from the caller (a firmware static); [`classify_window`] and [`extract`] are host
//! conveniences that put that 16 KiB buffer on the stack. The firmware and `classifier file`
//! print through [`summary`] (array windows too, their
//! fixed decimals by [`fixed`]), so equal bits give equal text.
//!
//! ## Architecture
//!
//! A window flows through five stages, one module each:
//!
//! 1. **Sampling** ([`window`]): a ring of the last `N` samples with sequence numbers. Gaps and
//!    NaN/Inf samples restart the window; only `N` consecutive finite samples are handed out.
//! 2. **Spectrum** ([`spectrum`], [`fft`]): mean removal, an in-place real FFT (microfft's
//!    `rfft_4096` on the host; on the Cortex-M4F [`fft`], the same operations scheduled for it),
//!    single-sided amplitudes `2|X_k|/N` with the packed Nyquist bin unpacked.
//! 3. **Fit** ([`fit`]): `a exp(-(f - mu)^2 / (2 sigma^2))` over `0 < f <= 5` by a log-parabola
//!    start and a bounded Levenberg–Marquardt (nalgebra 3x3), with reasons for failure.
//! 4. **Features** ([`features`]): the paper's `V = (mu, a, sigma)` or the enhanced set
//!    ([`features::enhanced`]), plus the skewness of U' for the vK/rvK sign rule.
//! 5. **Decision** ([`knn`], [`classify`](mod@classify)): kNN over a [`library::Table`] (a flat `f32` array
//!    and a label array, postcard-encoded with a header and CRC, read in place from flash),
//!    majority vote over {2S, E1, O1, O2} with ties toward the nearest neighbour, then the sign
//!    rule for 2S.
//!
//! Capacities are compile-time constants in [`config`]. Every fallible step has its own small
//! error enum ([`window::WindowError`], [`spectrum::SpectrumError`], [`fit::FitError`],
//! [`features::FeatureError`], [`library::LibraryError`], [`knn::KnnError`],
//! [`classify::ClassifyError`]). The default libraries are embedded ([`default_library`]).
//!
//! With the `std` feature (default) the crate adds file loading and a `Vec` encoder
//! ([`library::OwnedLibrary`], [`library::encode()`]). [`csv`] reads a `t,u` window the way
//! `classifier file` and the firmware's build script both do.
//!
//! ## Example
//! ```
//! use classifier_core::{classify::classify_window, config::WINDOW_LEN, default_library, window::Window};
//!
//! let table = default_library::paper()?;
//! let mut window: Window = Window::new();
//! for seq in 0..WINDOW_LEN as u64 {
//!     let t = seq as f32 * 0.01;
//!     // A stand-in signal: a Gaussian wave packet around f = 1.
//!     let u = libm::expf(-0.5 * ((t - 20.0) / 3.0).powi(2)) * libm::cosf(2.0 * core::f32::consts::PI * t);
//!     window.push(seq, u)?;
//! }
//! let mut samples = [0.0f32; WINDOW_LEN];
//! window.copy_latest(&mut samples)?;
//! let result = classify_window(&table, &samples, 0)?;
//! println!("{} (mu = {:.3})", result.label, result.extraction.fit.mu);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod array;
pub mod classify;
pub mod config;
pub mod confusion;
pub mod csv;
pub mod default_library;
pub mod features;
pub mod fft;
pub mod fit;
pub mod fixed;
pub mod half_window;
pub mod knn;
pub mod label;
pub mod library;
pub mod math;
pub mod shortest;
pub mod spectrum;
pub mod summary;
pub mod window;

pub use classify::{Classification, ClassifyError, classify, classify_window};
pub use features::{Extraction, FeatureSet, FeatureVector, extract};
pub use label::{VoteClass, WakeLabel};
pub use library::{LibraryHeader, Scaling, Table};
pub use window::Window;

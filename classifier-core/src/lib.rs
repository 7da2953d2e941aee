//! # classifier-core
//!
//! The part of the artificial lateral line that would run on the sensor's microcontroller
//! (a Cortex-M4F, `thumbv7em-none-eabihf`): it turns one window of sensor samples `U'(t)` into a
//! wake label. `no_std`, no allocation, no panics; the same code runs on the host.
//!
//! (Architecture overview and table of contents: filled in by the classifier-core work.)
#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![deny(unsafe_code)]

pub mod config;
pub mod label;

pub use label::{VoteClass, WakeLabel};

/// iceoryx2 message types shared by all three processes (pipeline issue).
#[cfg(feature = "node")]
pub mod ipc;

//! # sim-physics
//!
//! Physics of the lateral-line benchmark (conventions in `docs/conventions.md`): periodic
//! point-vortex wakes, the NACA 0020 lumped-vortex body and the sensor signal U'(t).
//!
//! - [`wake`]: a wake is a strip of point vortices repeated with period `L` (paper eq. 3),
//!   advected by `U_inf = 1` in the fixed body frame. 2S streets (vK: near row clockwise,
//!   drifts upstream; rvK: the mirror) translate rigidly and are evaluated exactly. Glide-
//!   reflective 2P wakes are integrated with RK4 on vortices 1 and 2 only, sub-stepped until the
//!   strip energy drifts by < 1e-8. [`wake::regime`] labels a 2P wake by the topology of its
//!   level curve of the reduced Hamiltonian H(X, Y; gamma, P) on the cylinder `X mod pi`:
//!   **E1** winds around the cylinder (the rows keep exchanging partners), **O1** is closed
//!   around the point where vortices 1 and 4 meet (opposite-signed pairs orbit), **O2** is closed
//!   around the point where 1 and 2 meet (like-signed pairs orbit), anything else is *other*.
//! - [`body`]: NACA 0020 with `P` lumped-vortex panels; the influence matrix is factored once.
//! - [`signal`]: U' is the fluid-side tangential speed at one collocation point minus its
//!   freestream value; being linear in the wake velocity, it is a precomputed functional
//!   ([`signal::SensorModel`]), cheap enough to simulate thousands of wakes.
//! - [`array`]: the wake on either side and yawed, arrays of velocity and canal-pressure
//!   channels on both flanks (the default lateral line), the array envelope.
//! - [`dataset`]: the seeded benchmark protocol (labelled draws, parallel generation, file format).
//! - [`signal_args`]: one signal as the command line asks for it (wake, side, channels),
//!   checked with its one-line messages and simulated, for every front end alike.

pub mod array;
pub mod bench;
pub mod body;
pub mod dataset;
pub mod signal;
pub mod signal_args;
pub mod wake;

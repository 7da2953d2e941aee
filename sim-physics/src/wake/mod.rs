//! Periodic point-vortex wakes (conventions §4-6).
//!
//! A wake is a strip of `N` point vortices repeated with period `L` along x (paper eq. 3). The
//! simulator works in the body frame: every vortex is advected by `U_inf = 1` along +x plus the
//! velocity induced by all the others and their periodic images; the body does not act back on
//! the wake.
//!
//! - [`strip`]: the general N-vortex strip (velocities, Hamiltonian, impulse, RK4).
//! - [`street`]: 2S streets (vK, rvK), which translate rigidly and are integrated exactly.
//! - [`pair`]: glide-reflective 2P wakes; only vortices 1 and 2 are integrated, 3 and 4 follow
//!   from the glide symmetry.
//! - [`regime`]: the reduced Hamiltonian H(X, Y; gamma, P), its critical points and the
//!   topological regime (E1, O1, O2, other) of a level curve.
//! - [`spec`]: [`WakeSpec`], the parameters of one wake and its truth label.

pub mod pair;
pub mod regime;
pub mod spec;
pub mod street;
pub mod strip;

/// Complex positions and velocities (`x + i y`, `u + i v`).
pub type C64 = nalgebra::Complex<f64>;

pub use regime::{
    Classification, CriticalKind, CriticalPoint, Regime, RegimeClassifier, RegimeError,
    cached_classifier,
};
pub use spec::{SpecError, WakeSpec};
pub use street::StreetKind;
pub use strip::Vortex;

//! # sim-publisher
//!
//! Physics of the lateral-line benchmark (SPEC sections 1-7): periodic point-vortex wakes,
//! the NACA 0020 lumped-vortex body and the sensor signal U'(t).
//! (Module overview: filled in by the simulator work.)

//! # sim-publisher
//!
//! Physics of the lateral-line benchmark (SPEC sections 1-7): periodic point-vortex wakes,
//! the NACA 0020 lumped-vortex body and the sensor signal U'(t); and on top of it the library
//! builder, the accuracy study, the report figures and the iceoryx2 sample publisher.
//! (Module overview: filled in by the simulator work.)

// Physics (simulator issue).
pub mod body;
pub mod dataset;
pub mod signal;
pub mod wake;

// Library construction, accuracy study and figures (evaluation issue).
pub mod evaluation;
pub mod library_build;
pub mod report;

// Live stream over iceoryx2 (pipeline issue).
pub mod publish;

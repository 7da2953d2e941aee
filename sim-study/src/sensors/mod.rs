//! Sensors: how many, which kind, where (the paper's questions about the lateral line).
//!
//! Files, each importing only those before it: [`pool`] (the candidate channels simulated once,
//! noise-free, and a configuration's noisy windows), [`score`] (a configuration's array
//! library from the library split, scored by the kNN vote on another split) and [`study`]
//! (the configurations, the placement search on validation wakes, the test table).

pub mod pool;
pub mod score;
pub mod study;

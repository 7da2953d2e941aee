//! Library construction from simulated wakes (stub).

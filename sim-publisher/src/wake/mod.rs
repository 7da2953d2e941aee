//! Periodic point-vortex wakes (stub).

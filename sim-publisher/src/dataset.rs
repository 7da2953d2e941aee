//! Benchmark-protocol datasets (stub).

//! The sensor signal U(t) (stub).

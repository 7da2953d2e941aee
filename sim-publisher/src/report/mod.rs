//! Report figures (stub).

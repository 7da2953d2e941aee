//! Accuracy study over k and library size (stub).

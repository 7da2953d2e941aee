//! Placeholder: the classifier-core work replaces this with the per-window criterion bench.
fn main() {}

//! Placeholder: the simulator work replaces this with the dataset benchmark.
fn main() {}

//! Control-step benchmarks (being written).
fn main() {}

//! Benchmarks: spatial (being written).
fn main() {
    divan::main();
}

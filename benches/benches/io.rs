//! Benchmarks: io (being written).
fn main() {
    divan::main();
}

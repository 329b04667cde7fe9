//! Benchmarks: normals (being written).
fn main() {
    divan::main();
}

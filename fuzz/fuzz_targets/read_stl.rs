#![no_main]
//! The STL reader on arbitrary bytes (fuzz/README.md).
libfuzzer_sys::fuzz_target!(|data: &[u8]| pointweave_fuzz::read_as("stl", data));

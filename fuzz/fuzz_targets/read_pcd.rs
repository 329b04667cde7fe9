#![no_main]
//! The PCD reader on arbitrary bytes (fuzz/README.md).
libfuzzer_sys::fuzz_target!(|data: &[u8]| pointweave_fuzz::read_as("pcd", data));

//! STL (ASCII and binary).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = lamina::io::read_stl_bytes(data, "fuzz.stl");
});

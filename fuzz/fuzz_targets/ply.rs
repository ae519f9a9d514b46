//! PLY (ASCII and binary, clouds and meshes).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = lamina::io::read_ply_bytes(data, "fuzz.ply");
});

//! `.path` trajectories (thesis File 1).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = lamina::io::read_path_str(text, "fuzz.path");
    }
});

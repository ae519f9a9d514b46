//! `.carmen` logs: any text parses or fails with an error, never panics, hangs or
//! allocates without bound.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = lamina::io::read_carmen_str(text, "fuzz.carmen");
    }
});

//! OBJ meshes.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = lamina::io::read_obj_mesh_str(text, "fuzz.obj");
    }
});

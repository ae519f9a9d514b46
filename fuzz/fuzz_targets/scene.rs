//! Scene TOML files (meshes named in them are looked up in an empty directory).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = lamina::sim::Scene::from_toml_str(text, "fuzz.toml", std::path::Path::new("/nonexistent-lamina-fuzz"));
    }
});

//! Shared helpers: a tiny seeded generator and access to ../shared/data.

use std::path::PathBuf;

/// xorshift64*: deterministic numbers for tests without the crate's RNG.
pub struct Rng(pub u64);
impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545F4914F6CDD1D)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// `../shared/data/<rel>` if present. When absent: `None` (the test skips, saying so),
/// or a panic when LAMINA_REQUIRE_SHARED=1.
pub fn shared(rel: &str) -> Option<PathBuf> {
    let root = std::env::var_os("LAMINA_SHARED_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data"));
    let p = root.join(rel);
    if p.exists() {
        return Some(p);
    }
    if std::env::var("LAMINA_REQUIRE_SHARED").is_ok_and(|v| v == "1") {
        panic!("{} is required (LAMINA_REQUIRE_SHARED=1) but absent", p.display());
    }
    eprintln!(
        "skipped: {} is absent (the shared data set lives beside the repository)",
        p.display()
    );
    None
}

pub fn tmpdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("temp dir")
}

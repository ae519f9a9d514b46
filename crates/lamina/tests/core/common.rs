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

/// A sphere of radius r: an octahedron subdivided `levels` times, pushed to the sphere.
pub fn sphere(r: f64, levels: u32) -> lamina::geom::TriMesh {
    let mut v: Vec<[f64; 3]> = vec![
        [1., 0., 0.],
        [-1., 0., 0.],
        [0., 1., 0.],
        [0., -1., 0.],
        [0., 0., 1.],
        [0., 0., -1.],
    ];
    let mut t: Vec<[u32; 3]> = vec![
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    for _ in 0..levels {
        let mut mid = std::collections::HashMap::new();
        let mut nt = vec![];
        let mut m = |a: u32, b: u32, v: &mut Vec<[f64; 3]>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let (p, q) = (v[a as usize], v[b as usize]);
                v.push([(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0, (p[2] + q[2]) / 2.0]);
                v.len() as u32 - 1
            })
        };
        for &[a, b, c] in &t {
            let (ab, bc, ca) = (m(a, b, &mut v), m(b, c, &mut v), m(c, a, &mut v));
            nt.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        }
        t = nt;
    }
    for p in &mut v {
        let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        *p = [r * p[0] / l, r * p[1] / l, r * p[2] / l];
    }
    lamina::geom::TriMesh::new(v, t).expect("sphere")
}

/// A built-in scene swept the thesis's way (`spacing` between scans), simulated with
/// the LMS400 noise of `seed` (or none): the simulator's configuration and the log.
pub fn builtin_log(scene: &str, spacing: f64, seed: Option<u64>) -> (lamina::sim::SimConfig, lamina::scan::ScanLog) {
    use lamina::sim::{simulate, thesis_sweep, NoiseModel, Scene, SimConfig, SweepParams};
    let scene = Scene::builtin(scene, 1.0).expect("scene");
    let traj = thesis_sweep(
        &scene,
        &lamina::frames::HandEye::default(),
        &SweepParams {
            spacing,
            ..Default::default()
        },
    )
    .expect("sweep");
    let cfg = match seed {
        Some(seed) => SimConfig {
            noise: Some(NoiseModel::lms400()),
            seed,
            ..Default::default()
        },
        None => SimConfig::default(),
    };
    let (log, _) = simulate(&scene, &traj, &cfg).expect("sim");
    (cfg, log)
}

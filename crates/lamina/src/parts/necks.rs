//! Part boundaries where the surface narrows: each arc of the simplified Reeb graph is cut
//! at its deepest neck — the level set of μ shortest against the widest level set on
//! either side of it — when that one is narrower than [`NECK`] × both.
//!
//! The level sets are sampled at [`LEVELS`] values across the arc's μ range; a level
//! set's length is the sum, over the arc's faces it crosses, of the segment it cuts
//! through the face (μ linear on each face). The neck is looked for away from the arc's
//! ends (the first and last [`END`] levels), where the level sets close around a tip or
//! open onto a saddle. One cut per arc, one pass: O(faces · levels).

use super::*;

/// A neck is narrower than this fraction of the widest level set on either side.
pub(super) const NECK: f64 = 0.8;
/// Level sets sampled per arc.
const LEVELS: usize = 32;
/// Levels skipped at each end of an arc.
const END: usize = 3;

/// The length of μ's level set `c` through the face `t` (0 when it does not cross).
fn crossing(m: &TriMesh, mu: &[f64], t: [u32; 3], c: f64) -> f64 {
    let mut pts: Vec<nalgebra::Vector3<f64>> = Vec::with_capacity(2);
    for e in 0..3 {
        let (a, b) = (t[e] as usize, t[(e + 1) % 3] as usize);
        let (ma, mb) = (mu[a], mu[b]);
        if (ma < c) != (mb < c) {
            let s = (c - ma) / (mb - ma);
            let (pa, pb) = (
                nalgebra::Vector3::from(m.vertices[a]),
                nalgebra::Vector3::from(m.vertices[b]),
            );
            pts.push(pa + (pb - pa) * s);
        }
    }
    if pts.len() == 2 {
        (pts[0] - pts[1]).norm()
    } else {
        0.0
    }
}

/// The level sets of μ across the faces `fs`: [`LEVELS`] − 1 values evenly inside their
/// μ range, and the length of each (smoothed); None when μ is constant on them.
fn profile(m: &TriMesh, mu: &[f64], fs: &[usize]) -> Option<(Vec<f64>, Vec<f64>)> {
    let (lo, hi) = fs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &f| {
        let t = m.triangles[f];
        t.iter()
            .fold((a, b), |(a, b), &v| (a.min(mu[v as usize]), b.max(mu[v as usize])))
    });
    if !(hi > lo) {
        return None;
    }
    let levels: Vec<f64> = (1..LEVELS).map(|k| lo + (hi - lo) * k as f64 / LEVELS as f64).collect();
    let mut len = vec![0.0; levels.len()];
    for &f in fs {
        let t = m.triangles[f];
        let (a, b) = t.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(mu[v as usize]), b.max(mu[v as usize]))
        });
        for (k, &c) in levels.iter().enumerate() {
            if c > a && c < b {
                len[k] += crossing(m, mu, t, c);
            }
        }
    }
    // a noisy surface's level sets zigzag: their lengths scatter by ±10 % about the
    // shape's, and the widest of 30 such is an outlier; a running mean of three levels
    // takes the noise out, not a narrowing spanning several levels
    let len = (0..len.len())
        .map(|k| {
            let w = &len[k.saturating_sub(1)..(k + 2).min(len.len())];
            w.iter().sum::<f64>() / w.len() as f64
        })
        .collect();
    Some((levels, len))
}

/// Cuts every region of `face_region` (0..count) at its neck, if it has one: the faces
/// above the neck's level (by their mean μ) become a new region. Returns the new count
/// and, per region, the length of its widest sampled level set.
pub(super) fn split_at_necks(m: &TriMesh, mu: &[f64], face_region: &mut [u32], count: usize) -> (usize, Vec<f64>) {
    let fmu: Vec<f64> = m
        .triangles
        .iter()
        .map(|t| t.iter().map(|&v| mu[v as usize]).sum::<f64>() / 3.0)
        .collect();
    let mut faces: Vec<Vec<usize>> = vec![vec![]; count];
    for (f, &r) in face_region.iter().enumerate() {
        faces[r as usize].push(f);
    }
    let mut widest = vec![0.0; count];
    let mut n = count;
    for r in 0..count {
        let fs = &faces[r];
        let Some((levels, len)) = profile(m, mu, fs) else {
            continue;
        };
        let top = len.iter().copied().fold(0.0, f64::max);
        widest[r] = top;
        if len.len() <= 2 * END {
            continue;
        }
        // the deepest narrowing: the level set shortest against the widest on either
        // side of it (near a tip the level sets are short but nothing above is wider)
        let mut best: Option<(f64, usize, f64, f64)> = None;
        for k in END..len.len() - END {
            let below = len[..k].iter().copied().fold(0.0, f64::max);
            let above = len[k + 1..].iter().copied().fold(0.0, f64::max);
            let ratio = len[k] / below.min(above).max(f64::MIN_POSITIVE);
            if best.is_none_or(|b| ratio < b.0) {
                best = Some((ratio, k, below, above));
            }
        }
        let Some((ratio, k, below, above)) = best else {
            continue;
        };
        if !(ratio < NECK) {
            continue;
        }
        // the faces above the neck become region n
        let c = levels[k];
        let mut moved = false;
        for &f in fs {
            if fmu[f] > c {
                face_region[f] = n as u32;
                moved = true;
            }
        }
        if moved {
            widest[r] = below;
            widest.push(above);
            n += 1;
        }
    }
    (n, widest)
}

/// Per pair of adjacent regions, the length of the level set of μ along their border: at
/// the mean μ of the border's vertices, through the faces around them (a border follows
/// mesh edges and zigzags; the level set it stands for is what a part boundary measures).
pub(super) fn border_widths(
    m: &TriMesh,
    mu: &[f64],
    s: &super::mu::Surface,
    face_region: &[u32],
) -> FxHashMap<(u32, u32), f64> {
    // the border's vertices per pair, and the faces around them
    let mut verts: FxHashMap<(u32, u32), Vec<u32>> = FxHashMap::default();
    for (key, (a, b)) in s.borders(face_region) {
        verts.entry(key).or_default().extend([a, b]);
    }
    let mut faces_of: Vec<Vec<u32>> = vec![vec![]; m.vertices.len()];
    for (f, t) in m.triangles.iter().enumerate() {
        for &v in t {
            faces_of[v as usize].push(f as u32);
        }
    }
    let mut out = FxHashMap::default();
    for (key, mut vs) in verts {
        vs.sort_unstable();
        vs.dedup();
        let c = vs.iter().map(|&v| mu[v as usize]).sum::<f64>() / vs.len() as f64;
        let mut fs: Vec<u32> = vs.iter().flat_map(|&v| faces_of[v as usize].iter().copied()).collect();
        fs.sort_unstable();
        fs.dedup();
        let w: f64 = fs
            .iter()
            .filter(|&&f| face_region[f as usize] == key.0 || face_region[f as usize] == key.1)
            .map(|&f| crossing(m, mu, m.triangles[f as usize], c))
            .sum();
        out.insert(key, w);
    }
    out
}

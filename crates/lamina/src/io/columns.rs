//! Where a cloud's attributes sit among a file's per-point values, and what they are
//! called — shared by the PCD and PLY readers and writers. The names are PCL's and
//! Open3D's: `x y z`, `normal_x normal_y normal_z` (PCD; PLY's `nx ny nz`, as Open3D,
//! MeshLab and CloudCompare read it, and PCL's `normal_x…` read too), `curvature`,
//! `intensity`, PCL's viewpoint fields `vp_x vp_y vp_z`; lamina's own `scan` and `ray`.
//! Must not: know a format's encoding (that is the format's module).

use crate::geom::Cloud;

/// The columns of x y z (required), and of the normals, curvature, viewpoints, scan,
/// ray and intensity when the file has them.
pub(super) struct Columns {
    xyz: [usize; 3],
    normal: Option<[usize; 3]>,
    curvature: Option<usize>,
    viewpoint: Option<[usize; 3]>,
    scan: Option<usize>,
    ray: Option<usize>,
    intensity: Option<usize>,
}

/// The names a format may give the normal's components, in the order they are tried.
pub(super) const NORMAL_NAMES: [[&str; 3]; 2] = [["normal_x", "normal_y", "normal_z"], ["nx", "ny", "nz"]];

impl Columns {
    /// The columns among `names`; `None` without x, y and z.
    pub(super) fn find(names: &[&str]) -> Option<Self> {
        let col = |n: &str| names.iter().position(|p| *p == n);
        let tri = |[a, b, c]: [&str; 3]| match (col(a), col(b), col(c)) {
            (Some(a), Some(b), Some(c)) => Some([a, b, c]),
            _ => None,
        };
        Some(Self {
            xyz: tri(["x", "y", "z"])?,
            normal: NORMAL_NAMES.into_iter().find_map(tri),
            curvature: col("curvature"),
            viewpoint: tri(["vp_x", "vp_y", "vp_z"]),
            scan: col("scan"),
            ray: col("ray"),
            intensity: col("intensity"),
        })
    }

    /// An empty cloud with room for `n` points and the attributes the columns name.
    pub(super) fn cloud(&self, n: usize) -> Cloud {
        Cloud {
            points: Vec::with_capacity(n),
            normals: self.normal.map(|_| Vec::with_capacity(n)),
            curvature: self.curvature.map(|_| Vec::with_capacity(n)),
            viewpoints: self.viewpoint.map(|_| Vec::with_capacity(n)),
            scan: self.scan.map(|_| Vec::with_capacity(n)),
            ray: self.ray.map(|_| Vec::with_capacity(n)),
            intensity: self.intensity.map(|_| Vec::with_capacity(n)),
        }
    }

    /// One point's values onto the cloud.
    pub(super) fn push(&self, c: &mut Cloud, vals: &[f64]) {
        let three = |i: [usize; 3]| [vals[i[0]], vals[i[1]], vals[i[2]]];
        c.points.push(three(self.xyz));
        if let (Some(v), Some(i)) = (c.normals.as_mut(), self.normal) {
            v.push(three(i));
        }
        if let (Some(v), Some(i)) = (c.curvature.as_mut(), self.curvature) {
            v.push(vals[i]);
        }
        if let (Some(v), Some(i)) = (c.viewpoints.as_mut(), self.viewpoint) {
            v.push(three(i));
        }
        if let (Some(v), Some(i)) = (c.scan.as_mut(), self.scan) {
            v.push(vals[i] as u32);
        }
        if let (Some(v), Some(i)) = (c.ray.as_mut(), self.ray) {
            v.push(vals[i] as u32);
        }
        if let (Some(v), Some(i)) = (c.intensity.as_mut(), self.intensity) {
            v.push(vals[i]);
        }
    }
}

/// How wide the floating-point fields of a written cloud are. Single (float32) is what
/// PCL's point types hold and what PCL before 1.14.1 can load; double keeps every bit of
/// lamina's float64 coordinates. Scan and ray indices are uint32 either way.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Precision {
    #[default]
    Single,
    Double,
}

impl Precision {
    /// Bytes per floating-point value.
    pub fn size(self) -> usize {
        match self {
            Precision::Single => 4,
            Precision::Double => 8,
        }
    }
}

/// One written column's values.
pub(super) enum Values<'a> {
    Float(Vec<f64>),
    Float1(&'a [f64]),
    Index(&'a [u32]),
}

/// One value of a written column.
pub(super) enum Cell {
    Float(f64),
    Index(u32),
}

impl Values<'_> {
    pub(super) fn at(&self, i: usize) -> Cell {
        match self {
            Values::Float(v) => Cell::Float(v[i]),
            Values::Float1(v) => Cell::Float(v[i]),
            Values::Index(v) => Cell::Index(v[i]),
        }
    }
}

/// A cloud's columns as written, in file order: (PCD name, PLY name, values).
pub(super) fn out_columns(cloud: &Cloud) -> Vec<(&'static str, &'static str, Values<'_>)> {
    fn three(v: &[[f64; 3]], k: usize) -> Values<'static> {
        Values::Float(v.iter().map(|p| p[k]).collect())
    }
    let mut out = vec![
        ("x", "x", three(&cloud.points, 0)),
        ("y", "y", three(&cloud.points, 1)),
        ("z", "z", three(&cloud.points, 2)),
    ];
    if let Some(v) = &cloud.normals {
        for (k, (pcd, ply)) in NORMAL_NAMES[0].into_iter().zip(NORMAL_NAMES[1]).enumerate() {
            out.push((pcd, ply, three(v, k)));
        }
    }
    if let Some(v) = &cloud.curvature {
        out.push(("curvature", "curvature", Values::Float1(v)));
    }
    if let Some(v) = &cloud.viewpoints {
        for (k, name) in ["vp_x", "vp_y", "vp_z"].into_iter().enumerate() {
            out.push((name, name, three(v, k)));
        }
    }
    if let Some(v) = &cloud.intensity {
        out.push(("intensity", "intensity", Values::Float1(v)));
    }
    if let Some(v) = &cloud.scan {
        out.push(("scan", "scan", Values::Index(v)));
    }
    if let Some(v) = &cloud.ray {
        out.push(("ray", "ray", Values::Index(v)));
    }
    out
}

/// Value `i` of a column appended as little- or big-endian bytes at `prec`.
pub(super) fn push_bytes(out: &mut Vec<u8>, col: &Values<'_>, i: usize, prec: Precision, big: bool) {
    match (col.at(i), prec) {
        (Cell::Index(u), _) => out.extend_from_slice(&if big { u.to_be_bytes() } else { u.to_le_bytes() }),
        (Cell::Float(f), Precision::Single) => {
            let f = f as f32;
            out.extend_from_slice(&if big { f.to_be_bytes() } else { f.to_le_bytes() })
        }
        (Cell::Float(f), Precision::Double) => {
            out.extend_from_slice(&if big { f.to_be_bytes() } else { f.to_le_bytes() })
        }
    }
}

/// Value `i` of a column appended as text at `prec` (the shortest text that reads back
/// to the written value).
pub(super) fn push_text(s: &mut String, col: &Values<'_>, i: usize, prec: Precision) {
    use std::fmt::Write as _;
    match (col.at(i), prec) {
        (Cell::Index(u), _) => {
            let _ = write!(s, "{u}");
        }
        (Cell::Float(f), Precision::Single) => super::text::push_f32(s, f as f32),
        (Cell::Float(f), Precision::Double) => super::text::push_f64(s, f),
    }
}

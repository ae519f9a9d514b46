//! Where a cloud's attributes sit among a file's per-point values — shared by the PCD and
//! PLY readers, which differ only in what they call the normals.

use crate::geom::Cloud;

/// The columns of x y z (required), and of the normals, viewpoints, scan, ray and
/// intensity when the file has them.
pub(super) struct Columns {
    xyz: [usize; 3],
    normal: Option<[usize; 3]>,
    viewpoint: Option<[usize; 3]>,
    scan: Option<usize>,
    ray: Option<usize>,
    intensity: Option<usize>,
}

impl Columns {
    /// The columns among `names` (`normal`: the format's names of the normal's three
    /// components); `None` without x, y and z.
    pub(super) fn find(names: &[&str], normal: [&str; 3]) -> Option<Self> {
        let col = |n: &str| names.iter().position(|p| *p == n);
        let tri = |[a, b, c]: [&str; 3]| match (col(a), col(b), col(c)) {
            (Some(a), Some(b), Some(c)) => Some([a, b, c]),
            _ => None,
        };
        Some(Self {
            xyz: tri(["x", "y", "z"])?,
            normal: tri(normal),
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

//! Procedural closed meshes: spheres, ellipsoids, capsules, boxes, surfaces of
//! revolution and tubes, and the built-in objects made from them in the spirit of
//! the thesis's set (doll, jug, horse, small table, T block).
//!
//! Every built-in object stands on z = 0, centred on the z axis, in metres, at
//! roughly the size of the thesis's objects (15–26 cm). `detail` scales the
//! tessellation (1 = default; the triangle count grows as detail²).

use crate::frames::rot_z;
use crate::geom::TriMesh;
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::{PI, TAU};

/// Names of the built-in objects.
pub const BUILTIN_OBJECTS: [&str; 5] = ["doll", "jug", "horse", "table", "t"];

/// A closed surface of revolution about z from a profile of `(r, z)` points walked
/// from the bottom pole (r = 0) to the top pole (r = 0), counter-clockwise seen with
/// the solid on the left; `seg` segments around.
pub fn revolve(profile: &[(f64, f64)], seg: usize) -> TriMesh {
    debug_assert!(profile.len() >= 3 && seg >= 3, "profile needs ≥ 3 points, ≥ 3 segments");
    let inner = &profile[1..profile.len() - 1];
    let mut v = vec![[0.0, 0.0, profile[0].1]];
    for &(r, z) in inner {
        for j in 0..seg {
            let a = TAU * j as f64 / seg as f64;
            v.push([r * a.cos(), r * a.sin(), z]);
        }
    }
    let top = v.len() as u32;
    v.push([0.0, 0.0, profile[profile.len() - 1].1]);
    let ring = |i: usize, j: usize| (1 + i * seg + j % seg) as u32;
    let mut t = Vec::new();
    for j in 0..seg {
        t.push([0, ring(0, j + 1), ring(0, j)]);
    }
    for i in 0..inner.len() - 1 {
        for j in 0..seg {
            let (a, b, c, d) = (ring(i, j), ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j));
            t.push([a, b, c]);
            t.push([a, c, d]);
        }
    }
    let last = inner.len() - 1;
    for j in 0..seg {
        t.push([top, ring(last, j), ring(last, j + 1)]);
    }
    TriMesh {
        vertices: v,
        triangles: t,
    }
}

/// An ellipsoid with semi-axes `radii` at `center`.
pub fn ellipsoid(center: [f64; 3], radii: [f64; 3], detail: f64) -> TriMesh {
    let n = ((24.0 * detail) as usize).max(6);
    let profile: Vec<(f64, f64)> = (0..=n)
        .map(|i| {
            let a = -PI / 2.0 + PI * i as f64 / n as f64;
            (a.cos().max(0.0), a.sin())
        })
        .collect();
    let mut m = revolve(&profile, 2 * n);
    for p in &mut m.vertices {
        *p = [
            center[0] + p[0] * radii[0],
            center[1] + p[1] * radii[1],
            center[2] + p[2] * radii[2],
        ];
    }
    m
}

/// A sphere.
pub fn sphere(center: [f64; 3], r: f64, detail: f64) -> TriMesh {
    ellipsoid(center, [r, r, r], detail)
}

/// Rotation taking +z to the unit vector `d`.
fn frame_z_to(d: Vector3<f64>) -> Matrix3<f64> {
    let z = d.normalize();
    let helper = if z.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let x = helper.cross(&z).normalize();
    let y = z.cross(&x);
    Matrix3::from_columns(&[x, y, z])
}

/// A capsule: the cylinder of radius `r` from `a` to `b` with hemispherical ends.
pub fn capsule(a: [f64; 3], b: [f64; 3], r: f64, detail: f64) -> TriMesh {
    let (pa, pb) = (Vector3::from(a), Vector3::from(b));
    let len = (pb - pa).norm();
    let n = ((12.0 * detail) as usize).max(4);
    let mut profile = Vec::new();
    for i in 0..=n {
        let t = -PI / 2.0 + (PI / 2.0) * i as f64 / n as f64;
        profile.push((r * t.cos(), r * t.sin()));
    }
    for i in 0..=n {
        let t = (PI / 2.0) * i as f64 / n as f64;
        profile.push((r * t.cos(), len + r * t.sin()));
    }
    profile[0].0 = 0.0;
    let l = profile.len() - 1;
    profile[l].0 = 0.0;
    let mut m = revolve(&profile, 4 * n);
    let rot = frame_z_to(pb - pa);
    for p in &mut m.vertices {
        let q = pa + rot * Vector3::from(*p);
        *p = [q.x, q.y, q.z];
    }
    m
}

/// An axis-aligned box from `lo` to `hi`.
pub fn cuboid(lo: [f64; 3], hi: [f64; 3]) -> TriMesh {
    let v: Vec<[f64; 3]> = (0..8)
        .map(|i| {
            [
                if i & 1 == 0 { lo[0] } else { hi[0] },
                if i & 2 == 0 { lo[1] } else { hi[1] },
                if i & 4 == 0 { lo[2] } else { hi[2] },
            ]
        })
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let mut t = Vec::new();
    for q in quads {
        t.push([q[0], q[1], q[2]]);
        t.push([q[0], q[2], q[3]]);
    }
    TriMesh {
        vertices: v,
        triangles: t,
    }
}

/// A closed tube of radius `r` along the polyline `path` (flat end caps).
pub fn tube(path: &[[f64; 3]], r: f64, detail: f64) -> TriMesh {
    let seg = ((16.0 * detail) as usize).max(6);
    let pts: Vec<Vector3<f64>> = path.iter().map(|p| Vector3::from(*p)).collect();
    let mut v = Vec::new();
    let mut t = Vec::new();
    let mut prev_x: Option<Vector3<f64>> = None;
    for i in 0..pts.len() {
        let d = if i == 0 {
            pts[1] - pts[0]
        } else if i == pts.len() - 1 {
            pts[i] - pts[i - 1]
        } else {
            pts[i + 1] - pts[i - 1]
        }
        .normalize();
        // parallel transport of the ring's x axis
        let x = match prev_x {
            Some(px) => (px - d * px.dot(&d)).normalize(),
            None => frame_z_to(d).column(0).into_owned(),
        };
        prev_x = Some(x);
        let y = d.cross(&x);
        for j in 0..seg {
            let a = TAU * j as f64 / seg as f64;
            let q = pts[i] + (x * a.cos() + y * a.sin()) * r;
            v.push([q.x, q.y, q.z]);
        }
    }
    let ring = |i: usize, j: usize| (i * seg + j % seg) as u32;
    for i in 0..pts.len() - 1 {
        for j in 0..seg {
            t.push([ring(i, j), ring(i + 1, j + 1), ring(i + 1, j)]);
            t.push([ring(i, j), ring(i, j + 1), ring(i + 1, j + 1)]);
        }
    }
    let c0 = v.len() as u32;
    v.push(path[0]);
    let c1 = v.len() as u32;
    v.push(path[path.len() - 1]);
    let last = pts.len() - 1;
    for j in 0..seg {
        t.push([c0, ring(0, j + 1), ring(0, j)]);
        t.push([c1, ring(last, j), ring(last, j + 1)]);
    }
    TriMesh {
        vertices: v,
        triangles: t,
    }
}

fn union(parts: Vec<TriMesh>) -> TriMesh {
    let mut m = TriMesh::default();
    for p in &parts {
        m.append(p);
    }
    m
}

/// A doll ≈ 26 cm tall: head, body, two arms, two legs.
pub fn doll(detail: f64) -> TriMesh {
    union(vec![
        sphere([0.0, 0.0, 0.218], 0.035, detail),
        ellipsoid([0.0, 0.0, 0.14], [0.045, 0.03, 0.06], detail),
        capsule([-0.032, 0.0, 0.18], [-0.085, 0.0, 0.11], 0.013, detail),
        capsule([0.032, 0.0, 0.18], [0.085, 0.0, 0.11], 0.013, detail),
        capsule([-0.025, 0.0, 0.1], [-0.03, 0.0, 0.015], 0.015, detail),
        capsule([0.025, 0.0, 0.1], [0.03, 0.0, 0.015], 0.015, detail),
    ])
}

/// A jug ≈ 20 cm tall: a closed body of revolution (a belly narrowing to a straight
/// neck, so nothing overhangs) with a handle whose ends sink into the body.
pub fn jug(detail: f64) -> TriMesh {
    let n = ((40.0 * detail) as usize).max(8);
    let radius = |z: f64| {
        if z <= 0.16 {
            0.04 + 0.025 * (PI * z / 0.16).sin()
        } else {
            0.04
        }
    };
    let mut profile = vec![(0.0, 0.0)];
    for i in 0..=n {
        let z = 0.2 * i as f64 / n as f64;
        profile.push((radius(z), z));
    }
    profile.push((0.0, 0.2));
    let body = revolve(&profile, 2 * n);
    let m = n;
    let handle: Vec<[f64; 3]> = (0..=m)
        .map(|i| {
            let a = -PI / 2.0 + PI * i as f64 / m as f64;
            [0.05 + 0.055 * a.cos(), 0.0, 0.11 + 0.05 * a.sin()]
        })
        .collect();
    union(vec![body, tube(&handle, 0.009, detail)])
}

/// A horse ≈ 27 cm long, 22 cm tall: body, four legs, neck, head, tail.
pub fn horse(detail: f64) -> TriMesh {
    let mut parts = vec![
        capsule([-0.06, 0.0, 0.12], [0.06, 0.0, 0.12], 0.04, detail),
        capsule([0.07, 0.0, 0.13], [0.1, 0.0, 0.19], 0.022, detail),
        capsule([0.1, 0.0, 0.195], [0.135, 0.0, 0.175], 0.018, detail),
        capsule([-0.085, 0.0, 0.135], [-0.11, 0.0, 0.08], 0.008, detail),
    ];
    for (x, y) in [(0.055, 0.025), (0.055, -0.025), (-0.055, 0.025), (-0.055, -0.025)] {
        parts.push(capsule([x, y, 0.11], [x, y, 0.012], 0.012, detail));
    }
    union(parts)
}

/// A small table 20 × 14 cm, 13.5 cm tall: top and four legs.
pub fn small_table(_detail: f64) -> TriMesh {
    let mut parts = vec![cuboid([-0.1, -0.07, 0.12], [0.1, 0.07, 0.135])];
    for (x, y) in [(-0.08, -0.05), (-0.08, 0.05), (0.08, -0.05), (0.08, 0.05)] {
        parts.push(cuboid([x - 0.0075, y - 0.0075, 0.0], [x + 0.0075, y + 0.0075, 0.1205]));
    }
    union(parts)
}

/// An upright T block 16 cm wide, 20 cm tall: a stem and a cross bar.
pub fn t_block(_detail: f64) -> TriMesh {
    union(vec![
        cuboid([-0.02, -0.02, 0.0], [0.02, 0.02, 0.1605]),
        cuboid([-0.08, -0.02, 0.16], [0.08, 0.02, 0.2]),
    ])
}

/// A built-in object by name (see [`BUILTIN_OBJECTS`]).
pub fn builtin(name: &str, detail: f64) -> Option<TriMesh> {
    let m = match name {
        "doll" => doll(detail),
        "jug" => jug(detail),
        "horse" => horse(detail),
        "table" => small_table(detail),
        "t" | "T" => t_block(detail),
        _ => return None,
    };
    // tessellated round ends need not touch z = 0 exactly: stand the object on it
    let z0 = m.bounds().map_or(0.0, |(lo, _)| lo[2]);
    Some(m.translated([0.0, 0.0, -z0]))
}

/// Rotates a mesh about the z axis (radians).
pub fn yawed(m: &TriMesh, yaw: f64) -> TriMesh {
    let r = rot_z(yaw);
    TriMesh {
        vertices: m.vertices.iter().map(|v| (r * Vector3::from(*v)).into()).collect(),
        triangles: m.triangles.clone(),
    }
}

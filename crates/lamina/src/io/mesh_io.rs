//! Triangle meshes by extension: OBJ, PLY (ascii/binary) and STL (ascii/binary).
//! STL stores unshared corners; they are merged by exact position.

use super::obj::read_obj_mesh_str;
use super::ply::{read_ply_bytes, write_ply_mesh, PlyEncoding};
use super::text::utf8;
use super::{display, ext, read_bytes, write_atomic};
use crate::error::{Error, Result};
use crate::geom::TriMesh;
use std::collections::HashMap;
use std::io::Write;
use std::path::Path;

/// Reads a triangle mesh: `.obj`, `.ply` or `.stl`.
pub fn read_mesh(path: &Path) -> Result<TriMesh> {
    let name = display(path);
    let data = read_bytes(path)?;
    match ext(path).as_str() {
        "obj" => read_obj_mesh_str(utf8(&data, &name)?, &name),
        "ply" => {
            let d = read_ply_bytes(&data, &name)?;
            if d.triangles.is_empty() {
                return Err(Error::parse(&name, 1, "PLY has no faces: not a mesh"));
            }
            d.into_mesh()
        }
        "stl" => read_stl_bytes(&data, &name),
        e => Err(Error::invalid(format!(
            "{name}: unknown mesh extension '.{e}' (expected .obj, .ply or .stl)"
        ))),
    }
}

/// Writes a triangle mesh: `.ply` (binary little-endian) or `.obj`.
pub fn write_mesh(path: &Path, mesh: &TriMesh) -> Result<()> {
    match ext(path).as_str() {
        "ply" => write_ply_mesh(path, mesh, PlyEncoding::BinaryLittleEndian),
        "obj" => {
            mesh.validate()?;
            write_atomic(path, |w| {
                for v in &mesh.vertices {
                    writeln!(w, "v {} {} {}", v[0], v[1], v[2])?;
                }
                for t in &mesh.triangles {
                    writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
                }
                Ok(())
            })
        }
        e => Err(Error::invalid(format!(
            "{}: unknown mesh extension '.{e}' (expected .ply or .obj)",
            path.display()
        ))),
    }
}

struct Welder {
    map: HashMap<[u64; 3], u32>,
    vertices: Vec<[f64; 3]>,
}

impl Welder {
    fn id(&mut self, v: [f64; 3]) -> u32 {
        let key = v.map(|c| if c == 0.0 { 0 } else { c.to_bits() });
        let next = self.vertices.len() as u32;
        *self.map.entry(key).or_insert_with(|| {
            self.vertices.push(v);
            next
        })
    }
}

/// Parses STL (binary if the size matches the binary layout, else ascii).
pub fn read_stl_bytes(data: &[u8], file: &str) -> Result<TriMesh> {
    let mut w = Welder {
        map: HashMap::new(),
        vertices: vec![],
    };
    let mut tris = Vec::new();
    let binary_count =
        (data.len() >= 84).then(|| u32::from_le_bytes(data[80..84].try_into().expect("4 bytes")) as usize);
    let is_binary = binary_count.is_some_and(|n| n.checked_mul(50).and_then(|b| b.checked_add(84)) == Some(data.len()));
    if is_binary || !data.starts_with(b"solid") {
        let n = binary_count.ok_or_else(|| Error::ParseBinary {
            file: file.into(),
            offset: data.len() as u64,
            msg: "shorter than a binary STL header (84 bytes)".into(),
        })?;
        let need = 84 + n.saturating_mul(50);
        if need > data.len() {
            return Err(Error::ParseBinary {
                file: file.into(),
                offset: data.len() as u64,
                msg: format!(
                    "binary STL declares {n} triangles ({need} bytes), file has {} (truncated)",
                    data.len()
                ),
            });
        }
        for t in 0..n {
            let rec = &data[84 + 50 * t..84 + 50 * (t + 1)];
            let mut ids = [0u32; 3];
            for (k, id) in ids.iter_mut().enumerate() {
                let mut v = [0.0; 3];
                for (c, vc) in v.iter_mut().enumerate() {
                    let o = 12 + 12 * k + 4 * c;
                    *vc = f32::from_le_bytes(rec[o..o + 4].try_into().expect("4 bytes")) as f64;
                }
                if !crate::geom::all_finite(&v) {
                    return Err(Error::ParseBinary {
                        file: file.into(),
                        offset: (84 + 50 * t) as u64,
                        msg: "non-finite vertex".into(),
                    });
                }
                *id = w.id(v);
            }
            tris.push(ids);
        }
    } else {
        let text = utf8(data, file)?;
        let mut corner: Vec<u32> = Vec::with_capacity(3);
        for (i, l) in text.lines().enumerate() {
            let t: Vec<&str> = l.split_whitespace().collect();
            match t.first().copied() {
                Some("vertex") => {
                    if t.len() != 4 {
                        return Err(Error::parse(file, i + 1, "vertex line needs 3 numbers"));
                    }
                    let mut v = [0.0; 3];
                    for (c, tok) in v.iter_mut().zip(&t[1..]) {
                        *c = super::text::parse_finite(tok, file, i + 1, "vertex coordinate")?;
                    }
                    corner.push(w.id(v));
                }
                Some("endloop") => {
                    if corner.len() < 3 {
                        return Err(Error::parse(
                            file,
                            i + 1,
                            format!("facet with {} vertices", corner.len()),
                        ));
                    }
                    for j in 1..corner.len() - 1 {
                        tris.push([corner[0], corner[j], corner[j + 1]]);
                    }
                    corner.clear();
                }
                _ => {}
            }
        }
    }
    if tris.is_empty() {
        return Err(Error::parse(file, 1, "STL has no triangle"));
    }
    TriMesh::new(w.vertices, tris)
}

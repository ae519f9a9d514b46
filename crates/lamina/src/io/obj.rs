//! Wavefront OBJ: point clouds as `v x y z` lines (thesis File 3) and triangle meshes
//! (`v`, `f` with `i`, `i/t`, `i//n`, `i/t/n` and negative indices; polygons are fanned).

use super::text::push_f64;
use super::text::{content_lines, parse_finite, utf8};
use super::{display, read_bytes, write_atomic};
use crate::error::{Error, Result};
use crate::geom::Cloud;
use crate::geom::TriMesh;
use std::io::Write;
use std::path::Path;

fn parse_v(toks: &[&str], file: &str, ln: usize) -> Result<[f64; 3]> {
    if toks.len() < 4 {
        return Err(Error::parse(
            file,
            ln,
            format!("vertex needs 3 coordinates, line has {}", toks.len() - 1),
        ));
    }
    Ok([
        parse_finite(toks[1], file, ln, "x")?,
        parse_finite(toks[2], file, ln, "y")?,
        parse_finite(toks[3], file, ln, "z")?,
    ])
}

/// Reads the `v` lines of an OBJ as a cloud (faces and other records are ignored).
pub fn read_obj_cloud(path: &Path) -> Result<Cloud> {
    let bytes = read_bytes(path)?;
    let name = display(path);
    let text = utf8(&bytes, &name)?;
    let mut pts = Vec::new();
    for (ln, line) in content_lines(text) {
        let toks: Vec<&str> = line.split_whitespace().collect();
        if toks[0] == "v" {
            pts.push(parse_v(&toks, &name, ln)?);
        }
    }
    if pts.is_empty() {
        return Err(Error::parse(&name, 1, "no vertex ('v x y z' line) in the file"));
    }
    Ok(Cloud::from_points(pts))
}

/// Writes a cloud as `v x y z` lines, in the cloud's order.
pub fn write_obj_cloud(path: &Path, cloud: &Cloud) -> Result<()> {
    write_atomic(path, |w| {
        let mut s = String::with_capacity(80);
        for p in &cloud.points {
            s.clear();
            s.push('v');
            for c in p {
                s.push(' ');
                push_f64(&mut s, *c);
            }
            s.push('\n');
            w.write_all(s.as_bytes())?;
        }
        Ok(())
    })
}

/// Parses an OBJ mesh from text.
pub fn read_obj_mesh_str(text: &str, file: &str) -> Result<TriMesh> {
    let mut vs: Vec<[f64; 3]> = Vec::new();
    let mut tris = Vec::new();
    for (ln, line) in content_lines(text) {
        let toks: Vec<&str> = line.split_whitespace().collect();
        match toks[0] {
            "v" => vs.push(parse_v(&toks, file, ln)?),
            "f" => {
                if toks.len() < 4 {
                    return Err(Error::parse(
                        file,
                        ln,
                        format!("face needs at least 3 vertices, has {}", toks.len() - 1),
                    ));
                }
                let mut idx = Vec::with_capacity(toks.len() - 1);
                for tok in &toks[1..] {
                    let first = tok.split('/').next().unwrap_or("");
                    let i: i64 = first
                        .parse()
                        .map_err(|_| Error::parse(file, ln, format!("face vertex '{tok}' is not an index")))?;
                    let n = vs.len() as i64;
                    let k = if i > 0 { i - 1 } else { n + i };
                    if i == 0 || k < 0 || k >= n {
                        return Err(Error::parse(
                            file,
                            ln,
                            format!("face vertex index {i} out of range (1…{n} so far)"),
                        ));
                    }
                    idx.push(k as u32);
                }
                for j in 1..idx.len() - 1 {
                    tris.push([idx[0], idx[j], idx[j + 1]]);
                }
            }
            _ => {}
        }
    }
    if tris.is_empty() {
        return Err(Error::parse(file, 1, "no face ('f' line) in the file: not a mesh"));
    }
    TriMesh::new(vs, tris)
}

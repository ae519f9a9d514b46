//! Readers and writers: `.path` trajectories, `.carmen` scan logs, point clouds
//! (OBJ, PLY, PCD), triangle meshes (OBJ, PLY, STL), hand-eye and scene files (TOML).
//!
//! Every parser error names the file and the line (or byte offset) and says what is
//! wrong; no parser panics or allocates more than the file can hold. Writers go to a
//! temporary file in the target directory and rename it into place, so a failed
//! write leaves no partial output. This module converts units at the edges (mm and
//! degrees in `.path`); it must not transform or filter geometry.

mod carmen;
mod columns;
mod lzf;
mod mesh_io;
mod obj;
mod path_file;
mod pcd;
mod ply;
mod text;

pub use carmen::{read_carmen, read_carmen_str, write_carmen};
pub use columns::Precision;
pub use lzf::{lzf_compress, lzf_decompress};
pub use mesh_io::{read_mesh, read_stl_bytes, write_mesh};
pub use obj::{read_obj_cloud, read_obj_mesh_str, write_obj_cloud};
pub use path_file::{path_text, read_path, read_path_str, write_path, PathSegment, Trajectory};
pub use pcd::{read_pcd, read_pcd_bytes, write_pcd, PcdEncoding, PcdHeader};
pub use ply::{read_ply, read_ply_bytes, write_ply_cloud, write_ply_mesh, PlyData, PlyEncoding};

use crate::error::{Error, Result};
use crate::frames::HandEye;
use crate::geom::Cloud;
use crate::sim::Scene;
use std::io::{BufWriter, Write};
use std::path::Path;

/// Writes a file atomically: `fill` writes into a temporary file beside `path`,
/// which is renamed onto `path` only when everything succeeded.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| Error::invalid(format!("{}: not a file path", path.display())))?;
    let tmp = dir.join(format!(".{}.{}.tmp", name.to_string_lossy(), std::process::id()));
    let result = (|| {
        let f = std::fs::File::create(&tmp)?;
        let mut w = BufWriter::with_capacity(1 << 20, f);
        fill(&mut w)?;
        w.flush()?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    Ok(())
}

pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| Error::io(path, e))
}

/// Reads a point cloud by extension: `.ply`, `.pcd` or `.obj` (`v` lines).
pub fn read_cloud(path: &Path) -> Result<Cloud> {
    match ext(path).as_str() {
        "ply" => Ok(read_ply(path)?.cloud),
        "pcd" => Ok(read_pcd(path)?.0),
        "obj" => read_obj_cloud(path),
        e => Err(Error::invalid(format!(
            "{}: unknown point-cloud extension '.{e}' (expected .ply, .pcd or .obj)",
            path.display()
        ))),
    }
}

/// Writes a point cloud by extension: `.ply` (binary little-endian), `.pcd` (binary), both
/// float32 (`Precision::Single`), or `.obj`.
pub fn write_cloud(path: &Path, cloud: &Cloud) -> Result<()> {
    match ext(path).as_str() {
        "ply" => write_ply_cloud(path, cloud, PlyEncoding::BinaryLittleEndian, Precision::Single),
        "pcd" => write_pcd(path, cloud, PcdEncoding::Binary, Precision::Single),
        "obj" => write_obj_cloud(path, cloud),
        e => Err(Error::invalid(format!(
            "{}: unknown point-cloud extension '.{e}' (expected .ply, .pcd or .obj)",
            path.display()
        ))),
    }
}

pub(crate) fn ext(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default()
}

pub(crate) fn display(path: &Path) -> String {
    path.display().to_string()
}

/// A hand-eye TOML file (`HandEye::from_toml_str`).
///
/// # Errors
/// `Error::Io` if it cannot be read, `Error::Config` naming the file for bad content.
pub fn read_hand_eye(path: &Path) -> Result<HandEye> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    HandEye::from_toml_str(&text, &path.display().to_string())
}

/// Writes a hand-eye TOML file atomically.
///
/// # Errors
/// `Error::Io` if it cannot be written (nothing is left behind).
pub fn write_hand_eye(path: &Path, he: &HandEye) -> Result<()> {
    let text = he.to_toml_string();
    write_atomic(path, |w| w.write_all(text.as_bytes()))
}

/// A scene TOML file; the meshes it names are read relative to its folder.
///
/// # Errors
/// `Error::Io` / `Error::Config` naming the file (or the mesh file) and what is wrong.
pub fn read_scene(path: &Path) -> Result<Scene> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    Scene::from_toml_str(&text, &path.display().to_string(), &|rel| read_mesh(&dir.join(rel)))
}

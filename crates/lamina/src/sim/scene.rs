//! Scenes: a table (an infinite-looking plane patch or a box top) and objects with
//! poses, from a TOML file or built in.
//!
//! ```toml
//! [table]                    # top face at z = height (metres, base frame)
//! height = 0.0
//! center = [0.0, 0.9]
//! size = [1.2, 0.8]
//! kind = "plane"             # or "box" (then `thickness`, default 0.03)
//! [[object]]
//! mesh = "models/jug.obj"    # relative to the scene file; or builtin = "jug"
//! fit = 0.2                  # longest side → 0.2 m (or scale = 0.001)
//! position = [0.1, 0.9]      # x, y of the bounding-box centre; it rests on the table
//! rotation_zyz_deg = [30, 0, 0]
//! ```

use super::shapes::{builtin, BUILTIN_OBJECTS};
use crate::config::{opt_finite, opt_finite_numbers};
use crate::error::{Error, Result};
use crate::frames::zyz_to_matrix;
use crate::geom::TriMesh;
use nalgebra::Vector3;
use serde::Deserialize;

/// The support surface.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub height: f64,
    pub center: [f64; 2],
    pub size: [f64; 2],
    /// `None`: a plane patch (two triangles); `Some(t)`: a box top `t` thick.
    pub thickness: Option<f64>,
}

impl Default for Table {
    fn default() -> Self {
        Table {
            height: 0.0,
            center: [0.0, 0.9],
            size: [1.2, 0.8],
            thickness: None,
        }
    }
}

impl Table {
    pub fn mesh(&self) -> TriMesh {
        let (cx, cy) = (self.center[0], self.center[1]);
        let (hx, hy) = (self.size[0] / 2.0, self.size[1] / 2.0);
        match self.thickness {
            None => TriMesh {
                vertices: vec![
                    [cx - hx, cy - hy, self.height],
                    [cx + hx, cy - hy, self.height],
                    [cx + hx, cy + hy, self.height],
                    [cx - hx, cy + hy, self.height],
                ],
                triangles: vec![[0, 1, 2], [0, 2, 3]],
            },
            Some(t) => super::shapes::cuboid([cx - hx, cy - hy, self.height - t], [cx + hx, cy + hy, self.height]),
        }
    }
}

/// One object placed in the base frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneObject {
    pub name: String,
    /// The mesh in base coordinates.
    pub mesh: TriMesh,
}

/// A table and objects, all in base coordinates.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scene {
    pub table: Option<Table>,
    pub objects: Vec<SceneObject>,
}

/// How to place a mesh on the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// Longest bounding-box side after scaling (metres); exclusive with `scale`.
    pub fit: Option<f64>,
    pub scale: Option<f64>,
    pub position: [f64; 2],
    pub rotation_zyz: [f64; 3],
}

impl Scene {
    /// Places `mesh`: rotate (ZYZ about its bounding-box centre), scale (`fit`: the
    /// longest side of the rotated bounding box becomes `fit`; or a factor), then move so
    /// its bounding-box centre is at `position` and its lowest point on the table top
    /// (z = 0 without a table).
    pub fn place(&mut self, name: &str, mesh: &TriMesh, p: &Placement) -> Result<()> {
        let (lo, hi) = mesh
            .bounds()
            .ok_or_else(|| Error::invalid(format!("object '{name}': mesh has no vertex")))?;
        let c = Vector3::new((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, (lo[2] + hi[2]) / 2.0);
        let r = zyz_to_matrix(p.rotation_zyz[0], p.rotation_zyz[1], p.rotation_zyz[2]);
        let rotated = TriMesh {
            vertices: mesh
                .vertices
                .iter()
                .map(|q| (r * (Vector3::from(*q) - c)).into())
                .collect(),
            triangles: mesh.triangles.clone(),
        };
        let (lo, hi) = rotated.bounds().expect("non-empty");
        let longest = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
        let s = match (p.fit, p.scale) {
            (Some(_), Some(_)) => {
                return Err(Error::invalid(format!(
                    "object '{name}': give `fit` or `scale`, not both"
                )))
            }
            (Some(f), None) => {
                if !(f > 0.0 && longest > 0.0) {
                    return Err(Error::invalid(format!(
                        "object '{name}': fit must be > 0 and the mesh not flat to a point"
                    )));
                }
                f / longest
            }
            (None, Some(s)) if s > 0.0 && s.is_finite() => s,
            (None, Some(s)) => return Err(Error::invalid(format!("object '{name}': scale {s} must be > 0"))),
            (None, None) => 1.0,
        };
        let m = rotated.scaled(s);
        let (lo2, hi2) = m.bounds().expect("non-empty");
        let z0 = self.table.as_ref().map_or(0.0, |t| t.height);
        let shift = [
            p.position[0] - (lo2[0] + hi2[0]) / 2.0,
            p.position[1] - (lo2[1] + hi2[1]) / 2.0,
            z0 - lo2[2],
        ];
        self.objects.push(SceneObject {
            name: name.to_string(),
            mesh: m.translated(shift),
        });
        Ok(())
    }

    /// Every surface (table and objects) as one mesh, in base coordinates.
    pub fn ground_truth(&self) -> TriMesh {
        let mut m = self.table.as_ref().map(Table::mesh).unwrap_or_default();
        for o in &self.objects {
            m.append(&o.mesh);
        }
        m
    }

    /// Bounding box of the objects (or of the table when there is none).
    pub fn objects_bounds(&self) -> Option<([f64; 3], [f64; 3])> {
        let mut m = TriMesh::default();
        for o in &self.objects {
            m.append(&o.mesh);
        }
        if m.vertices.is_empty() {
            return self.table.as_ref().and_then(|t| t.mesh().bounds());
        }
        m.bounds()
    }

    /// A built-in scene: `tabletop` (all five objects on the table), `calibration` (a
    /// 7.5 cm sphere on the table, for `lamina calibrate`) or the name of one built-in
    /// object, alone at the table's centre.
    pub fn builtin(name: &str, detail: f64) -> Result<Scene> {
        let mut s = Scene {
            table: Some(Table::default()),
            objects: vec![],
        };
        let c = s.table.as_ref().map_or([0.0, 0.9], |t| t.center);
        let place = |x: f64, y: f64, yaw_deg: f64| Placement {
            fit: None,
            scale: None,
            position: [c[0] + x, c[1] + y],
            rotation_zyz: [yaw_deg.to_radians(), 0.0, 0.0],
        };
        if name == "calibration" {
            // a 7.5 cm sphere resting on the table's centre, finely faceted (chord error
            // ≈ 3 µm) so that it is a sphere to the laser
            let r = 0.075;
            let z = s.table.as_ref().map_or(0.0, |t| t.height) + r;
            let m = super::shapes::sphere([c[0], c[1], z], r, 8.0);
            s.objects.push(SceneObject {
                name: "sphere".into(),
                mesh: m,
            });
            return Ok(s);
        }
        if name == "tabletop" {
            let layout = [
                ("doll", -0.3, 0.12, 0.0),
                ("jug", 0.0, 0.15, 30.0),
                ("horse", 0.3, 0.12, 20.0),
                ("table", -0.16, -0.15, 10.0),
                ("t", 0.18, -0.15, -15.0),
            ];
            for (obj, x, y, yaw) in layout {
                let m = builtin(obj, detail).expect("builtin names are known");
                s.place(obj, &m, &place(x, y, yaw))?;
            }
            return Ok(s);
        }
        let m = builtin(name, detail).ok_or_else(|| {
            Error::invalid(format!(
                "unknown built-in scene '{name}' (known: tabletop, calibration, {})",
                BUILTIN_OBJECTS.join(", ")
            ))
        })?;
        s.place(name, &m, &place(0.0, 0.0, 0.0))?;
        Ok(s)
    }

    /// Parses a scene TOML text; `file` names it in messages; `load_mesh` gives the mesh
    /// a `mesh = "…"` key names (`io::read_scene` reads it relative to the scene file).
    pub fn from_toml_str(text: &str, file: &str, load_mesh: &dyn Fn(&str) -> Result<TriMesh>) -> Result<Scene> {
        let cfg = |msg: String| Error::Config {
            file: file.to_string(),
            msg,
        };
        let f: SceneFile = toml::from_str(text).map_err(|e| Error::toml(file, text, &e))?;
        let mut s = Scene::default();
        if let Some(t) = f.table {
            let d = Table::default();
            let thickness = match t.kind.as_deref().unwrap_or("plane") {
                "plane" => None,
                "box" => Some(t.thickness.unwrap_or(0.03)),
                o => return Err(cfg(format!("table.kind '{o}' is not 'plane' or 'box'"))),
            };
            let size = t.size.unwrap_or(d.size);
            if !(size[0] > 0.0 && size[1] > 0.0) || thickness.is_some_and(|x| x <= 0.0) {
                return Err(cfg("table size and thickness must be > 0".into()));
            }
            s.table = Some(Table {
                height: t.height.unwrap_or(d.height),
                center: t.center.unwrap_or(d.center),
                size,
                thickness,
            });
        }
        for (i, o) in f.object.into_iter().enumerate() {
            let ctx = format!("object {}", i + 1);
            let (name, mesh) = match (o.mesh, o.builtin) {
                (Some(rel), None) => {
                    let m = load_mesh(&rel)?;
                    (rel, m)
                }
                (None, Some(b)) => {
                    let m = builtin(&b, 1.0).ok_or_else(|| {
                        cfg(format!(
                            "{ctx}: unknown builtin '{b}' (known: {})",
                            BUILTIN_OBJECTS.join(", ")
                        ))
                    })?;
                    (b, m)
                }
                _ => return Err(cfg(format!("{ctx}: give exactly one of `mesh` or `builtin`"))),
            };
            let p = Placement {
                fit: o.fit,
                scale: o.scale,
                position: o
                    .position
                    .or_else(|| s.table.as_ref().map(|t| t.center))
                    .unwrap_or([0.0, 0.0]),
                rotation_zyz: o.rotation_zyz_deg.unwrap_or([0.0; 3]).map(f64::to_radians),
            };
            s.place(o.name.as_deref().unwrap_or(&name), &mesh, &p)
                .map_err(|e| cfg(e.to_string()))?;
        }
        if s.table.is_none() && s.objects.is_empty() {
            return Err(cfg("the scene has neither a [table] nor any [[object]]".into()));
        }
        Ok(s)
    }
}

/// The scene file as written: `[table]` and `[[object]]`, nothing else.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    table: Option<TableFile>,
    #[serde(default)]
    object: Vec<ObjectFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TableFile {
    #[serde(default, deserialize_with = "opt_finite")]
    height: Option<f64>,
    #[serde(default, deserialize_with = "opt_finite_numbers")]
    center: Option<[f64; 2]>,
    #[serde(default, deserialize_with = "opt_finite_numbers")]
    size: Option<[f64; 2]>,
    kind: Option<String>,
    #[serde(default, deserialize_with = "opt_finite")]
    thickness: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectFile {
    mesh: Option<String>,
    builtin: Option<String>,
    name: Option<String>,
    #[serde(default, deserialize_with = "opt_finite")]
    fit: Option<f64>,
    #[serde(default, deserialize_with = "opt_finite")]
    scale: Option<f64>,
    #[serde(default, deserialize_with = "opt_finite_numbers")]
    position: Option<[f64; 2]>,
    #[serde(default, deserialize_with = "opt_finite_numbers")]
    rotation_zyz_deg: Option<[f64; 3]>,
}

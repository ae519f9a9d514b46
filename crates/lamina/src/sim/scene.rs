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
use crate::error::{Error, Result};
use crate::frames::zyz_to_matrix;
use crate::geom::TriMesh;
use crate::toml_value::{array, num};
use nalgebra::Vector3;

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
        let v: toml::Table = text.parse().map_err(|e: toml::de::Error| cfg(e.to_string()))?;
        for k in v.keys() {
            if k != "table" && k != "object" {
                return Err(cfg(format!("unknown key '{k}' (expected [table] and [[object]])")));
            }
        }
        let mut s = Scene::default();
        if let Some(t) = v.get("table") {
            let t = t.as_table().ok_or_else(|| cfg("`table` must be a table".into()))?;
            let d = Table::default();
            let kind = t.get("kind").map_or(Ok("plane"), |k| {
                k.as_str().ok_or(cfg("table.kind must be a string".into()))
            })?;
            let thickness = match kind {
                "plane" => None,
                "box" => Some(get_f(t, "thickness", "table", file)?.unwrap_or(0.03)),
                o => return Err(cfg(format!("table.kind '{o}' is not 'plane' or 'box'"))),
            };
            let size = get_arr::<2>(t, "size", "table", file)?.unwrap_or(d.size);
            if !(size[0] > 0.0 && size[1] > 0.0) || thickness.is_some_and(|x| x <= 0.0) {
                return Err(cfg("table size and thickness must be > 0".into()));
            }
            s.table = Some(Table {
                height: get_f(t, "height", "table", file)?.unwrap_or(d.height),
                center: get_arr::<2>(t, "center", "table", file)?.unwrap_or(d.center),
                size,
                thickness,
            });
        }
        let objs = match v.get("object") {
            None => vec![],
            Some(toml::Value::Array(a)) => a.clone(),
            Some(_) => return Err(cfg("`object` must be an array of tables ([[object]])".into())),
        };
        for (i, o) in objs.iter().enumerate() {
            let ctx = format!("object {}", i + 1);
            let o = o.as_table().ok_or_else(|| cfg(format!("{ctx} is not a table")))?;
            for k in o.keys() {
                if ![
                    "mesh",
                    "builtin",
                    "fit",
                    "scale",
                    "position",
                    "rotation_zyz_deg",
                    "name",
                ]
                .contains(&k.as_str())
                {
                    return Err(cfg(format!("{ctx}: unknown key '{k}'")));
                }
            }
            let (name, mesh) = match (o.get("mesh"), o.get("builtin")) {
                (Some(m), None) => {
                    let rel = m
                        .as_str()
                        .ok_or_else(|| cfg(format!("{ctx}: `mesh` must be a path string")))?;
                    (rel.to_string(), load_mesh(rel)?)
                }
                (None, Some(b)) => {
                    let b = b
                        .as_str()
                        .ok_or_else(|| cfg(format!("{ctx}: `builtin` must be a string")))?;
                    let m = builtin(b, 1.0).ok_or_else(|| {
                        cfg(format!(
                            "{ctx}: unknown builtin '{b}' (known: {})",
                            BUILTIN_OBJECTS.join(", ")
                        ))
                    })?;
                    (b.to_string(), m)
                }
                _ => return Err(cfg(format!("{ctx}: give exactly one of `mesh` or `builtin`"))),
            };
            let name = o.get("name").and_then(|n| n.as_str()).map_or(name, str::to_string);
            let pos = get_arr::<2>(o, "position", &ctx, file)?
                .or_else(|| s.table.as_ref().map(|t| t.center))
                .unwrap_or([0.0, 0.0]);
            let rot = get_arr::<3>(o, "rotation_zyz_deg", &ctx, file)?.unwrap_or([0.0; 3]);
            let p = Placement {
                fit: get_f(o, "fit", &ctx, file)?,
                scale: get_f(o, "scale", &ctx, file)?,
                position: pos,
                rotation_zyz: rot.map(f64::to_radians),
            };
            s.place(&name, &mesh, &p).map_err(|e| cfg(e.to_string()))?;
        }
        if s.table.is_none() && s.objects.is_empty() {
            return Err(cfg("the scene has neither a [table] nor any [[object]]".into()));
        }
        Ok(s)
    }
}

fn get_f(t: &toml::Table, key: &str, ctx: &str, file: &str) -> Result<Option<f64>> {
    match t.get(key) {
        None => Ok(None),
        Some(v) => match num(v) {
            Some(x) if x.is_finite() => Ok(Some(x)),
            _ => Err(Error::Config {
                file: file.into(),
                msg: format!("{ctx}: `{key}` must be a finite number, found {v}"),
            }),
        },
    }
}

fn get_arr<const N: usize>(t: &toml::Table, key: &str, ctx: &str, file: &str) -> Result<Option<[f64; N]>> {
    array::<N>(t, key).map_err(|msg| Error::Config {
        file: file.into(),
        msg: format!("{ctx}: {msg}"),
    })
}

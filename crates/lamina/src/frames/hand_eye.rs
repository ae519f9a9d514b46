//! The hand-eye transform `tool_from_laser` and its TOML file.
//!
//! The file's `matrix` key (4×4, row-major, metres, laser → tool) is authoritative;
//! `translation_mm`, `rotation_zyz_deg` and `rotation_rpy_deg` are written beside it
//! for people to read. A file without `matrix` may give `translation_mm` and
//! `rotation_zyz_deg` instead. `range_offset_mm` (default 0), when given, is added to
//! every valid range reading before projection (a calibrated zero offset of the
//! scanner). Other keys (a `[calibration]` table with its statistics) are ignored here.

use crate::error::{Error, Result};
use crate::geom::pose_from_matrix4;
use crate::geom::{matrix_to_rpy, matrix_to_zyz, zyz_to_matrix};
use nalgebra::Matrix4;
use serde::{Deserialize, Serialize};

/// The thesis's empirical tilt of the scan plane about the laser's y axis (degrees).
pub const THESIS_PHI_DEG: f64 = 1.03914;
/// The thesis's laser origin in the tool frame (millimetres).
pub const THESIS_TRANSLATION_MM: [f64; 3] = [12.0, -105.3, 107.6];

/// Fixed transform from the laser frame to the tool (flange) frame, kept as the exact
/// 4×4 matrix it was given as (checked rigid on construction).
#[derive(Debug, Clone, PartialEq)]
pub struct HandEye {
    tool_from_laser: Matrix4<f64>,
    /// Added to every valid range reading (metres).
    range_offset: f64,
}

impl Default for HandEye {
    /// The thesis calibration: d = (12.0, −105.3, 107.6) mm, R = Ry(φ)·Rx(+90°),
    /// φ = 1.03914°, i.e. T = [R_l·R_l^t, d].
    fn default() -> Self {
        // Ry(φ)·Rx(90°) written out, so that its zeros are exact
        let (s, c) = THESIS_PHI_DEG.to_radians().sin_cos();
        let d = THESIS_TRANSLATION_MM.map(|v| v * 1e-3);
        #[rustfmt::skip]
        let m = Matrix4::new(
            c, s, 0.0, d[0],
            0.0, 0.0, -1.0, d[1],
            -s, c, 0.0, d[2],
            0.0, 0.0, 0.0, 1.0,
        );
        HandEye {
            tool_from_laser: m,
            range_offset: 0.0,
        }
    }
}

impl HandEye {
    /// From a 4×4 laser → tool matrix (metres), which must be rigid within 1e-6.
    pub fn from_matrix(m: &Matrix4<f64>) -> Result<Self> {
        pose_from_matrix4(m, 1e-6)?;
        Ok(HandEye {
            tool_from_laser: *m,
            range_offset: 0.0,
        })
    }

    /// From a translation (metres) and ZYZ angles (radians).
    pub fn from_translation_zyz(t: [f64; 3], zyz: [f64; 3]) -> Self {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&zyz_to_matrix(zyz[0], zyz[1], zyz[2]));
        for (i, v) in t.iter().enumerate() {
            m[(i, 3)] = *v;
        }
        HandEye {
            tool_from_laser: m,
            range_offset: 0.0,
        }
    }

    /// The same transform with a range offset (metres, added to every valid reading).
    pub fn with_range_offset(mut self, offset: f64) -> Self {
        self.range_offset = offset;
        self
    }

    /// The range offset (metres) added to every valid reading.
    pub fn range_offset(&self) -> f64 {
        self.range_offset
    }

    /// The 4×4 laser → tool matrix.
    pub fn matrix(&self) -> Matrix4<f64> {
        self.tool_from_laser
    }

    /// The laser origin in the tool frame (metres).
    pub fn translation(&self) -> [f64; 3] {
        [
            self.tool_from_laser[(0, 3)],
            self.tool_from_laser[(1, 3)],
            self.tool_from_laser[(2, 3)],
        ]
    }

    /// Parses the TOML text of a hand-eye file; `name` is used in messages. Keys: `matrix`
    /// (4 rows of 4, or 16 numbers, row-major, metres — authoritative), else
    /// `translation_mm` with `rotation_zyz_deg`; `rotation_rpy_deg` is for reading only;
    /// `range_offset_mm`; a `[calibration]` table (what `lamina calibrate` reports) is kept
    /// out of the way; any other key is an error.
    pub fn from_toml_str(text: &str, name: &str) -> Result<Self> {
        let cfg = |msg: String| Error::Config {
            file: name.to_string(),
            msg,
        };
        let f: HandEyeFile = toml::from_str(text).map_err(|e| Error::toml(name, text, &e))?;
        let offset = match f.range_offset_mm {
            None => 0.0,
            Some(mm) if mm.is_finite() && mm.abs() < 1000.0 => mm * 1e-3,
            Some(mm) => {
                return Err(cfg(format!(
                    "`range_offset_mm` must be a number of millimetres below 1 m, got {mm}"
                )))
            }
        };
        let he = if let Some(rows) = f.matrix {
            let flat: Vec<f64> = rows
                .into_iter()
                .flat_map(|r| match r {
                    RowOrNumber::Row(v) => v,
                    RowOrNumber::Number(x) => vec![x],
                })
                .collect();
            if flat.len() != 16 {
                return Err(cfg(format!(
                    "`matrix` must have 16 numbers (4×4 row-major), found {}",
                    flat.len()
                )));
            }
            HandEye::from_matrix(&Matrix4::from_row_slice(&flat)).map_err(|e| cfg(format!("`matrix`: {e}")))?
        } else {
            match (f.translation_mm, f.rotation_zyz_deg) {
                (Some(t), Some(a)) => HandEye::from_translation_zyz(t.map(|x| x * 1e-3), a.map(f64::to_radians)),
                _ => {
                    return Err(cfg(
                        "no `matrix` key (nor `translation_mm` with `rotation_zyz_deg`)".into()
                    ))
                }
            }
        };
        Ok(he.with_range_offset(offset))
    }

    /// TOML text: the authoritative matrix plus readable fields, written by the serializer.
    pub fn to_toml_string(&self) -> String {
        let m = self.matrix();
        let r = m.fixed_view::<3, 3>(0, 0).into_owned();
        let f = HandEyeFile {
            matrix: Some(
                (0..4)
                    .map(|i| RowOrNumber::Row((0..4).map(|j| m[(i, j)]).collect()))
                    .collect(),
            ),
            translation_mm: Some(self.translation().map(|v| readable_mm(v * 1e3))),
            rotation_zyz_deg: Some(matrix_to_zyz(&r).map(readable)),
            rotation_rpy_deg: Some(matrix_to_rpy(&r).map(readable)),
            range_offset_mm: (self.range_offset != 0.0).then(|| readable_mm(self.range_offset * 1e3)),
            _calibration: None,
        };
        let body = toml::to_string(&f).unwrap_or_else(|e| format!("# not serialisable: {e}\n"));
        format!(
            "# lamina hand-eye transform: laser frame -> tool (flange) frame.\n\
             # `matrix` (4x4, row-major, metres) is authoritative; the other keys are for reading.\n{body}"
        )
    }
}

/// Degrees rounded to 1e-9 for the readable fields.
fn readable(rad: f64) -> f64 {
    (rad.to_degrees() * 1e9).round() / 1e9
}

fn readable_mm(mm: f64) -> f64 {
    (mm * 1e9).round() / 1e9
}

/// A hand-eye file as TOML has it.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct HandEyeFile {
    #[serde(skip_serializing_if = "Option::is_none")]
    matrix: Option<Vec<RowOrNumber>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    translation_mm: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    rotation_zyz_deg: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    rotation_rpy_deg: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    range_offset_mm: Option<f64>,
    /// What `lamina calibrate` appends (its report); not read.
    #[serde(rename = "calibration", skip_serializing)]
    _calibration: Option<toml::Table>,
}

/// A matrix row, or one number of a flat row-major list.
#[derive(Debug, Serialize, Deserialize)]
#[serde(untagged)]
enum RowOrNumber {
    Row(Vec<f64>),
    Number(f64),
}

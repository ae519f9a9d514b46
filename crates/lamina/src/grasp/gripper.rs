//! A parallel-jaw gripper: stroke, force, payload and the boxes its fingers and palm
//! occupy, read from a TOML file; the default is the Schunk PG 70 of the thesis (SPEC §1).
//!
//! Gripper frame: origin at the grasp centre (midway between the two contact points),
//! x the closing axis (finger 1 at −x, finger 2 at +x), z the approach direction (from
//! the palm toward the fingertips), y = z × x. Each finger is a box `thickness` (x) ×
//! `width` (y) × `length` (z) whose inner face is at x = ±opening/2 and whose tip is at
//! z = +pad/2, so the contacts sit at the middle of the `pad` at the fingertip; the palm is a
//! box below the fingers' bases.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// A parallel-jaw gripper (metres, newtons, kilograms). Its TOML file has these keys
/// (read and written by serde; a missing key keeps the PG 70's value, an unknown one is
/// an error).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Gripper {
    pub name: String,
    pub min_opening: f64,
    pub max_opening: f64,
    /// Grip force range (N).
    pub force: (f64, f64),
    /// Largest mass it may carry (kg).
    pub payload: f64,
    pub finger_width: f64,
    pub finger_thickness: f64,
    pub finger_length: f64,
    /// Length of the contact pad at the fingertip (along z).
    pub pad: f64,
    /// Palm box: along x (the stroke), y, z (depth).
    pub palm: [f64; 3],
}

impl Default for Gripper {
    /// Schunk PG 70: 0–70 mm opening (35 mm stroke per jaw), 30–200 N, 1 kg payload
    /// (SPEC §1); fingers and body sized after the catalogue outline (body ≈ 90 × 60 mm,
    /// 20 mm wide fingers 60 mm long).
    fn default() -> Self {
        Gripper {
            name: "Schunk PG 70".into(),
            min_opening: 0.0,
            max_opening: 0.070,
            force: (30.0, 200.0),
            payload: 1.0,
            finger_width: 0.020,
            finger_thickness: 0.012,
            finger_length: 0.060,
            pad: 0.020,
            palm: [0.110, 0.060, 0.090],
        }
    }
}

impl Gripper {
    /// Checks the numbers make a gripper.
    pub fn validate(&self) -> Result<()> {
        let pos = [
            self.max_opening,
            self.force.1,
            self.payload,
            self.finger_width,
            self.finger_thickness,
            self.finger_length,
            self.pad,
            self.palm[0],
            self.palm[1],
            self.palm[2],
        ];
        if pos.iter().any(|v| !(v.is_finite() && *v > 0.0))
            || !(self.min_opening >= 0.0 && self.min_opening < self.max_opening)
            || !(self.force.0 >= 0.0 && self.force.0 <= self.force.1)
            || self.pad > self.finger_length
        {
            return Err(Error::invalid(format!(
                "gripper '{}': sizes, payload and the largest force must be > 0, 0 ≤ min_opening < max_opening, \
                 0 ≤ force min ≤ max, pad ≤ finger length",
                self.name
            )));
        }
        Ok(())
    }

    /// Parses a gripper TOML (keys as in `Gripper::to_toml_string`); missing keys keep
    /// the PG 70's values; unknown keys are errors.
    ///
    /// # Errors
    /// `Error::Config` naming `file`, and the line and key (TOML's message) or what the
    /// numbers fail (`validate`).
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self> {
        let cfg = |msg: String| Error::Config {
            file: file.to_string(),
            msg,
        };
        let g: Gripper = toml::from_str(text).map_err(|e| Error::toml(file, text, &e))?;
        g.validate().map_err(|e| cfg(e.to_string()))?;
        Ok(g)
    }

    /// The gripper as TOML (metres, newtons, kilograms), written by the serializer.
    pub fn to_toml_string(&self) -> String {
        let body = toml::to_string(self).unwrap_or_else(|e| format!("# not serialisable: {e}\n"));
        format!("# lamina gripper: metres, newtons, kilograms (docs/grasping.md)\n{body}")
    }

    /// The gripper's boxes at `opening`, in the gripper frame: (centre, half extents) of
    /// finger 1, finger 2 and the palm; `behind` extends the fingers and the palm back
    /// along −z (the volume swept while approaching).
    pub fn boxes(&self, opening: f64, behind: f64) -> [([f64; 3], [f64; 3]); 3] {
        let t = self.finger_thickness;
        let l = self.finger_length + behind;
        let zc = self.pad / 2.0 - l / 2.0;
        let hf = [t / 2.0, self.finger_width / 2.0, l / 2.0];
        let x = opening / 2.0 + t / 2.0;
        let base = self.pad / 2.0 - self.finger_length;
        let pz = self.palm[2] + behind;
        let palm = (
            [0.0, 0.0, base - pz / 2.0],
            [self.palm[0] / 2.0, self.palm[1] / 2.0, pz / 2.0],
        );
        [([-x, 0.0, zc], hf), ([x, 0.0, zc], hf), palm]
    }
}

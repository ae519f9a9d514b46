//! `.path` trajectories (thesis File 1): odd lines a pose `x y z α β γ` (mm, degrees,
//! ZYZ), even lines `e k s` between two poses (laser on/off, acquisitions, speed 0–100).
//!
//! Values are kept in the file's units so that a generated trajectory written and read
//! back is identical to the bit; `Trajectory::pose_si` converts. The type is `geom::Trajectory`.

use super::text::{content_lines, parse_finite, utf8};
use super::{display, read_bytes, write_atomic};
use crate::error::{Error, Result};
pub use crate::geom::{PathSegment, Trajectory};
use std::io::Write;
use std::path::Path;

/// Parses `.path` text; `file` names it in messages. Blank lines and `#` comments are allowed.
pub fn read_path_str(text: &str, file: &str) -> Result<Trajectory> {
    let mut t = Trajectory::default();
    let mut expect_pose = true;
    let mut last_line = 0;
    for (ln, line) in content_lines(text) {
        last_line = ln;
        let toks: Vec<&str> = line.split_whitespace().collect();
        if expect_pose {
            if toks.len() != 6 {
                return Err(Error::parse(
                    file,
                    ln,
                    format!(
                        "expected a pose 'x y z alpha beta gamma' (6 numbers), found {} fields",
                        toks.len()
                    ),
                ));
            }
            let mut p = [0.0; 6];
            for (k, (v, tok)) in p.iter_mut().zip(&toks).enumerate() {
                *v = parse_finite(tok, file, ln, ["x", "y", "z", "alpha", "beta", "gamma"][k])?;
            }
            t.poses_mm_deg.push(p);
        } else {
            if toks.len() != 3 {
                return Err(Error::parse(
                    file,
                    ln,
                    format!(
                        "expected segment parameters 'e k s' (3 fields), found {} fields",
                        toks.len()
                    ),
                ));
            }
            let laser_on = match toks[0].to_ascii_lowercase().as_str() {
                "1" | "true" | "on" => true,
                "0" | "false" | "off" => false,
                o => {
                    return Err(Error::parse(
                        file,
                        ln,
                        format!("laser flag e: '{o}' is not 0/1 (or true/false)"),
                    ))
                }
            };
            let steps: u32 = toks[1].parse().map_err(|_| {
                Error::parse(
                    file,
                    ln,
                    format!("acquisitions k: '{}' is not a non-negative integer", toks[1]),
                )
            })?;
            let speed = parse_finite(toks[2], file, ln, "speed s")?;
            if !(0.0..=100.0).contains(&speed) {
                return Err(Error::parse(file, ln, format!("speed s = {speed} is outside [0, 100]")));
            }
            t.segments.push(PathSegment { laser_on, steps, speed });
        }
        expect_pose = !expect_pose;
    }
    if t.poses_mm_deg.is_empty() {
        return Err(Error::parse(
            file,
            last_line.max(1),
            "no pose in the file (empty trajectory)",
        ));
    }
    if expect_pose {
        return Err(Error::parse(
            file,
            last_line,
            "file ends after segment parameters: the final pose is missing",
        ));
    }
    Ok(t)
}

pub fn read_path(path: &Path) -> Result<Trajectory> {
    let bytes = read_bytes(path)?;
    let name = display(path);
    read_path_str(utf8(&bytes, &name)?, &name)
}

pub fn write_path(path: &Path, t: &Trajectory) -> Result<()> {
    t.validate()?;
    let text = path_text(t);
    write_atomic(path, |w| w.write_all(text.as_bytes()))
}

/// The `.path` text of a trajectory.
pub fn path_text(t: &Trajectory) -> String {
    let mut s = String::new();
    for (i, p) in t.poses_mm_deg.iter().enumerate() {
        s.push_str(&format!("{} {} {} {} {} {}\n", p[0], p[1], p[2], p[3], p[4], p[5]));
        if let Some(seg) = t.segments.get(i) {
            s.push_str(&format!("{} {} {}\n", u8::from(seg.laser_on), seg.steps, seg.speed));
        }
    }
    s
}

//! `.carmen` scan logs in the thesis form (File 2): alternating
//! `FLASER N ρ0 … ρN−1` (metres) and `ODOM x y z α β γ` (metres, radians ZYZ).
//!
//! The reader accepts blank lines, `#` comments and extra trailing tokens (a first
//! numeric trailing token on ODOM, or else on FLASER, is taken as the time stamp).
//! It recognises plain 2D CARMEN logs (`ODOM x y θ tv rv accel ts host ts`, `PARAM`,
//! `ROBOTLASER1`, …) and refuses them: they cannot carry a 6-DOF tool pose.
//! Readings are kept as written; 0, NaN and out-of-range values stay in the log and
//! are marked invalid by the scanner model, never turned into points.

use super::text::{content_lines, is_number, parse_f64, parse_finite, push_f64, utf8};
use super::{display, read_bytes, write_atomic};
use crate::error::{Error, Result};
use crate::scan::ScanLog;
use std::io::Write;
use std::path::Path;

/// Largest ray count a FLASER line may announce.
const MAX_RAYS: usize = 1_000_000;

const CARMEN_2D_RECORDS: [&str; 10] = [
    "PARAM",
    "SYNC",
    "ROBOTLASER1",
    "ROBOTLASER2",
    "RAWLASER1",
    "RAWLASER2",
    "RAWLASER3",
    "RAWLASER4",
    "TRUEPOS",
    "NMEAGGA",
];

fn plain_2d(file: &str, line: usize, what: &str) -> Error {
    Error::parse(
        file,
        line,
        format!(
            "this is a plain 2D CARMEN log ({what}); it cannot carry a 6-DOF tool pose. \
             lamina needs the thesis form: 'FLASER N r0 … rN-1' then 'ODOM x y z alpha beta gamma' (m, rad, ZYZ)"
        ),
    )
}

/// 2D CARMEN trailers look like `ipc_timestamp ipc_hostname logger_timestamp`.
fn looks_like_2d_trailer(trailing: &[&str]) -> bool {
    trailing.len() >= 3 && trailing.iter().any(|t| !is_number(t))
}

/// Parses `.carmen` text; `file` names it in messages.
pub fn read_carmen_str(text: &str, file: &str) -> Result<ScanLog> {
    let mut log = ScanLog::new(0);
    let mut pending: Option<(usize, Vec<f64>, f64)> = None; // line, ranges, stamp
    let mut last = 0;
    for (ln, line) in content_lines(text) {
        last = ln;
        let toks: Vec<&str> = line.split_whitespace().collect();
        match toks[0] {
            "FLASER" => {
                if let Some((pl, _, _)) = pending {
                    return Err(Error::parse(
                        file,
                        ln,
                        format!("FLASER at line {pl} has no ODOM line after it"),
                    ));
                }
                let n_tok = toks
                    .get(1)
                    .ok_or_else(|| Error::parse(file, ln, "FLASER without a range count"))?;
                let n: usize = n_tok.parse().map_err(|_| {
                    Error::parse(file, ln, format!("FLASER range count '{n_tok}' is not a whole number"))
                })?;
                if n > MAX_RAYS {
                    return Err(Error::parse(
                        file,
                        ln,
                        format!("FLASER announces {n} ranges (more than {MAX_RAYS})"),
                    ));
                }
                let have = toks.len() - 2;
                if have < n {
                    return Err(Error::parse(
                        file,
                        ln,
                        format!("FLASER announces {n} ranges, line has {have}"),
                    ));
                }
                let mut ranges = Vec::with_capacity(n);
                for (k, tok) in toks[2..2 + n].iter().enumerate() {
                    ranges.push(parse_f64(tok, file, ln, &format!("range {k}"))?);
                }
                let trailing = &toks[2 + n..];
                if trailing.len() >= 6 && looks_like_2d_trailer(&trailing[6..]) {
                    return Err(plain_2d(
                        file,
                        ln,
                        "FLASER line carries a 2D odometry x y theta and an IPC trailer",
                    ));
                }
                let stamp = trailing.first().and_then(|t| t.parse::<f64>().ok()).unwrap_or(f64::NAN);
                if log.is_empty() && log.rays == 0 {
                    log.rays = n;
                } else if n != log.rays {
                    return Err(Error::parse(
                        file,
                        ln,
                        format!("FLASER announces {n} ranges, earlier scans have {}", log.rays),
                    ));
                }
                pending = Some((ln, ranges, stamp));
            }
            "ODOM" => {
                let vals = &toks[1..];
                if vals.len() >= 7 && looks_like_2d_trailer(&vals[6..]) {
                    return Err(plain_2d(file, ln, "ODOM x y theta tv rv accel with an IPC trailer"));
                }
                let Some((_, ranges, fl_stamp)) = pending.take() else {
                    return Err(Error::parse(file, ln, "ODOM line without a FLASER line before it"));
                };
                if vals.len() < 6 {
                    return Err(if vals.len() == 3 {
                        plain_2d(file, ln, "ODOM has 3 values, x y theta")
                    } else {
                        Error::parse(
                            file,
                            ln,
                            format!("ODOM needs 6 values 'x y z alpha beta gamma', line has {}", vals.len()),
                        )
                    });
                }
                let mut p = [0.0; 6];
                for (k, (v, tok)) in p.iter_mut().zip(vals).enumerate() {
                    *v = parse_finite(tok, file, ln, ["x", "y", "z", "alpha", "beta", "gamma"][k])?;
                }
                let stamp = vals.get(6).and_then(|t| t.parse::<f64>().ok()).unwrap_or(fl_stamp);
                log.ranges.extend_from_slice(&ranges);
                log.poses.push(p);
                log.stamps.push(stamp);
            }
            r if CARMEN_2D_RECORDS.contains(&r) => return Err(plain_2d(file, ln, &format!("{r} record"))),
            r => {
                return Err(Error::parse(
                    file,
                    ln,
                    format!("unknown record '{r}' (expected FLASER or ODOM)"),
                ));
            }
        }
    }
    if let Some((pl, _, _)) = pending {
        return Err(Error::parse(
            file,
            pl,
            "truncated log: FLASER without its ODOM line at the end of the file",
        ));
    }
    if log.is_empty() {
        return Err(Error::parse(file, last.max(1), "no scan in the file (empty log)"));
    }
    Ok(log)
}

pub fn read_carmen(path: &Path) -> Result<ScanLog> {
    let bytes = read_bytes(path)?;
    let name = display(path);
    read_carmen_str(utf8(&bytes, &name)?, &name)
}

/// Writes a log in the thesis form, with the time stamp (when finite) as a trailing
/// token on ODOM lines. Numbers are written in the shortest form that reads back to
/// the same `f64`, so a log round-trips exactly.
pub fn write_carmen(path: &Path, log: &ScanLog) -> Result<()> {
    log.validate()?;
    write_atomic(path, |w| {
        let mut line = String::with_capacity(16 * log.rays + 32);
        for s in 0..log.len() {
            line.clear();
            line.push_str("FLASER ");
            line.push_str(&log.rays.to_string());
            for r in log.scan(s) {
                line.push(' ');
                push_f64(&mut line, *r);
            }
            line.push_str("\nODOM");
            for v in log.poses[s] {
                line.push(' ');
                push_f64(&mut line, v);
            }
            if log.stamps[s].is_finite() {
                line.push(' ');
                push_f64(&mut line, log.stamps[s]);
            }
            line.push('\n');
            w.write_all(line.as_bytes())?;
        }
        Ok(())
    })
}

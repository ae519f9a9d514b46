//! Helpers for line-oriented text formats.

use crate::error::{Error, Result};

/// Lines with their 1-based numbers, skipping blank lines and `#` comments.
pub(crate) fn content_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines().enumerate().filter_map(|(i, l)| {
        let t = l.trim();
        (!t.is_empty() && !t.starts_with('#')).then_some((i + 1, t))
    })
}

/// Parses a float token; `what` names it in the message.
pub(crate) fn parse_f64(tok: &str, file: &str, line: usize, what: &str) -> Result<f64> {
    tok.parse::<f64>()
        .map_err(|_| Error::parse(file, line, format!("{what}: '{tok}' is not a number")))
}

/// Parses a float that must be finite.
pub(crate) fn parse_finite(tok: &str, file: &str, line: usize, what: &str) -> Result<f64> {
    let v = parse_f64(tok, file, line, what)?;
    if !v.is_finite() {
        return Err(Error::parse(file, line, format!("{what}: '{tok}' is not finite")));
    }
    Ok(v)
}

pub(crate) fn is_number(tok: &str) -> bool {
    tok.parse::<f64>().is_ok()
}

/// Text of a file, with a clear error for non-UTF-8 content.
pub(crate) fn utf8<'a>(bytes: &'a [u8], file: &str) -> Result<&'a str> {
    std::str::from_utf8(bytes).map_err(|e| {
        let line = bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count() + 1;
        Error::parse(file, line, "not a text file (invalid UTF-8)")
    })
}

/// Shortest round-trip decimal form of a float of its own width (`0` for zero, `nan`
/// for NaN): a float32 gets its own shortest text, not its float64's.
fn push_float<T: std::fmt::Display + Copy + Into<f64>>(s: &mut String, v: T) {
    use std::fmt::Write as _;
    let x: f64 = v.into();
    if x == 0.0 {
        s.push('0');
    } else if x.is_nan() {
        s.push_str("nan");
    } else {
        let _ = write!(s, "{v}");
    }
}

pub(crate) fn push_f32(s: &mut String, v: f32) {
    push_float(s, v)
}

pub(crate) fn push_f64(s: &mut String, v: f64) {
    push_float(s, v)
}

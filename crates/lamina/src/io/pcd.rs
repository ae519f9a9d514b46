//! PCD (PCL's format), versions 0.6/0.7: `ascii`, `binary` and `binary_compressed`
//! (LZF, field-major) readers and writers.
//!
//! Read: `x y z` (required), `normal_x normal_y normal_z`, `vp_x vp_y vp_z`; other
//! fields are skipped. Non-finite points (organized clouds mark holes with NaN) are kept
//! as they are: filters drop them, as PCL's do. Written: `x y z` and the attributes the
//! cloud has, as doubles (so values round-trip exactly), `scan`/`ray` as `U 4`.

use super::columns::{out_columns, push_bytes, push_text, Columns, Precision, Values};
use super::lzf::{lzf_compress, lzf_decompress};
use super::{display, read_bytes, write_atomic};
use crate::error::{Error, Result};
use crate::geom::Cloud;
use std::io::Write;
use std::path::Path;

/// How a PCD body is stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PcdEncoding {
    Ascii,
    Binary,
    BinaryCompressed,
}

/// What a PCD header says beside the fields.
#[derive(Debug, Clone, PartialEq)]
pub struct PcdHeader {
    pub fields: Vec<String>,
    pub width: usize,
    pub height: usize,
    /// Sensor acquisition pose `tx ty tz qw qx qy qz`.
    pub viewpoint: [f64; 7],
    pub encoding: PcdEncoding,
}

#[derive(Clone, Copy)]
struct Field {
    ty: u8,
    size: usize,
    count: usize,
    offset: usize,
}

fn value(b: &[u8], ty: u8, size: usize) -> f64 {
    macro_rules! le {
        ($t:ty) => {
            <$t>::from_le_bytes(b[..std::mem::size_of::<$t>()].try_into().expect("size checked")) as f64
        };
    }
    match (ty, size) {
        (b'F', 4) => le!(f32),
        (b'F', 8) => le!(f64),
        (b'I', 1) => b[0] as i8 as f64,
        (b'I', 2) => le!(i16),
        (b'I', 4) => le!(i32),
        (b'I', 8) => le!(i64),
        (b'U', 1) => b[0] as f64,
        (b'U', 2) => le!(u16),
        (b'U', 4) => le!(u32),
        (b'U', 8) => le!(u64),
        _ => f64::NAN,
    }
}

/// The header as written: one entry per field, and where the body starts.
struct Header {
    fields: Vec<String>,
    sizes: Vec<usize>,
    types: Vec<u8>,
    counts: Vec<usize>,
    width: Option<usize>,
    height: usize,
    points: Option<usize>,
    viewpoint: [f64; 7],
    encoding: PcdEncoding,
    /// The DATA line's number (messages about the body count from it).
    line: usize,
    /// The body's first byte.
    body: usize,
}

/// Reads the header lines up to and including `DATA` (a bound: each line consumes at
/// least one byte, and the loop ends at the end of the data).
fn parse_header(data: &[u8], file: &str) -> Result<Header> {
    let mut pos = 0;
    let mut ln = 0;
    let mut h = Header {
        fields: vec![],
        sizes: vec![],
        types: vec![],
        counts: vec![],
        width: None,
        height: 1,
        points: None,
        viewpoint: [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        encoding: PcdEncoding::Ascii,
        line: 0,
        body: 0,
    };
    loop {
        if pos >= data.len() {
            return Err(Error::parse(
                file,
                ln.max(1),
                "header ends without a DATA line (not a PCD file or truncated)",
            ));
        }
        let end = data[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(data.len(), |e| pos + e);
        ln += 1;
        let line =
            std::str::from_utf8(&data[pos..end]).map_err(|_| Error::parse(file, ln, "header line is not text"))?;
        pos = (end + 1).min(data.len());
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let t: Vec<&str> = line.split_whitespace().collect();
        let rest = &t[1..];
        let uints = |what: &str| -> Result<Vec<usize>> {
            rest.iter()
                .map(|s| {
                    s.parse::<usize>()
                        .map_err(|_| Error::parse(file, ln, format!("{what}: '{s}' is not a whole number")))
                })
                .collect()
        };
        match t[0] {
            "VERSION" => {}
            "FIELDS" | "COLUMNS" => h.fields = rest.iter().map(|s| s.to_string()).collect(),
            "SIZE" => h.sizes = uints("SIZE")?,
            "TYPE" => {
                h.types = rest
                    .iter()
                    .map(|s| match *s {
                        "F" | "I" | "U" => Ok(s.as_bytes()[0]),
                        o => Err(Error::parse(file, ln, format!("TYPE '{o}' is not F, I or U"))),
                    })
                    .collect::<Result<_>>()?
            }
            "COUNT" => h.counts = uints("COUNT")?,
            "WIDTH" => h.width = uints("WIDTH")?.first().copied(),
            "HEIGHT" => h.height = uints("HEIGHT")?.first().copied().unwrap_or(1),
            "POINTS" => h.points = uints("POINTS")?.first().copied(),
            "VIEWPOINT" => {
                if rest.len() != 7 {
                    return Err(Error::parse(
                        file,
                        ln,
                        "VIEWPOINT needs 7 numbers (tx ty tz qw qx qy qz)",
                    ));
                }
                for (v, s) in h.viewpoint.iter_mut().zip(rest) {
                    *v = s
                        .parse()
                        .map_err(|_| Error::parse(file, ln, format!("VIEWPOINT: '{s}' is not a number")))?;
                }
            }
            "DATA" => {
                h.encoding = match rest.first().copied() {
                    Some("ascii") => PcdEncoding::Ascii,
                    Some("binary") => PcdEncoding::Binary,
                    Some("binary_compressed") => PcdEncoding::BinaryCompressed,
                    o => return Err(Error::parse(file, ln, format!("unknown DATA encoding {o:?}"))),
                };
                h.line = ln;
                h.body = pos;
                return Ok(h);
            }
            o => return Err(Error::parse(file, ln, format!("unknown header key '{o}'"))),
        }
    }
}

/// Each field's type, size, count and offset in a record, the record's size, the width
/// and the number of points — checked against each other.
fn layout(h: &mut Header, file: &str) -> Result<(Vec<Field>, usize, usize, usize)> {
    let ln = h.line;
    let nf = h.fields.len();
    if nf == 0 {
        return Err(Error::parse(file, ln, "no FIELDS line in the header"));
    }
    if h.counts.is_empty() {
        h.counts = vec![1; nf];
    }
    if h.sizes.len() != nf || h.types.len() != nf || h.counts.len() != nf {
        return Err(Error::parse(
            file,
            ln,
            format!(
                "FIELDS has {nf} entries but SIZE {}, TYPE {}, COUNT {}",
                h.sizes.len(),
                h.types.len(),
                h.counts.len()
            ),
        ));
    }
    let mut fields = Vec::with_capacity(nf);
    let mut off = 0usize;
    for i in 0..nf {
        let (ty, size, count) = (h.types[i], h.sizes[i], h.counts[i]);
        let ok = matches!((ty, size), (b'F', 4 | 8) | (b'I' | b'U', 1 | 2 | 4 | 8));
        if !ok || count == 0 || count > 1 << 20 {
            return Err(Error::parse(
                file,
                ln,
                format!("field '{}' has an unsupported TYPE/SIZE/COUNT", h.fields[i]),
            ));
        }
        fields.push(Field {
            ty,
            size,
            count,
            offset: off,
        });
        off += size * count;
    }
    let width = h
        .width
        .ok_or_else(|| Error::parse(file, ln, "no WIDTH in the header"))?;
    let n = h.points.unwrap_or(width.saturating_mul(h.height));
    if width.checked_mul(h.height) != Some(n) {
        return Err(Error::parse(
            file,
            ln,
            format!("POINTS {n} differs from WIDTH × HEIGHT = {width} × {}", h.height),
        ));
    }
    Ok((fields, off, width, n))
}

/// An ascii body: one line per point, the values of every field (all `count` of them);
/// the first value of each field is kept.
fn ascii_rows(body: &[u8], layout: &[Field], n: usize, file: &str, ln: usize) -> Result<Vec<Vec<f64>>> {
    let text = std::str::from_utf8(body).map_err(|_| Error::parse(file, ln + 1, "ascii body is not text"))?;
    let per: usize = layout.iter().map(|f| f.count).sum();
    if text.len() / 2 + 1 < n {
        return Err(Error::parse(
            file,
            ln,
            format!("header declares {n} points, the body is too short for them"),
        ));
    }
    let mut out = Vec::with_capacity(n);
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    for p in 0..n {
        let Some((i, l)) = lines.next() else {
            return Err(Error::parse(
                file,
                ln + 1,
                format!("file ends after {p} of {n} points (truncated)"),
            ));
        };
        let lno = ln + 1 + i;
        let toks: Vec<&str> = l.split_whitespace().collect();
        if toks.len() != per {
            return Err(Error::parse(
                file,
                lno,
                format!("point has {} values, the header declares {per}", toks.len()),
            ));
        }
        let mut row = Vec::with_capacity(layout.len());
        let mut k = 0;
        for f in layout {
            let bad = || Error::parse(file, lno, format!("'{}' is not a number", toks[k]));
            // a 4-byte float field holds the f32 nearest to the text, as PCL reads it
            let v = if f.ty == b'F' && f.size == 4 {
                toks[k].parse::<f32>().map_err(|_| bad())? as f64
            } else {
                toks[k].parse::<f64>().map_err(|_| bad())?
            };
            row.push(v);
            k += f.count;
        }
        out.push(row);
    }
    Ok(out)
}

/// A binary body: `n` records of `step` bytes (point-major).
fn binary_rows(body: &[u8], layout: &[Field], step: usize, n: usize, file: &str, at: usize) -> Result<Vec<Vec<f64>>> {
    let need = n
        .checked_mul(step)
        .filter(|&b| b <= body.len())
        .ok_or_else(|| Error::ParseBinary {
            file: file.into(),
            offset: at as u64,
            msg: format!(
                "binary body has {} bytes, {n} points of {step} bytes need more (truncated)",
                body.len()
            ),
        })?;
    let body = &body[..need];
    Ok((0..n)
        .map(|p| {
            layout
                .iter()
                .map(|f| value(&body[p * step + f.offset..], f.ty, f.size))
                .collect()
        })
        .collect())
}

/// A binary_compressed body: compressed and uncompressed sizes (u32 each), then LZF of
/// the field-major records (field f occupies n × size·count bytes from n × offset).
fn compressed_rows(
    body: &[u8],
    layout: &[Field],
    step: usize,
    n: usize,
    file: &str,
    at: usize,
) -> Result<Vec<Vec<f64>>> {
    let bad = |o: usize, m: String| Error::ParseBinary {
        file: file.into(),
        offset: (at + o) as u64,
        msg: m,
    };
    if body.len() < 8 {
        return Err(bad(0, "compressed body shorter than its 8-byte size header".into()));
    }
    let csize = u32::from_le_bytes(body[0..4].try_into().expect("4 bytes")) as usize;
    let usize_ = u32::from_le_bytes(body[4..8].try_into().expect("4 bytes")) as usize;
    if n.checked_mul(step) != Some(usize_) {
        return Err(bad(
            4,
            format!("uncompressed size {usize_} differs from {n} points × {step} bytes"),
        ));
    }
    if 8 + csize > body.len() {
        return Err(bad(
            0,
            format!("compressed size {csize} runs past the end of the file (truncated)"),
        ));
    }
    let raw = lzf_decompress(&body[8..8 + csize], usize_).map_err(|(o, m)| bad(8 + o, format!("LZF: {m}")))?;
    Ok((0..n)
        .map(|p| {
            layout
                .iter()
                .map(|f| value(&raw[n * f.offset + p * f.size * f.count..], f.ty, f.size))
                .collect()
        })
        .collect())
}

/// Parses PCD bytes; `file` names it in messages.
pub fn read_pcd_bytes(data: &[u8], file: &str) -> Result<(Cloud, PcdHeader)> {
    let mut h = parse_header(data, file)?;
    let (fields, step, width, n) = layout(&mut h, file)?;
    let names: Vec<&str> = h.fields.iter().map(String::as_str).collect();
    let columns = Columns::find(&names).ok_or_else(|| Error::parse(file, h.line, "FIELDS lacks x, y and z"))?;
    let body = &data[h.body..];
    let rows = match h.encoding {
        PcdEncoding::Ascii => ascii_rows(body, &fields, n, file, h.line)?,
        PcdEncoding::Binary => binary_rows(body, &fields, step, n, file, h.body)?,
        PcdEncoding::BinaryCompressed => compressed_rows(body, &fields, step, n, file, h.body)?,
    };
    Ok((
        {
            let mut c = columns.cloud(rows.len());
            for r in &rows {
                columns.push(&mut c, r);
            }
            c
        },
        PcdHeader {
            fields: h.fields,
            width,
            height: h.height,
            viewpoint: h.viewpoint,
            encoding: h.encoding,
        },
    ))
}

pub fn read_pcd(path: &Path) -> Result<(Cloud, PcdHeader)> {
    let data = read_bytes(path)?;
    read_pcd_bytes(&data, &display(path))
}

/// Writes a cloud (unorganized: WIDTH = points, HEIGHT = 1) with its attributes under
/// PCL's field names (`columns`), floats at `prec` (float32 is what PCL 1.13 loads).
pub fn write_pcd(path: &Path, cloud: &Cloud, enc: PcdEncoding, prec: Precision) -> Result<()> {
    cloud.validate()?;
    let n = cloud.len();
    let cols = out_columns(cloud);
    let field = |f: &dyn Fn(&Values<'_>) -> String| cols.iter().map(|(_, _, v)| f(v)).collect::<Vec<_>>().join(" ");
    let is_index = |v: &Values<'_>| matches!(v, Values::Index(_));
    let data = match enc {
        PcdEncoding::Ascii => "ascii",
        PcdEncoding::Binary => "binary",
        PcdEncoding::BinaryCompressed => "binary_compressed",
    };
    let header = format!(
        "# .PCD v0.7 - Point Cloud Data file format (written by lamina)\nVERSION 0.7\nFIELDS {}\nSIZE {}\nTYPE {}\nCOUNT {}\n\
         WIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data}\n",
        cols.iter().map(|(name, _, _)| *name).collect::<Vec<_>>().join(" "),
        field(&|v| if is_index(v) { "4".into() } else { prec.size().to_string() }),
        field(&|v| if is_index(v) { "U".into() } else { "F".into() }),
        vec!["1"; cols.len()].join(" ")
    );
    write_atomic(path, |w| {
        w.write_all(header.as_bytes())?;
        match enc {
            PcdEncoding::Ascii => {
                let mut s = String::new();
                for i in 0..n {
                    s.clear();
                    for (k, (_, _, c)) in cols.iter().enumerate() {
                        if k > 0 {
                            s.push(' ');
                        }
                        push_text(&mut s, c, i, prec);
                    }
                    s.push('\n');
                    w.write_all(s.as_bytes())?;
                }
            }
            PcdEncoding::Binary => {
                let mut rec = Vec::new();
                for i in 0..n {
                    rec.clear();
                    for (_, _, c) in &cols {
                        push_bytes(&mut rec, c, i, prec, false);
                    }
                    w.write_all(&rec)?;
                }
            }
            PcdEncoding::BinaryCompressed => {
                // field-major: every point's first field, then every point's second …
                let mut raw = Vec::with_capacity(n * 8 * cols.len());
                for (_, _, c) in &cols {
                    for i in 0..n {
                        push_bytes(&mut raw, c, i, prec, false);
                    }
                }
                let comp = lzf_compress(&raw);
                w.write_all(&(comp.len() as u32).to_le_bytes())?;
                w.write_all(&(raw.len() as u32).to_le_bytes())?;
                w.write_all(&comp)?;
            }
        }
        Ok(())
    })
}

//! PLY point clouds and meshes: ascii, binary little- and big-endian.
//!
//! Vertex properties read: `x y z` (required), `nx ny nz`, `vp_x vp_y vp_z` (the
//! viewpoint, PCL's name), `scan`, `ray`; other properties and elements are skipped.
//! Faces (`vertex_indices` or `vertex_index` lists) are fanned into triangles.

use super::columns::{out_columns, push_bytes, push_text, Columns, Precision, Values as Column};
use super::text::push_f64;
use super::{display, read_bytes, write_atomic};
use crate::error::{Error, Result};
use crate::geom::Cloud;
use crate::geom::TriMesh;
use std::io::Write;
use std::path::Path;

/// How a PLY body is stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlyEncoding {
    Ascii,
    BinaryLittleEndian,
    BinaryBigEndian,
}

/// What a PLY file holds: the vertices as a cloud, and triangles if it has faces.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlyData {
    pub cloud: Cloud,
    pub triangles: Vec<[u32; 3]>,
}

impl PlyData {
    pub fn into_mesh(self) -> Result<TriMesh> {
        TriMesh::new(self.cloud.points, self.triangles)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
}

#[derive(Debug, Clone)]
enum Prop {
    Scalar(String, Scalar),
    List(String, Scalar, Scalar),
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Prop>,
}

struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
    big: bool,
    file: &'a str,
}

impl Cursor<'_> {
    fn read(&mut self, t: Scalar) -> Result<f64> {
        let n = t.size();
        if self.pos + n > self.data.len() {
            return Err(Error::ParseBinary {
                file: self.file.into(),
                offset: self.pos as u64,
                msg: "file ends inside the binary body (truncated)".into(),
            });
        }
        let b = &self.data[self.pos..self.pos + n];
        self.pos += n;
        macro_rules! num {
            ($ty:ty) => {{
                let a: [u8; std::mem::size_of::<$ty>()] = b.try_into().expect("slice length checked");
                if self.big {
                    <$ty>::from_be_bytes(a) as f64
                } else {
                    <$ty>::from_le_bytes(a) as f64
                }
            }};
        }
        Ok(match t {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => num!(i16),
            Scalar::U16 => num!(u16),
            Scalar::I32 => num!(i32),
            Scalar::U32 => num!(u32),
            Scalar::F32 => num!(f32),
            Scalar::F64 => num!(f64),
        })
    }
}

struct AsciiTokens<'a> {
    lines: std::iter::Enumerate<std::str::Lines<'a>>,
    current: std::str::SplitWhitespace<'a>,
    line: usize,
    file: &'a str,
}

impl AsciiTokens<'_> {
    /// The next token as a value of type `ty` (a `float` property holds the f32 nearest
    /// to the text, as a binary one would).
    fn next(&mut self, ty: Scalar) -> Result<f64> {
        loop {
            if let Some(t) = self.current.next() {
                let bad = || Error::parse(self.file, self.line, format!("'{t}' is not a number"));
                return if ty == Scalar::F32 {
                    t.parse::<f32>().map(f64::from).map_err(|_| bad())
                } else {
                    t.parse::<f64>().map_err(|_| bad())
                };
            }
            match self.lines.next() {
                Some((i, l)) => {
                    self.line = i + 1;
                    self.current = l.split_whitespace();
                }
                None => {
                    return Err(Error::parse(
                        self.file,
                        self.line,
                        "file ends before the declared element counts (truncated)",
                    ))
                }
            }
        }
    }
}

/// The header: the encoding, the elements with their properties, the header's last
/// line number, and where the body starts.
struct Header {
    encoding: PlyEncoding,
    elements: Vec<Element>,
    lines: usize,
    body: usize,
}

fn parse_header(data: &[u8], file: &str) -> Result<Header> {
    let end = find_header_end(data)
        .ok_or_else(|| Error::parse(file, 1, "no 'end_header' line: not a PLY file or truncated header"))?;
    let header = std::str::from_utf8(&data[..end.0]).map_err(|_| Error::parse(file, 1, "PLY header is not text"))?;
    let mut lines = header.lines().enumerate();
    match lines.next() {
        Some((_, l)) if l.trim() == "ply" => {}
        _ => return Err(Error::parse(file, 1, "first line is not 'ply': not a PLY file")),
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut header_lines = 1;
    for (i, l) in lines {
        let ln = i + 1;
        header_lines = ln;
        let t: Vec<&str> = l.split_whitespace().collect();
        match t.first().copied() {
            None | Some("comment") | Some("obj_info") => {}
            Some("format") => {
                encoding = Some(match t.get(1).copied() {
                    Some("ascii") => PlyEncoding::Ascii,
                    Some("binary_little_endian") => PlyEncoding::BinaryLittleEndian,
                    Some("binary_big_endian") => PlyEncoding::BinaryBigEndian,
                    o => return Err(Error::parse(file, ln, format!("unknown PLY format {o:?}"))),
                });
            }
            Some("element") => {
                if t.len() != 3 {
                    return Err(Error::parse(file, ln, "element line must be 'element NAME COUNT'"));
                }
                let count: usize = t[2]
                    .parse()
                    .map_err(|_| Error::parse(file, ln, format!("element count '{}' is not a whole number", t[2])))?;
                elements.push(Element {
                    name: t[1].to_string(),
                    count,
                    props: vec![],
                });
            }
            Some("property") => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| Error::parse(file, ln, "property before any element"))?;
                if t.get(1) == Some(&"list") {
                    if t.len() != 5 {
                        return Err(Error::parse(
                            file,
                            ln,
                            "list property must be 'property list COUNT_TYPE ITEM_TYPE NAME'",
                        ));
                    }
                    let (Some(c), Some(it)) = (Scalar::parse(t[2]), Scalar::parse(t[3])) else {
                        return Err(Error::parse(
                            file,
                            ln,
                            format!("unknown list types '{} {}'", t[2], t[3]),
                        ));
                    };
                    el.props.push(Prop::List(t[4].to_string(), c, it));
                } else {
                    if t.len() != 3 {
                        return Err(Error::parse(file, ln, "property must be 'property TYPE NAME'"));
                    }
                    let ty = Scalar::parse(t[1])
                        .ok_or_else(|| Error::parse(file, ln, format!("unknown property type '{}'", t[1])))?;
                    el.props.push(Prop::Scalar(t[2].to_string(), ty));
                }
            }
            Some(o) => return Err(Error::parse(file, ln, format!("unknown header line '{o}'"))),
        }
    }
    let encoding = encoding.ok_or_else(|| Error::parse(file, header_lines, "header has no 'format' line"))?;
    Ok(Header {
        encoding,
        elements,
        lines: header_lines,
        body: end.1,
    })
}

/// Declared counts bounded by what the body can hold (≥ 1 byte or 2 characters per
/// value): a wrong count fails here, before anything is allocated for it.
fn check_counts(h: &Header, body: &[u8], file: &str) -> Result<()> {
    let min_bytes: usize = h
        .elements
        .iter()
        .map(|e| {
            let per: usize = e
                .props
                .iter()
                .map(|p| match (p, h.encoding) {
                    (_, PlyEncoding::Ascii) => 2,
                    (Prop::Scalar(_, t), _) => t.size(),
                    (Prop::List(_, c, _), _) => c.size(),
                })
                .sum();
            e.count.saturating_mul(per.max(1))
        })
        .fold(0usize, |a, b| a.saturating_add(b));
    if min_bytes > body.len() {
        return Err(Error::parse(
            file,
            h.lines,
            format!(
                "declared element counts need at least {min_bytes} bytes, the body has {} (truncated or wrong counts)",
                body.len()
            ),
        ));
    }
    Ok(())
}

/// One value source for the body: ascii tokens or binary scalars.
enum Values<'a> {
    Ascii(AsciiTokens<'a>),
    Binary(Cursor<'a>),
}

impl Values<'_> {
    fn next(&mut self, t: Scalar) -> Result<f64> {
        match self {
            Values::Ascii(a) => a.next(t),
            Values::Binary(b) => b.read(t),
        }
    }
}

/// Reads one record of `el`: its scalar values (a list's length in its place) into
/// `vals`, and a face's vertex indices into `face` (other lists are skipped).
fn read_record(
    src: &mut Values,
    el: &Element,
    vals: &mut Vec<f64>,
    face: &mut Vec<u32>,
    file: &str,
    ln: usize,
) -> Result<()> {
    vals.clear();
    face.clear();
    for p in &el.props {
        match p {
            Prop::Scalar(_, t) => vals.push(src.next(*t)?),
            Prop::List(name, c, it) => {
                let n = src.next(*c)?;
                if !(n >= 0.0 && n.fract() == 0.0 && n <= 1e6) {
                    return Err(Error::parse(
                        file,
                        ln,
                        format!("list length {n} in element '{}' is invalid", el.name),
                    ));
                }
                let keep = el.name == "face" && (name == "vertex_indices" || name == "vertex_index");
                for _ in 0..n as usize {
                    let v = src.next(*it)?;
                    if keep {
                        if !(v >= 0.0 && v.fract() == 0.0 && v < u32::MAX as f64) {
                            return Err(Error::parse(file, ln, format!("face index {v} is invalid")));
                        }
                        face.push(v as u32);
                    }
                }
                vals.push(n);
            }
        }
    }
    Ok(())
}

/// Parses PLY bytes; `file` names it in messages.
pub fn read_ply_bytes(data: &[u8], file: &str) -> Result<PlyData> {
    let h = parse_header(data, file)?;
    let ln = h.lines;
    let vertex = h
        .elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or_else(|| Error::parse(file, ln, "no 'vertex' element"))?;
    let names: Vec<&str> = h.elements[vertex]
        .props
        .iter()
        .map(|p| match p {
            Prop::Scalar(n, _) | Prop::List(n, _, _) => n.as_str(),
        })
        .collect();
    let columns =
        Columns::find(&names).ok_or_else(|| Error::parse(file, ln, "vertex element lacks x, y and z properties"))?;
    let body = &data[h.body..];
    check_counts(&h, body, file)?;
    let nv = h.elements[vertex].count;
    let mut src = if h.encoding == PlyEncoding::Ascii {
        let text = std::str::from_utf8(body).map_err(|_| Error::parse(file, ln + 1, "ascii PLY body is not text"))?;
        Values::Ascii(AsciiTokens {
            lines: text.lines().enumerate(),
            current: "".split_whitespace(),
            line: ln,
            file,
        })
    } else {
        Values::Binary(Cursor {
            data: body,
            pos: 0,
            big: h.encoding == PlyEncoding::BinaryBigEndian,
            file,
        })
    };
    let mut out = PlyData {
        cloud: columns.cloud(nv),
        triangles: vec![],
    };
    let (mut vals, mut face) = (Vec::new(), Vec::new());
    for (ei, el) in h.elements.iter().enumerate() {
        for _ in 0..el.count {
            read_record(&mut src, el, &mut vals, &mut face, file, ln)?;
            if ei == vertex {
                columns.push(&mut out.cloud, &vals);
            } else if face.len() >= 3 {
                for j in 1..face.len() - 1 {
                    out.triangles.push([face[0], face[j], face[j + 1]]);
                }
            }
        }
    }
    if let Some(i) = crate::geom::first_non_finite(&out.cloud.points) {
        return Err(Error::parse(
            file,
            ln,
            format!("vertex {i} has a non-finite coordinate"),
        ));
    }
    if let Some((i, t)) = out
        .triangles
        .iter()
        .enumerate()
        .find(|(_, t)| t.iter().any(|&v| v as usize >= nv))
    {
        return Err(Error::parse(
            file,
            ln,
            format!("face {i} {t:?} refers to a vertex beyond the {nv} vertices"),
        ));
    }
    Ok(out)
}

/// `(header length, body start)`: the header ends after the line `end_header`.
fn find_header_end(data: &[u8]) -> Option<(usize, usize)> {
    let limit = data.len().min(1 << 20);
    let needle = b"end_header";
    let mut i = 0;
    while i + needle.len() <= limit {
        if &data[i..i + needle.len()] == needle && (i == 0 || data[i - 1] == b'\n') {
            let mut j = i + needle.len();
            if j < data.len() && data[j] == b'\r' {
                j += 1;
            }
            if j < data.len() && data[j] == b'\n' {
                j += 1;
            }
            return Some((i, j));
        }
        i += 1;
    }
    None
}

pub fn read_ply(path: &Path) -> Result<PlyData> {
    let data = read_bytes(path)?;
    read_ply_bytes(&data, &display(path))
}

fn header(enc: PlyEncoding, comment: &str) -> String {
    let f = match enc {
        PlyEncoding::Ascii => "ascii",
        PlyEncoding::BinaryLittleEndian => "binary_little_endian",
        PlyEncoding::BinaryBigEndian => "binary_big_endian",
    };
    format!("ply\nformat {f} 1.0\ncomment {comment}\n")
}

/// Writes a cloud with whatever attributes it has, under the names Open3D and PCL read
/// (`columns`), floats at `prec`.
pub fn write_ply_cloud(path: &Path, cloud: &Cloud, enc: PlyEncoding, prec: Precision) -> Result<()> {
    cloud.validate()?;
    let cols = out_columns(cloud);
    let mut h = header(enc, "written by lamina");
    h.push_str(&format!("element vertex {}\n", cloud.len()));
    let float = match prec {
        Precision::Single => "float",
        Precision::Double => "double",
    };
    for (_, name, v) in &cols {
        let ty = if matches!(v, Column::Index(_)) { "uint" } else { float };
        h.push_str(&format!("property {ty} {name}\n"));
    }
    h.push_str("end_header\n");
    write_atomic(path, |w| {
        w.write_all(h.as_bytes())?;
        let mut line = String::new();
        let mut rec = Vec::new();
        for i in 0..cloud.len() {
            match enc {
                PlyEncoding::Ascii => {
                    line.clear();
                    for (k, (_, _, c)) in cols.iter().enumerate() {
                        if k > 0 {
                            line.push(' ');
                        }
                        push_text(&mut line, c, i, prec);
                    }
                    line.push('\n');
                    w.write_all(line.as_bytes())?;
                }
                PlyEncoding::BinaryLittleEndian | PlyEncoding::BinaryBigEndian => {
                    rec.clear();
                    let big = enc == PlyEncoding::BinaryBigEndian;
                    for (_, _, c) in &cols {
                        push_bytes(&mut rec, c, i, prec, big);
                    }
                    w.write_all(&rec)?;
                }
            }
        }
        Ok(())
    })
}

fn write_record(
    w: &mut impl Write,
    enc: PlyEncoding,
    f: &[f64],
    ints: &[u32],
    line: &mut String,
) -> std::io::Result<()> {
    match enc {
        PlyEncoding::Ascii => {
            line.clear();
            for (k, v) in f.iter().enumerate() {
                if k > 0 {
                    line.push(' ');
                }
                push_f64(line, *v);
            }
            for v in ints {
                line.push(' ');
                line.push_str(&v.to_string());
            }
            line.push('\n');
            w.write_all(line.as_bytes())
        }
        PlyEncoding::BinaryLittleEndian => {
            for v in f {
                w.write_all(&v.to_le_bytes())?;
            }
            for v in ints {
                w.write_all(&v.to_le_bytes())?;
            }
            Ok(())
        }
        PlyEncoding::BinaryBigEndian => {
            for v in f {
                w.write_all(&v.to_be_bytes())?;
            }
            for v in ints {
                w.write_all(&v.to_be_bytes())?;
            }
            Ok(())
        }
    }
}

/// Writes a triangle mesh (double vertices, `uchar int` face lists).
pub fn write_ply_mesh(path: &Path, mesh: &TriMesh, enc: PlyEncoding) -> Result<()> {
    mesh.validate()?;
    let mut h = header(enc, "written by lamina");
    h.push_str(&format!(
        "element vertex {}\nproperty double x\nproperty double y\nproperty double z\n\
         element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        mesh.vertices.len(),
        mesh.triangles.len()
    ));
    write_atomic(path, |w| {
        w.write_all(h.as_bytes())?;
        let mut line = String::new();
        for v in &mesh.vertices {
            write_record(w, enc, v, &[], &mut line)?;
        }
        for t in &mesh.triangles {
            match enc {
                PlyEncoding::Ascii => writeln!(w, "3 {} {} {}", t[0], t[1], t[2])?,
                PlyEncoding::BinaryLittleEndian => {
                    w.write_all(&[3u8])?;
                    for i in t {
                        w.write_all(&(*i as i32).to_le_bytes())?;
                    }
                }
                PlyEncoding::BinaryBigEndian => {
                    w.write_all(&[3u8])?;
                    for i in t {
                        w.write_all(&(*i as i32).to_be_bytes())?;
                    }
                }
            }
        }
        Ok(())
    })
}

//! Stanford PLY: `ascii`, `binary_little_endian` and `binary_big_endian`.
//!
//! The `vertex` element's `x`, `y`, `z` (any numeric type) and the `face` element's list
//! `vertex_indices` (or `vertex_index`; any integer count and index types) are read; every other
//! element and property, lists included, is skipped in every encoding. Header lines `comment`
//! and `obj_info` are ignored. Ascii bodies are read as a token stream (rows need not be one per
//! line); binary bodies are read with bounds checks, and a fixed-size element whose rows cannot
//! fit in the remaining bytes is reported before anything is allocated.

use std::io::Write;

use super::text::{
    check_utf8, parse_f64, parse_i64, push_face, push_position, snippet, tokens, Cursor, Lines,
};
use super::{fail, Location, PResult};
use crate::soup::{IndexedMesh, Soup};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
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
    fn parse(name: &[u8]) -> Option<Self> {
        Some(match name {
            b"char" | b"int8" => Self::I8,
            b"uchar" | b"uint8" => Self::U8,
            b"short" | b"int16" => Self::I16,
            b"ushort" | b"uint16" => Self::U16,
            b"int" | b"int32" => Self::I32,
            b"uint" | b"uint32" => Self::U32,
            b"float" | b"float32" => Self::F32,
            b"double" | b"float64" => Self::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }

    fn is_int(self) -> bool {
        !matches!(self, Self::F32 | Self::F64)
    }
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug)]
struct Property {
    name: Vec<u8>,
    kind: Kind,
}

#[derive(Debug)]
struct Element {
    name: Vec<u8>,
    count: u64,
    props: Vec<Property>,
    line: usize,
}

impl Element {
    /// The row size if every property is a scalar.
    fn fixed_size(&self) -> Option<usize> {
        self.props.iter().try_fold(0, |acc, p| match p.kind {
            Kind::Scalar(s) => Some(acc + s.size()),
            Kind::List { .. } => None,
        })
    }

    /// The fewest bytes one row can take in `encoding` (each ascii value needs a digit and a
    /// separator; a binary list needs at least its count).
    fn min_row_bytes(&self, encoding: Encoding) -> usize {
        self.props
            .iter()
            .map(|p| match (encoding, p.kind) {
                (Encoding::Ascii, _) => 2,
                (_, Kind::Scalar(s)) => s.size(),
                (_, Kind::List { count, .. }) => count.size(),
            })
            .sum()
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Little,
    Big,
}

/// One source of values: an ascii token stream or a binary buffer.
trait Source {
    /// Reads one value of type `t` as `f64` (exact for every PLY integer type).
    fn read(&mut self, t: Scalar, what: &dyn Fn() -> String) -> PResult<f64>;
    /// Skips `n` values of type `t`.
    fn skip(&mut self, t: Scalar, n: u64, what: &dyn Fn() -> String) -> PResult<()>;
    fn loc(&self) -> Location;
    fn remaining(&self) -> usize;
}

struct Ascii<'a>(Cursor<'a>);

impl Source for Ascii<'_> {
    fn read(&mut self, t: Scalar, what: &dyn Fn() -> String) -> PResult<f64> {
        let Some(tok) = self.0.next_token() else {
            return fail(self.0.loc(), format!("file ends inside {}", what()));
        };
        let loc = self.0.loc();
        // Parse first; build the message (an allocation) only on failure.
        let text = std::str::from_utf8(tok).unwrap_or("");
        if t.is_int() {
            let (lo, hi) = match t {
                Scalar::I8 => (i8::MIN as i64, i8::MAX as i64),
                Scalar::U8 => (0, u8::MAX as i64),
                Scalar::I16 => (i16::MIN as i64, i16::MAX as i64),
                Scalar::U16 => (0, u16::MAX as i64),
                Scalar::I32 => (i32::MIN as i64, i32::MAX as i64),
                _ => (0, u32::MAX as i64),
            };
            match text.parse::<i64>() {
                Ok(v) if (lo..=hi).contains(&v) => Ok(v as f64),
                Ok(v) => fail(loc, format!("{}: {v} does not fit its type {t:?}", what())),
                Err(_) => parse_i64(tok, loc, &what()).map(|v| v as f64),
            }
        } else {
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => parse_f64(tok, loc, &format!("value in {}", what())),
            }
        }
    }

    fn skip(&mut self, t: Scalar, n: u64, what: &dyn Fn() -> String) -> PResult<()> {
        for _ in 0..n {
            self.read(t, what)?;
        }
        Ok(())
    }

    fn loc(&self) -> Location {
        self.0.loc()
    }

    fn remaining(&self) -> usize {
        self.0.remaining()
    }
}

struct Binary<'a> {
    data: &'a [u8],
    pos: usize,
    big: bool,
}

impl Binary<'_> {
    fn take<const N: usize>(&mut self, what: &dyn Fn() -> String) -> PResult<[u8; N]> {
        match self.data.get(self.pos..self.pos + N) {
            Some(b) => {
                let mut a = [0; N];
                a.copy_from_slice(b);
                if self.big {
                    a.reverse();
                }
                self.pos += N;
                Ok(a)
            }
            None => fail(
                Location::Byte(self.pos as u64),
                format!("binary PLY body truncated inside {}", what()),
            ),
        }
    }
}

impl Source for Binary<'_> {
    fn read(&mut self, t: Scalar, what: &dyn Fn() -> String) -> PResult<f64> {
        let at = self.pos as u64;
        let v = match t {
            Scalar::I8 => i8::from_le_bytes(self.take(what)?) as f64,
            Scalar::U8 => u8::from_le_bytes(self.take(what)?) as f64,
            Scalar::I16 => i16::from_le_bytes(self.take(what)?) as f64,
            Scalar::U16 => u16::from_le_bytes(self.take(what)?) as f64,
            Scalar::I32 => i32::from_le_bytes(self.take(what)?) as f64,
            Scalar::U32 => u32::from_le_bytes(self.take(what)?) as f64,
            Scalar::F32 => f32::from_le_bytes(self.take(what)?) as f64,
            Scalar::F64 => f64::from_le_bytes(self.take(what)?),
        };
        if !v.is_finite() {
            return fail(
                Location::Byte(at),
                format!("value in {} is {v}, not a finite number", what()),
            );
        }
        Ok(v)
    }

    fn skip(&mut self, t: Scalar, n: u64, what: &dyn Fn() -> String) -> PResult<()> {
        let bytes = n.saturating_mul(t.size() as u64);
        if bytes > self.remaining() as u64 {
            return fail(
                Location::Byte(self.pos as u64),
                format!(
                    "binary PLY body truncated inside {}: needs {bytes} more bytes, file holds {}",
                    what(),
                    self.remaining()
                ),
            );
        }
        self.pos += bytes as usize;
        Ok(())
    }

    fn loc(&self) -> Location {
        Location::Byte(self.pos as u64)
    }

    fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }
}

struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// Byte offset of the body.
    body: usize,
    /// Line number of the body's first line.
    body_line: usize,
}

fn parse_header(data: &[u8]) -> PResult<Header> {
    let mut lines = Lines::new(data);
    match lines.next() {
        Some((_, l)) if l.trim_ascii_end() == b"ply" => {}
        Some((_, l)) => {
            return fail(
                Location::Line(1),
                format!("not a PLY file: expected 'ply', found {}", snippet(l)),
            )
        }
        None => return fail(Location::None, "empty file"),
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    for (n, line) in lines.by_ref() {
        let loc = Location::Line(n);
        if std::str::from_utf8(line).is_err() {
            return fail(
                loc,
                format!("PLY header line is not text: {}", snippet(line)),
            );
        }
        let toks: Vec<&[u8]> = tokens(line).collect();
        match toks.as_slice() {
            [] => {}
            [b"end_header"] => {
                let Some(encoding) = encoding else {
                    return fail(loc, "PLY header has no 'format' line");
                };
                return Ok(Header {
                    encoding,
                    elements,
                    body: lines.pos,
                    body_line: n + 1,
                });
            }
            [b"comment" | b"obj_info", ..] => {}
            [b"format", f, version] => {
                if *version != b"1.0" {
                    return fail(loc, format!("unsupported PLY version {}", snippet(version)));
                }
                encoding = Some(match *f {
                    b"ascii" => Encoding::Ascii,
                    b"binary_little_endian" => Encoding::Little,
                    b"binary_big_endian" => Encoding::Big,
                    _ => return fail(loc, format!("unknown PLY format {}", snippet(f))),
                });
            }
            [b"element", name, count] => {
                let count = parse_i64(count, loc, "element count")?;
                if count < 0 {
                    return fail(loc, format!("element count is negative ({count})"));
                }
                elements.push(Element {
                    name: name.to_vec(),
                    count: count as u64,
                    props: Vec::new(),
                    line: n,
                });
            }
            [b"property", rest @ ..] => {
                let Some(element) = elements.last_mut() else {
                    return fail(loc, "PLY property before any element");
                };
                let scalar = |t: &[u8]| match Scalar::parse(t) {
                    Some(s) => Ok(s),
                    None => fail(loc, format!("unknown PLY type {}", snippet(t))),
                };
                let (name, kind) = match rest {
                    [b"list", count, item, name] => {
                        let count = scalar(count)?;
                        if !count.is_int() {
                            return fail(loc, "PLY list count type must be an integer type");
                        }
                        (
                            name,
                            Kind::List {
                                count,
                                item: scalar(item)?,
                            },
                        )
                    }
                    [t, name] => (name, Kind::Scalar(scalar(t)?)),
                    _ => {
                        return fail(
                            loc,
                            format!("malformed PLY property line {}", snippet(line)),
                        )
                    }
                };
                element.props.push(Property {
                    name: name.to_vec(),
                    kind,
                });
            }
            _ => return fail(loc, format!("unexpected PLY header line {}", snippet(line))),
        }
    }
    fail(
        Location::Line(lines.line),
        "PLY header has no 'end_header' line",
    )
}

pub(crate) fn parse(data: &[u8]) -> PResult<Soup> {
    // Text editors on Windows may start the file with a UTF-8 byte-order mark.
    let data = data.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(data);
    let header = parse_header(data)?;
    match header.encoding {
        Encoding::Ascii => {
            // The header is text already, so the first bad byte of the whole file is in the body;
            // checking the whole file gives absolute line numbers.
            check_utf8(data)?;
            let cursor = Cursor::new(data, header.body, header.body_line);
            read_body(&mut Ascii(cursor), &header)
        }
        enc => read_body(
            &mut Binary {
                data,
                pos: header.body,
                big: enc == Encoding::Big,
            },
            &header,
        ),
    }
}

fn read_body(src: &mut impl Source, header: &Header) -> PResult<Soup> {
    let mut soup = Soup::new();
    // The largest index seen and where, checked once all elements are read (a face element may
    // precede the vertex element).
    let mut max_index: Option<(u32, Location)> = None;
    let mut n_vertices: Option<u64> = None;
    let mut face_buf: Vec<u32> = Vec::with_capacity(16);
    for el in &header.elements {
        let el_name = String::from_utf8_lossy(&el.name);
        let is_vertex = el.name == b"vertex" && n_vertices.is_none();
        let is_face = el.name == b"face";
        if el.props.is_empty() {
            // Nothing to read, whatever the count says.
            if is_vertex {
                return fail(
                    Location::Line(el.line),
                    "PLY vertex element has no x, y, z properties",
                );
            }
            continue;
        }
        // A header whose count the rest of the file cannot hold is refused before any work.
        let min_row = el.min_row_bytes(header.encoding) as u64;
        // (+1: the last ascii value of the file needs no separator after it.)
        let slack = u64::from(header.encoding == Encoding::Ascii);
        let holds = (src.remaining() as u64 + slack) / min_row;
        if el.count > holds {
            let problem = match header.encoding {
                Encoding::Ascii => format!("PLY header says {} '{el_name}' rows, but the rest of the file can hold at most {holds}", el.count),
                _ => format!("binary PLY body truncated: header says {} '{el_name}' rows of at least {min_row} bytes, file holds room for {holds}", el.count),
            };
            return fail(src.loc(), problem);
        }
        let count = el.count as usize;
        if is_vertex {
            let axes: Vec<Option<usize>> = [b"x", b"y", b"z"]
                .iter()
                .map(|a| el.props.iter().position(|p| p.name == *a))
                .collect();
            let mut xyz = [0usize; 3];
            for (i, a) in axes.iter().enumerate() {
                let Some(a) = *a else {
                    return fail(
                        Location::Line(el.line),
                        format!(
                            "PLY vertex element has no '{}' property",
                            ["x", "y", "z"][i]
                        ),
                    );
                };
                if !matches!(el.props[a].kind, Kind::Scalar(_)) {
                    return fail(
                        Location::Line(el.line),
                        format!("PLY vertex property '{}' is a list", ["x", "y", "z"][i]),
                    );
                }
                xyz[i] = a;
            }
            if el.count > u64::from(u32::MAX) {
                return fail(
                    Location::Line(el.line),
                    format!("vertex count {} does not fit in 32 bits", el.count),
                );
            }
            n_vertices = Some(el.count);
            soup.positions.reserve(count);
            for row in 0..count {
                let what = || format!("vertex {row} of {}", el.count);
                let mut p = [0.0; 3];
                let loc = src.loc();
                for (k, prop) in el.props.iter().enumerate() {
                    match prop.kind {
                        Kind::Scalar(t) => {
                            let v = src.read(t, &what)?;
                            if let Some(axis) = xyz.iter().position(|&a| a == k) {
                                p[axis] = v;
                            }
                        }
                        Kind::List { count, item } => {
                            let n = src.read(count, &what)?;
                            skip_list(src, item, n, &what)?;
                        }
                    }
                }
                push_position(&mut soup, p, loc)?;
            }
        } else if let Some(list) = el
            .props
            .iter()
            .position(|p| is_face && (p.name == b"vertex_indices" || p.name == b"vertex_index"))
        {
            let Kind::List { count: _, item } = el.props[list].kind else {
                return fail(
                    Location::Line(el.line),
                    "PLY face property 'vertex_indices' is not a list",
                );
            };
            if !item.is_int() {
                return fail(
                    Location::Line(el.line),
                    "PLY face indices have a floating-point type",
                );
            }
            soup.offsets.reserve(count);
            soup.indices
                .reserve(count.saturating_mul(3).min(src.remaining()));
            for row in 0..count {
                let what = || format!("face {row} of {}", el.count);
                let loc = src.loc();
                for (k, prop) in el.props.iter().enumerate() {
                    match prop.kind {
                        Kind::Scalar(t) => {
                            src.read(t, &what)?;
                        }
                        Kind::List { count, item } if k == list => {
                            let n = src.read(count, &what)?;
                            if n < 0.0 {
                                return fail(
                                    loc,
                                    format!("face {row} has a negative vertex count {n}"),
                                );
                            }
                            face_buf.clear();
                            for _ in 0..n as u64 {
                                let loc = src.loc();
                                let i = src.read(item, &what)?;
                                if i < 0.0 {
                                    return fail(loc, format!("face index {i} is negative"));
                                }
                                let i = i as u32;
                                if max_index.is_none_or(|(m, _)| i > m) {
                                    max_index = Some((i, loc));
                                }
                                face_buf.push(i);
                            }
                        }
                        Kind::List { count, item } => {
                            let n = src.read(count, &what)?;
                            skip_list(src, item, n, &what)?;
                        }
                    }
                }
                push_face(&mut soup, &face_buf, loc)?;
            }
        } else {
            let what = || format!("element '{el_name}'");
            match el.fixed_size() {
                Some(size) if header.encoding != Encoding::Ascii => {
                    src.skip(Scalar::U8, el.count.saturating_mul(size as u64), &what)?;
                }
                _ => {
                    for _ in 0..count {
                        for prop in &el.props {
                            match prop.kind {
                                Kind::Scalar(t) => src.skip(t, 1, &what)?,
                                Kind::List { count, item } => {
                                    let n = src.read(count, &what)?;
                                    skip_list(src, item, n, &what)?;
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    if n_vertices.is_none() {
        return fail(Location::None, "PLY file has no 'vertex' element");
    }
    let n = soup.positions.len() as u64;
    if let Some((max, loc)) = max_index {
        if u64::from(max) >= n {
            return fail(
                loc,
                format!("face index {max} is out of range (the file has {n} vertices)"),
            );
        }
    }
    Ok(soup)
}

fn skip_list(
    src: &mut impl Source,
    item: Scalar,
    n: f64,
    what: &dyn Fn() -> String,
) -> PResult<()> {
    if n < 0.0 {
        return fail(src.loc(), format!("negative list length {n} in {}", what()));
    }
    src.skip(item, n as u64, what)
}

/// Writes a PLY file: `double` x, y, z (and an optional per-vertex `double` scalar), faces as
/// `list uchar int vertex_indices` (`uint` if the vertex count exceeds `i32::MAX`).
pub(crate) fn write(
    w: &mut impl Write,
    mesh: &IndexedMesh,
    scalar: Option<(&str, &[f64])>,
    binary: bool,
) -> std::io::Result<()> {
    let format = if binary {
        "binary_little_endian"
    } else {
        "ascii"
    };
    let index_type = if mesh.positions.len() > i32::MAX as usize {
        "uint"
    } else {
        "int"
    };
    write!(
        w,
        "ply\nformat {format} 1.0\ncomment written by delmesh\nelement vertex {}\nproperty double x\nproperty double y\nproperty double z\n",
        mesh.positions.len()
    )?;
    if let Some((name, _)) = scalar {
        writeln!(w, "property double {name}")?;
    }
    write!(
        w,
        "element face {}\nproperty list uchar {index_type} vertex_indices\nend_header\n",
        mesh.triangles.len()
    )?;
    let value = |v: usize| scalar.map(|(_, s)| s[v]);
    if binary {
        for (v, p) in mesh.positions.iter().enumerate() {
            for c in p {
                w.write_all(&c.to_le_bytes())?;
            }
            if let Some(s) = value(v) {
                w.write_all(&s.to_le_bytes())?;
            }
        }
        for t in &mesh.triangles {
            w.write_all(&[3])?;
            for i in t {
                w.write_all(&i.to_le_bytes())?;
            }
        }
        Ok(())
    } else {
        super::write::write_ascii_rows(w, mesh, scalar.map(|(_, s)| s))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a failed unwrap is a failed test
mod tests {
    use super::*;

    #[test]
    fn ascii_with_extra_element_and_list() {
        let s = parse(
            b"ply\nformat ascii 1.0\ncomment hi\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty list uchar int junk\nelement face 1\nproperty list uchar int vertex_indices\nproperty uchar red\nelement edge 1\nproperty int a\nend_header\n0 0 0 2 7 7\n1 0 0 0\n0 1 0 1 5\n3 0 1 2 255\n0\n",
        )
        .unwrap();
        assert_eq!(s.positions[2], [0.0, 1.0, 0.0]);
        assert_eq!(s.face(0), &[0, 1, 2]);
    }

    #[test]
    fn ascii_last_value_without_newline() {
        let s = parse(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement e 1\nproperty uchar a\nend_header\n1 2 3\n7").unwrap();
        assert_eq!(s.positions, vec![[1.0, 2.0, 3.0]]);
    }

    #[test]
    fn lying_binary_count_is_refused_before_allocation() {
        let mut f = b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n".to_vec();
        f.extend_from_slice(&[0; 12]);
        let e = parse(&f).unwrap_err();
        assert!(e.problem.contains("truncated"), "{}", e.problem);
    }
}

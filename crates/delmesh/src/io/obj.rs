//! Wavefront OBJ: `v` and `f` statements; everything else is ignored.
//!
//! Faces accept `v`, `v/vt`, `v//vn` and `v/vt/vn` and refer to positions only (a vertex is
//! never duplicated per texture coordinate). Positive indices start at 1 and may refer to
//! vertices defined later in the file (checked at the end); negative indices count back from
//! the last vertex defined so far. A line ending in `\` continues on the next line.

use std::io::Write;

use super::text::{
    check_utf8, parse_f64, parse_i64, push_face, push_position, snippet, strip_comment, tokens,
    Lines,
};
use super::{fail, Location, PResult};
use crate::soup::{IndexedMesh, Soup};

struct State {
    soup: Soup,
    face: Vec<u32>,
    /// The largest positive (1-based) index seen and its line, checked at the end.
    max_index: Option<(u64, usize)>,
}

pub(crate) fn parse(data: &[u8]) -> PResult<Soup> {
    // Text editors on Windows may start the file with a UTF-8 byte-order mark.
    let data = data.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(data);
    check_utf8(data)?;
    let mut st = State {
        soup: Soup::new(),
        face: Vec::with_capacity(16),
        max_index: None,
    };
    // Continued lines are joined here; rare, so one buffer suffices.
    let mut joined: Vec<u8> = Vec::new();
    let mut joined_line = 0;
    for (line_no, line) in Lines::new(data) {
        let trimmed = line.trim_ascii_end();
        if let [head @ .., b'\\'] = trimmed {
            if joined.is_empty() {
                joined_line = line_no;
            }
            joined.extend_from_slice(head);
            joined.push(b' ');
            continue;
        }
        if joined.is_empty() {
            statement(&mut st, line, line_no)?;
        } else {
            joined.extend_from_slice(line);
            let text = std::mem::take(&mut joined);
            statement(&mut st, &text, joined_line)?;
        }
    }
    if !joined.is_empty() {
        let text = std::mem::take(&mut joined);
        statement(&mut st, &text, joined_line)?;
    }
    let n = st.soup.positions.len() as u64;
    if let Some((max, line)) = st.max_index {
        if max > n {
            return fail(
                Location::Line(line),
                format!("face index {max} is out of range (the file has {n} vertices)"),
            );
        }
    }
    Ok(st.soup)
}

fn statement(st: &mut State, line: &[u8], line_no: usize) -> PResult<()> {
    let loc = Location::Line(line_no);
    let mut toks = tokens(strip_comment(line));
    let Some(keyword) = toks.next() else {
        return Ok(());
    };
    match keyword {
        b"v" => {
            let mut p = [0.0; 3];
            for (axis, c) in p.iter_mut().enumerate() {
                let Some(tok) = toks.next() else {
                    return fail(loc, format!("vertex has {axis} coordinates; it needs 3"));
                };
                *c = parse_f64(tok, loc, ["x", "y", "z"][axis])?;
            }
            // A w or colour values may follow, and are ignored; anything else is an error.
            for tok in toks {
                parse_f64(tok, loc, "vertex w or colour")?;
            }
            push_position(&mut st.soup, p, loc)
        }
        b"f" => {
            st.face.clear();
            let n = st.soup.positions.len() as i64;
            for tok in toks {
                let first = tok.split(|&b| b == b'/').next().unwrap_or(tok);
                let i = parse_i64(first, loc, "face index")?;
                let index = if i > 0 {
                    let i = i as u64;
                    if i > u64::from(u32::MAX) {
                        return fail(loc, format!("face index {i} does not fit in 32 bits"));
                    }
                    if st.max_index.is_none_or(|(m, _)| i > m) {
                        st.max_index = Some((i, line_no));
                    }
                    (i - 1) as u32
                } else if i == 0 {
                    return fail(loc, "face index 0 is out of range (OBJ indices start at 1)");
                } else if -i <= n {
                    (n + i) as u32
                } else {
                    return fail(
                        loc,
                        format!("face index {i} is out of range (only {n} vertices precede it)"),
                    );
                };
                st.face.push(index);
            }
            push_face(&mut st.soup, &st.face, loc)
        }
        other => {
            // Any other statement (vt, vn, g, o, s, usemtl, mtllib, l, ...) is ignored, but a
            // "keyword" that is not printable ASCII means this is not an OBJ file.
            if other.iter().all(u8::is_ascii_graphic) {
                Ok(())
            } else {
                fail(loc, format!("not an OBJ statement: {}", snippet(line)))
            }
        }
    }
}

/// Writes `v` and `f` lines (1-based indices), floats in shortest round-trip form.
pub(crate) fn write(w: &mut impl Write, mesh: &IndexedMesh) -> std::io::Result<()> {
    let mut buf = ryu::Buffer::new();
    for p in &mesh.positions {
        w.write_all(b"v")?;
        for &c in p {
            w.write_all(b" ")?;
            w.write_all(buf.format_finite(c).as_bytes())?;
        }
        w.write_all(b"\n")?;
    }
    for t in &mesh.triangles {
        writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a failed unwrap is a failed test
mod tests {
    use super::*;

    #[test]
    fn all_face_forms_and_negative_indices() {
        let s = parse(b"v 0 0 0\nv 1 0 0\nv 0 1 0 1.0 0.5 0.5 0.5\nvt 0 0\nvn 0 0 1\nf 1/1 2//1 3/1/1\nf -3 -2 -1\n")
            .unwrap();
        assert_eq!(s.positions.len(), 3);
        assert_eq!(s.face(0), &[0, 1, 2]);
        assert_eq!(s.face(1), &[0, 1, 2]);
    }

    #[test]
    fn forward_reference_is_checked_at_end() {
        assert!(parse(b"f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n").is_ok());
        let e = parse(b"f 1 2 4\nv 0 0 0\nv 1 0 0\nv 0 1 0\n").unwrap_err();
        assert_eq!(e.location, Location::Line(1));
    }

    #[test]
    fn continuation() {
        let s = parse(b"v 0 0 0\nv 1 0 0\nv 0 1 \\\n 0\nf 1 2 \\\n3\n").unwrap();
        assert_eq!(s.positions[2], [0.0, 1.0, 0.0]);
        assert_eq!(s.face(0), &[0, 1, 2]);
    }
}

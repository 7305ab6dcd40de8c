//! STL, ascii and binary, told apart by content rather than by the word `solid` (many binary
//! files start their 80-byte header with it): a file is binary iff its length is exactly
//! `84 + 50 n` for the triangle count `n` in its header; otherwise it is read as ascii if it
//! starts with `solid`, and otherwise reported as a binary file of the wrong length.
//!
//! Each triangle gives 3 new positions: welding identical corners is the soup repair's job.

use std::io::Write;

use super::text::{check_utf8, parse_f64, push_face, push_position, snippet, Cursor};
use super::{fail, Location, PResult};
use crate::soup::{IndexedMesh, Soup};

pub(crate) fn parse(data: &[u8]) -> PResult<Soup> {
    let len = data.len() as u64;
    let count = data
        .get(80..84)
        .map(|b| u64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])));
    let expected = count.map(|n| 84 + 50 * n);
    if let (Some(n), Some(expected)) = (count, expected) {
        if expected == len {
            return parse_binary(data, n as usize);
        }
    }
    // Text editors on Windows may start an ascii file with a UTF-8 byte-order mark.
    let data = data.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(data);
    let starts_solid = data
        .trim_ascii_start()
        .get(..5)
        .is_some_and(|w| w.eq_ignore_ascii_case(b"solid"));
    if starts_solid {
        if let Err(not_text) = check_utf8(data) {
            let bad_byte = std::str::from_utf8(data)
                .err()
                .map_or(0, |e| e.valid_up_to());
            // Text that is not text: most likely a binary file whose header starts with "solid"
            // and whose length does not match its count, if the bad byte is past the 80-byte header.
            return match (count, expected) {
                (Some(n), Some(expected)) if expected > len && bad_byte >= 80 => {
                    let holds = (len - 84) / 50;
                    fail(
                        Location::Byte(84 + 50 * holds),
                        format!("binary STL body truncated: header says {n} triangles, file holds {holds} (the file starts with 'solid' but is not ascii STL: {})", not_text.problem),
                    )
                }
                _ => Err(not_text),
            };
        }
        return parse_ascii(data);
    }
    match (count, expected) {
        (Some(n), Some(expected)) if expected > len => {
            let holds = (len - 84) / 50;
            fail(
                Location::Byte(84 + 50 * holds),
                format!("binary STL body truncated: header says {n} triangles, file holds {holds}"),
            )
        }
        (Some(n), Some(expected)) => fail(
            Location::Byte(expected),
            format!(
                "binary STL has {} bytes after the {n} triangles its header announces",
                len - expected
            ),
        ),
        _ => fail(
            Location::None,
            format!("not an STL file: {len} bytes is too short for binary STL (84-byte header) and it does not start with 'solid'"),
        ),
    }
}

fn parse_binary(data: &[u8], n: usize) -> PResult<Soup> {
    let mut soup = Soup::new();
    // The caller checked the length, so `n` is backed by 50 bytes per triangle.
    soup.positions.reserve(3 * n);
    soup.indices.reserve(3 * n);
    soup.offsets.reserve(n);
    for (t, rec) in data[84..].chunks_exact(50).enumerate() {
        let start = 84 + 50 * t as u64;
        for corner in 0..3 {
            let mut p = [0.0; 3];
            for (axis, c) in p.iter_mut().enumerate() {
                let at = 12 + 12 * corner + 4 * axis;
                let v = f32::from_le_bytes([rec[at], rec[at + 1], rec[at + 2], rec[at + 3]]);
                if !v.is_finite() {
                    return fail(
                        Location::Byte(start + at as u64),
                        format!("triangle {t} has a non-finite coordinate {v}"),
                    );
                }
                *c = f64::from(v);
            }
            push_position(&mut soup, p, Location::Byte(start))?;
        }
        let base = 3 * t as u32;
        push_face(
            &mut soup,
            &[base, base + 1, base + 2],
            Location::Byte(start),
        )?;
    }
    Ok(soup)
}

fn expect(cur: &mut Cursor<'_>, word: &str) -> PResult<()> {
    match cur.next_token() {
        Some(t) if t.eq_ignore_ascii_case(word.as_bytes()) => Ok(()),
        Some(t) => fail(
            cur.loc(),
            format!("expected '{word}', found {}", snippet(t)),
        ),
        None => fail(cur.loc(), format!("file ends where '{word}' was expected")),
    }
}

fn parse_ascii(data: &[u8]) -> PResult<Soup> {
    check_utf8(data)?;
    let mut cur = Cursor::new(data, 0, 1);
    let mut soup = Soup::new();
    let mut face: Vec<u32> = Vec::with_capacity(3);
    expect(&mut cur, "solid")?;
    cur.skip_line(); // the solid's name
    loop {
        let Some(tok) = cur.next_token() else {
            // A missing `endsolid` is tolerated.
            return Ok(soup);
        };
        if tok.eq_ignore_ascii_case(b"endsolid") {
            cur.skip_line();
            match cur.next_token() {
                None => return Ok(soup),
                Some(s) if s.eq_ignore_ascii_case(b"solid") => {
                    cur.skip_line();
                    continue;
                }
                Some(s) => {
                    return fail(
                        cur.loc(),
                        format!(
                            "expected 'solid' or the end of the file after 'endsolid', found {}",
                            snippet(s)
                        ),
                    )
                }
            }
        }
        if !tok.eq_ignore_ascii_case(b"facet") {
            return fail(
                cur.loc(),
                format!("expected 'facet' or 'endsolid', found {}", snippet(tok)),
            );
        }
        let facet_loc = cur.loc();
        expect(&mut cur, "normal")?;
        for _ in 0..3 {
            // The normal is not used; it must still be present.
            if cur.next_token().is_none() {
                return fail(cur.loc(), "file ends inside a facet normal");
            }
        }
        expect(&mut cur, "outer")?;
        expect(&mut cur, "loop")?;
        face.clear();
        loop {
            let Some(tok) = cur.next_token() else {
                return fail(cur.loc(), "file ends inside a facet's loop");
            };
            if tok.eq_ignore_ascii_case(b"endloop") {
                break;
            }
            if !tok.eq_ignore_ascii_case(b"vertex") {
                return fail(
                    cur.loc(),
                    format!("expected 'vertex' or 'endloop', found {}", snippet(tok)),
                );
            }
            let mut p = [0.0; 3];
            for (axis, c) in p.iter_mut().enumerate() {
                let Some(tok) = cur.next_token() else {
                    return fail(cur.loc(), "file ends inside a vertex");
                };
                *c = parse_f64(tok, cur.loc(), ["x", "y", "z"][axis])?;
            }
            let loc = cur.loc();
            push_position(&mut soup, p, loc)?;
            face.push((soup.positions.len() - 1) as u32);
        }
        push_face(&mut soup, &face, facet_loc)?;
        expect(&mut cur, "endfacet")?;
    }
}

fn normal(mesh: &IndexedMesh, t: &[u32; 3]) -> [f64; 3] {
    let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if len > 0.0 && len.is_finite() {
        n.map(|x| x / len)
    } else {
        [0.0; 3]
    }
}

/// Writes binary STL (`f32` coordinates, so not exact for every `f64`) or ascii STL (shortest
/// round-trip `f64` text).
pub(crate) fn write(w: &mut impl Write, mesh: &IndexedMesh, binary: bool) -> std::io::Result<()> {
    if binary {
        let mut header = [b' '; 80];
        header[..15].copy_from_slice(b"binary delmesh ");
        w.write_all(&header)?;
        let n = u32::try_from(mesh.triangles.len())
            .map_err(|_| std::io::Error::other("more than 2^32 - 1 triangles for binary STL"))?;
        w.write_all(&n.to_le_bytes())?;
        let mut rec = [0u8; 50];
        for t in &mesh.triangles {
            let nrm = normal(mesh, t);
            let values = nrm
                .iter()
                .chain(t.iter().flat_map(|&i| &mesh.positions[i as usize]));
            for (k, &v) in values.enumerate() {
                rec[4 * k..4 * k + 4].copy_from_slice(&(v as f32).to_le_bytes());
            }
            w.write_all(&rec)?;
        }
    } else {
        let mut buf = ryu::Buffer::new();
        let mut put = |w: &mut dyn Write, v: &[f64; 3]| -> std::io::Result<()> {
            for &c in v {
                w.write_all(b" ")?;
                w.write_all(buf.format_finite(c).as_bytes())?;
            }
            w.write_all(b"\n")
        };
        w.write_all(b"solid delmesh\n")?;
        for t in &mesh.triangles {
            w.write_all(b"facet normal")?;
            put(w, &normal(mesh, t))?;
            w.write_all(b"outer loop\n")?;
            for &i in t {
                w.write_all(b"vertex")?;
                put(w, &mesh.positions[i as usize])?;
            }
            w.write_all(b"endloop\nendfacet\n")?;
        }
        w.write_all(b"endsolid delmesh\n")?;
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a failed unwrap is a failed test
mod tests {
    use super::*;

    fn binary(n_header: u32, n_body: usize, header_start: &[u8]) -> Vec<u8> {
        let mut f = vec![0u8; 80];
        f[..header_start.len()].copy_from_slice(header_start);
        f.extend_from_slice(&n_header.to_le_bytes());
        for t in 0..n_body {
            f.extend_from_slice(&[0; 12]);
            for c in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, t as f32]] {
                for x in c {
                    f.extend_from_slice(&x.to_le_bytes());
                }
            }
            f.extend_from_slice(&[0; 2]);
        }
        f
    }

    #[test]
    fn binary_starting_with_solid() {
        let s = parse(&binary(2, 2, b"solid but binary")).unwrap();
        assert_eq!(s.positions.len(), 6);
        assert_eq!(s.n_faces(), 2);
        assert_eq!(s.positions[5], [0.0, 1.0, 1.0]);
    }

    #[test]
    fn truncated() {
        let e = parse(&binary(12, 3, b"x")).unwrap_err();
        assert_eq!(e.location, Location::Byte(84 + 150));
        assert!(e.problem.contains("header says 12 triangles, file holds 3"));
    }

    #[test]
    fn ascii() {
        let s = parse(b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid x\n").unwrap();
        assert_eq!(s.positions.len(), 3);
        assert_eq!(s.face(0), &[0, 1, 2]);
    }
}

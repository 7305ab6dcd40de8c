//! Object File Format (OFF), text only.
//!
//! `OFF` (or `COFF`, `NOFF`, `CNOFF`, `STOFF`...: the prefixes only add per-vertex values, which
//! are ignored), then `#V #F [#E]` (on the header line or the next), one vertex per line (its
//! first three numbers), one face per line (`n i0 .. in-1`, trailing colour values ignored).
//! `#` starts a comment anywhere; blank lines are skipped.

use std::io::Write;

use super::text::{
    check_utf8, parse_count, parse_f64, push_face, push_position, snippet, strip_comment, tokens,
    Lines,
};
use super::{fail, Location, PResult};
use crate::soup::{IndexedMesh, Soup};

/// The next line that has a token once comments are removed.
fn content<'a>(lines: &mut Lines<'a>) -> Option<(usize, &'a [u8])> {
    lines.find_map(|(n, l)| {
        let l = strip_comment(l);
        tokens(l).next().is_some().then_some((n, l))
    })
}

/// Whether `tok` is an OFF keyword with prefixes that only add per-vertex data.
fn is_off_keyword(tok: &[u8]) -> bool {
    let Some(prefix) = tok.strip_suffix(b"OFF") else {
        return false;
    };
    let mut rest = prefix.strip_prefix(b"ST").unwrap_or(prefix);
    rest = rest.strip_prefix(b"C").unwrap_or(rest);
    rest = rest.strip_prefix(b"N").unwrap_or(rest);
    rest.is_empty()
}

pub(crate) fn parse(data: &[u8]) -> PResult<Soup> {
    // Text editors on Windows may start the file with a UTF-8 byte-order mark.
    let data = data.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(data);
    check_utf8(data)?;
    let mut lines = Lines::new(data);
    let Some((header_line, header)) = content(&mut lines) else {
        return fail(
            Location::None,
            "no OFF header (the file has only comments or blank lines)",
        );
    };
    let mut toks = tokens(header);
    let keyword = toks.next().unwrap_or_default();
    if !is_off_keyword(keyword) {
        let problem = if keyword.ends_with(b"OFF") {
            format!(
                "unsupported OFF variant {} (only OFF, COFF, NOFF, STOFF and combinations)",
                snippet(keyword)
            )
        } else {
            format!("expected the OFF header 'OFF', found {}", snippet(header))
        };
        return fail(Location::Line(header_line), problem);
    }
    let mut counts: Vec<&[u8]> = toks.collect();
    let mut counts_line = header_line;
    if counts.first() == Some(&&b"BINARY"[..]) {
        return fail(Location::Line(header_line), "binary OFF is not supported");
    }
    if counts.is_empty() {
        let Some((n, l)) = content(&mut lines) else {
            return fail(
                Location::Line(header_line),
                "file ends before the counts line (#vertices #faces #edges)",
            );
        };
        counts = tokens(l).collect();
        counts_line = n;
    }
    let loc = Location::Line(counts_line);
    if counts.len() < 2 {
        return fail(
            loc,
            format!(
                "expected '#vertices #faces [#edges]', found {} numbers",
                counts.len()
            ),
        );
    }
    let nv = parse_count(counts[0], loc, "vertex count")?;
    let nf = parse_count(counts[1], loc, "face count")?;

    let mut soup = Soup::new();
    // Never trust the header for allocation: a vertex line needs at least "0 0 0\n", a face
    // line at least "3 0 0 0\n".
    let remaining = lines.remaining();
    soup.positions.reserve((nv as usize).min(remaining / 6));
    soup.offsets.reserve((nf as usize).min(remaining / 8));
    soup.indices.reserve((nf as usize).min(remaining / 8) * 3);

    for i in 0..nv {
        let Some((n, l)) = content(&mut lines) else {
            return fail(
                Location::Line(lines.line),
                format!("file ends after {i} of the {nv} vertices its header announces"),
            );
        };
        let loc = Location::Line(n);
        let mut toks = tokens(l);
        let mut p = [0.0; 3];
        for (axis, c) in p.iter_mut().enumerate() {
            let Some(tok) = toks.next() else {
                return fail(
                    loc,
                    format!("vertex {i} has {axis} coordinates; it needs 3"),
                );
            };
            *c = parse_f64(tok, loc, ["x", "y", "z"][axis])?;
        }
        push_position(&mut soup, p, loc)?;
    }

    let mut face: Vec<u32> = Vec::with_capacity(16);
    for f in 0..nf {
        let Some((n, l)) = content(&mut lines) else {
            return fail(
                Location::Line(lines.line),
                format!("file ends after {f} of the {nf} faces its header announces"),
            );
        };
        let loc = Location::Line(n);
        let mut toks = tokens(l);
        let k = parse_count(toks.next().unwrap_or_default(), loc, "face size")?;
        face.clear();
        for j in 0..k {
            let Some(tok) = toks.next() else {
                return fail(
                    loc,
                    format!("face {f} says it has {k} vertices but lists {j}"),
                );
            };
            let index = parse_count(tok, loc, "face index")?;
            if index >= nv {
                return fail(
                    loc,
                    format!("face index {index} is out of range (the file has {nv} vertices)"),
                );
            }
            face.push(index);
        }
        push_face(&mut soup, &face, loc)?;
    }
    // More data than the header announces: a count is wrong, and faces would be lost unsaid.
    if let Some((n, l)) = content(&mut lines) {
        return fail(
            Location::Line(n),
            format!(
                "more data after the {nf} faces the header announces: {}",
                snippet(l)
            ),
        );
    }
    Ok(soup)
}

/// Writes `OFF`, the counts, vertices and triangles; floats in shortest round-trip form.
pub(crate) fn write(w: &mut impl Write, mesh: &IndexedMesh) -> std::io::Result<()> {
    writeln!(
        w,
        "OFF\n{} {} 0",
        mesh.positions.len(),
        mesh.triangles.len()
    )?;
    super::write::write_ascii_rows(w, mesh, None)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a failed unwrap is a failed test
mod tests {
    use super::*;

    #[test]
    fn counts_on_header_line_and_comments() {
        let s =
            parse(b"OFF 3 1 0 # counts\n# a comment\n0 0 0\n1 0 0 # x\n0 1 0\n\n3 0 1 2 255 0 0\n")
                .unwrap();
        assert_eq!(s.positions.len(), 3);
        assert_eq!(s.face(0), &[0, 1, 2]);
    }

    #[test]
    fn coff_extra_values_ignored() {
        let s =
            parse(b"COFF\n3 1 0\n0 0 0 1 0 0 1\n1 0 0 1 0 0 1\n0 1 0 1 0 0 1\n3 0 1 2\n").unwrap();
        assert_eq!(s.positions[1], [1.0, 0.0, 0.0]);
    }

    #[test]
    fn lying_header_is_an_error_not_an_allocation() {
        let e = parse(b"OFF\n4000000000 4000000000 0\n0 0 0\n").unwrap_err();
        assert!(
            e.problem
                .contains("file ends after 1 of the 4000000000 vertices"),
            "{}",
            e.problem
        );
    }

    #[test]
    fn keywords() {
        assert!(is_off_keyword(b"OFF") && is_off_keyword(b"STCNOFF") && is_off_keyword(b"NOFF"));
        assert!(!is_off_keyword(b"4OFF") && !is_off_keyword(b"nOFF") && !is_off_keyword(b"OF"));
    }
}

//! Shared pieces of the readers: line and token splitting over bytes, number parsing with
//! located errors, and the checks every reader applies when it adds to a soup.

use super::{fail, Location, PResult};
use crate::soup::Soup;

/// Checks that `data` is UTF-8, naming the line where it stops being so.
pub(crate) fn check_utf8(data: &[u8]) -> PResult<()> {
    match std::str::from_utf8(data) {
        Ok(_) => Ok(()),
        Err(e) => {
            let at = e.valid_up_to();
            let line = 1 + data[..at].iter().filter(|&&b| b == b'\n').count();
            fail(
                Location::Line(line),
                format!(
                    "not UTF-8 text (bad byte 0x{:02x} at byte {at}): is this a binary file?",
                    data[at]
                ),
            )
        }
    }
}

/// A short, escaped, single-line rendering of some file bytes for error messages.
pub(crate) fn snippet(bytes: &[u8]) -> String {
    const MAX: usize = 40;
    let text = String::from_utf8_lossy(&bytes[..bytes.len().min(MAX)]);
    let mut out: String = text.chars().flat_map(char::escape_debug).collect();
    if bytes.len() > MAX {
        out.push_str("...");
    }
    format!("\"{out}\"")
}

/// Lines of a byte buffer: yields `(1-based line number, line without "\n" or "\r\n")`.
pub(crate) struct Lines<'a> {
    data: &'a [u8],
    /// Offset of the next unread byte.
    pub pos: usize,
    /// Number of the last line returned.
    pub line: usize,
}

impl<'a> Lines<'a> {
    pub(crate) fn new(data: &'a [u8]) -> Self {
        Self {
            data,
            pos: 0,
            line: 0,
        }
    }

    /// How many bytes are left after the last line returned.
    pub(crate) fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }
}

impl<'a> Iterator for Lines<'a> {
    type Item = (usize, &'a [u8]);

    fn next(&mut self) -> Option<Self::Item> {
        if self.pos >= self.data.len() {
            return None;
        }
        let rest = &self.data[self.pos..];
        // Lines end in LF, CRLF or a lone CR (classic Mac OS files).
        let (line, advance) = match rest.iter().position(|&b| b == b'\n' || b == b'\r') {
            Some(i) if rest[i] == b'\r' && rest.get(i + 1) == Some(&b'\n') => (&rest[..i], i + 2),
            Some(i) => (&rest[..i], i + 1),
            None => (rest, rest.len()),
        };
        self.pos += advance;
        self.line += 1;
        Some((self.line, line))
    }
}

/// Whitespace-separated tokens of one line.
pub(crate) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace())
        .filter(|t| !t.is_empty())
}

/// `line` up to its first `#`.
pub(crate) fn strip_comment(line: &[u8]) -> &[u8] {
    match line.iter().position(|&b| b == b'#') {
        Some(i) => &line[..i],
        None => line,
    }
}

/// Parses a finite `f64`; `what` names the value in messages ("x coordinate").
pub(crate) fn parse_f64(tok: &[u8], loc: Location, what: &str) -> PResult<f64> {
    let value = std::str::from_utf8(tok)
        .ok()
        .and_then(|s| s.parse::<f64>().ok());
    match value {
        Some(v) if v.is_finite() => Ok(v),
        Some(v) => fail(loc, format!("{what} is {v}, not a finite number")),
        None => fail(
            loc,
            format!("{what}: expected a number, found {}", snippet(tok)),
        ),
    }
}

/// Parses a decimal integer (sign allowed).
pub(crate) fn parse_i64(tok: &[u8], loc: Location, what: &str) -> PResult<i64> {
    match std::str::from_utf8(tok).ok().map(str::parse::<i64>) {
        Some(Ok(v)) => Ok(v),
        Some(Err(e))
            if matches!(
                e.kind(),
                std::num::IntErrorKind::PosOverflow | std::num::IntErrorKind::NegOverflow
            ) =>
        {
            fail(loc, format!("{what} {} is too large", snippet(tok)))
        }
        _ => fail(
            loc,
            format!("{what}: expected an integer, found {}", snippet(tok)),
        ),
    }
}

/// Parses a count that must fit in `u32`.
pub(crate) fn parse_count(tok: &[u8], loc: Location, what: &str) -> PResult<u32> {
    let v = parse_i64(tok, loc, what)?;
    if v < 0 {
        return fail(loc, format!("{what} is negative ({v})"));
    }
    u32::try_from(v).or_else(|_| fail(loc, format!("{what} {v} does not fit in 32 bits")))
}

/// Appends a polygon of in-range indices, refusing fewer than 3 vertices and u32 overflow of
/// the flat index array.
pub(crate) fn push_face(soup: &mut Soup, face: &[u32], loc: Location) -> PResult<()> {
    if face.len() < 3 {
        return fail(
            loc,
            format!("face has {} vertices; a face needs at least 3", face.len()),
        );
    }
    if soup.indices.len() + face.len() > u32::MAX as usize {
        return fail(loc, "more than 2^32 face indices in total");
    }
    soup.push_face(face);
    Ok(())
}

/// Appends a position, refusing more than `u32::MAX` of them.
pub(crate) fn push_position(soup: &mut Soup, p: [f64; 3], loc: Location) -> PResult<()> {
    if soup.positions.len() >= u32::MAX as usize {
        return fail(loc, "more than 2^32 - 1 vertices");
    }
    soup.positions.push(p);
    Ok(())
}

/// A token cursor over a whole text (PLY ascii bodies, ascii STL) that knows its line.
pub(crate) struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
    /// The 1-based line of the last token returned (or of the cursor, before any).
    pub line: usize,
}

impl<'a> Cursor<'a> {
    /// A cursor at byte `pos` of `data`, which is on line `line`.
    pub(crate) fn new(data: &'a [u8], pos: usize, line: usize) -> Self {
        Self { data, pos, line }
    }

    /// The next token, or `None` at the end of the data.
    pub(crate) fn next_token(&mut self) -> Option<&'a [u8]> {
        while let Some(&b) = self.data.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            // A line ends in LF, CRLF or a lone CR, as for [`Lines`].
            if b == b'\n' || (b == b'\r' && self.data.get(self.pos + 1) != Some(&b'\n')) {
                self.line += 1;
            }
            self.pos += 1;
        }
        if self.pos >= self.data.len() {
            return None;
        }
        let start = self.pos;
        while let Some(&b) = self.data.get(self.pos) {
            if b.is_ascii_whitespace() {
                break;
            }
            self.pos += 1;
        }
        Some(&self.data[start..self.pos])
    }

    /// Skips to the start of the next line.
    pub(crate) fn skip_line(&mut self) {
        let rest = &self.data[self.pos..];
        match rest.iter().position(|&b| b == b'\n' || b == b'\r') {
            Some(i) => {
                let crlf = rest[i] == b'\r' && rest.get(i + 1) == Some(&b'\n');
                self.pos += i + 1 + usize::from(crlf);
                self.line += 1;
            }
            None => self.pos = self.data.len(),
        }
    }

    /// How many bytes are left.
    pub(crate) fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    /// The current location.
    pub(crate) fn loc(&self) -> Location {
        Location::Line(self.line)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a failed unwrap is a failed test
mod tests {
    use super::*;

    #[test]
    fn lines_strip_crlf_and_count() {
        let v: Vec<_> = Lines::new(b"a\r\nb\n\nc").collect();
        assert_eq!(
            v,
            vec![
                (1, &b"a"[..]),
                (2, &b"b"[..]),
                (3, &b""[..]),
                (4, &b"c"[..])
            ]
        );
    }

    #[test]
    fn utf8_error_names_line() {
        let e = check_utf8(b"ok\nok\n\xff\xfe").unwrap_err();
        assert_eq!(e.location, Location::Line(3));
    }

    #[test]
    fn snippet_is_one_line() {
        let s = snippet(b"a\nb\r\x00");
        assert!(!s.contains('\n') && !s.contains('\r'), "{s}");
    }

    #[test]
    fn cursor_tracks_lines() {
        let mut c = Cursor::new(b"a b\n\n c\n", 0, 1);
        assert_eq!(c.next_token(), Some(&b"a"[..]));
        assert_eq!(c.next_token(), Some(&b"b"[..]));
        assert_eq!(c.next_token(), Some(&b"c"[..]));
        assert_eq!(c.line, 3);
        assert_eq!(c.next_token(), None);
    }

    #[test]
    fn float_checks() {
        let l = Location::Line(1);
        assert!(parse_f64(b"nan", l, "x").is_err());
        assert!(parse_f64(b"1e400", l, "x").is_err());
        assert!(parse_f64(b"-inf", l, "x").is_err());
        assert_eq!(parse_f64(b"-1.5e-3", l, "x").ok(), Some(-1.5e-3));
        assert!(parse_count(b"4294967296", l, "n").is_err());
        assert!(parse_count(b"99999999999999999999999", l, "n").is_err());
    }
}

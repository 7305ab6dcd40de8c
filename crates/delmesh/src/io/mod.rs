//! Mesh files: OBJ, OFF, PLY (ascii and both binary encodings) and STL (ascii and binary).
//!
//! Readers turn a whole file (read at once with [`std::fs::read`]) into a [`Soup`] whose indices
//! are all in range and whose coordinates are all finite, so later stages need not re-check.
//! Every failure is one [`ReadError`] whose `Display` is a single line naming the file, the
//! place (a line for text, a byte offset for binary) and the problem:
//!
//! ```text
//! cube.obj: line 12: face index 0 is out of range (OBJ indices start at 1)
//! part.stl: byte 234: binary STL body truncated: header says 12 triangles, file holds 3
//! ```
//!
//! Writers ([`write_mesh`], [`write_ply_with_scalar`]) write into a temporary file in the target's
//! directory and rename it into place, so a failed write never leaves a half-written file, and
//! they refuse to replace an existing file (unless asked) or any input file (ever). A caller
//! writing several files checks them all first ([`check_target`], [`same_target`]), stages each
//! ([`stage_mesh`], [`stage`]: complete and synced beside its target) and renames them only
//! once all are staged ([`Staged::persist`]); the CLI does so for a mesh with its report and
//! trace.
//!
//! # Hardening
//!
//! - A count in a header is never trusted for an allocation: reservations are capped by what the
//!   remaining bytes could hold (for example a binary PLY vertex row of 12 bytes), and a header
//!   whose counts the file cannot hold is reported as a truncated body.
//! - Every loop consumes at least one byte or one token per step, so no input makes a reader
//!   hang; every step is O(1) amortised, so reading is O(file size).
//! - Text formats must be UTF-8 (checked once, up front); binary garbage is reported with the
//!   line where it starts.
//! - Counts and indices must fit in `u32` (the soup's index type).
//! - Text lines end in LF, CRLF or a lone CR, and a leading UTF-8 byte-order mark is skipped
//!   (files from Windows editors and classic Mac OS). Data beyond what an OFF header announces,
//!   and words after an OBJ vertex's numbers, are errors rather than silently dropped.
//!
//! # Why hand-written parsers
//!
//! The crates that exist for these formats were considered; the parsers here are small and
//! hand-written because the requirements above (error locations in one line, header counts that
//! never drive allocation, content-based STL detection, positions-only OBJ faces) are what this
//! layer is for. What was checked in each crate's published documentation:
//!
//! - `tobj`: reads from a `BufRead` and returns one model per object/group, with `f32` positions
//!   unless the `use_f64` feature is on; merging models back into one soup, and the `single_index`
//!   option that duplicates positions per texture coordinate, are things we would work around,
//!   not use. (Its error type's contents were not checked.)
//! - `ply-rs` (0.1.3): its parser's errors are `std::io::Error`s whose messages span several lines
//!   (`"Line {}: {}\n\tString: '{}'..."` in `parser/mod.rs`); we need one line with a byte offset
//!   for binary bodies. How it sizes buffers from header counts was not checked.
//! - `stl_io`: `read_stl` returns an `IndexedMesh` (its own welded vertices), while this layer must
//!   give 3 new positions per triangle and leave welding to the soup repair; its docs say writing
//!   is limited to binary STL, and we also write ascii. How it tells ascii from binary was not
//!   checked.
//!
//! Text output uses the `ryu` crate for floats: it is the shortest representation that reads back
//! to the same `f64` (as Rust's `{}` is too), but it switches to exponent notation for very large
//! or small magnitudes (`1e300`), where `{}` would print hundreds of digits.
//!
//! # Performance
//!
//! One pass over the bytes with hand-rolled line and token splitting and `str::parse::<f64>`.
//! Measured with `tests/io_speed.rs` (`cargo test --release -p delmesh --test io_speed --
//! --ignored --nocapture`) on a generated grid of 501,264 vertices and 999,698 triangles, one
//! core of a shared 2-core machine, file read included: OFF (48 MB) 0.30 s, OBJ (49 MB) 0.32 s,
//! binary PLY (25 MB) 0.06 s, ascii PLY 0.37 s, binary STL 0.13 s.

mod obj;
mod off;
mod ply;
mod stl;
mod text;
mod write;

use std::fmt;
use std::path::Path;

use crate::soup::Soup;

pub use write::{
    check_single_precision, check_target, remove_staged_temporaries, same_target, stage,
    stage_mesh, write_atomic, write_mesh, write_ply_with_scalar, Staged, WriteError, WriteOptions,
};

/// A mesh file format, chosen by file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    /// Wavefront OBJ (text).
    Obj,
    /// Object File Format (text).
    Off,
    /// Stanford PLY (ascii, binary little endian, binary big endian).
    Ply,
    /// STL (ascii or binary, told apart by content).
    Stl,
}

impl Format {
    /// The format named by `path`'s extension (`obj`, `off`, `ply`, `stl`, any case), or `None`.
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?;
        [
            ("obj", Format::Obj),
            ("off", Format::Off),
            ("ply", Format::Ply),
            ("stl", Format::Stl),
        ]
        .into_iter()
        .find(|(e, _)| ext.eq_ignore_ascii_case(e))
        .map(|(_, f)| f)
    }

    /// The format's short upper-case name, e.g. `"OBJ"`.
    pub fn name(self) -> &'static str {
        match self {
            Format::Obj => "OBJ",
            Format::Off => "OFF",
            Format::Ply => "PLY",
            Format::Stl => "STL",
        }
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Where in a file a problem was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// The whole file (e.g. it is empty, or could not be opened).
    None,
    /// A 1-based line of a text file (or of a PLY header / ascii body).
    Line(usize),
    /// A 0-based byte offset into a binary file.
    Byte(u64),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::None => Ok(()),
            Location::Line(l) => write!(f, "line {l}"),
            Location::Byte(b) => write!(f, "byte {b}"),
        }
    }
}

/// A file could not be read: which file, where, and what is wrong.
///
/// `Display` is one line: `"<path>: line 12: <problem>"`, `"<path>: byte 84: <problem>"` or
/// `"<path>: <problem>"`. The problem text never contains a newline (snippets of the file are
/// escaped and shortened).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub struct ReadError {
    /// The file's path (or the name given to [`parse_soup`]).
    pub path: String,
    /// Where the problem is.
    pub location: Location,
    /// What is wrong, in words, on one line.
    pub problem: String,
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.location {
            Location::None => write!(f, "{}: {}", self.path, self.problem),
            loc => write!(f, "{}: {}: {}", self.path, loc, self.problem),
        }
    }
}

/// A reader's failure before the file name is attached.
#[derive(Debug)]
pub(crate) struct Fail {
    pub location: Location,
    pub problem: String,
}

pub(crate) type PResult<T> = Result<T, Fail>;

/// Shorthand for an `Err(Fail)`.
pub(crate) fn fail<T>(location: Location, problem: impl Into<String>) -> PResult<T> {
    Err(Fail {
        location,
        problem: problem.into(),
    })
}

/// Reads the mesh file at `path`, choosing the format by its extension (case-insensitive).
///
/// # Errors
/// A [`ReadError`] naming `path` if the extension is unknown, the file cannot be read, or its
/// contents are malformed (see [`parse_soup`]).
///
/// # Performance
/// Reads the file whole, then parses it in one O(size) pass.
pub fn read_soup(path: &Path) -> Result<Soup, ReadError> {
    let name = path.display().to_string();
    let Some(format) = Format::from_path(path) else {
        return Err(ReadError {
            path: name,
            location: Location::None,
            problem: "unknown mesh file extension (expected .obj, .off, .ply or .stl)".into(),
        });
    };
    let bytes = std::fs::read(path).map_err(|e| ReadError {
        path: name.clone(),
        location: Location::None,
        problem: format!("cannot read file: {e}"),
    })?;
    parse_soup(&bytes, format, &name)
}

/// Parses the bytes of a mesh file in `format`; `name` is used in error messages.
///
/// On success every index of the soup is below `positions.len()` and every coordinate is finite.
/// Polygons keep their size (no triangulation). STL gives 3 new positions per triangle (welding
/// is the soup repair's job). A file without faces gives a soup without faces.
///
/// # Errors
/// A [`ReadError`] for empty files, garbage, non-UTF-8 text, NaN or infinite coordinates,
/// out-of-range indices, faces with fewer than 3 vertices, truncated binary bodies, header counts
/// the file cannot hold, and counts or indices that overflow `u32`.
pub fn parse_soup(bytes: &[u8], format: Format, name: &str) -> Result<Soup, ReadError> {
    let result = if bytes.is_empty() {
        fail(Location::None, format!("empty file (expected {format})"))
    } else {
        match format {
            Format::Obj => obj::parse(bytes),
            Format::Off => off::parse(bytes),
            Format::Ply => ply::parse(bytes),
            Format::Stl => stl::parse(bytes),
        }
    };
    result.map_err(|f| ReadError {
        path: name.to_string(),
        location: f.location,
        problem: f.problem,
    })
}

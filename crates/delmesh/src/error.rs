//! Errors, one enum per layer, with the ids of the offending elements in the payload.
//!
//! Every front end turns these into one line: the CLI prints it and exits non-zero, Python raises
//! it as a `ValueError` subclass, Rust callers get a `Result`.

use thiserror::Error;

/// Bad `(V, F)` arrays handed in by a caller.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum IndexError {
    /// A coordinate is NaN or infinite.
    #[error("vertex {row} has a non-finite coordinate {value:?}")]
    NonFinite {
        /// The vertex row.
        row: usize,
        /// Its coordinates.
        value: [f64; 3],
    },
    /// The coordinates are too large or the mesh too small for `f64` arithmetic: see
    /// [`crate::soup::MAX_COORDINATE`] and [`crate::soup::MIN_DIAGONAL`].
    #[error(
        "coordinates out of range: the largest |coordinate| is {largest:.3e} and the bounding-box \
         diagonal {diagonal:.3e}; delmesh needs |coordinate| <= 1e30 and a diagonal >= 1e-30 \
         (rescale the mesh)"
    )]
    OutOfScale {
        /// The largest coordinate magnitude.
        largest: f64,
        /// The bounding box's diagonal.
        diagonal: f64,
    },
    /// A triangle refers to a vertex that does not exist.
    #[error("triangle {row} {triangle:?} refers to a vertex outside 0..{vertices}")]
    OutOfRange {
        /// The triangle row.
        row: usize,
        /// Its indices.
        triangle: [u32; 3],
        /// How many vertices there are.
        vertices: usize,
    },
}

/// Any delmesh error.
#[derive(Debug, Error)]
pub enum Error {
    /// A request that makes no sense (an unknown kind, an out-of-range option).
    #[error("{0}")]
    Usage(String),
    /// Bad arrays.
    #[error(transparent)]
    Index(#[from] IndexError),
    /// A file could not be read.
    #[error(transparent)]
    Read(#[from] crate::io::ReadError),
    /// A file could not be written.
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
    /// A soup could not be made into a manifold mesh.
    #[error(transparent)]
    Soup(#[from] crate::soup::SoupError),
    /// A file's coordinates are out of range ([`IndexError::OutOfScale`]).
    #[error("{path}: {source}")]
    ArraysInFile {
        /// The file.
        path: String,
        /// What is wrong with its arrays.
        source: IndexError,
    },
    /// A file's faces could not be made into a manifold mesh.
    #[error("{path}: {source}")]
    SoupInFile {
        /// The file.
        path: String,
        /// What is wrong with its faces.
        source: crate::soup::SoupError,
    },
    /// The halfedge mesh could not be built.
    #[error(transparent)]
    Build(#[from] crate::mesh::BuildError),
    /// The Delaunay construction could not run.
    #[error(transparent)]
    Construct(#[from] crate::delaunay::ConstructError),
    /// The simplification could not run.
    #[error(transparent)]
    Simplify(#[from] crate::simplify::SimplifyError),
    /// The heat method could not run.
    #[error(transparent)]
    Heat(#[from] crate::heat::HeatError),
    /// A picture could not be drawn or written.
    #[error(transparent)]
    Render(#[from] crate::render::RenderError),
}

//! Mesh files: OBJ, OFF, PLY and STL. (Being written: see the io helper.)

/// A file could not be read.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct ReadError(pub String);

/// A file could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct WriteError(pub String);

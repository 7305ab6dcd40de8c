//! The mutable halfedge mesh. (Being written: see the mesh helper.)

/// The halfedge mesh could not be built.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BuildError(pub String);

//! Soup repair. (Being written: see the soup helper.)

/// A soup could not be made into a manifold mesh.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct SoupError(pub String);

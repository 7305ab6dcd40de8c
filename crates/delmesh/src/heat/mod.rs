//! Thermal diffusion and geodesic distance by the heat method.
//!
//! The paper (section 4.1, eq. 7) judges its Delaunay meshes by a thermal-diffusion simulation
//! built on the cotan Laplacian `Delta u_i = 1/(2 A_i) sum_j (cot a_ij + cot b_ij)(u_j - u_i)`,
//! `A_i` one third of the area around vertex `i`. This module assembles that operator
//! ([`cotan_laplacian`]) and computes geodesic distance with the heat method of Crane,
//! Weischedel and Wardetzky, "Geodesics in Heat" (ACM TOG 2013):
//!
//! ```text
//! 1. solve (M + t L) u = delta_source          heat flow for one implicit Euler step, t = m h^2
//! 2. X = -grad u / |grad u|                    per triangle
//! 3. b_i = sum_triangles A grad(phi_i) . X     integrated divergence (weak form, sign for PSD L)
//! 4. solve (L + eps I) phi = b                 Poisson
//! 5. phi -= phi(source)                        per connected component
//! ```
//!
//! `L` is positive semi-definite here (see [`CotanLaplacian`]); `M` is the lumped one-third
//! area mass matrix; `h` is the mean edge length and `m` is [`HeatOptions::t_coef`]. On meshes
//! with many negative cotan weights (non-Delaunay meshes, the paper's point) the heat step can
//! go negative and the distance degrades: [`CotanLaplacian::negative_weights`] counts them.
//!
//! [`HeatSolver`] factors once and answers any number of source sets; [`heat_distance`] is the
//! one-off helper beside it.
//!
//! Sparse linear algebra is [faer](https://docs.rs/faer) (`faer::sparse::linalg::solvers`
//! `SymbolicLlt`/`Llt`): a maintained pure-Rust crate with a supernodal sparse Cholesky, a
//! fill-reducing ordering and rayon parallelism, so the core crate stays free of C/Fortran
//! dependencies. The heat and Poisson matrices share one pattern, so one symbolic analysis
//! serves every factorization.

mod laplacian;
mod solver;

pub use laplacian::{cotan_laplacian, CotanLaplacian};
pub use solver::{
    heat_distance, Boundary, HeatOptions, HeatSolver, HeatTimings, Source, T_COEF_RANGE,
};

use thiserror::Error;

/// Why the heat method could not run.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum HeatError {
    /// The mesh has no triangles.
    #[error("the mesh has no triangles")]
    EmptyMesh,
    /// The mesh arrays themselves are bad (a non-finite coordinate, an index out of range).
    #[error(transparent)]
    Input(#[from] crate::error::IndexError),
    /// A point given by coordinates (a source point) is NaN, infinite, or beyond
    /// [`crate::soup::MAX_COORDINATE`] (its squared distances would overflow).
    #[error("the point {point:?} has a coordinate that is not finite or beyond 1e30")]
    NonFinitePoint {
        /// The point given.
        point: [f64; 3],
    },
    /// A triangle has a repeated vertex, zero area or an infinite cotangent: the cotan
    /// Laplacian is undefined there. Repair the mesh (e.g. collapse slivers) first.
    #[error("triangle {triangle} {vertices:?} is degenerate (zero area or repeated vertex)")]
    DegenerateTriangle {
        /// The triangle.
        triangle: usize,
        /// Its vertex indices.
        vertices: [u32; 3],
    },
    /// The time coefficient is outside [`T_COEF_RANGE`].
    #[error("t_coef must be in [1e-4, 1e4], got {t_coef}")]
    InvalidTimeCoefficient {
        /// The value given.
        t_coef: f64,
    },
    /// A sparse Cholesky factorization failed.
    #[error("Cholesky factorization of the {matrix} matrix failed: {reason}")]
    Factorization {
        /// Which matrix.
        matrix: &'static str,
        /// faer's reason, or the first non-finite entry.
        reason: String,
    },
    /// No source was given.
    #[error("no source given")]
    NoSources,
    /// A vertex source is out of range.
    #[error("source {index}: vertex {vertex} is outside 0..{n_vertices}")]
    VertexOutOfRange {
        /// Position in the source list.
        index: usize,
        /// The vertex given.
        vertex: u32,
        /// `#V`.
        n_vertices: usize,
    },
    /// A point source names a triangle out of range.
    #[error("source {index}: triangle {triangle} is outside 0..{n_triangles}")]
    TriangleOutOfRange {
        /// Position in the source list.
        index: usize,
        /// The triangle given.
        triangle: u32,
        /// `#F`.
        n_triangles: usize,
    },
    /// Barycentric coordinates not finite, negative, or not summing to 1 (within 1e-9).
    #[error("source {index}: barycentric coordinates {barycentric:?} must be >= 0 and sum to 1")]
    BadBarycentric {
        /// Position in the source list.
        index: usize,
        /// The coordinates given.
        barycentric: [f64; 3],
    },
    /// With [`Boundary::Dirichlet`] a source on the boundary would emit no heat.
    #[error("source {index} touches boundary vertex {vertex}, where Dirichlet fixes u = 0")]
    SourceOnDirichletBoundary {
        /// Position in the source list.
        index: usize,
        /// The boundary vertex.
        vertex: usize,
    },
    /// A vector's length does not match `#V`.
    #[error("expected {expected} values, got {got}")]
    LengthMismatch {
        /// `#V`.
        expected: usize,
        /// The length given.
        got: usize,
    },
}

//! delmesh: Delaunay mesh construction and simplification by minimal volume destruction.
//!
//! The data flows soup -> mesh -> algorithm -> report -> writer:
//!
//! - [`io`] reads OBJ, OFF, PLY and STL files into a [`Soup`] and writes [`IndexedMesh`]es;
//! - [`soup`] repairs a polygon soup into a clean, oriented, manifold [`IndexedMesh`];
//! - [`mesh`] is the mutable halfedge [`mesh::Mesh`] with checked edits;
//! - [`metrics`] measures a mesh (counts, NLD edges, angles, volume, area, Hausdorff);
//! - [`generate`] makes the meshes that the demo, tests and benchmarks use;
//! - [`delaunay`] makes a mesh Delaunay (the paper's Algorithm 1);
//! - [`simplify`] removes vertices, cheapest volume first, keeping it Delaunay (Algorithm 2);
//! - [`heat`] assembles the cotan Laplacian and computes heat-method geodesic distance;
//! - [`render`] draws meshes and scalar fields to PNG in software (no GPU);
//! - [`geom`] holds the small geometric kernels shared by all of them.

pub mod delaunay;
pub mod error;
pub mod generate;
pub mod geom;
pub mod heat;
pub mod io;
pub mod load;
pub mod mesh;
pub mod metrics;
pub mod render;
pub mod simplify;
pub mod soup;
#[cfg(test)]
mod test_rng;

pub use error::Error;
pub use load::read_mesh;
pub use soup::{IndexedMesh, Soup};

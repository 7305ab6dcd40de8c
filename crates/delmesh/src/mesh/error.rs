//! The mesh layer's errors: building from arrays, refused edits, broken invariants. Every
//! variant names the offending element(s).

use super::ids::{EdgeId, Element, FaceId, HalfedgeId, VertexId};
use thiserror::Error;

/// Why [`super::Mesh::from_indexed`] rejected a triangle soup. The first bad element found is
/// named: faces are scanned in order, then edges in order of their lower vertex, then vertices.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum BuildError {
    /// A triangle refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {index}, outside 0..{n_vertices}")]
    IndexOutOfRange {
        /// The triangle row.
        face: usize,
        /// The bad index.
        index: u32,
        /// How many vertices there are.
        n_vertices: usize,
    },
    /// A triangle uses the same vertex twice.
    #[error("face {face} {triangle:?} repeats a vertex")]
    DegenerateFace {
        /// The triangle row.
        face: usize,
        /// Its indices.
        triangle: [u32; 3],
    },
    /// More than two triangles share an edge.
    #[error("edge ({a}, {b}) is shared by more than two faces (faces {faces:?} among them)")]
    NonManifoldEdge {
        /// One endpoint.
        a: u32,
        /// The other endpoint.
        b: u32,
        /// Three of the faces sharing it.
        faces: [usize; 3],
    },
    /// Two triangles traverse their shared edge in the same direction (or a triangle is
    /// repeated).
    #[error("faces {faces:?} both traverse edge ({a} -> {b}): inconsistent orientation")]
    InconsistentOrientation {
        /// The directed edge's tail.
        a: u32,
        /// Its head.
        b: u32,
        /// The two faces.
        faces: [usize; 2],
    },
    /// The faces around a vertex do not form a single fan.
    #[error("vertex {vertex} is non-manifold: its faces form more than one fan")]
    NonManifoldVertex {
        /// The vertex.
        vertex: u32,
    },
    /// Two faces on the same three vertices, glued along all their edges: a closed component
    /// of two faces, with no volume (the soup repair drops the second as a duplicate).
    #[error("faces {faces:?} lie on the same three vertices (a closed two-face component)")]
    DoubledFace {
        /// The two faces.
        faces: [usize; 2],
    },
    /// A vertex is used by no triangle.
    #[error("vertex {vertex} is used by no face")]
    UnreferencedVertex {
        /// The vertex.
        vertex: u32,
    },
    /// A coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite position {position:?}")]
    NonFinitePosition {
        /// The vertex.
        vertex: u32,
        /// Its coordinates.
        position: [f64; 3],
    },
    /// The coordinates are out of the range delmesh computes with
    /// ([`crate::IndexedMesh::check_scale`]).
    #[error(transparent)]
    OutOfScale(crate::error::IndexError),
    /// The mesh has too many elements for `u32` ids.
    #[error("{faces} faces / {vertices} vertices exceed the u32 id range")]
    TooLarge {
        /// Face count.
        faces: usize,
        /// Vertex count.
        vertices: usize,
    },
}

/// Why an edit was refused. A refused edit leaves the mesh untouched.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum EditError {
    /// The element is out of range or deleted.
    #[error("{element} is not a live element")]
    NotLive {
        /// The element.
        element: Element,
    },
    /// The edit needs an interior edge.
    #[error("edge {edge} is a boundary edge")]
    BoundaryEdge {
        /// The edge.
        edge: EdgeId,
    },
    /// The edit would create an edge that already exists.
    #[error("edge ({a}, {b}) already exists")]
    EdgeExists {
        /// One endpoint.
        a: VertexId,
        /// The other endpoint.
        b: VertexId,
    },
    /// Collapsing the edge would violate the link condition (non-manifold result).
    #[error("collapsing edge {edge} violates the link condition")]
    LinkCondition {
        /// The edge.
        edge: EdgeId,
    },
    /// The edit would turn a triangle upside down.
    #[error("the edit would flip the orientation of face {face}")]
    FlipsTriangle {
        /// The face (its id before the edit).
        face: FaceId,
    },
    /// The edit would make a (near-)zero-area triangle; see [`super::Mesh::is_degenerate_triangle`].
    #[error("the edit would make face {face} degenerate")]
    DegenerateTriangle {
        /// The face (its id before the edit).
        face: FaceId,
    },
    /// A split parameter outside `(0, 1)`, non-finite, or so close to 0 or 1 that the new
    /// vertex would coincide with an endpoint.
    #[error(
        "bad edge parameter {t}: it must be finite, strictly inside (0, 1), and give a new point"
    )]
    BadParameter {
        /// The parameter.
        t: f64,
    },
    /// A new position is not finite.
    #[error("position {position:?} is not finite")]
    BadPosition {
        /// The position.
        position: [f64; 3],
    },
    /// The edit needs an interior vertex.
    #[error("vertex {vertex} is a boundary vertex")]
    BoundaryVertex {
        /// The vertex.
        vertex: VertexId,
    },
    /// The hole-patch triangulation handed to `remove_vertex` is not valid.
    #[error("bad hole patch: {reason}")]
    BadPatch {
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The edit would change the topology (Euler characteristic or boundary loops) or leave a
    /// doubled triangle.
    #[error("the edit would change the topology: {reason}")]
    TopologyChange {
        /// What would change.
        reason: &'static str,
    },
    /// The quad around the edge is not convex (only with the convexity check on).
    #[error("the quad around edge {edge} is not convex")]
    NonConvex {
        /// The edge.
        edge: EdgeId,
    },
    /// The halfedge is not one of the face's.
    #[error("halfedge {halfedge} is not a halfedge of face {face}")]
    NotInFace {
        /// The halfedge.
        halfedge: HalfedgeId,
        /// The face.
        face: FaceId,
    },
}

/// A broken mesh invariant found by [`super::Mesh::validate`].
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ValidationError {
    /// Internal arrays have inconsistent lengths.
    #[error("array lengths are inconsistent: {reason}")]
    Arrays {
        /// Which arrays.
        reason: &'static str,
    },
    /// A halfedge's connectivity is broken.
    #[error("halfedge {halfedge}: {reason}")]
    Halfedge {
        /// The halfedge.
        halfedge: HalfedgeId,
        /// What is broken.
        reason: &'static str,
    },
    /// An edge is broken.
    #[error("edge {edge}: {reason}")]
    Edge {
        /// The edge.
        edge: EdgeId,
        /// What is broken.
        reason: &'static str,
    },
    /// A face is broken.
    #[error("face {face}: {reason}")]
    Face {
        /// The face.
        face: FaceId,
        /// What is broken.
        reason: &'static str,
    },
    /// A vertex is broken.
    #[error("vertex {vertex}: {reason}")]
    Vertex {
        /// The vertex.
        vertex: VertexId,
        /// What is broken.
        reason: &'static str,
    },
    /// Two edges join the same two vertices.
    #[error("two edges join vertices {a} and {b}")]
    DuplicateEdge {
        /// One endpoint.
        a: VertexId,
        /// The other endpoint.
        b: VertexId,
    },
    /// A live-element counter disagrees with the arrays.
    #[error("{what}: stored count {stored}, counted {counted}")]
    Count {
        /// Which counter.
        what: &'static str,
        /// The stored value.
        stored: usize,
        /// The counted value.
        counted: usize,
    },
}

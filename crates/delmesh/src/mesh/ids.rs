//! Typed element ids: light `u32` handles into the mesh's flat arrays.
//!
//! The halfedges of edge `e` are `2e` and `2e + 1`, so the twin of `h` is `h ^ 1` and its edge
//! is `h >> 1` (geometry-central's implicit twin). The invalid sentinel is private to the mesh
//! module: the public API speaks `Option` and `Result`.

/// The private "no element" sentinel stored in the flat arrays.
pub(crate) const INVALID: u32 = u32::MAX;

macro_rules! id_type {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(pub u32);

        impl $name {
            /// The id as an index into id-indexed side arrays.
            #[inline]
            pub fn index(self) -> usize {
                self.0 as usize
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "{}", self.0)
            }
        }
    };
}

id_type!(
    /// A vertex id.
    VertexId
);
id_type!(
    /// A halfedge id: halfedge `2e + side` of edge `e`.
    HalfedgeId
);
id_type!(
    /// An (undirected) edge id.
    EdgeId
);
id_type!(
    /// A triangle id.
    FaceId
);

impl HalfedgeId {
    /// The oppositely directed halfedge of the same edge (`h ^ 1`).
    #[inline]
    pub fn twin(self) -> HalfedgeId {
        HalfedgeId(self.0 ^ 1)
    }

    /// The edge this halfedge belongs to (`h >> 1`).
    #[inline]
    pub fn edge(self) -> EdgeId {
        EdgeId(self.0 >> 1)
    }

    /// Which side of its edge this halfedge is: `0` or `1`.
    #[inline]
    pub fn side(self) -> usize {
        (self.0 & 1) as usize
    }
}

impl EdgeId {
    /// The halfedge `2e + side` (`side` is taken modulo 2).
    #[inline]
    pub fn halfedge(self, side: usize) -> HalfedgeId {
        HalfedgeId(2 * self.0 + (side as u32 & 1))
    }
}

/// Any mesh element, for errors that name one.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Element {
    /// A vertex.
    Vertex(VertexId),
    /// A halfedge.
    Halfedge(HalfedgeId),
    /// An edge.
    Edge(EdgeId),
    /// A face.
    Face(FaceId),
}

impl std::fmt::Display for Element {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Element::Vertex(v) => write!(f, "vertex {v}"),
            Element::Halfedge(h) => write!(f, "halfedge {h}"),
            Element::Edge(e) => write!(f, "edge {e}"),
            Element::Face(x) => write!(f, "face {x}"),
        }
    }
}

//! Edge flip.
//!
//! ```text
//!         c                    c
//!       /   \                / | \
//!      / f0  \              /  |  \
//!     a --h-> b    ==>     a f0|f1 b      h: d -> c (in f0 = (c, a, d))
//!      \ <-t /              \  |  /       t: c -> d (in f1 = (d, b, c))
//!       \ f1/                \ | /
//!         d                    d
//! ```
//! The edge id, both halfedge ids and both face ids survive; `e.halfedge(0)` ends at the old
//! apex of its own face.

use super::super::{EdgeId, EditError, Mesh};
use crate::geom::doubled_area_vector;

impl Mesh {
    /// Whether [`Mesh::flip`] would succeed.
    ///
    /// # Errors
    /// `NotLive`, `BoundaryEdge`, `TopologyChange` (the two apexes coincide), `EdgeExists` (the
    /// new diagonal is already an edge), `DegenerateTriangle` (a new face would be degenerate by
    /// [`Mesh::is_degenerate_triangle`]).
    pub fn can_flip(&self, e: EdgeId) -> Result<(), EditError> {
        self.can_flip_with(e, false)
    }

    /// [`Mesh::can_flip`], optionally also refusing a non-convex quad (`NonConvex`): the quad
    /// counts as convex when both new triangles have a positive normal component along the sum
    /// of the old normals (the new diagonal lies inside the quad seen from that direction).
    ///
    /// # Errors
    /// As [`Mesh::can_flip`], plus `NonConvex`.
    pub fn can_flip_with(&self, e: EdgeId, require_convex: bool) -> Result<(), EditError> {
        self.check_edge(e)?;
        if self.is_boundary_edge(e) {
            return Err(EditError::BoundaryEdge { edge: e });
        }
        let h = e.halfedge(0);
        let t = h.twin();
        let (a, b) = (self.tail(h), self.head(h));
        let c = self.tail(self.prev(h));
        let d = self.tail(self.prev(t));
        if c == d {
            return Err(EditError::TopologyChange {
                reason: "both faces of the edge have the same apex",
            });
        }
        // From either end: an apex may be a CAD fan centre with thousands of spokes.
        if self.find_halfedge_either(c, d).is_some() {
            return Err(EditError::EdgeExists { a: c, b: d });
        }
        let [pa, pb, pc, pd] = [a, b, c, d].map(|v| self.position(v));
        let (f0, f1) = (self.face(h), self.face(t));
        if self.is_degenerate_triangle(pc, pa, pd) {
            return Err(EditError::DegenerateTriangle {
                face: f0.unwrap_or_else(|| unreachable!("interior edge")),
            });
        }
        if self.is_degenerate_triangle(pd, pb, pc) {
            return Err(EditError::DegenerateTriangle {
                face: f1.unwrap_or_else(|| unreachable!("interior edge")),
            });
        }
        if require_convex {
            let n = doubled_area_vector(pa, pb, pc) + doubled_area_vector(pb, pa, pd);
            if doubled_area_vector(pc, pa, pd).dot(n) <= 0.0
                || doubled_area_vector(pd, pb, pc).dot(n) <= 0.0
            {
                return Err(EditError::NonConvex { edge: e });
            }
        }
        Ok(())
    }

    /// Flips interior edge `e` (see the module diagram). O(1) after the O(valence) check.
    ///
    /// # Errors
    /// As [`Mesh::can_flip`]; the mesh is unchanged on error.
    pub fn flip(&mut self, e: EdgeId) -> Result<(), EditError> {
        self.flip_with(e, false)
    }

    /// [`Mesh::flip`] with the optional convexity check of [`Mesh::can_flip_with`].
    ///
    /// # Errors
    /// As [`Mesh::can_flip_with`]; the mesh is unchanged on error.
    pub fn flip_with(&mut self, e: EdgeId, require_convex: bool) -> Result<(), EditError> {
        self.can_flip_with(e, require_convex)?;
        #[cfg(debug_assertions)]
        let euler = self.euler_characteristic();
        let h = e.halfedge(0);
        let t = h.twin();
        let (hn, hp) = (self.next(h), self.prev(h));
        let (tn, tp) = (self.next(t), self.prev(t));
        let (a, b) = (self.tail(h), self.tail(t));
        let (c, d) = (self.tail(hp), self.tail(tp));
        let (Some(f0), Some(f1)) = (self.face(h), self.face(t)) else {
            unreachable!("checked interior")
        };
        self.set_tail(h, d);
        self.set_tail(t, c);
        // f0 = (c, a, d): hp, tn, h ; f1 = (d, b, c): tp, hn, t
        self.set_triangle(f0, [h, hp, tn]);
        self.set_triangle(f1, [t, tp, hn]);
        if self.vertex_halfedge(a) == h {
            self.v_halfedge[a.index()] = tn.0;
        }
        if self.vertex_halfedge(b) == t {
            self.v_halfedge[b.index()] = hn.0;
        }
        #[cfg(debug_assertions)]
        self.debug_check_edit("flip", &[a, b, c, d], &[f0, f1], euler);
        Ok(())
    }
}

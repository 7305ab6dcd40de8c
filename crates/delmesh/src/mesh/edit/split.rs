//! Edge split (the paper's vertex insertion, section 3.2, places the new vertex with `t`).
//!
//! ```text
//!              c                               c
//!            /   \                           / | \
//!           / f0  \                         /f0|f2\          e  = (a, m)  h0 = a -> m
//!          /       \                       /   e2  \         e1 = (m, b)  e1.halfedge(0) = m -> b
//!         a ---h0--> b        ==>         a -e-> m -e1-> b   e2 = (m, c)  e2.halfedge(0) = m -> c
//!          \ <-h1-- /                      \   e3  /         e3 = (m, d)  e3.halfedge(0) = m -> d
//!           \  f1  /                        \f1|f3/
//!            \   /                           \ | /
//!              d                               d
//! ```
//! `h0 = e.halfedge(0)` runs from `a` to `b`. The old edge id `e` survives as the half
//! `(a, m)` with `h0 = a -> m` (its twin `h1 = m -> a`). New ids are appended in this order:
//! vertex `m`; edge `e1 = (m, b)`; edge `e2 = (m, c)` and face `f2 = (m, b, c)` if `h0` has a
//! face; edge `e3 = (m, d)` and face `f3 = (b, m, d)` if `h1` has a face. The old faces keep
//! their ids: `f0 = (a, m, c)`, `f1 = (m, a, d)`. A boundary side gets no new face: its
//! boundary loop just gains `m`.

use super::super::{EdgeId, EditError, Mesh, VertexId};
use crate::geom::DVec3;

impl Mesh {
    /// Whether [`Mesh::split_edge`] would succeed. No geometric check: splitting never makes a
    /// triangle degenerate that was not (the halves of a face have `t` and `1 - t` of its
    /// area, and a zero-area face may be split).
    ///
    /// # Errors
    /// `NotLive`; `BadParameter` when `t` is not finite, not strictly inside `(0, 1)`, or the
    /// interpolated point rounds onto an endpoint.
    pub fn can_split(&self, e: EdgeId, t: f64) -> Result<(), EditError> {
        self.check_edge(e)?;
        self.split_point(e, t).map(|_| ())
    }

    pub(crate) fn split_point(&self, e: EdgeId, t: f64) -> Result<DVec3, EditError> {
        if !(t.is_finite() && t > 0.0 && t < 1.0) {
            return Err(EditError::BadParameter { t });
        }
        let [a, b] = self.edge_vertices(e);
        let (pa, pb) = (self.position(a), self.position(b));
        let p = pa.lerp(pb, t);
        if p == pa || p == pb {
            return Err(EditError::BadParameter { t });
        }
        Ok(p)
    }

    /// Splits `e` at `lerp(position(tail), position(head), t)` of `e.halfedge(0)`, splitting
    /// each adjacent face in two, and returns the new vertex. See the module diagram for the
    /// ids of the new elements. O(valence of `b`).
    ///
    /// # Errors
    /// As [`Mesh::can_split`]; the mesh is unchanged on error.
    pub fn split_edge(&mut self, e: EdgeId, t: f64) -> Result<VertexId, EditError> {
        self.check_edge(e)?;
        let p = self.split_point(e, t)?;
        #[cfg(debug_assertions)]
        let euler = self.euler_characteristic();
        let h0 = e.halfedge(0);
        let h1 = h0.twin();
        let b = self.tail(h1);
        let (f0, f1) = (self.face(h0), self.face(h1));
        let (h0n, h0p) = (self.next(h0), self.prev(h0));
        let (h1n, h1p) = (self.next(h1), self.prev(h1));

        let m = self.push_vertex(p);
        let e1 = self.push_edge();
        let (mb, bm) = (e1.halfedge(0), e1.halfedge(1));
        self.set_tail(mb, m);
        self.set_tail(bm, b);
        self.set_tail(h1, m);

        match f0 {
            Some(f0) => {
                let c = self.tail(h0p);
                let e2 = self.push_edge();
                let (mc, cm) = (e2.halfedge(0), e2.halfedge(1));
                self.set_tail(mc, m);
                self.set_tail(cm, c);
                let f2 = self.push_face();
                self.set_triangle(f0, [h0, mc, h0p]);
                self.set_triangle(f2, [mb, h0n, cm]);
            }
            None => {
                // boundary loop ... -> h0 -> h0n ... becomes ... -> h0 -> mb -> h0n ...
                self.link_next(h0, mb);
                self.link_next(mb, h0n);
                self.he_face[mb.index()] = super::INVALID;
            }
        }
        match f1 {
            Some(f1) => {
                let d = self.tail(h1p);
                let e3 = self.push_edge();
                let (md, dm) = (e3.halfedge(0), e3.halfedge(1));
                self.set_tail(md, m);
                self.set_tail(dm, d);
                let f3 = self.push_face();
                self.set_triangle(f1, [h1, h1n, dm]);
                self.set_triangle(f3, [bm, md, h1p]);
            }
            None => {
                // boundary loop ... h1p -> h1 ... becomes ... h1p -> bm -> h1 ...
                self.link_next(h1p, bm);
                self.link_next(bm, h1);
                self.he_face[bm.index()] = super::INVALID;
            }
        }
        // m leaves through its boundary halfedge if it has one (mb when h0's side is open,
        // h1 when h1's side is open), b through bm if it used to leave through h1.
        self.v_halfedge[m.index()] = if f0.is_none() {
            mb.0
        } else if f1.is_none() {
            h1.0
        } else {
            mb.0
        };
        if self.v_halfedge[b.index()] == h1.0 {
            self.v_halfedge[b.index()] = bm.0;
        }
        #[cfg(debug_assertions)]
        {
            let a = self.tail(h0);
            let vertices: Vec<VertexId> = [m, a, b]
                .into_iter()
                .chain(f0.map(|_| self.tail(self.prev(h0))))
                .chain(f1.map(|_| self.tail(self.prev(h1))))
                .collect();
            let faces: Vec<super::super::FaceId> = [h0, h1, mb, bm]
                .into_iter()
                .filter_map(|x| self.face(x))
                .collect();
            self.debug_check_edit("split", &vertices, &faces, euler);
        }
        Ok(m)
    }
}

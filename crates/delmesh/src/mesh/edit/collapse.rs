//! Halfedge collapse: `tail(h)` merges into `head(h)`.
//!
//! ```text
//!          c                          c
//!        / | \                        |
//!       / f0  \                       |          a = tail(h) is deleted, b = head(h) survives
//!      a --h--> b        ==>          b          (placed at p); faces f0, f1 and edges (a, b),
//!       \  f1 /                       |          (a, c), (a, d) die; (b, c), (b, d) keep their
//!        \ | /                        |          ids. Every other edge or face of a is kept
//!          d                          d          with a replaced by b.
//! ```

use super::super::{EditError, FaceId, HalfedgeId, Mesh, VertexId};
use crate::geom::DVec3;

/// Beyond this many neighbour pairs the common-neighbour test sorts instead of scanning.
const PAIRWISE_LIMIT: usize = 256;

impl Mesh {
    /// Whether `a` and `b` have a common neighbour other than those in `allowed`.
    pub(crate) fn has_other_common_neighbour(
        &self,
        a: VertexId,
        b: VertexId,
        allowed: [Option<VertexId>; 2],
    ) -> Option<VertexId> {
        let is_allowed = |v: VertexId| allowed.contains(&Some(v)) || v == a || v == b;
        if self.valence(a) * self.valence(b) <= PAIRWISE_LIMIT {
            self.one_ring(b)
                .filter(|&x| !is_allowed(x))
                .find(|&x| self.one_ring(a).any(|y| y == x))
        } else {
            let mut ring_a: Vec<VertexId> = self.one_ring(a).collect();
            ring_a.sort_unstable();
            self.one_ring(b)
                .filter(|&x| !is_allowed(x))
                .find(|x| ring_a.binary_search(x).is_ok())
        }
    }

    /// Whether [`Mesh::collapse_edge`] would succeed.
    ///
    /// Topology (the link condition of Dey et al., made boundary-aware by coning every boundary
    /// loop to a virtual vertex; a, b = tail, head; c, d = the apexes of h's and twin's faces):
    /// 1. an interior edge whose two ends are both on the boundary would pinch the surface
    ///    (the virtual vertex is a common neighbour not opposite the edge): refused;
    /// 2. a face of the edge whose two other edges are both boundary edges is a dangling ear:
    ///    collapsing it would drop a whole face with its boundary loop segment: refused;
    /// 3. a boundary loop of three edges containing the edge would shrink to two: refused as a
    ///    topology change (this is also a common neighbour, but named separately);
    /// 4. a common neighbour of a and b other than c and d would make a duplicate edge or a
    ///    non-manifold vertex: refused;
    /// 5. the tetrahedron: if c and d both exist and a and b are interior vertices of valence 3,
    ///    the edge (c, d) lies in both links and the result is a doubled triangle: refused.
    ///
    /// These keep the Euler characteristic and the number of boundary loops unchanged.
    ///
    /// Geometry: every face that survives around a or b and moves must keep its orientation
    /// (old and new normals with positive dot product; faces degenerate before the move have no
    /// orientation and are exempt) and must not become degenerate by
    /// [`Mesh::is_degenerate_triangle`].
    ///
    /// # Errors
    /// `NotLive`, `BadPosition`, `LinkCondition`, `TopologyChange`, `FlipsTriangle`,
    /// `DegenerateTriangle`.
    pub fn can_collapse(&self, h: HalfedgeId, p: DVec3) -> Result<(), EditError> {
        self.check_halfedge(h)?;
        if !p.is_finite() {
            return Err(EditError::BadPosition {
                position: p.to_array(),
            });
        }
        let e = h.edge();
        let t = h.twin();
        let (a, b) = (self.tail(h), self.head(h));
        let (c, d) = (self.opposite_vertex(h), self.opposite_vertex(t));
        // 1. interior edge between two boundary vertices
        if !self.is_boundary_edge(e) && self.is_boundary_vertex(a) && self.is_boundary_vertex(b) {
            return Err(EditError::LinkCondition { edge: e });
        }
        // 2. ears: both other edges of an adjacent face on the boundary
        for side in [h, t] {
            if self.face(side).is_some()
                && self.is_boundary_edge(self.next(side).edge())
                && self.is_boundary_edge(self.prev(side).edge())
            {
                return Err(EditError::LinkCondition { edge: e });
            }
        }
        // 3. a three-edge boundary loop through the edge
        for side in [h, t] {
            if self.is_boundary_halfedge(side) && self.next(self.next(self.next(side))) == side {
                return Err(EditError::TopologyChange {
                    reason: "a boundary loop of three edges would shrink to two",
                });
            }
        }
        // 4. common neighbours other than the apexes
        if self.has_other_common_neighbour(a, b, [c, d]).is_some() {
            return Err(EditError::LinkCondition { edge: e });
        }
        // 5. tetrahedron
        if c.is_some()
            && d.is_some()
            && !self.is_boundary_vertex(a)
            && !self.is_boundary_vertex(b)
            && self.valence(a) == 3
            && self.valence(b) == 3
        {
            return Err(EditError::LinkCondition { edge: e });
        }
        let skip = [self.face(h), self.face(t)];
        self.check_moved_fan(a, p, skip)?;
        self.check_moved_fan(b, p, skip)?;
        Ok(())
    }

    /// Collapses `h`: `tail(h)` merges into `head(h)`, which keeps its id, moves to `p`, and is
    /// returned. Dies: the tail vertex, the edge of `h`, its one or two faces, and per face the
    /// edge from the tail to the apex (the edge from the head to the apex keeps its id).
    /// O(valence).
    ///
    /// # Errors
    /// As [`Mesh::can_collapse`]; the mesh is unchanged on error.
    pub fn collapse_edge(&mut self, h: HalfedgeId, p: DVec3) -> Result<VertexId, EditError> {
        self.can_collapse(h, p)?;
        Ok(self.collapse_unchecked(h, p))
    }

    /// The collapse itself; the caller has checked it.
    pub(crate) fn collapse_unchecked(&mut self, h: HalfedgeId, p: DVec3) -> VertexId {
        let t = h.twin();
        // For the debug builds' check: the apexes of the two dying faces change stars too.
        #[cfg(debug_assertions)]
        let (euler, apexes) = (
            self.euler_characteristic(),
            [h, t].map(|x| self.face(x).map(|_| self.tail(self.prev(x)))),
        );
        let (a, b) = (self.tail(h), self.head(h));
        let (f0, f1) = (self.face(h), self.face(t));
        // Halfedges leaving a that survive get b as their tail: collect them first.
        let out_a: Vec<HalfedgeId> = self.outgoing_halfedges(a).collect();
        let mut dead_faces: [Option<FaceId>; 2] = [None, None];
        let mut dead_edges = vec![h.edge()];
        // Boundary sides first: unlink h (or t) from its loop.
        for side in [h, t] {
            if self.is_boundary_halfedge(side) {
                let (p_, n_) = (self.prev(side), self.next(side));
                self.link_next(p_, n_);
            }
        }
        // Side h, face (a, b, c): hn = b -> c replaces a -> c (twin of hp) in its cycle.
        let mut b_start = None;
        if let Some(f0) = f0 {
            let (hn, hp) = (self.next(h), self.prev(h));
            let c = self.tail(hp);
            let o_ac = hp.twin();
            self.replace_in_cycle(o_ac, hn);
            if self.vertex_halfedge(c) == hp {
                self.v_halfedge[c.index()] = hn.twin().0;
            }
            dead_edges.push(hp.edge());
            dead_faces[0] = Some(f0);
            b_start = Some(hn);
        }
        // Side t, face (b, a, d): tp = d -> b replaces d -> a (twin of tn) in its cycle.
        if let Some(f1) = f1 {
            let (tn, tp) = (self.next(t), self.prev(t));
            let d = self.tail(tp);
            let o_da = tn.twin();
            self.replace_in_cycle(o_da, tp);
            if self.vertex_halfedge(d) == o_da {
                self.v_halfedge[d.index()] = tp.0;
            }
            dead_edges.push(tn.edge());
            dead_faces[1] = Some(f1);
            b_start.get_or_insert(tp.twin());
        }
        for &x in &out_a {
            if !dead_edges.contains(&x.edge()) {
                self.set_tail(x, b);
            }
        }
        for e in dead_edges {
            self.kill_edge(e);
        }
        for f in dead_faces.into_iter().flatten() {
            self.kill_face(f);
        }
        self.kill_vertex(a);
        if let Some(s) = b_start {
            self.refresh_vertex_halfedge(b, s);
        }
        self.positions[b.index()] = p;
        #[cfg(debug_assertions)]
        {
            // What changed: b's star where a's was (a's surviving halfedges), and the apexes'.
            let survivors = out_a.iter().filter(|x| self.is_live_halfedge(**x));
            let mut vertices: Vec<VertexId> = apexes.into_iter().flatten().collect();
            vertices.push(b);
            let mut faces = Vec::new();
            for &x in survivors {
                vertices.push(self.head(x));
                faces.extend(self.face(x));
            }
            self.debug_check_edit("collapse", &vertices, &faces, euler);
        }
        b
    }
}

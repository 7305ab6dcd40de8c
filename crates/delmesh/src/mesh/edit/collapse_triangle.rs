//! Narrow-triangle collapse (the paper's `collapseTriangle`, section 3.2, Figure 4c): the apex
//! of a face is merged onto a point of its base edge.
//!
//! ```text
//!            c                                      u = tail(base), w = head(base)
//!          /   \                                    c = apex of f, d = apex across base
//!         /  f  \                                   1. split base at t: new vertex m
//!        u -base-> w      ==>     u ---- m ---- w   2. collapse c into m (m survives)
//!         \  g  /                  \     |     /    f disappears, g is split in two by
//!          \   /                    \    |    /     the new edge (m, d); c's other faces
//!            d                          d           now use m.
//! ```

use super::super::{EditError, FaceId, HalfedgeId, Mesh, VertexId};

impl Mesh {
    /// `t` along `base` as a parameter along `base.edge().halfedge(0)`.
    fn edge_parameter(base: HalfedgeId, t: f64) -> f64 {
        if base.side() == 0 {
            t
        } else {
            1.0 - t
        }
    }

    /// Whether [`Mesh::collapse_triangle`] would succeed: the split and the collapse are
    /// checked together on the current mesh, as [`Mesh::can_split`] followed by
    /// [`Mesh::can_collapse`] on the split mesh would check them:
    /// - `base` must be a halfedge of live face `f`, `t` a valid split parameter along `base`;
    /// - base on the boundary and apex on the boundary: the apex would pinch the boundary loop
    ///   (link condition, refused);
    /// - the apex `c` already adjacent to the apex `d` across the base: the new edge (m, d)
    ///   would duplicate it (link condition, refused);
    /// - each face around `c` other than `f`, moved to the new point, must keep its orientation
    ///   and not become degenerate; the two halves of the face across the base must not be
    ///   degenerate unless that face already was.
    ///
    /// # Errors
    /// `NotLive`, `NotInFace`, `BadParameter`, `LinkCondition`, `FlipsTriangle`,
    /// `DegenerateTriangle`.
    pub fn can_collapse_triangle(
        &self,
        f: FaceId,
        base: HalfedgeId,
        t: f64,
    ) -> Result<(), EditError> {
        self.check_face(f)?;
        self.check_halfedge(base)?;
        if self.face(base) != Some(f) {
            return Err(EditError::NotInFace {
                halfedge: base,
                face: f,
            });
        }
        let e = base.edge();
        let te = Self::edge_parameter(base, t);
        let p = self
            .split_point(e, te)
            .map_err(|_| EditError::BadParameter { t })?;
        let c = self.tail(self.prev(base));
        let across = base.twin();
        match self.opposite_vertex(across) {
            None => {
                if self.is_boundary_vertex(c) {
                    return Err(EditError::LinkCondition { edge: e });
                }
            }
            Some(d) => {
                if d == c || self.find_halfedge(c, d).is_some() {
                    return Err(EditError::LinkCondition { edge: e });
                }
                let g = self
                    .face(across)
                    .unwrap_or_else(|| unreachable!("has an apex"));
                let [pu, pw, pd] = [self.tail(base), self.head(base), d].map(|v| self.position(v));
                if !self.is_degenerate_triangle(pw, pu, pd)
                    && (self.is_degenerate_triangle(pw, p, pd)
                        || self.is_degenerate_triangle(p, pu, pd))
                {
                    return Err(EditError::DegenerateTriangle { face: g });
                }
            }
        }
        self.check_moved_fan(c, p, [Some(f), None])
    }

    /// Merges the apex of `f` (opposite `base`) with the point at parameter `t` along `base`
    /// (`lerp(position(tail(base)), position(head(base)), t)`): splits `base`'s edge there,
    /// then collapses the apex into the new vertex, which is returned (it lies on the base
    /// line and has the new id that [`Mesh::split_edge`] gives). The apex, `f`, and the edges
    /// (apex, u), (apex, w) die; the face across the base is split in two. Counts: unchanged
    /// for an interior base; one edge and one face fewer for a boundary base. O(valence).
    ///
    /// # Errors
    /// As [`Mesh::can_collapse_triangle`]; the whole edit is checked first, so the mesh is
    /// unchanged on error.
    pub fn collapse_triangle(
        &mut self,
        f: FaceId,
        base: HalfedgeId,
        t: f64,
    ) -> Result<VertexId, EditError> {
        self.can_collapse_triangle(f, base, t)?;
        let c = self.tail(self.prev(base));
        let m = self.split_edge(base.edge(), Self::edge_parameter(base, t))?;
        let Some(hcm) = self.find_halfedge(c, m) else {
            unreachable!("the apex is adjacent to the split vertex")
        };
        let p = self.position(m);
        debug_assert_eq!(self.can_collapse(hcm, p), Ok(()));
        Ok(self.collapse_unchecked(hcm, p))
    }
}

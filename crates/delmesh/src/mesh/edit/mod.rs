//! Topological edits, each paired with its `can_*` check (PMP's `is_collapse_ok` + `collapse`).
//! An edit runs its check first and does nothing when it fails.

mod collapse;
mod collapse_triangle;
mod flip;
mod remove_vertex;
mod split;

use super::ids::INVALID;
use super::{EdgeId, EditError, Element, FaceId, HalfedgeId, Mesh, VertexId};
use crate::geom::DVec3;

/// How many outgoing halfedges of a vertex the debug builds' edit check walks: whole stars of
/// ordinary valence, a bounded piece of a fan's apex.
#[cfg(debug_assertions)]
const DEBUG_WALK: usize = 64;

impl Mesh {
    pub(crate) fn check_vertex(&self, v: VertexId) -> Result<(), EditError> {
        if self.is_live_vertex(v) {
            Ok(())
        } else {
            Err(EditError::NotLive {
                element: Element::Vertex(v),
            })
        }
    }
    pub(crate) fn check_edge(&self, e: EdgeId) -> Result<(), EditError> {
        if self.is_live_edge(e) {
            Ok(())
        } else {
            Err(EditError::NotLive {
                element: Element::Edge(e),
            })
        }
    }
    pub(crate) fn check_halfedge(&self, h: HalfedgeId) -> Result<(), EditError> {
        if self.is_live_halfedge(h) {
            Ok(())
        } else {
            Err(EditError::NotLive {
                element: Element::Halfedge(h),
            })
        }
    }
    pub(crate) fn check_face(&self, f: FaceId) -> Result<(), EditError> {
        if self.is_live_face(f) {
            Ok(())
        } else {
            Err(EditError::NotLive {
                element: Element::Face(f),
            })
        }
    }

    /// The debug builds' check after every edit: the rotations of `vertices` (the ones whose
    /// stars it changed, each walked for at most [`DEBUG_WALK`] halfedges) and the `faces` it
    /// made or re-linked pass the checks of [`Mesh::validate_around`], and the Euler
    /// characteristic is still `euler` (no edit changes it). A failure is a bug in the edit,
    /// hence a panic. The cost is of the order of the edit's own.
    #[cfg(debug_assertions)]
    pub(crate) fn debug_check_edit(
        &self,
        edit: &str,
        vertices: &[VertexId],
        faces: &[FaceId],
        euler: i64,
    ) {
        let checked = self
            .check_rotations(vertices, DEBUG_WALK)
            .and_then(|()| self.check_faces(faces));
        if let Err(e) = checked {
            panic!("{edit} broke the mesh: {e}");
        }
        assert_eq!(
            self.euler_characteristic(),
            euler,
            "{edit} changed the Euler characteristic"
        );
    }

    /// Marks a halfedge pair (an edge) dead.
    pub(crate) fn kill_edge(&mut self, e: EdgeId) {
        for h in [2 * e.index(), 2 * e.index() + 1] {
            self.he_next[h] = INVALID;
            self.he_prev[h] = INVALID;
            self.he_vertex[h] = INVALID;
            self.he_face[h] = INVALID;
        }
        self.n_edges -= 1;
    }
    pub(crate) fn kill_face(&mut self, f: FaceId) {
        self.f_halfedge[f.index()] = INVALID;
        self.n_faces -= 1;
    }
    pub(crate) fn kill_vertex(&mut self, v: VertexId) {
        self.v_halfedge[v.index()] = INVALID;
        self.n_vertices -= 1;
    }

    /// Appends a vertex with no halfedge yet (the caller links it).
    pub(crate) fn push_vertex(&mut self, p: DVec3) -> VertexId {
        self.v_halfedge.push(INVALID);
        self.positions.push(p);
        self.n_vertices += 1;
        VertexId(self.v_halfedge.len() as u32 - 1)
    }
    /// Appends an edge whose halfedges the caller fills in.
    pub(crate) fn push_edge(&mut self) -> EdgeId {
        for _ in 0..2 {
            self.he_next.push(INVALID);
            self.he_prev.push(INVALID);
            self.he_vertex.push(INVALID);
            self.he_face.push(INVALID);
        }
        self.n_edges += 1;
        EdgeId((self.he_next.len() / 2 - 1) as u32)
    }
    pub(crate) fn push_face(&mut self) -> FaceId {
        self.f_halfedge.push(INVALID);
        self.n_faces += 1;
        FaceId(self.f_halfedge.len() as u32 - 1)
    }

    /// Makes `a -> b -> c -> a` the halfedge cycle of face `f`.
    pub(crate) fn set_triangle(&mut self, f: FaceId, hs: [HalfedgeId; 3]) {
        for i in 0..3 {
            let h = hs[i].index();
            self.he_next[h] = hs[(i + 1) % 3].0;
            self.he_prev[h] = hs[(i + 2) % 3].0;
            self.he_face[h] = f.0;
        }
        self.f_halfedge[f.index()] = hs[0].0;
    }

    pub(crate) fn set_tail(&mut self, h: HalfedgeId, v: VertexId) {
        self.he_vertex[h.index()] = v.0;
    }

    /// Links `a -> b` in a cycle (`next(a) = b`, `prev(b) = a`).
    pub(crate) fn link_next(&mut self, a: HalfedgeId, b: HalfedgeId) {
        self.he_next[a.index()] = b.0;
        self.he_prev[b.index()] = a.0;
    }

    /// Puts `y` in `x`'s place in `x`'s cycle (face or boundary loop), taking its face; `x` is
    /// left dangling for the caller to kill. Reads the current links, so successive
    /// replacements of neighbouring halfedges compose.
    pub(crate) fn replace_in_cycle(&mut self, x: HalfedgeId, y: HalfedgeId) {
        let (n, p) = (self.he_next[x.index()], self.he_prev[x.index()]);
        let f = self.he_face[x.index()];
        self.he_next[y.index()] = n;
        self.he_prev[y.index()] = p;
        self.he_next[p as usize] = y.0;
        self.he_prev[n as usize] = y.0;
        self.he_face[y.index()] = f;
        if f != INVALID && self.f_halfedge[f as usize] == x.0 {
            self.f_halfedge[f as usize] = y.0;
        }
    }

    /// Resets `v`'s halfedge: its outgoing boundary halfedge if it has one, else `start`.
    pub(crate) fn refresh_vertex_halfedge(&mut self, v: VertexId, start: HalfedgeId) {
        self.v_halfedge[v.index()] = start.0;
        let b = self
            .outgoing_halfedges(v)
            .find(|&h| self.is_boundary_halfedge(h));
        if let Some(b) = b {
            self.v_halfedge[v.index()] = b.0;
        }
    }

    /// The faces around `v` other than `skip`, as `(face, positions)` with `v`'s position
    /// replaced by `p`, checked for orientation flips and degeneracy. Faces whose geometry does
    /// not change are not checked; a face degenerate before the move is checked only for
    /// degeneracy after it (its orientation is meaningless).
    pub(crate) fn check_moved_fan(
        &self,
        v: VertexId,
        p: DVec3,
        skip: [Option<FaceId>; 2],
    ) -> Result<(), EditError> {
        let old = self.position(v);
        if old == p {
            return Ok(());
        }
        for h in self.outgoing_halfedges(v) {
            let Some(f) = self.face(h) else { continue };
            if skip.contains(&Some(f)) {
                continue;
            }
            let b = self.position(self.head(h));
            let c = self.position(self.tail(self.prev(h)));
            self.check_moved_triangle(f, [old, b, c], [p, b, c])?;
        }
        Ok(())
    }

    pub(crate) fn check_moved_triangle(
        &self,
        f: FaceId,
        before: [DVec3; 3],
        after: [DVec3; 3],
    ) -> Result<(), EditError> {
        if self.is_degenerate_triangle(after[0], after[1], after[2]) {
            return Err(EditError::DegenerateTriangle { face: f });
        }
        if !self.is_degenerate_triangle(before[0], before[1], before[2]) {
            let n0 = crate::geom::doubled_area_vector(before[0], before[1], before[2]);
            let n1 = crate::geom::doubled_area_vector(after[0], after[1], after[2]);
            if n0.dot(n1) <= 0.0 {
                return Err(EditError::FlipsTriangle { face: f });
            }
        }
        Ok(())
    }
}

//! The mutable manifold triangle halfedge mesh, with boundaries, used by every algorithm
//! (paper section 3.1: one-rings `Ω(v)`, the link `D(v)`, and the standard local operations).
//!
//! # Layout
//!
//! geometry-central style flat `u32` arrays. Halfedges `2e` and `2e + 1` form edge `e`, so the
//! twin is implicit (`h ^ 1`). Per halfedge we store `next`, `prev`, its tail vertex and its face;
//! per vertex one outgoing halfedge and the position; per face one halfedge. Storing `prev`
//! costs one array but makes `prev` O(1) on boundary loops too.
//!
//! Boundaries: a boundary halfedge has no face; boundary halfedges are linked by `next`/`prev`
//! into boundary loops. Every edge has at least one face. The outgoing halfedge of a boundary
//! vertex is its (unique) outgoing boundary halfedge, so rotating counter-clockwise from it
//! visits the fan from boundary to boundary.
//!
//! Deletion leaves tombstones (the sentinel in the element's primary slot); [`Mesh::compact`]
//! removes them and returns the old -> new maps. Edits never panic on bad ids: they check
//! liveness and return [`EditError::NotLive`]. Navigation functions (`next`, `tail`, ...)
//! assume live ids (they are the hot path and do no checks beyond Rust's bounds checks).
//!
//! Invariants: in debug builds every edit (flip, split, collapse, triangle collapse, vertex
//! removal) ends by checking what it can have broken, [`Mesh::validate_around`] on the
//! vertices whose stars it changed, and that the Euler characteristic is unchanged; a failure
//! is a bug and panics. That costs the edit's own order of work, so debug builds of large
//! meshes stay usable. [`Mesh::validate`] checks the whole mesh in O(n) (what the local check
//! cannot see: a second fan at a vertex, the live counts); the algorithms' `check_invariants`
//! options run it after every edit, in the tests.
//!
//! Hand-written rather than taken from a crate: the algorithms need geometry-central's exact
//! layout (implicit twins, tombstones, `can_*` checks paired with each edit), which no Rust mesh
//! crate we know of offers with boundaries and checked edits.

mod build;
mod compact;
mod edit;
mod error;
mod frame;
mod ids;
mod validate;

pub use compact::CompactMaps;
pub use error::{BuildError, EditError, ValidationError};
pub(crate) use frame::{near_origin, origin_shift, shifted, BackInPlace};
pub use ids::{EdgeId, Element, FaceId, HalfedgeId, VertexId};

use crate::geom::DVec3;
use ids::INVALID;

/// Triangles whose doubled area is at most `DEGENERATE_AREA_REL * d^2` are degenerate, where `d`
/// is the bounding-box diagonal cached when the mesh was built ([`Mesh::scale`]).
pub const DEGENERATE_AREA_REL: f64 = 1e-14;

/// Triangles whose smallest angle has a sine below this (about 1e-8 rad) are degenerate.
pub const DEGENERATE_MIN_SIN: f64 = 1e-8;

/// A mutable manifold triangle mesh with boundaries. See the [module docs](self).
///
/// `PartialEq` compares the full internal state (including tombstones), so a refused edit can
/// be checked to leave the mesh bit-identical.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    he_next: Vec<u32>,
    he_prev: Vec<u32>,
    /// Tail vertex of each halfedge.
    he_vertex: Vec<u32>,
    /// Face of each halfedge, `INVALID` on boundary halfedges (and dead ones).
    he_face: Vec<u32>,
    /// An outgoing halfedge per vertex (the boundary one for boundary vertices); `INVALID` = dead.
    v_halfedge: Vec<u32>,
    positions: Vec<DVec3>,
    /// A halfedge per face; `INVALID` = dead.
    f_halfedge: Vec<u32>,
    n_vertices: usize,
    n_edges: usize,
    n_faces: usize,
    /// The bounding-box diagonal at build time: the length scale of the degeneracy test.
    scale: f64,
}

/// Counter-clockwise iterator over the outgoing halfedges of a vertex.
#[derive(Clone, Debug)]
pub struct Outgoing<'a> {
    mesh: &'a Mesh,
    start: u32,
    current: u32,
}

impl Iterator for Outgoing<'_> {
    type Item = HalfedgeId;

    #[inline]
    fn next(&mut self) -> Option<HalfedgeId> {
        if self.current == INVALID {
            return None;
        }
        let h = self.current;
        // ccw rotation: the twin of the halfedge coming into the tail.
        let n = self.mesh.he_prev[h as usize] ^ 1;
        self.current = if n == self.start { INVALID } else { n };
        Some(HalfedgeId(h))
    }
}

impl Mesh {
    // ---- counts and capacities -------------------------------------------------------------

    /// The number of live vertices.
    pub fn n_vertices(&self) -> usize {
        self.n_vertices
    }
    /// The number of live faces.
    pub fn n_faces(&self) -> usize {
        self.n_faces
    }
    /// The number of live edges.
    pub fn n_edges(&self) -> usize {
        self.n_edges
    }
    /// The number of live halfedges (`2 * n_edges`).
    pub fn n_halfedges(&self) -> usize {
        2 * self.n_edges
    }
    /// One past the largest vertex id ever used: the length of vertex-indexed side arrays.
    pub fn vertex_capacity(&self) -> usize {
        self.v_halfedge.len()
    }
    /// One past the largest face id ever used.
    pub fn face_capacity(&self) -> usize {
        self.f_halfedge.len()
    }
    /// One past the largest edge id ever used (halfedge capacity is twice this).
    pub fn edge_capacity(&self) -> usize {
        self.he_next.len() / 2
    }

    // ---- liveness and iteration ------------------------------------------------------------

    /// Whether `v` is in range and not deleted.
    #[inline]
    pub fn is_live_vertex(&self, v: VertexId) -> bool {
        self.v_halfedge
            .get(v.index())
            .is_some_and(|&h| h != INVALID)
    }
    /// Whether `f` is in range and not deleted.
    #[inline]
    pub fn is_live_face(&self, f: FaceId) -> bool {
        self.f_halfedge
            .get(f.index())
            .is_some_and(|&h| h != INVALID)
    }
    /// Whether `e` is in range and not deleted.
    #[inline]
    pub fn is_live_edge(&self, e: EdgeId) -> bool {
        self.he_next
            .get(2 * e.index())
            .is_some_and(|&n| n != INVALID)
    }
    /// Whether `h` is in range and not deleted.
    #[inline]
    pub fn is_live_halfedge(&self, h: HalfedgeId) -> bool {
        self.he_next.get(h.index()).is_some_and(|&n| n != INVALID)
    }

    /// Live vertices in increasing id order.
    pub fn vertices(&self) -> impl Iterator<Item = VertexId> + '_ {
        (0..self.v_halfedge.len() as u32)
            .filter(|&v| self.v_halfedge[v as usize] != INVALID)
            .map(VertexId)
    }
    /// Live faces in increasing id order.
    pub fn faces(&self) -> impl Iterator<Item = FaceId> + '_ {
        (0..self.f_halfedge.len() as u32)
            .filter(|&f| self.f_halfedge[f as usize] != INVALID)
            .map(FaceId)
    }
    /// Live edges in increasing id order.
    pub fn edges(&self) -> impl Iterator<Item = EdgeId> + '_ {
        (0..(self.he_next.len() / 2) as u32)
            .filter(|&e| self.he_next[2 * e as usize] != INVALID)
            .map(EdgeId)
    }
    /// Live halfedges in increasing id order.
    pub fn halfedges(&self) -> impl Iterator<Item = HalfedgeId> + '_ {
        (0..self.he_next.len() as u32)
            .filter(|&h| self.he_next[h as usize] != INVALID)
            .map(HalfedgeId)
    }

    // ---- geometry --------------------------------------------------------------------------

    /// The position of `v`.
    #[inline]
    pub fn position(&self, v: VertexId) -> DVec3 {
        self.positions[v.index()]
    }
    /// Moves `v` (geometry only; no check against flipping triangles).
    #[inline]
    pub fn set_position(&mut self, v: VertexId, p: DVec3) {
        self.positions[v.index()] = p;
    }
    /// The bounding-box diagonal cached at build time (also kept by [`Mesh::compact`]): the
    /// length scale of [`Mesh::is_degenerate_triangle`].
    pub fn scale(&self) -> f64 {
        self.scale
    }
    /// The bounding-box diagonal of the live vertices now (O(V)); 0 for an empty mesh.
    pub fn bounding_box_diagonal(&self) -> f64 {
        bbox_diagonal(self.vertices().map(|v| self.positions[v.index()]))
    }

    /// The degeneracy test used by flip, collapse and collapse_triangle: triangle `(a, b, c)` is
    /// degenerate when its doubled area is at most [`DEGENERATE_AREA_REL`]` * scale^2`, or when
    /// the sine of its smallest angle is below [`DEGENERATE_MIN_SIN`] (a needle or a cap; the
    /// smallest angle lies between the two longest sides, so its sine is
    /// `2A / (l_max * l_mid)`).
    pub fn is_degenerate_triangle(&self, a: DVec3, b: DVec3, c: DVec3) -> bool {
        let n = crate::geom::doubled_area_vector(a, b, c);
        let dbl_area = n.length();
        if dbl_area.is_nan() || dbl_area <= DEGENERATE_AREA_REL * self.scale * self.scale {
            return true;
        }
        let mut l = [(b - a).length(), (c - b).length(), (a - c).length()];
        l.sort_by(f64::total_cmp);
        dbl_area < DEGENERATE_MIN_SIN * l[2] * l[1]
    }

    /// Whether live face `f` is degenerate by [`Mesh::is_degenerate_triangle`].
    pub fn is_degenerate_face(&self, f: FaceId) -> bool {
        let [a, b, c] = self.face_vertices(f);
        self.is_degenerate_triangle(self.position(a), self.position(b), self.position(c))
    }

    /// Whether the mesh has faces and every one is degenerate: it has no surface to make
    /// Delaunay or to simplify (its faces lie on a line or a point). False without faces.
    pub fn is_all_degenerate(&self) -> bool {
        self.n_faces() > 0 && self.faces().all(|f| self.is_degenerate_face(f))
    }

    // ---- halfedge navigation ---------------------------------------------------------------

    /// The next halfedge around `h`'s face (or boundary loop).
    #[inline]
    pub fn next(&self, h: HalfedgeId) -> HalfedgeId {
        HalfedgeId(self.he_next[h.index()])
    }
    /// The previous halfedge around `h`'s face (or boundary loop).
    #[inline]
    pub fn prev(&self, h: HalfedgeId) -> HalfedgeId {
        HalfedgeId(self.he_prev[h.index()])
    }
    /// The oppositely directed halfedge of the same edge.
    #[inline]
    pub fn twin(&self, h: HalfedgeId) -> HalfedgeId {
        h.twin()
    }
    /// The vertex `h` leaves.
    #[inline]
    pub fn tail(&self, h: HalfedgeId) -> VertexId {
        VertexId(self.he_vertex[h.index()])
    }
    /// The vertex `h` points to.
    #[inline]
    pub fn head(&self, h: HalfedgeId) -> VertexId {
        VertexId(self.he_vertex[h.index() ^ 1])
    }
    /// The face left of `h`; `None` for a boundary halfedge.
    #[inline]
    pub fn face(&self, h: HalfedgeId) -> Option<FaceId> {
        let f = self.he_face[h.index()];
        (f != INVALID).then_some(FaceId(f))
    }
    /// The edge of `h`.
    #[inline]
    pub fn edge(&self, h: HalfedgeId) -> EdgeId {
        h.edge()
    }
    /// `[tail, head]` of `e.halfedge(0)`.
    #[inline]
    pub fn edge_vertices(&self, e: EdgeId) -> [VertexId; 2] {
        let h = e.halfedge(0);
        [self.tail(h), self.head(h)]
    }
    /// The first halfedge of face `f` (the one from `face_vertices(f)[0]` to `[1]`).
    #[inline]
    pub fn face_halfedge(&self, f: FaceId) -> HalfedgeId {
        HalfedgeId(self.f_halfedge[f.index()])
    }
    /// The three halfedges of `f`, counter-clockwise.
    #[inline]
    pub fn face_halfedges(&self, f: FaceId) -> [HalfedgeId; 3] {
        let h0 = self.face_halfedge(f);
        let h1 = self.next(h0);
        [h0, h1, self.next(h1)]
    }
    /// The three vertices of `f`, counter-clockwise.
    #[inline]
    pub fn face_vertices(&self, f: FaceId) -> [VertexId; 3] {
        self.face_halfedges(f).map(|h| self.tail(h))
    }
    /// The positions of `f`'s vertices, counter-clockwise.
    #[inline]
    pub fn face_positions(&self, f: FaceId) -> [DVec3; 3] {
        self.face_vertices(f).map(|v| self.position(v))
    }
    /// An outgoing halfedge of `v`: for a boundary vertex its outgoing boundary halfedge, so
    /// that counter-clockwise iteration covers the fan from boundary to boundary.
    #[inline]
    pub fn vertex_halfedge(&self, v: VertexId) -> HalfedgeId {
        HalfedgeId(self.v_halfedge[v.index()])
    }

    // ---- vertex neighbourhoods (allocation-free iterators) ---------------------------------

    /// The outgoing halfedges of `v`, counter-clockwise, starting at [`Mesh::vertex_halfedge`].
    /// Empty for a dead vertex.
    #[inline]
    pub fn outgoing_halfedges(&self, v: VertexId) -> Outgoing<'_> {
        let start = self.v_halfedge.get(v.index()).copied().unwrap_or(INVALID);
        Outgoing {
            mesh: self,
            start,
            current: start,
        }
    }
    /// The neighbours of `v` (one-ring `Ω(v)` vertices), counter-clockwise.
    pub fn one_ring(&self, v: VertexId) -> impl Iterator<Item = VertexId> + '_ {
        self.outgoing_halfedges(v).map(|h| self.head(h))
    }
    /// The faces around `v`, counter-clockwise.
    pub fn vertex_faces(&self, v: VertexId) -> impl Iterator<Item = FaceId> + '_ {
        self.outgoing_halfedges(v).filter_map(|h| self.face(h))
    }
    /// The number of edges at `v`.
    pub fn valence(&self, v: VertexId) -> usize {
        self.outgoing_halfedges(v).count()
    }
    /// `D(v)` of the paper: for each face around `v` (counter-clockwise), its halfedge opposite
    /// `v` (oriented counter-clockwise in that face).
    pub fn link(&self, v: VertexId) -> Vec<HalfedgeId> {
        self.outgoing_halfedges(v)
            .filter(|&h| self.he_face[h.index()] != INVALID)
            .map(|h| self.next(h))
            .collect()
    }
    /// The apexes of the faces of `e.halfedge(0)` and `e.halfedge(1)`; `None` on a boundary side.
    pub fn opposite_vertices(&self, e: EdgeId) -> [Option<VertexId>; 2] {
        [
            self.opposite_vertex(e.halfedge(0)),
            self.opposite_vertex(e.halfedge(1)),
        ]
    }
    /// The apex of `h`'s face (the vertex not on `h`); `None` for a boundary halfedge.
    #[inline]
    pub fn opposite_vertex(&self, h: HalfedgeId) -> Option<VertexId> {
        self.face(h).map(|_| self.tail(self.prev(h)))
    }
    /// The halfedge from `a` to `b`, if they are adjacent. O(valence of `a`).
    pub fn find_halfedge(&self, a: VertexId, b: VertexId) -> Option<HalfedgeId> {
        self.outgoing_halfedges(a).find(|&h| self.head(h) == b)
    }
    /// [`find_halfedge`](Self::find_halfedge), walking both ends' spokes in step: O(the
    /// smaller valence), so that a CAD fan centre's thousands of spokes are looked up from
    /// their rim end. Twice the walk of `find_halfedge` when `a` and `b` are not joined.
    pub fn find_halfedge_either(&self, a: VertexId, b: VertexId) -> Option<HalfedgeId> {
        let (mut from_a, mut from_b) = (self.outgoing_halfedges(a), self.outgoing_halfedges(b));
        loop {
            let h = from_a.next()?;
            if self.head(h) == b {
                return Some(h);
            }
            let h = from_b.next()?;
            if self.head(h) == a {
                return Some(h.twin());
            }
        }
    }

    // ---- boundary --------------------------------------------------------------------------

    /// Whether `h` has no face.
    #[inline]
    pub fn is_boundary_halfedge(&self, h: HalfedgeId) -> bool {
        self.he_face[h.index()] == INVALID
    }
    /// Whether one side of `e` has no face.
    #[inline]
    pub fn is_boundary_edge(&self, e: EdgeId) -> bool {
        self.is_boundary_halfedge(e.halfedge(0)) || self.is_boundary_halfedge(e.halfedge(1))
    }
    /// Whether `v` lies on a boundary loop. O(1).
    #[inline]
    pub fn is_boundary_vertex(&self, v: VertexId) -> bool {
        self.is_boundary_halfedge(self.vertex_halfedge(v))
    }
    /// The boundary loops, each as its halfedges in `next` order, starting from the loop's
    /// smallest halfedge id; loops sorted by that id. O(H).
    pub fn boundary_loops(&self) -> Vec<Vec<HalfedgeId>> {
        let mut seen = vec![false; self.he_next.len()];
        let mut loops = Vec::new();
        for h in self.halfedges() {
            if seen[h.index()] || !self.is_boundary_halfedge(h) {
                continue;
            }
            let mut lp = Vec::new();
            let mut c = h;
            while !seen[c.index()] {
                seen[c.index()] = true;
                lp.push(c);
                c = self.next(c);
            }
            loops.push(lp);
        }
        loops
    }
    /// The number of boundary loops. O(H).
    pub fn n_boundary_loops(&self) -> usize {
        self.boundary_loops().len()
    }
    /// `V - E + F` of the live elements.
    pub fn euler_characteristic(&self) -> i64 {
        self.n_vertices as i64 - self.n_edges as i64 + self.n_faces as i64
    }
}

/// The diagonal of the bounding box of some points; 0 for none. A box so small that the squared
/// length underflows (or so large that it overflows) is measured scaled by its largest extent.
pub(crate) fn bbox_diagonal(points: impl Iterator<Item = DVec3>) -> f64 {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    let mut any = false;
    for p in points {
        lo = lo.min(p);
        hi = hi.max(p);
        any = true;
    }
    if !any {
        return 0.0;
    }
    let extent = hi - lo;
    let d = extent.length();
    let e = extent.max_element();
    if (d == 0.0 || d.is_infinite()) && e > 0.0 && e.is_finite() {
        e * (extent / e).length()
    } else {
        d
    }
}

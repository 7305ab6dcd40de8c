//! Building a [`Mesh`] from `(V, F)` arrays and back.
//!
//! Twin matching is a counting sort: every face corner (directed edge `a -> b`) is bucketed by
//! `min(a, b)`, each bucket (about six entries) is sorted by `max(a, b)`, and equal keys pair
//! up. That is O(F) plus tiny sorts, with a handful of flat allocations and none per face.

use super::ids::INVALID;
use super::{bbox_diagonal, BuildError, FaceId, Mesh, VertexId};
use crate::geom::DVec3;
use crate::IndexedMesh;

impl Mesh {
    /// Builds the halfedge mesh of a manifold, consistently oriented triangle soup (boundaries
    /// allowed). Edge ids follow the lower endpoint, then the higher; for an interior edge
    /// `halfedge(0)` runs from the lower to the higher vertex id, for a boundary edge
    /// `halfedge(0)` is the one with a face. `face_vertices(f)` returns `m.triangles[f]` exactly.
    ///
    /// # Errors
    /// [`BuildError`] naming the first bad element: an index out of range, a triangle repeating
    /// a vertex, an edge shared by more than two faces, two faces traversing an edge the same
    /// way, a vertex whose faces form several fans, a vertex used by no face, a non-finite
    /// position, or more elements than `u32` ids can hold.
    ///
    /// # Performance
    /// O(V + F) with flat allocations only; 0.55 s for a 2M-face sphere in release on a shared
    /// 2-core machine (`tests/mesh_speed.rs`).
    pub fn from_indexed(m: &IndexedMesh) -> Result<Mesh, BuildError> {
        let nv = m.positions.len();
        let nf = m.triangles.len();
        // 3F corners and up to 6F halfedges (all-boundary soups) must stay below the sentinel.
        if nf >= (u32::MAX / 6) as usize || nv >= u32::MAX as usize {
            return Err(BuildError::TooLarge {
                faces: nf,
                vertices: nv,
            });
        }
        for (f, t) in m.triangles.iter().enumerate() {
            if let Some(&index) = t.iter().find(|&&i| i as usize >= nv) {
                return Err(BuildError::IndexOutOfRange {
                    face: f,
                    index,
                    n_vertices: nv,
                });
            }
            if t[0] == t[1] || t[1] == t[2] || t[2] == t[0] {
                return Err(BuildError::DegenerateFace {
                    face: f,
                    triangle: *t,
                });
            }
        }
        for (v, p) in m.positions.iter().enumerate() {
            if !p.iter().all(|c| c.is_finite()) {
                return Err(BuildError::NonFinitePosition {
                    vertex: v as u32,
                    position: *p,
                });
            }
        }
        m.check_scale().map_err(BuildError::OutOfScale)?;

        // Bucket corners by their lower endpoint (counting sort).
        let n_corners = 3 * nf;
        let mut offsets = vec![0u32; nv + 1];
        let mut corner_count = vec![0u32; nv];
        for t in &m.triangles {
            for i in 0..3 {
                let (a, b) = (t[i], t[(i + 1) % 3]);
                offsets[a.min(b) as usize + 1] += 1;
                corner_count[a as usize] += 1;
            }
        }
        if let Some(v) = corner_count.iter().position(|&c| c == 0) {
            return Err(BuildError::UnreferencedVertex { vertex: v as u32 });
        }
        for v in 0..nv {
            offsets[v + 1] += offsets[v];
        }
        let mut fill = offsets.clone();
        // Entry: (higher endpoint << 32) | corner, so sorting a bucket groups by edge.
        let mut entries = vec![0u64; n_corners];
        for (f, t) in m.triangles.iter().enumerate() {
            for i in 0..3 {
                let (a, b) = (t[i], t[(i + 1) % 3]);
                let slot = &mut fill[a.min(b) as usize];
                entries[*slot as usize] = (u64::from(a.max(b)) << 32) | (3 * f + i) as u64;
                *slot += 1;
            }
        }
        drop(fill);

        let corner_tail = |c: u32| m.triangles[c as usize / 3][c as usize % 3];
        let corner_face = |c: u32| c as usize / 3;
        // corner -> halfedge id; boundary edges are listed to create their faceless halfedges.
        let mut corner_he = vec![INVALID; n_corners];
        let mut n_edges: u32 = 0;
        let mut boundary_edges: Vec<u32> = Vec::new();
        for lo in 0..nv {
            let bucket = &mut entries[offsets[lo] as usize..offsets[lo + 1] as usize];
            bucket.sort_unstable();
            let mut i = 0;
            while i < bucket.len() {
                let hi = (bucket[i] >> 32) as u32;
                let mut j = i + 1;
                while j < bucket.len() && (bucket[j] >> 32) as u32 == hi {
                    j += 1;
                }
                let c0 = bucket[i] as u32;
                match j - i {
                    1 => {
                        corner_he[c0 as usize] = 2 * n_edges;
                        boundary_edges.push(n_edges);
                    }
                    2 => {
                        let c1 = bucket[i + 1] as u32;
                        let (t0, t1) = (corner_tail(c0), corner_tail(c1));
                        if t0 == t1 {
                            return Err(BuildError::InconsistentOrientation {
                                a: t0,
                                b: if t0 == lo as u32 { hi } else { lo as u32 },
                                faces: [corner_face(c0), corner_face(c1)],
                            });
                        }
                        // side 0 runs from the lower to the higher vertex
                        let (s0, s1) = if t0 == lo as u32 { (c0, c1) } else { (c1, c0) };
                        corner_he[s0 as usize] = 2 * n_edges;
                        corner_he[s1 as usize] = 2 * n_edges + 1;
                    }
                    _ => {
                        return Err(BuildError::NonManifoldEdge {
                            a: lo as u32,
                            b: hi,
                            faces: [
                                corner_face(c0),
                                corner_face(bucket[i + 1] as u32),
                                corner_face(bucket[i + 2] as u32),
                            ],
                        });
                    }
                }
                n_edges += 1;
                i = j;
            }
        }
        drop(entries);
        drop(offsets);

        let nh = 2 * n_edges as usize;
        let mut he_next = vec![INVALID; nh];
        let mut he_prev = vec![INVALID; nh];
        let mut he_vertex = vec![INVALID; nh];
        let mut he_face = vec![INVALID; nh];
        let mut v_halfedge = vec![INVALID; nv];
        let mut f_halfedge = vec![INVALID; nf];
        for (f, t) in m.triangles.iter().enumerate() {
            let hs = [corner_he[3 * f], corner_he[3 * f + 1], corner_he[3 * f + 2]];
            for i in 0..3 {
                let h = hs[i] as usize;
                he_next[h] = hs[(i + 1) % 3];
                he_prev[h] = hs[(i + 2) % 3];
                he_vertex[h] = t[i];
                he_face[h] = f as u32;
                v_halfedge[t[i] as usize] = hs[i];
            }
            f_halfedge[f] = hs[0];
        }
        drop(corner_he);
        // Two faces on one vertex triple, glued along all three edges: a closed component
        // with no volume, which every edit (a split, a collapse) breaks into duplicate edges.
        let twin_face = |h: usize| he_face[h ^ 1];
        for (f, &h) in f_halfedge.iter().enumerate() {
            let h = h as usize;
            let g = twin_face(h);
            if g != INVALID
                && g == twin_face(he_next[h] as usize)
                && g == twin_face(he_prev[h] as usize)
            {
                return Err(BuildError::DoubledFace {
                    faces: [f, g as usize],
                });
            }
        }

        // Faceless twins of boundary edges; each vertex may leave through at most one.
        let mut boundary_out = vec![INVALID; nv];
        for &e in &boundary_edges {
            let (h, b) = (2 * e as usize, 2 * e as usize + 1);
            let tail = he_vertex[he_next[h] as usize]; // head of h
            he_vertex[b] = tail;
            if boundary_out[tail as usize] != INVALID {
                return Err(BuildError::NonManifoldVertex { vertex: tail });
            }
            boundary_out[tail as usize] = b as u32;
        }
        for &e in &boundary_edges {
            let b = 2 * e as usize + 1;
            let head = he_vertex[b - 1];
            let n = boundary_out[head as usize];
            he_next[b] = n;
            he_prev[n as usize] = b as u32;
        }
        drop(boundary_edges);
        for (v, &b) in boundary_out.iter().enumerate() {
            if b != INVALID {
                v_halfedge[v] = b;
            }
        }
        drop(boundary_out);

        // One fan per vertex: the ccw rotation from v_halfedge must reach every corner at v
        // (plus the boundary halfedge).
        for v in 0..nv {
            let start = v_halfedge[v];
            let expected =
                corner_count[v] as usize + usize::from(he_face[start as usize] == INVALID);
            let mut h = start;
            let mut count = 0usize;
            loop {
                count += 1;
                h = he_prev[h as usize] ^ 1;
                if h == start || count > expected {
                    break;
                }
            }
            if count != expected {
                return Err(BuildError::NonManifoldVertex { vertex: v as u32 });
            }
        }

        let positions: Vec<DVec3> = m.positions.iter().map(|&p| DVec3::from_array(p)).collect();
        let scale = bbox_diagonal(positions.iter().copied());
        Ok(Mesh {
            he_next,
            he_prev,
            he_vertex,
            he_face,
            v_halfedge,
            positions,
            f_halfedge,
            n_vertices: nv,
            n_edges: n_edges as usize,
            n_faces: nf,
            scale,
        })
    }

    /// The live mesh as `(V, F)` arrays: vertices renumbered in increasing id order, faces in
    /// increasing id order, each triangle starting at its [`Mesh::face_halfedge`].
    pub fn to_indexed(&self) -> IndexedMesh {
        let mut new_id = vec![INVALID; self.vertex_capacity()];
        let mut positions = Vec::with_capacity(self.n_vertices);
        for v in self.vertices() {
            new_id[v.index()] = positions.len() as u32;
            positions.push(self.position(v).to_array());
        }
        let triangles = self
            .faces()
            .map(|f| self.face_vertices(f).map(|v: VertexId| new_id[v.index()]))
            .collect();
        IndexedMesh {
            positions,
            triangles,
        }
    }

    /// The live faces as vertex-id triples (ids not renumbered), for tests and debugging.
    pub fn face_list(&self) -> Vec<(FaceId, [VertexId; 3])> {
        self.faces().map(|f| (f, self.face_vertices(f))).collect()
    }
}

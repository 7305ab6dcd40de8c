//! Vertex removal with a caller-supplied hole patch (the paper's improved vertex collapsing,
//! section 3.3: the hole left by `v` is re-triangulated, e.g. by Delaunay hole patching).
//!
//! ```text
//!      r3 ---- r2            r3 ---- r2
//!     /  \    /  \          /  `.      \        k = valence(v) faces and edges around v die;
//!   r4 -- v ---- r1   ==>  r4     `.    r1      the patch adds k - 2 faces and k - 3 edges,
//!     \  /    \  /          \       `.  /       reusing the ids of the first k - 2 faces and
//!      r5 ---- r0            r5 ---- r0         first k - 3 edges (v, r_i) in ccw order.
//! ```
//!
//! A boundary vertex (meshoptimizer's "border" vertex) is removed the same way with its fan
//! open: `r0` and `r1` are its boundary neighbours (`v -> r0` is its boundary halfedge, the
//! loop runs `r1 -> v -> r0`), its `k - 1` faces die, and the patch's `k - 2` triangles
//! include the new edge `r0 -> r1`, whose other side becomes the boundary `r1 -> r0`:
//!
//! ```text
//!   r1 ---- v ---- r0        r1 ------------ r0      boundary loop one vertex shorter;
//!    \    / | \    /          \  `.        /         k - 1 faces -> k - 2, k edges -> k - 2,
//!     \  /  |  \  /    ==>     \    `.    /          so the Euler characteristic and the
//!      r2 - r3 - r4             r2 - r3 - r4         loops are kept.
//! ```

use super::super::{EdgeId, EditError, FaceId, HalfedgeId, Mesh, VertexId};

/// The hole of `v` with its patch checked: everything `remove_vertex` needs.
struct Plan {
    /// Outgoing halfedges `v -> r_i`, ccw (for a boundary vertex, `out[0]` is the boundary one).
    out: Vec<HalfedgeId>,
    /// Whether `v` is a boundary vertex (the hole edge `(0, 1)` is then new).
    open: bool,
    /// Per patch triangle, its ring indices.
    tris: Vec<[usize; 3]>,
    /// Interior patch edges `(i, j)` with `i < j`, sorted.
    interior: Vec<(usize, usize)>,
}

impl Mesh {
    fn plan_removal(&self, v: VertexId, patch: &[[VertexId; 3]]) -> Result<Plan, EditError> {
        self.check_vertex(v)?;
        let open = self.is_boundary_vertex(v);
        let out: Vec<HalfedgeId> = self.outgoing_halfedges(v).collect();
        let k = out.len();
        if open {
            // The boundary halfedge first (the mesh keeps it as the vertex's halfedge).
            if !self.is_boundary_halfedge(out[0]) {
                return Err(EditError::BoundaryVertex { vertex: v });
            }
            if k < 3 {
                return Err(EditError::TopologyChange {
                    reason: "a boundary vertex of a single face (removing it removes the face)",
                });
            }
            let (a, b) = (self.head(out[0]), self.head(out[1]));
            if self.find_halfedge(a, b).is_some() {
                // Also the case of a boundary loop of three edges, which would close.
                return Err(EditError::EdgeExists { a, b });
            }
        }
        if patch.len() + 2 != k {
            return Err(EditError::BadPatch {
                reason: "the patch must have exactly valence - 2 triangles",
            });
        }
        // ring vertex -> ring index, by binary search on a sorted copy
        let mut ring: Vec<(VertexId, usize)> = out
            .iter()
            .enumerate()
            .map(|(i, &h)| (self.head(h), i))
            .collect();
        ring.sort_unstable();
        let index_of = |x: VertexId| -> Result<usize, EditError> {
            ring.binary_search_by_key(&x, |&(r, _)| r)
                .map(|pos| ring[pos].1)
                .map_err(|_| EditError::BadPatch {
                    reason: "a patch vertex is not on the one-ring",
                })
        };
        let mut tris = Vec::with_capacity(patch.len());
        // directed edges (i, j, triangle)
        let mut directed: Vec<(usize, usize, usize)> = Vec::with_capacity(3 * patch.len());
        for (ti, tri) in patch.iter().enumerate() {
            let idx = [index_of(tri[0])?, index_of(tri[1])?, index_of(tri[2])?];
            if idx[0] == idx[1] || idx[1] == idx[2] || idx[2] == idx[0] {
                return Err(EditError::BadPatch {
                    reason: "a patch triangle repeats a vertex",
                });
            }
            for s in 0..3 {
                directed.push((idx[s], idx[(s + 1) % 3], ti));
            }
            tris.push(idx);
        }
        directed.sort_unstable();
        if directed
            .windows(2)
            .any(|w| (w[0].0, w[0].1) == (w[1].0, w[1].1))
        {
            return Err(EditError::BadPatch {
                reason: "a directed edge is used twice (overlap or inconsistent orientation)",
            });
        }
        let find = |i: usize, j: usize| {
            directed
                .binary_search_by_key(&(i, j), |&(a, b, _)| (a, b))
                .ok()
                .map(|pos| directed[pos].2)
        };
        let mut n_boundary = 0;
        let mut interior = Vec::new();
        for &(i, j, _) in &directed {
            if j == (i + 1) % k {
                n_boundary += 1;
            } else if i == (j + 1) % k {
                return Err(EditError::BadPatch {
                    reason: "a patch triangle is oriented against the hole boundary",
                });
            } else {
                if find(j, i).is_none() {
                    return Err(EditError::BadPatch {
                        reason: "an interior patch edge is not shared by two triangles",
                    });
                }
                if i < j {
                    let (a, b) = (self.head(out[i]), self.head(out[j]));
                    if self.find_halfedge(a, b).is_some() {
                        return Err(EditError::EdgeExists { a, b });
                    }
                    interior.push((i, j));
                }
            }
        }
        if n_boundary != k {
            return Err(EditError::BadPatch {
                reason: "a hole boundary edge is not covered",
            });
        }
        // One fan per ring vertex: walking from the boundary edge (i, i+1) through triangles
        // (i, y, z) -> (i, z, ..) must reach the edge (i-1, i) and visit every triangle at i.
        let mut at_vertex = vec![0usize; k];
        for t in &tris {
            for &i in t {
                at_vertex[i] += 1;
            }
        }
        for (i, &count) in at_vertex.iter().enumerate() {
            let last = (i + k - 1) % k;
            let mut y = (i + 1) % k;
            let mut steps = 0;
            loop {
                let Some(ti) = find(i, y) else {
                    return Err(EditError::BadPatch {
                        reason: "the patch is not a disk (a vertex fan is broken)",
                    });
                };
                steps += 1;
                let t = tris[ti];
                let s = t.iter().position(|&x| x == i).unwrap_or(0);
                let z = t[(s + 2) % 3];
                if z == last || steps > count {
                    break;
                }
                y = z;
            }
            if steps != count {
                return Err(EditError::BadPatch {
                    reason: "the patch is not a disk (a vertex has two fans)",
                });
            }
        }
        // A triangle hole whose other side is a single face: the result would be a doubled
        // triangle (the tetrahedron case).
        if k == 3 && !open {
            let g: Vec<Option<FaceId>> = out
                .iter()
                .map(|&h| self.face(self.next(h).twin()))
                .collect();
            if g[0].is_some() && g[0] == g[1] && g[1] == g[2] {
                return Err(EditError::TopologyChange {
                    reason: "the patch would duplicate the triangle on the other side",
                });
            }
        }
        Ok(Plan {
            out,
            open,
            tris,
            interior,
        })
    }

    /// Whether [`Mesh::remove_vertex`] would succeed with this patch.
    ///
    /// The patch must triangulate the hole bounded by `v`'s one-ring: exactly `valence - 2`
    /// triangles of ring vertices, oriented like the hole boundary (counter-clockwise, as the
    /// faces were), covering each hole boundary edge once, every other patch edge used twice in
    /// opposite directions, forming a disk (one fan per ring vertex), and with no interior
    /// patch edge already in the mesh. No geometric check is made: the caller chooses the patch.
    /// For a boundary vertex the one-ring starts at its boundary halfedge (`r_0`, then `r_1`, its
    /// other boundary neighbour) and the hole edge `r_0 -> r_1` is new: it must not exist, and
    /// the vertex needs at least two faces.
    ///
    /// # Errors
    /// `NotLive`, `BadPatch` (saying what is wrong), `EdgeExists`, `TopologyChange`.
    pub fn can_remove_vertex(&self, v: VertexId, patch: &[[VertexId; 3]]) -> Result<(), EditError> {
        self.plan_removal(v, patch).map(|_| ())
    }

    /// Removes vertex `v` and fills its hole with `patch`; returns the new faces in patch order
    /// (they reuse the ids of the first `valence - 2` faces around `v` in ccw order from
    /// [`Mesh::vertex_halfedge`]; the interior patch edges reuse the ids of the first
    /// `valence - 3` edges `(v, r_i)`, and a boundary vertex's new boundary edge `r_0 r_1` the
    /// next one, its halfedge 0 being `r_0 -> r_1`). O(valence log valence).
    ///
    /// # Errors
    /// As [`Mesh::can_remove_vertex`]; the mesh is unchanged on error.
    pub fn remove_vertex(
        &mut self,
        v: VertexId,
        patch: &[[VertexId; 3]],
    ) -> Result<Vec<FaceId>, EditError> {
        let plan = self.plan_removal(v, patch)?;
        #[cfg(debug_assertions)]
        let euler = self.euler_characteristic();
        let k = plan.out.len();
        let open = plan.open;
        let ring: Vec<VertexId> = plan.out.iter().map(|&h| self.head(h)).collect();
        // link[i] = r_i -> r_i+1; an open fan has none at 0 (r_0 -> r_1 is made below).
        let link: Vec<HalfedgeId> = plan.out.iter().map(|&h| self.next(h)).collect();
        let first_face = usize::from(open);
        let old_faces: Vec<FaceId> = plan.out[first_face..]
            .iter()
            .map(|&h| {
                self.face(h)
                    .unwrap_or_else(|| unreachable!("only out[0] of an open fan is a boundary"))
            })
            .collect();
        let old_edges: Vec<EdgeId> = plan.out.iter().map(|&h| h.edge()).collect();
        // The boundary around an open fan: before_r1 -> r1 -> v -> r0 -> after_r0.
        let before_r1 = self.prev(self.prev(plan.out[0]));
        let after_r0 = self.next(plan.out[0]);
        // ring vertices leaving through r_i -> v now leave through the link halfedge r_i -> r_i+1
        for i in first_face..k {
            if self.vertex_halfedge(ring[i]) == plan.out[i].twin() {
                self.v_halfedge[ring[i].index()] = link[i].0;
            }
        }
        for &e in &old_edges {
            self.kill_edge(e);
        }
        for &f in &old_faces {
            self.kill_face(f);
        }
        self.kill_vertex(v);
        // interior edges: reuse edge ids, halfedge(0) = r_i -> r_j (i < j)
        for (n, &(i, j)) in plan.interior.iter().enumerate() {
            let e = old_edges[n];
            self.set_tail(e.halfedge(0), ring[i]);
            self.set_tail(e.halfedge(1), ring[j]);
            self.n_edges += 1;
        }
        // An open fan's new edge: r_0 -> r_1 in the patch, r_1 -> r_0 on the boundary, which
        // is r_1's boundary halfedge now.
        let closing = open.then(|| {
            let e = old_edges[plan.interior.len()];
            self.set_tail(e.halfedge(0), ring[0]);
            self.set_tail(e.halfedge(1), ring[1]);
            self.n_edges += 1;
            let boundary = e.halfedge(1);
            self.he_face[boundary.index()] = super::super::ids::INVALID;
            self.link_next(before_r1, boundary);
            self.link_next(boundary, after_r0);
            self.v_halfedge[ring[1].index()] = boundary.0;
            e.halfedge(0)
        });
        let halfedge_of = |i: usize, j: usize| -> HalfedgeId {
            if let (Some(h), (0, 1)) = (closing, (i, j)) {
                return h;
            }
            if j == (i + 1) % k {
                return link[i];
            }
            let (lo, hi) = (i.min(j), i.max(j));
            let pos = plan
                .interior
                .binary_search(&(lo, hi))
                .unwrap_or_else(|_| unreachable!("checked interior edge"));
            old_edges[pos].halfedge(usize::from(i > j))
        };
        let mut new_faces = Vec::with_capacity(k - 2);
        for (n, t) in plan.tris.iter().enumerate() {
            let f = old_faces[n];
            self.f_halfedge[f.index()] = 0; // revive; set_triangle fills it
            self.n_faces += 1;
            let hs = [
                halfedge_of(t[0], t[1]),
                halfedge_of(t[1], t[2]),
                halfedge_of(t[2], t[0]),
            ];
            self.set_triangle(f, hs);
            new_faces.push(f);
        }
        #[cfg(debug_assertions)]
        self.debug_check_edit("vertex removal", &ring, &new_faces, euler);
        Ok(new_faces)
    }
}

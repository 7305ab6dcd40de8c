//! The O(n) consistency check run after every edit in the tests.

use super::ids::INVALID;
use super::{EdgeId, FaceId, HalfedgeId, Mesh, ValidationError, VertexId};

impl Mesh {
    /// Checks every connectivity invariant, in O(V + H):
    /// array lengths; `next`/`prev` inverse, `twin` of a live halfedge live, tails live and
    /// distinct from heads, `head(h) == tail(next(h))`; every face a 3-cycle of its own
    /// halfedges; boundary halfedges linked into faceless loops; every edge with at least one
    /// face; each vertex's halfedge outgoing, the boundary one for boundary vertices; one fan per
    /// vertex (manifold); no two edges between the same vertices; finite positions; live counts.
    ///
    /// # Errors
    /// The first broken invariant, naming the element.
    pub fn validate(&self) -> Result<(), ValidationError> {
        let nh = self.he_next.len();
        let nv = self.v_halfedge.len();
        let nf = self.f_halfedge.len();
        if nh % 2 != 0
            || self.he_prev.len() != nh
            || self.he_vertex.len() != nh
            || self.he_face.len() != nh
        {
            return Err(ValidationError::Arrays {
                reason: "halfedge arrays differ in length or are odd",
            });
        }
        if self.positions.len() != nv {
            return Err(ValidationError::Arrays {
                reason: "positions and vertex halfedges differ in length",
            });
        }

        // Pass 1: per-halfedge local structure.
        let mut n_live_edges = 0usize;
        for e in 0..nh / 2 {
            let (a, b) = (
                self.he_next[2 * e] != INVALID,
                self.he_next[2 * e + 1] != INVALID,
            );
            if a != b {
                return Err(ValidationError::Edge {
                    edge: EdgeId(e as u32),
                    reason: "one halfedge live and the other dead",
                });
            }
            if a {
                n_live_edges += 1;
                if self.he_face[2 * e] == INVALID && self.he_face[2 * e + 1] == INVALID {
                    return Err(ValidationError::Edge {
                        edge: EdgeId(e as u32),
                        reason: "no face on either side",
                    });
                }
            }
        }
        for h in 0..nh {
            if self.he_next[h] != INVALID {
                self.check_live_halfedge(h)?;
            }
        }
        let mut n_live_faces = 0usize;
        for f in 0..nf {
            let h = self.f_halfedge[f];
            if h == INVALID {
                continue;
            }
            n_live_faces += 1;
            self.check_face_halfedge(f as u32)?;
        }

        // Pass 2: vertices. Count outgoing (and outgoing boundary) halfedges, then check the
        // ccw rotation from the vertex halfedge sees them all: one fan.
        let mut out_count = vec![0u32; nv];
        let mut bnd_count = vec![0u8; nv];
        for h in 0..nh {
            if self.he_next[h] != INVALID {
                let t = self.he_vertex[h] as usize;
                out_count[t] += 1;
                if self.he_face[h] == INVALID {
                    bnd_count[t] = bnd_count[t].saturating_add(1);
                }
            }
        }
        let mut mark = vec![INVALID; nv];
        let mut n_live_vertices = 0usize;
        for v in 0..nv {
            let start = self.v_halfedge[v];
            let v_err = |reason| ValidationError::Vertex {
                vertex: VertexId(v as u32),
                reason,
            };
            if start == INVALID {
                if out_count[v] != 0 {
                    return Err(v_err("dead vertex is the tail of a live halfedge"));
                }
                continue;
            }
            n_live_vertices += 1;
            if !self.positions[v].is_finite() {
                return Err(v_err("position is not finite"));
            }
            if !self.h_live(start) || self.he_vertex[start as usize] as usize != v {
                return Err(v_err("vertex halfedge is dead or not outgoing"));
            }
            if bnd_count[v] > 1 {
                return Err(v_err(
                    "several boundary loops pass through it (non-manifold)",
                ));
            }
            if bnd_count[v] == 1 && self.he_face[start as usize] != INVALID {
                return Err(v_err(
                    "boundary vertex whose halfedge is not the boundary one",
                ));
            }
            let mut h = start;
            let mut count = 0u32;
            loop {
                let head = self.he_vertex[h as usize ^ 1];
                if mark[head as usize] == v as u32 {
                    return Err(ValidationError::DuplicateEdge {
                        a: VertexId(v as u32),
                        b: VertexId(head),
                    });
                }
                mark[head as usize] = v as u32;
                count += 1;
                h = self.he_prev[h as usize] ^ 1;
                if h == start || count > out_count[v] {
                    break;
                }
            }
            if count != out_count[v] {
                return Err(v_err(
                    "faces around it form more than one fan (non-manifold)",
                ));
            }
        }

        for (what, stored, counted) in [
            ("vertices", self.n_vertices, n_live_vertices),
            ("edges", self.n_edges, n_live_edges),
            ("faces", self.n_faces, n_live_faces),
        ] {
            if stored != counted {
                return Err(ValidationError::Count {
                    what,
                    stored,
                    counted,
                });
            }
        }
        Ok(())
    }

    /// Whether `v` is a live vertex id.
    fn v_live(&self, v: u32) -> bool {
        (v as usize) < self.v_halfedge.len() && self.v_halfedge[v as usize] != INVALID
    }

    /// Whether `h` is a live halfedge id.
    fn h_live(&self, h: u32) -> bool {
        (h as usize) < self.he_next.len() && self.he_next[h as usize] != INVALID
    }

    /// The local structure of the live halfedge `h`: `next`/`prev` live and inverse, its
    /// tail live and not its head, `next` starting at its head; a face's halfedge live in a
    /// 3-cycle of its own face, whose halfedge lies in it; a boundary halfedge followed by a
    /// boundary halfedge.
    fn check_live_halfedge(&self, h: usize) -> Result<(), ValidationError> {
        let he_err = |reason| ValidationError::Halfedge {
            halfedge: HalfedgeId(h as u32),
            reason,
        };
        let (n, p) = (self.he_next[h], self.he_prev[h]);
        if !self.h_live(n) || !self.h_live(p) {
            return Err(he_err("next or prev is dead or out of range"));
        }
        if self.he_prev[n as usize] as usize != h || self.he_next[p as usize] as usize != h {
            return Err(he_err("next and prev are not inverse"));
        }
        let (t, hd) = (self.he_vertex[h], self.he_vertex[h ^ 1]);
        if !self.v_live(t) {
            return Err(he_err("tail vertex is dead or out of range"));
        }
        if t == hd {
            return Err(he_err("tail equals head"));
        }
        if self.he_vertex[n as usize] != hd {
            return Err(he_err("next does not start at this halfedge's head"));
        }
        let f = self.he_face[h];
        if f != INVALID {
            if f as usize >= self.f_halfedge.len() || self.f_halfedge[f as usize] == INVALID {
                return Err(he_err("face is dead or out of range"));
            }
            self.check_face_halfedge(f)?;
            if self.he_face[n as usize] != f {
                return Err(he_err("next lies in another face"));
            }
            if self.he_next[n as usize] != p || n as usize == h {
                return Err(he_err("face is not a triangle"));
            }
        } else if self.he_face[n as usize] != INVALID {
            return Err(he_err("boundary halfedge followed by a face halfedge"));
        }
        Ok(())
    }

    /// The halfedges of the live `faces` and their twins, checked as in [`Mesh::validate`].
    #[cfg(debug_assertions)]
    pub(crate) fn check_faces(&self, faces: &[FaceId]) -> Result<(), ValidationError> {
        for &f in faces {
            if f.index() >= self.f_halfedge.len() {
                return Err(ValidationError::Face {
                    face: f,
                    reason: "out of range",
                });
            }
            self.check_face_halfedge(f.0)?;
            let h = self.f_halfedge[f.index()];
            let (n, p) = (self.he_next[h as usize], self.he_prev[h as usize]);
            for x in [h, n, p] {
                self.check_edge_halves(x)?;
            }
        }
        Ok(())
    }

    /// Face `f`'s halfedge is live and lies in `f`.
    fn check_face_halfedge(&self, f: u32) -> Result<(), ValidationError> {
        let h = self.f_halfedge[f as usize];
        if self.h_live(h) && self.he_face[h as usize] == f {
            Ok(())
        } else {
            Err(ValidationError::Face {
                face: FaceId(f),
                reason: "its halfedge is dead or lies in another face",
            })
        }
    }

    /// Both halfedges of `h`'s edge live, each with the structure of
    /// [`Mesh::check_live_halfedge`].
    fn check_edge_halves(&self, h: u32) -> Result<(), ValidationError> {
        for x in [h, h ^ 1] {
            if !self.h_live(x) {
                return Err(ValidationError::Edge {
                    edge: EdgeId(h / 2),
                    reason: "one halfedge live and the other dead",
                });
            }
            self.check_live_halfedge(x as usize)?;
        }
        Ok(())
    }

    /// The checks of [`Mesh::validate`] that an edit at `vertices` can break, in
    /// O(sum of their valences, times log valence): each vertex live with a finite position;
    /// its halfedge outgoing, and the boundary one if it has one; its rotation a closed fan of
    /// live halfedges (both directions checked as in `validate`) with at most one boundary
    /// halfedge, each edge with a face, and no two edges to the same neighbour. Run after
    /// every edit in debug builds (it is what makes those checks affordable on large meshes).
    /// Not seen from there: a second fan at one of the vertices, anything elsewhere, the
    /// live counts; [`Mesh::validate`] checks those.
    ///
    /// # Errors
    /// The first broken invariant, naming the element.
    pub fn validate_around(&self, vertices: &[VertexId]) -> Result<(), ValidationError> {
        self.check_rotations(vertices, usize::MAX)
    }

    /// [`Mesh::validate_around`] walking at most `walk` outgoing halfedges of each vertex
    /// (from its own halfedge): what it sees is checked the same way, but a longer rotation is
    /// not followed round to its start. The debug builds' edit checks use it, so that an edit
    /// next to a vertex of valence 10 000 (a CAD fan's apex) does not cost a walk around it.
    pub(crate) fn check_rotations(
        &self,
        vertices: &[VertexId],
        walk: usize,
    ) -> Result<(), ValidationError> {
        let mut heads: Vec<u32> = Vec::new();
        for &v in vertices {
            let v_err = |reason| ValidationError::Vertex { vertex: v, reason };
            if !self.v_live(v.0) {
                return Err(v_err("not live"));
            }
            if !self.positions[v.index()].is_finite() {
                return Err(v_err("position is not finite"));
            }
            let start = self.v_halfedge[v.index()];
            if !self.h_live(start) || self.he_vertex[start as usize] != v.0 {
                return Err(v_err("vertex halfedge is dead or not outgoing"));
            }
            heads.clear();
            let (mut h, mut boundaries) = (start, 0usize);
            loop {
                self.check_edge_halves(h)?;
                if self.he_vertex[h as usize] != v.0 {
                    return Err(v_err("its rotation leaves the vertex"));
                }
                if self.he_face[h as usize] == INVALID {
                    if self.he_face[h as usize ^ 1] == INVALID {
                        return Err(ValidationError::Edge {
                            edge: EdgeId(h / 2),
                            reason: "no face on either side",
                        });
                    }
                    boundaries += 1;
                }
                heads.push(self.he_vertex[h as usize ^ 1]);
                if heads.len() > self.he_next.len() {
                    return Err(v_err("its rotation does not close"));
                }
                h = self.he_prev[h as usize] ^ 1;
                if h == start || heads.len() >= walk {
                    break;
                }
            }
            if boundaries > 1 {
                return Err(v_err(
                    "several boundary loops pass through it (non-manifold)",
                ));
            }
            if boundaries == 1 && self.he_face[start as usize] != INVALID {
                return Err(v_err(
                    "boundary vertex whose halfedge is not the boundary one",
                ));
            }
            heads.sort_unstable();
            if let Some(w) = heads.windows(2).find(|w| w[0] == w[1]) {
                return Err(ValidationError::DuplicateEdge {
                    a: v,
                    b: VertexId(w[0]),
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    //! The validator's own bad-input tests: corrupt one field at a time and check it is named.
    use super::super::ids::INVALID;
    use super::super::{HalfedgeId, Mesh, ValidationError, VertexId};
    use crate::IndexedMesh;

    fn octahedron() -> Mesh {
        let positions = vec![
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ];
        let triangles = vec![
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        match Mesh::from_indexed(&IndexedMesh {
            positions,
            triangles,
        }) {
            Ok(m) => m,
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn clean_mesh_validates() {
        assert_eq!(octahedron().validate(), Ok(()));
    }

    #[test]
    fn corruptions_are_named() {
        let mut m = octahedron();
        m.he_prev[3] = m.he_prev[4];
        assert!(matches!(
            m.validate(),
            Err(ValidationError::Halfedge { .. })
        ));

        let mut m = octahedron();
        m.he_vertex[5] = INVALID;
        assert!(matches!(
            m.validate(),
            Err(ValidationError::Halfedge {
                halfedge: HalfedgeId(4 | 5),
                ..
            })
        ));

        let mut m = octahedron();
        m.he_face[0] = INVALID;
        assert!(m.validate().is_err());

        let mut m = octahedron();
        m.positions[2].y = f64::INFINITY;
        assert_eq!(
            m.validate(),
            Err(ValidationError::Vertex {
                vertex: VertexId(2),
                reason: "position is not finite"
            })
        );

        let mut m = octahedron();
        // vertex 1's halfedge made an incoming one
        m.v_halfedge[1] ^= 1;
        assert!(matches!(
            m.validate(),
            Err(ValidationError::Vertex {
                vertex: VertexId(1),
                ..
            })
        ));

        let mut m = octahedron();
        m.n_faces += 1;
        assert!(matches!(
            m.validate(),
            Err(ValidationError::Count { what: "faces", .. })
        ));

        let mut m = octahedron();
        m.f_halfedge[3] = m.f_halfedge[4];
        assert!(matches!(m.validate(), Err(ValidationError::Face { .. })));

        let mut m = octahedron();
        m.he_next.push(0);
        assert!(matches!(m.validate(), Err(ValidationError::Arrays { .. })));

        // a dead vertex still used as a tail
        let mut m = octahedron();
        m.v_halfedge[0] = INVALID;
        assert!(m.validate().is_err());
    }

    #[test]
    fn the_local_check_finds_the_corruptions_at_its_vertices() {
        let all: Vec<VertexId> = (0..6).map(VertexId).collect();
        assert_eq!(octahedron().validate_around(&all), Ok(()));
        let corruptions: [fn(&mut Mesh); 6] = [
            |m| m.he_prev[3] = m.he_prev[4],
            |m| m.he_vertex[5] = INVALID,
            |m| m.he_face[0] = INVALID,
            |m| m.positions[2].y = f64::INFINITY,
            |m| m.v_halfedge[1] ^= 1,
            |m| m.f_halfedge[3] = m.f_halfedge[4],
        ];
        for (i, corrupt) in corruptions.iter().enumerate() {
            let mut m = octahedron();
            corrupt(&mut m);
            let (global, local) = (m.validate(), m.validate_around(&all));
            assert!(
                global.is_err() && local.is_err(),
                "corruption {i}: {local:?}"
            );
        }
        // Only its own neighbourhood: vertex 2's position is not vertex 0's business.
        let mut m = octahedron();
        m.positions[2].y = f64::INFINITY;
        assert_eq!(m.validate_around(&[VertexId(0)]), Ok(()));
        assert!(m.validate_around(&[VertexId(2)]).is_err());
    }

    #[cfg(debug_assertions)]
    #[test]
    #[should_panic(expected = "flip broke the mesh: face 3")]
    fn an_edit_that_breaks_its_faces_panics_in_debug_builds() {
        let mut m = octahedron();
        m.f_halfedge[3] = m.f_halfedge[4];
        let euler = m.euler_characteristic();
        m.debug_check_edit("flip", &[VertexId(0)], &[super::super::FaceId(3)], euler);
    }

    #[cfg(debug_assertions)]
    #[test]
    #[should_panic(expected = "split changed the Euler characteristic")]
    fn an_edit_that_changes_the_euler_characteristic_panics_in_debug_builds() {
        let m = octahedron();
        let euler = m.euler_characteristic();
        m.debug_check_edit("split", &[VertexId(0)], &[], euler + 1);
    }

    #[test]
    fn boundary_vertex_must_point_at_boundary_halfedge() {
        let mut m = match Mesh::from_indexed(&IndexedMesh {
            positions: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]],
            triangles: vec![[0, 1, 3], [0, 3, 2]],
        }) {
            Ok(m) => m,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(m.validate(), Ok(()));
        let v = VertexId(0);
        let interior = m
            .outgoing_halfedges(v)
            .find(|&h| !m.is_boundary_halfedge(h));
        let Some(interior) = interior else {
            panic!("no interior halfedge")
        };
        m.v_halfedge[0] = interior.0;
        assert_eq!(
            m.validate(),
            Err(ValidationError::Vertex {
                vertex: v,
                reason: "boundary vertex whose halfedge is not the boundary one"
            })
        );
    }
}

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
        let he_err = |h: usize, reason| ValidationError::Halfedge {
            halfedge: HalfedgeId(h as u32),
            reason,
        };
        let v_live = |v: u32| (v as usize) < nv && self.v_halfedge[v as usize] != INVALID;
        let h_live = |h: u32| (h as usize) < nh && self.he_next[h as usize] != INVALID;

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
            let n = self.he_next[h];
            if n == INVALID {
                continue;
            }
            let p = self.he_prev[h];
            if !h_live(n) || !h_live(p) {
                return Err(he_err(h, "next or prev is dead or out of range"));
            }
            if self.he_prev[n as usize] as usize != h || self.he_next[p as usize] as usize != h {
                return Err(he_err(h, "next and prev are not inverse"));
            }
            let (t, hd) = (self.he_vertex[h], self.he_vertex[h ^ 1]);
            if !v_live(t) {
                return Err(he_err(h, "tail vertex is dead or out of range"));
            }
            if t == hd {
                return Err(he_err(h, "tail equals head"));
            }
            if self.he_vertex[n as usize] != hd {
                return Err(he_err(h, "next does not start at this halfedge's head"));
            }
            let f = self.he_face[h];
            if f != INVALID {
                if f as usize >= nf || self.f_halfedge[f as usize] == INVALID {
                    return Err(he_err(h, "face is dead or out of range"));
                }
                if self.he_face[n as usize] != f {
                    return Err(he_err(h, "next lies in another face"));
                }
                if self.he_next[n as usize] != p || n as usize == h {
                    return Err(he_err(h, "face is not a triangle"));
                }
            } else if self.he_face[n as usize] != INVALID {
                return Err(he_err(h, "boundary halfedge followed by a face halfedge"));
            }
        }
        let mut n_live_faces = 0usize;
        for f in 0..nf {
            let h = self.f_halfedge[f];
            if h == INVALID {
                continue;
            }
            n_live_faces += 1;
            if !h_live(h) || self.he_face[h as usize] as usize != f {
                return Err(ValidationError::Face {
                    face: FaceId(f as u32),
                    reason: "its halfedge is dead or lies in another face",
                });
            }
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
            if !h_live(start) || self.he_vertex[start as usize] as usize != v {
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

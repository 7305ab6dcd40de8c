//! Removing tombstones.

use super::ids::INVALID;
use super::{EdgeId, FaceId, Mesh, VertexId};

/// Old id -> new id maps returned by [`Mesh::compact`]; `None` for deleted elements. Indexed by
/// the old id (lengths are the old capacities). Halfedge `2e + s` maps to `2 * edges[e] + s`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CompactMaps {
    /// Old vertex id -> new vertex id.
    pub vertices: Vec<Option<VertexId>>,
    /// Old edge id -> new edge id.
    pub edges: Vec<Option<EdgeId>>,
    /// Old face id -> new face id.
    pub faces: Vec<Option<FaceId>>,
}

fn renumber(live: impl Iterator<Item = bool>) -> (Vec<u32>, u32) {
    let mut next = 0u32;
    let map = live
        .map(|l| {
            if l {
                next += 1;
                next - 1
            } else {
                INVALID
            }
        })
        .collect();
    (map, next)
}

impl Mesh {
    /// Removes deleted elements, renumbering the live ones in their current order (so relative
    /// order is kept and a mesh without tombstones is unchanged). Halfedges keep their side.
    ///
    /// # Performance
    /// O(V + H), allocating the new arrays once.
    pub fn compact(&mut self) -> CompactMaps {
        let (vmap, nv) = renumber(self.v_halfedge.iter().map(|&h| h != INVALID));
        let (fmap, nf) = renumber(self.f_halfedge.iter().map(|&h| h != INVALID));
        let (emap, ne) = renumber(self.he_next.chunks(2).map(|c| c[0] != INVALID));
        let hmap = |h: u32| -> u32 {
            if h == INVALID {
                INVALID
            } else {
                2 * emap[h as usize / 2] + (h & 1)
            }
        };
        let fmap_of = |f: u32| {
            if f == INVALID {
                INVALID
            } else {
                fmap[f as usize]
            }
        };

        let nh = 2 * ne as usize;
        let mut he_next = vec![INVALID; nh];
        let mut he_prev = vec![INVALID; nh];
        let mut he_vertex = vec![INVALID; nh];
        let mut he_face = vec![INVALID; nh];
        for h in 0..self.he_next.len() {
            if self.he_next[h] == INVALID {
                continue;
            }
            let n = hmap(h as u32) as usize;
            he_next[n] = hmap(self.he_next[h]);
            he_prev[n] = hmap(self.he_prev[h]);
            he_vertex[n] = vmap[self.he_vertex[h] as usize];
            he_face[n] = fmap_of(self.he_face[h]);
        }
        let mut v_halfedge = Vec::with_capacity(nv as usize);
        let mut positions = Vec::with_capacity(nv as usize);
        for v in 0..self.v_halfedge.len() {
            if self.v_halfedge[v] != INVALID {
                v_halfedge.push(hmap(self.v_halfedge[v]));
                positions.push(self.positions[v]);
            }
        }
        let f_halfedge: Vec<u32> = self
            .f_halfedge
            .iter()
            .filter(|&&h| h != INVALID)
            .map(|&h| hmap(h))
            .collect();
        debug_assert_eq!(f_halfedge.len(), nf as usize);

        self.he_next = he_next;
        self.he_prev = he_prev;
        self.he_vertex = he_vertex;
        self.he_face = he_face;
        self.v_halfedge = v_halfedge;
        self.positions = positions;
        self.f_halfedge = f_halfedge;

        let opt = |x: u32| (x != INVALID).then_some(x);
        CompactMaps {
            vertices: vmap.iter().map(|&x| opt(x).map(VertexId)).collect(),
            edges: emap.iter().map(|&x| opt(x).map(EdgeId)).collect(),
            faces: fmap.iter().map(|&x| opt(x).map(FaceId)).collect(),
        }
    }
}

//! Edge adjacency from sorted keys and the union-find passes behind the topological counts.
//!
//! No halfedge mesh is involved, on purpose: these counts are an independent cross-check of
//! `mesh::Mesh`. Every face corner `3f + k` contributes the edge from `t[k]` to `t[(k + 1) % 3]`,
//! keyed by its sorted endpoints; sorting the keys (rayon `par_sort_unstable`) makes every
//! undirected edge one run of equal keys, whose length is its number of faces.

use rayon::prelude::*;

/// One face corner's edge: `(min << 32 | max, 3f + k)`.
pub(crate) type EdgeEntry = (u64, u64);

/// The sorted corner edges and where each undirected edge's run starts.
pub(crate) struct EdgeTable {
    /// Sorted by key, then by corner: deterministic.
    pub entries: Vec<EdgeEntry>,
    /// `entries[starts[e]..starts[e + 1]]` is edge `e`; one past the last run at the end.
    pub starts: Vec<usize>,
}

impl EdgeTable {
    /// Builds the table over the triangles for which `valid(f)` holds.
    pub fn new(triangles: &[[u32; 3]], valid: &[bool]) -> Self {
        let mut entries: Vec<EdgeEntry> = triangles
            .par_iter()
            .zip(valid.par_iter())
            .enumerate()
            .flat_map_iter(|(f, (t, &ok))| {
                (0..3usize).filter(move |_| ok).map(move |k| {
                    let (u, v) = (t[k], t[(k + 1) % 3]);
                    let key = (u64::from(u.min(v)) << 32) | u64::from(u.max(v));
                    (key, 3 * f as u64 + k as u64)
                })
            })
            .collect();
        entries.par_sort_unstable();
        let mut starts: Vec<usize> = (0..entries.len())
            .into_par_iter()
            .filter(|&i| i == 0 || entries[i].0 != entries[i - 1].0)
            .collect();
        starts.push(entries.len());
        Self { entries, starts }
    }

    /// The number of undirected edges.
    pub fn len(&self) -> usize {
        self.starts.len() - 1
    }

    /// The corner entries of edge `e`.
    #[inline]
    pub fn run(&self, e: usize) -> &[EdgeEntry] {
        &self.entries[self.starts[e]..self.starts[e + 1]]
    }
}

/// The endpoints `(min, max)` of an edge key.
#[inline]
pub(crate) fn endpoints(key: u64) -> (u32, u32) {
    ((key >> 32) as u32, key as u32)
}

/// Union-find over `0..n` with path halving and union by index (the smaller root wins, so the
/// result does not depend on the order of the unions).
pub(crate) struct UnionFind {
    parent: Vec<u32>,
}

impl UnionFind {
    pub fn new(n: usize) -> Self {
        Self {
            parent: (0..n as u32).collect(),
        }
    }

    #[inline]
    pub fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let grand = self.parent[self.parent[x as usize] as usize];
            self.parent[x as usize] = grand;
            x = grand;
        }
        x
    }

    #[inline]
    pub fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = (ra.min(rb), ra.max(rb));
            self.parent[hi as usize] = lo;
        }
    }
}

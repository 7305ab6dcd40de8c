//! Edge adjacency from sorted keys and the union-find passes behind the topological counts.
//!
//! No halfedge mesh is involved, on purpose: these counts are an independent cross-check of
//! `mesh::Mesh`. Every face corner `3f + k` contributes the edge from `t[k]` to `t[(k + 1) % 3]`,
//! keyed by its sorted endpoints; sorting the keys makes every undirected edge one run of equal
//! keys, whose length is its number of faces. The sort is a counting sort on the smaller
//! endpoint (O(n), two sequential passes) followed by a sort of each vertex's short bucket, in
//! parallel over vertex ranges: 3-4x faster than `par_sort_unstable` of the 3F entries, with the
//! same, fully deterministic, order.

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
    /// Builds the table over the triangles for which `valid[f]` holds; every index of a valid
    /// triangle is below `n_vertices`.
    pub fn new(triangles: &[[u32; 3]], valid: &[bool], n_vertices: usize) -> Self {
        let key = |t: &[u32; 3], k: usize| {
            let (u, v) = (t[k], t[(k + 1) % 3]);
            (u64::from(u.min(v)) << 32) | u64::from(u.max(v))
        };
        // Counting sort by the smaller endpoint.
        let mut offsets = vec![0usize; n_vertices + 1];
        for (t, _) in triangles.iter().zip(valid).filter(|(_, &ok)| ok) {
            for k in 0..3 {
                offsets[(key(t, k) >> 32) as usize + 1] += 1;
            }
        }
        for v in 0..n_vertices {
            offsets[v + 1] += offsets[v];
        }
        let mut entries: Vec<EdgeEntry> = vec![(0, 0); offsets[n_vertices]];
        let mut next = offsets.clone();
        for (f, (t, _)) in triangles
            .iter()
            .zip(valid)
            .enumerate()
            .filter(|(_, (_, &ok))| ok)
        {
            for k in 0..3 {
                let e = key(t, k);
                let slot = &mut next[(e >> 32) as usize];
                entries[*slot] = (e, 3 * f as u64 + k as u64);
                *slot += 1;
            }
        }
        // Sort each bucket, in parallel over ranges of vertices.
        const VERTICES_PER_TASK: usize = 1 << 14;
        let mut pieces: Vec<&mut [EdgeEntry]> = Vec::new();
        let mut rest: &mut [EdgeEntry] = &mut entries;
        let mut v0 = 0usize;
        while v0 < n_vertices {
            let v1 = (v0 + VERTICES_PER_TASK).min(n_vertices);
            let (piece, tail) = rest.split_at_mut(offsets[v1] - offsets[v0]);
            pieces.push(piece);
            rest = tail;
            v0 = v1;
        }
        pieces.into_par_iter().enumerate().for_each(|(i, piece)| {
            let v0 = i * VERTICES_PER_TASK;
            let v1 = (v0 + VERTICES_PER_TASK).min(n_vertices);
            let base = offsets[v0];
            for v in v0..v1 {
                let bucket = &mut piece[offsets[v] - base..offsets[v + 1] - base];
                if bucket.len() > 1 {
                    bucket.sort_unstable();
                }
            }
        });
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

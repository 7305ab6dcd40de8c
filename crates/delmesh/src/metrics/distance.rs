//! Exact point-to-surface distance through a bounding volume hierarchy over the triangles.
//!
//! # Why hand-written and not parry3d-f64
//!
//! parry3d-f64 0.31 was evaluated first, in a scratch crate on this 2-core machine: its
//! `TriMesh` builds a BVH and projects points exactly, and it handles collinear triangles (it
//! projects them on their longest edge). On the same 1M-triangle height field and the same one
//! million points 0.001 above it (`time_height_field_queries` in `tests/metrics_timing.rs`),
//! parry's `distance_to_local_point` and [`SurfaceDistance::distance`] gave the same sum of
//! distances to the last digit, in 4.2 s for parry and 3.1 s here (rayon, both on a loaded
//! machine); builds took 0.58 s and 0.35 s. So speed did not decide; weight did. parry brings
//! about thirty crates (simba, wide, glamx with a second glam version, spade, rstar, ...)
//! and 70 s to a cold release build for the one query we need, while the hierarchy below is
//! about 250 lines that we control: query hints for coherent streams, thread-count-independent
//! results, and a sliver-robust triangle test that our own tests pin down.
//!
//! The hierarchy: a median split on the longest axis of the centroids (balanced, so the node
//! layout is known in advance and both halves build in parallel, in place; a large node made
//! mostly of slivers is split along their principal direction, see [`build`]), leaves of at
//! most [`LEAF_SIZE`] triangles, and a pruned depth-first nearest query that visits the nearer
//! child first. The per-triangle test is [`geom::closest_point_on_triangle`] (Ericson's region
//! method; slivers and degenerate triangles go through the plane projection or their edges),
//! skipped for a triangle whose own box is beyond the best distance by more than the rounding
//! of that test could make up ([`cull_margin`]; [`LEAF_SIZE`] triangles share a leaf box, and
//! near the surface most of them are farther than the nearest one).
//!
//! Thin nodes also carry an oriented box (its axes: the triangles' normal and their principal
//! direction in that plane), and a node's distance is the larger of its two boxes'. A CAD
//! exporter tessellates a disk as one fan of thousands of slivers from one vertex: the
//! axis-aligned box of a diagonal spoke covers a quarter of the disk, so a query on the disk
//! entered thousands of leaves (125 us per query on a 100k-face `cad-cylinder`, against under
//! 1 us on a sphere), while a wedge of spokes has an oriented box as thin as itself (9 us; the
//! points near the fan's apex, where every spoke passes, stay expensive). A node is thin when
//! its axis-aligned box is [`THIN_RATIO`] times the area of its triangles and they are nearly
//! coplanar. Meshes without thin nodes (the organic shared meshes, icospheres and tori) search
//! exactly as before, ties included; with them the answers are the same exact distances, and
//! only a tie between triangles may go the other way. Splitting long triangles into pieces was
//! the other way out, but a fan needs pieces as thin as its spokes are close: thousands each.
//!
//! [`geom::closest_point_on_triangle`]: crate::geom::closest_point_on_triangle

use crate::geom::{closest_point_on_triangle, v3, DVec3};
use crate::IndexedMesh;
use rayon::prelude::*;

/// The most triangles in a leaf.
pub const LEAF_SIZE: usize = 4;

/// Subtrees smaller than this are built serially.
const PARALLEL_CUTOFF: usize = 1 << 14;

/// Triangles per task of the build's per-triangle passes.
const PASS_CHUNK: usize = 1 << 12;

#[derive(Clone, Copy, Debug)]
struct Node {
    min: DVec3,
    max: DVec3,
    /// Leaf: the first triangle slot. Internal: the index of the right child (the left child
    /// follows its parent).
    first: u32,
    /// Leaf: the number of triangles, 1..=LEAF_SIZE. Internal: 0.
    count: u32,
}

impl Node {
    const EMPTY: Node = Node {
        min: DVec3::ZERO,
        max: DVec3::ZERO,
        first: 0,
        count: 0,
    };

    /// The squared distance from `p` to this node's box; 0 inside.
    #[inline]
    fn distance_squared(&self, p: DVec3) -> f64 {
        let d = (self.min - p).max(p - self.max).max(DVec3::ZERO);
        d.length_squared()
    }
}

/// A surface prepared for exact closest-point queries: build once, query from many threads.
///
/// Triangle rows that [`compute`](super::compute) counts as invalid (an index out of range or
/// repeated) and triangles with a non-finite corner are left out; geometrically degenerate
/// triangles (distinct vertices at collinear or equal positions) stay in, since they are part
/// of the surface.
///
/// # Performance
/// Building is O(n log n) and parallel (rayon): about half a second for one million triangles
/// on two busy cores. A query costs O(log n) for points near the surface, under a microsecond
/// at one million triangles; it stays exact, but slows down, for points far from it. In a leaf,
/// a triangle whose own bounding box is farther than the best distance so far (by more than a
/// rounding margin) is skipped without the closest-point test: it could not be taken, so the
/// answer is unchanged, but near the surface the tests per query fall from 6-9 to 2-4.
///
/// # Example
/// ```
/// use delmesh::{metrics::SurfaceDistance, IndexedMesh, geom::DVec3};
/// let square = IndexedMesh {
///     positions: vec![[0., 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]],
///     triangles: vec![[0, 1, 2], [0, 2, 3]],
/// };
/// let surface = SurfaceDistance::new(&square);
/// assert_eq!(surface.distance(DVec3::new(0.5, 0.5, 2.0)), 2.0);
/// let (q, d, _) = surface.closest_point(DVec3::new(2.0, 0.5, 0.0)).expect("not empty");
/// assert_eq!((q, d), (DVec3::new(1.0, 0.5, 0.0), 1.0));
/// ```
#[derive(Clone, Debug)]
pub struct SurfaceDistance {
    nodes: Vec<Node>,
    /// Triangle corners in leaf order.
    corners: Vec<[DVec3; 3]>,
    /// The mesh's index of the triangle in each slot.
    ids: Vec<u32>,
    /// Per slot, the margin of the box cull (see [`cull_margin`]); infinite: never culled.
    margin: Vec<f64>,
    /// Per node, its parent (`u32::MAX` for the root), for the searches that start at a leaf
    /// ([`SurfaceDistance::closest_point_near`]).
    parent: Vec<u32>,
    /// Per node, the slots of its subtree (`start..end`): its place in the search order.
    span: Vec<[u32; 2]>,
    /// Per slot, its leaf.
    leaf_of: Vec<u32>,
    /// Per mesh triangle index, its slot (`u32::MAX`: left out).
    slot_of: Vec<u32>,
    /// Per node, its oriented box in `oriented` (`u32::MAX`: none); empty when no node has one.
    oriented_of: Vec<u32>,
    /// The oriented boxes of the thin nodes ([`thin_nodes`]).
    oriented: Vec<OrientedBox>,
}

/// The number of nodes of the tree over `n >= 1` triangles.
fn node_count(n: usize) -> usize {
    if n <= LEAF_SIZE {
        1
    } else {
        1 + node_count(n / 2) + node_count(n - n / 2)
    }
}

impl SurfaceDistance {
    /// Builds the hierarchy over the mesh's triangles.
    ///
    /// The per-triangle passes run in parallel (the recursive split too, above
    /// [`PARALLEL_CUTOFF`]): on the 1M-face sphere they were most of the build, and the input's
    /// hierarchy is built while nothing else runs. Every pass is a map in triangle or slot order,
    /// so the hierarchy does not depend on the thread count.
    pub fn new(mesh: &IndexedMesh) -> Self {
        let n_vertices = mesh.positions.len();
        let (ids, corners): (Vec<u32>, Vec<[DVec3; 3]>) = mesh
            .triangles
            .par_iter()
            .enumerate()
            .with_min_len(PASS_CHUNK)
            .filter_map(|(f, t)| {
                if !super::is_valid_triangle(t, n_vertices) {
                    return None;
                }
                let c = t.map(|i| v3(mesh.positions[i as usize]));
                c.iter().all(|p| p.is_finite()).then_some((f as u32, c))
            })
            .unzip();
        if corners.is_empty() {
            return Self {
                nodes: Vec::new(),
                corners,
                ids,
                margin: Vec::new(),
                parent: Vec::new(),
                span: Vec::new(),
                leaf_of: Vec::new(),
                slot_of: vec![u32::MAX; mesh.triangles.len()],
                oriented_of: Vec::new(),
                oriented: Vec::new(),
            };
        }
        let (centroids, sliver): (Vec<DVec3>, Vec<bool>) = corners
            .par_iter()
            .with_min_len(PASS_CHUNK)
            .map(|&c| ((c[0] + c[1] + c[2]) / 3.0, is_sliver(c)))
            .unzip();
        let mut order: Vec<u32> = (0..corners.len() as u32).collect();
        let mut nodes = vec![Node::EMPTY; node_count(order.len())];
        let input = BuildInput {
            centroids: &centroids,
            corners: &corners,
            sliver: &sliver,
        };
        build(&mut nodes, 0, &mut order, 0, &input);
        let (corners, ids): (Vec<[DVec3; 3]>, Vec<u32>) = order
            .par_iter()
            .with_min_len(PASS_CHUNK)
            .map(|&i| (corners[i as usize], ids[i as usize]))
            .unzip();
        let margin = corners
            .par_iter()
            .with_min_len(PASS_CHUNK)
            .map(|&c| cull_margin(c))
            .collect();
        // Children come after their parent (the left one right after it), so one backward
        // pass gives every subtree's slots and one forward pass the parents.
        let mut span = vec![[0u32; 2]; nodes.len()];
        let mut parent = vec![u32::MAX; nodes.len()];
        let mut leaf_of = vec![0u32; corners.len()];
        for (n, nd) in nodes.iter().enumerate().rev() {
            span[n] = if nd.count > 0 {
                leaf_of[nd.first as usize..(nd.first + nd.count) as usize].fill(n as u32);
                [nd.first, nd.first + nd.count]
            } else {
                [span[n + 1][0], span[nd.first as usize][1]]
            };
        }
        for (n, nd) in nodes.iter().enumerate() {
            if nd.count == 0 {
                parent[n + 1] = n as u32;
                parent[nd.first as usize] = n as u32;
            }
        }
        let mut slot_of = vec![u32::MAX; mesh.triangles.len()];
        for (slot, &id) in ids.iter().enumerate() {
            slot_of[id as usize] = slot as u32;
        }
        let (oriented_of, oriented) = thin_nodes(&nodes, &span, &corners);
        Self {
            nodes,
            corners,
            ids,
            margin,
            parent,
            span,
            leaf_of,
            slot_of,
            oriented_of,
            oriented,
        }
    }

    /// How many nodes carry an oriented box besides their axis-aligned one (nodes much larger
    /// than their nearly coplanar triangles): none on a mesh of well-spread triangles, many on
    /// a CAD fan.
    pub fn oriented_boxes(&self) -> usize {
        self.oriented.len()
    }

    /// A lower bound on the squared distance from `p` to anything in node `n`: its box's
    /// distance, raised by its oriented box's where it has one. Every search, and
    /// [`reached_before`](Self::reached_before)'s order, goes through this one function.
    #[inline]
    fn bound_d2(&self, n: usize, p: DVec3) -> f64 {
        let d2 = self.nodes[n].distance_squared(p);
        if self.oriented_of.is_empty() {
            return d2;
        }
        match self.oriented_of[n] {
            u32::MAX => d2,
            k => d2.max(self.oriented[k as usize].distance_squared(p)),
        }
    }

    /// The number of triangles in the hierarchy.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether there is no triangle to measure against.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// The distance from `p` to the surface; infinite when the surface is empty.
    #[inline]
    pub fn distance(&self, p: DVec3) -> f64 {
        self.closest_point(p).map_or(f64::INFINITY, |(_, d, _)| d)
    }

    /// The closest point of the surface to `p`, its distance, and the mesh index of the
    /// triangle it lies on (on ties, the same one every time); `None` when the surface is
    /// empty or `p` is not finite.
    pub fn closest_point(&self, p: DVec3) -> Option<(DVec3, f64, u32)> {
        self.nearest(p)
            .map(|(q, d2, slot)| (q, d2.sqrt(), self.ids[slot]))
    }

    /// The distance from `p` to the mesh's triangle `tri`, by the same point-triangle test as
    /// the queries (so it equals their distance when `tri` is their answer); `None` when `tri`
    /// is not in the hierarchy (out of range, or left out).
    pub fn triangle_distance(&self, p: DVec3, tri: u32) -> Option<f64> {
        let [a, b, c] = self.triangle_corners(tri)?;
        Some(
            (closest_point_on_triangle(p, a, b, c) - p)
                .length_squared()
                .sqrt(),
        )
    }

    /// The corners of the mesh's triangle `tri` as the hierarchy holds them; `None` when `tri`
    /// is not in it.
    pub fn triangle_corners(&self, tri: u32) -> Option<[DVec3; 3]> {
        let slot = *self.slot_of.get(tri as usize)?;
        self.corners.get(slot as usize).copied()
    }

    /// [`closest_point`](Self::closest_point) with a known upper bound on the distance (say,
    /// the distance to a triangle found by an earlier, nearby query): subtrees farther than
    /// `bound` are never entered. The answer is the same as `closest_point`'s, triangle included
    /// on ties, whenever the distance is at most `bound`; otherwise (a bound that was too small)
    /// it is `None`, and so for an empty surface or a non-finite `p`.
    ///
    /// # Performance
    /// A tight bound skips most of the descent and backtracking of a fresh query.
    pub fn closest_point_within(&self, p: DVec3, bound: f64) -> Option<(DVec3, f64, u32)> {
        if bound.is_nan() || bound < 0.0 {
            return None;
        }
        // A relative margin for the rounding of `bound` (a square root of a squared distance):
        // it must only ever be looser than the exact bound, never tighter.
        let b2 = bound * bound * (1.0 + 1e-9) + f64::MIN_POSITIVE;
        self.nearest_below(p, b2)
            .map(|(q, d2, slot)| (q, d2.sqrt(), self.ids[slot]))
    }

    /// [`closest_point`](Self::closest_point), searched outward from the leaf that holds the
    /// mesh's triangle `near` (say, the triangle an earlier, nearby query found) instead of
    /// down from the root: the same answer, the triangle on ties included. When `near` is not
    /// in the hierarchy (out of range, or left out), this is `closest_point(p)`.
    ///
    /// The search climbs from that leaf to the root and enters each sibling subtree whose box
    /// is not farther than the best so far; on an exact tie it keeps the triangle that
    /// [`closest_point`](Self::closest_point)'s depth-first order (nearer child first, slots
    /// in order within a leaf) reaches first, decided at the two triangles' lowest common
    /// node. So the result does not depend on `near`.
    ///
    /// # Performance
    /// A fresh query tests both children's boxes at every level on the way down; this one
    /// tests one sibling box per level on the way up, and near the start leaf the answer is
    /// usually found at once, so far siblings are skipped.
    pub fn closest_point_near(&self, p: DVec3, near: u32) -> Option<(DVec3, f64, u32)> {
        match self.slot_of.get(near as usize) {
            Some(&slot) if slot != u32::MAX => self
                .nearest_from(p, slot as usize)
                .map(|(q, d2, slot)| (q, d2.sqrt(), self.ids[slot])),
            _ => self.closest_point(p),
        }
    }

    /// Whether, for the query point `p`, the depth-first order of [`nearest`](Self::nearest)
    /// reaches slot `a` before slot `b` (`b == usize::MAX`: nothing yet, so `a` is first).
    fn reached_before(&self, p: DVec3, a: usize, b: usize) -> bool {
        if b == usize::MAX {
            return true;
        }
        let (la, lb) = (self.leaf_of[a] as usize, self.leaf_of[b] as usize);
        if la == lb {
            return a < b;
        }
        // The lowest common node: the first ancestor of `a`'s leaf whose slots hold `b`.
        let mut n = la;
        while !(self.span[n][0] as usize <= b && b < self.span[n][1] as usize) {
            n = self.parent[n] as usize;
        }
        let (l, r) = (n + 1, self.nodes[n].first as usize);
        let left_first = self.bound_d2(l, p) <= self.bound_d2(r, p);
        let a_left = a < self.span[l][1] as usize;
        a_left == left_first
    }

    /// The nearest point, its squared distance and its triangle slot, by the climb of
    /// [`closest_point_near`](Self::closest_point_near) from the leaf of `start`.
    fn nearest_from(&self, p: DVec3, start: usize) -> Option<(DVec3, f64, usize)> {
        if self.nodes.is_empty() || !p.is_finite() {
            return None;
        }
        let mut best = Best {
            d2: f64::INFINITY,
            q: p,
            slot: usize::MAX,
            root: f64::INFINITY,
            p_scale: CULL_ABS * p.abs().max_element(),
        };
        // One stack for every subtree searched (filling it per subtree cost more than the
        // search saved).
        let mut stack: SearchStack = [0; 72];
        let mut node = self.leaf_of[start] as usize;
        self.scan_leaf(p, node, &mut best);
        // A far start (its leaf's box away from `p`): up to the first box that holds `p`, and
        // down from there, so that the climb below starts with a near best.
        let leaf = node;
        while self.bound_d2(node, p) > 0.0 && self.parent[node] != u32::MAX {
            node = self.parent[node] as usize;
        }
        if node != leaf {
            self.search_down(p, node, &mut best, &mut stack);
        }
        loop {
            let up = self.parent[node];
            if up == u32::MAX {
                break;
            }
            let up = up as usize;
            let sibling = self.sibling(node, up);
            // `<=`: a subtree at exactly the best distance may hold a tie reached earlier.
            if self.bound_d2(sibling, p) <= best.d2 {
                self.search_down(p, sibling, &mut best, &mut stack);
            }
            node = up;
        }
        (best.slot != usize::MAX).then_some((best.q, best.d2, best.slot))
    }

    /// Searches the subtree of node `n` for triangles not farther than `best` (nearer child
    /// first, which only saves work: ties are decided by `reached_before`).
    fn search_down(&self, p: DVec3, mut n: usize, best: &mut Best, stack: &mut SearchStack) {
        let mut top = 0usize;
        loop {
            let nd = &self.nodes[n];
            if nd.count > 0 {
                self.scan_leaf(p, n, best);
            } else {
                let ((near, dn), (far, df)) = self.children_nearer_first(n, p);
                if df <= best.d2 {
                    stack[top] = far as u32;
                    top += 1;
                }
                if dn <= best.d2 {
                    n = near;
                    continue;
                }
            }
            // Pop the next subtree that can still hold a triangle not farther than the best.
            loop {
                if top == 0 {
                    return;
                }
                top -= 1;
                // Tested again (storing the distance made the stack, filled per query, cost
                // more than the test).
                let c = stack[top] as usize;
                if self.bound_d2(c, p) <= best.d2 {
                    n = c;
                    break;
                }
            }
        }
    }

    /// Tests the triangles of leaf `n` against `best` (the cull of [`nearest_below`]; ties by
    /// [`reached_before`](Self::reached_before)).
    ///
    /// [`nearest_below`]: Self::nearest_below
    /// The other child of node `up`, whose child `node` is (the left child is `up + 1`).
    #[inline]
    fn sibling(&self, node: usize, up: usize) -> usize {
        if node == up + 1 {
            self.nodes[up].first as usize
        } else {
            up + 1
        }
    }

    /// The box cull: whether triangle slot `s`'s box is farther from `p` than `root` (the
    /// search's reach from its best distance) plus the slot's rounding allowance, so that its
    /// closest point cannot be taken (see `cull_margin`) and its test is skipped, the answer
    /// unchanged.
    #[inline]
    fn box_culled(&self, s: usize, p: DVec3, root: f64) -> bool {
        let [a, b, c] = self.corners[s];
        let box_d2 = (a.min(b).min(c) - p)
            .max(p - a.max(b).max(c))
            .max(DVec3::ZERO)
            .length_squared();
        let reach = root + self.margin[s];
        box_d2 > reach * reach
    }

    #[inline]
    fn scan_leaf(&self, p: DVec3, n: usize, best: &mut Best) {
        let nd = &self.nodes[n];
        let first = nd.first as usize;
        for s in first..first + nd.count as usize {
            if self.box_culled(s, p, best.root) {
                continue;
            }
            let [a, b, c] = self.corners[s];
            #[cfg(test)]
            tests::TESTED.with(|t| t.set(t.get() + 1));
            let q = closest_point_on_triangle(p, a, b, c);
            let d2 = (q - p).length_squared();
            if d2 < best.d2 || (d2 == best.d2 && self.reached_before(p, s, best.slot)) {
                best.d2 = d2;
                best.root = root_margin(d2, best.p_scale);
                best.q = q;
                best.slot = s;
            }
        }
    }

    /// [`distance`](Self::distance) for a stream of nearby points: `hint` remembers where the
    /// last answer was, and the search for the next point climbs from its leaf (as
    /// [`closest_point_near`](Self::closest_point_near)).
    /// The result is exactly the same distance; only the work changes. Sorting queries
    /// spatially (mesh order is usually good enough) makes a hint pay off.
    #[inline]
    pub fn distance_with_hint(&self, p: DVec3, hint: &mut QueryHint) -> f64 {
        // The climb from the hint's leaf (`closest_point_near`); a fresh query without one.
        let found = match hint.0 {
            Some(s) if (s as usize) < self.corners.len() => self.nearest_from(p, s as usize),
            _ => self.nearest(p),
        };
        match found {
            Some((_, d2, slot)) => {
                hint.0 = Some(slot as u32);
                d2.sqrt()
            }
            None => f64::INFINITY,
        }
    }

    /// The largest distance from `points` to the surface (0 for no points): exactly the
    /// largest [`distance`](Self::distance), found with fewer full queries. A point within
    /// the largest distance found so far (of its chunk) cannot raise it, and
    /// [`within_with_hint`](Self::within_with_hint) says so at the first triangle within it;
    /// only the others get a full query. Parallel over chunks of the points, in order within
    /// each (nearby points in a row reuse the last answer).
    ///
    /// # Performance
    /// On a CAD part's output, whose points lie on the input up to rounding, a full query must
    /// rule out every box that holds the point (a fan's spokes pass through many), a check
    /// only finds one triangle: the relaxation's estimate over 100k face centroids of the 1M
    /// CAD cylinder took 1.1 s of full queries (docs/simplification.md, "Outputs on the
    /// input").
    pub fn largest_distance(&self, points: &[DVec3]) -> f64 {
        points
            .par_chunks(PASS_CHUNK)
            .map(|chunk| {
                let mut hint = QueryHint::default();
                let mut largest = 0.0f64;
                for &p in chunk {
                    if !self.within_with_hint(p, largest, &mut hint) {
                        largest = largest.max(self.distance_with_hint(p, &mut hint));
                    }
                }
                largest
            })
            .reduce(|| 0.0, f64::max)
    }

    /// Whether the surface comes within `bound` of `p`: exactly
    /// `self.distance(p) <= bound` (so `false` for a NaN `bound`, and for an empty surface or a
    /// non-finite `p` only an infinite `bound` passes), answered without finding the nearest
    /// triangle: the search stops at the first triangle within `bound`. `hint` is tried first
    /// (the triangle that answered the last call of a stream) and then remembers the triangle
    /// that answered this one.
    ///
    /// The answer is the same as the comparison because the nearest distance is the least
    /// distance over the triangles, each computed by the same
    /// [`closest_point_on_triangle`] and square root as the full query: some triangle is within
    /// `bound` exactly when the least one is. The search enters every node whose bound (the
    /// full query's own lower bound) is at most a slightly widened `bound`, and skips a triangle
    /// only by the full query's box cull, so it finds the nearest triangle whenever that one is
    /// within `bound`.
    ///
    /// # Performance
    /// A check against a bound above the distance (the relaxation's distance samples, which
    /// mostly pass) ends at the first leaf that holds a triangle within it; a full query must
    /// also rule out every other box that holds `p`, and on a CAD mesh (a long triangle's box
    /// spans a face, up the tree) a point lies in several such boxes at every level. With a
    /// hint the search starts at the hint's leaf and climbs (as
    /// [`closest_point_near`](Self::closest_point_near)), so the next sample of a stream is
    /// usually found a few levels up: on the 1M-face CAD box's relaxation samples 34 node
    /// bounds and 3.3 triangle tests per check, against 72 and 2.9 from the root and 170 and
    /// 16 for the full query with a hint.
    pub fn within_with_hint(&self, p: DVec3, bound: f64, hint: &mut QueryHint) -> bool {
        if self.nodes.is_empty() || !p.is_finite() {
            return f64::INFINITY <= bound;
        }
        // NaN or negative: no distance (at least 0, never NaN here) passes.
        if bound.is_nan() || bound < 0.0 {
            return false;
        }
        let hit = |s: usize| {
            let [a, b, c] = self.corners[s];
            let q = closest_point_on_triangle(p, a, b, c);
            (q - p).length_squared().sqrt() <= bound
        };
        // Looser than `bound` (as `closest_point_within`'s): a node is skipped only when the
        // full query could not take anything in it either.
        let b2 = bound * bound * (1.0 + 1e-9) + f64::MIN_POSITIVE;
        // The cull's reach as in the full query with its best at `bound`.
        let root = bound * (1.0 + SLIVER_REL) + CULL_ABS * p.abs().max_element();
        let Some(start) = hint
            .0
            .map(|s| s as usize)
            .filter(|&s| s < self.corners.len())
        else {
            let found = self.first_within(p, 0, b2, root, &hit);
            hint.0 = found.map(|s| s as u32).or(hint.0);
            return found.is_some();
        };
        if hit(start) {
            return true;
        }
        // Outward from the hint's leaf (its subtree, then each sibling on the way up: the
        // whole tree), so that a stream of nearby points does not descend from the root each
        // time past every box that holds them.
        let mut node = self.leaf_of[start] as usize;
        let mut found = self.first_within(p, node, b2, root, &hit);
        while found.is_none() {
            let up = self.parent[node];
            if up == u32::MAX {
                break;
            }
            let up = up as usize;
            let sibling = self.sibling(node, up);
            if self.bound_d2(sibling, p) <= b2 {
                found = self.first_within(p, sibling, b2, root, &hit);
            }
            node = up;
        }
        if let Some(s) = found {
            hint.0 = Some(s as u32);
        }
        found.is_some()
    }

    /// The first triangle of the subtree of node `n` (its bound not tested here) for which
    /// `hit` holds, among those not skipped by the box cull of reach `root` or a node bound
    /// above `b2` ([`within_with_hint`](Self::within_with_hint)).
    fn first_within(
        &self,
        p: DVec3,
        mut n: usize,
        b2: f64,
        root: f64,
        hit: &impl Fn(usize) -> bool,
    ) -> Option<usize> {
        let mut stack: SearchStack = [0; 72];
        let mut top = 0usize;
        loop {
            let nd = &self.nodes[n];
            if nd.count > 0 {
                let first = nd.first as usize;
                for s in first..first + nd.count as usize {
                    if self.box_culled(s, p, root) {
                        continue;
                    }
                    #[cfg(test)]
                    tests::TESTED.with(|t| t.set(t.get() + 1));
                    if hit(s) {
                        return Some(s);
                    }
                }
            } else {
                let ((near, dn), (far, df)) = self.children_nearer_first(n, p);
                if df <= b2 {
                    stack[top] = far as u32;
                    top += 1;
                }
                if dn <= b2 {
                    n = near;
                    continue;
                }
            }
            if top == 0 {
                return None;
            }
            top -= 1;
            n = stack[top] as usize;
        }
    }

    /// The two children of inner node `n` with their bounds at `p`, the nearer first (the left
    /// one on a tie): the order of every descent.
    #[inline]
    fn children_nearer_first(&self, n: usize, p: DVec3) -> ((usize, f64), (usize, f64)) {
        let (l, r) = (n + 1, self.nodes[n].first as usize);
        let (dl, dr) = (self.bound_d2(l, p), self.bound_d2(r, p));
        if dl <= dr {
            ((l, dl), (r, dr))
        } else {
            ((r, dr), (l, dl))
        }
    }

    /// The nearest point, its squared distance and its triangle slot.
    fn nearest(&self, p: DVec3) -> Option<(DVec3, f64, usize)> {
        self.nearest_below(p, f64::INFINITY)
    }

    /// [`nearest`](Self::nearest) among the triangles at squared distance below `below`:
    /// the search starts as if a triangle at `below` had been found. Since a subtree is entered
    /// and a triangle taken only when strictly nearer than the best so far, every triangle
    /// nearer than `below` is reached in the same order as without the bound, so the answer
    /// (ties included) is the unbounded one whenever that one is below `below`.
    fn nearest_below(&self, p: DVec3, below: f64) -> Option<(DVec3, f64, usize)> {
        if self.nodes.is_empty() || !p.is_finite() {
            return None;
        }
        let (mut best_d2, mut best) = (below, (p, usize::MAX));
        let p_scale = CULL_ABS * p.abs().max_element();
        let mut best_root = root_margin(best_d2, p_scale);
        // The median split keeps the depth at most log2(n) + 1, and the stack holds at most
        // one sibling per level, so it cannot overflow.
        let mut stack: [(u32, f64); 72] = [(0, 0.0); 72];
        let mut top = 0usize;
        let mut node = 0usize;
        loop {
            let nd = &self.nodes[node];
            if nd.count > 0 {
                let first = nd.first as usize;
                for s in first..first + nd.count as usize {
                    if self.box_culled(s, p, best_root) {
                        continue;
                    }
                    let [a, b, c] = self.corners[s];
                    #[cfg(test)]
                    tests::TESTED.with(|t| t.set(t.get() + 1));
                    let q = closest_point_on_triangle(p, a, b, c);
                    let d2 = (q - p).length_squared();
                    if d2 < best_d2 {
                        best_d2 = d2;
                        best_root = root_margin(d2, p_scale);
                        best = (q, s);
                    }
                }
            } else {
                let ((near, dn), (far, df)) = self.children_nearer_first(node, p);
                if df < best_d2 {
                    stack[top] = (far as u32, df);
                    top += 1;
                }
                if dn < best_d2 {
                    node = near;
                    continue;
                }
            }
            // Pop the next subtree that can still hold something nearer.
            loop {
                if top == 0 {
                    // Every box of a non-empty tree is finite, so something was found.
                    return (best.1 != usize::MAX).then_some((best.0, best_d2, best.1));
                }
                top -= 1;
                let (n, d2) = stack[top];
                if d2 < best_d2 {
                    node = n as usize;
                    break;
                }
            }
        }
    }
}

/// The subtrees still to search: at most one sibling per level (the median split keeps the
/// depth at most log2(n) + 1).
type SearchStack = [u32; 72];

/// The best triangle so far of a [`SurfaceDistance::nearest_from`] search.
struct Best {
    d2: f64,
    q: DVec3,
    slot: usize,
    /// [`root_margin`] of `d2`.
    root: f64,
    p_scale: f64,
}

/// The relative rounding allowance of the box cull, far above the error of
/// [`closest_point_on_triangle`] on a well-shaped triangle ([`cull_margin`]).
const CULL_REL: f64 = 1e-9;
/// The same for slivers, relative to their extent and to the best distance: the region
/// method (used down to `sin^2 = 1e-8` of the first corner's angle) loses about
/// `eps / sin^2 <= 2e-8`, the plane projection below it `eps / sin <= 2.2e-7` for
/// `sin^2 > 1e-18`.
const SLIVER_REL: f64 = 1e-6;
/// The allowance for the rounding of coordinates, relative to their magnitude.
const CULL_ABS: f64 = 1e-12;

/// The distance that a triangle's box must exceed, beyond the best squared distance `d2`,
/// before the triangle is culled: `sqrt(d2)` raised by [`SLIVER_REL`] and by `p_scale`
/// ([`CULL_ABS`] times the query point's largest coordinate); infinite for an infinite `d2`.
/// (A well-shaped triangle would need only [`CULL_REL`]; the looser one costs a test of a
/// triangle whose box is less than a millionth beyond the best, which never matters.)
#[inline]
fn root_margin(d2: f64, p_scale: f64) -> f64 {
    d2.sqrt() * (1.0 + SLIVER_REL) + p_scale
}

/// The per-triangle part of the cull's allowance, for a computed closest point that may lie
/// outside the triangle's box by rounding: [`CULL_REL`] times its box's largest extent plus
/// [`CULL_ABS`] times its largest coordinate, for a triangle whose corner at `a` (the basis of
/// the region method) has a sine above 1e-2 (`|ab x ac|^2 > 1e-4 |ab|^2 |ac|^2`); for slivers
/// down to `sin^2 = 1e-18`, [`SLIVER_REL`] of the extent instead. Infinite (never culled) for
/// degenerate triangles, whose computed normal, and so their projected point, may be far off.
/// A CAD mesh is mostly slivers (its fans' spokes, its walls' strips): without their cull
/// every leaf a query entered cost a closest-point test per triangle.
fn cull_margin([a, b, c]: [DVec3; 3]) -> f64 {
    let (ab, ac) = (b - a, c - a);
    let n2 = ab.cross(ac).length_squared();
    let scale = ab.length_squared() * ac.length_squared();
    let (lo, hi) = (a.min(b).min(c), a.max(b).max(c));
    let coords = CULL_ABS * lo.abs().max(hi.abs()).max_element();
    if n2 > 1e-4 * scale {
        CULL_REL * (hi - lo).max_element() + coords
    } else if n2 > 1e-18 * scale {
        SLIVER_REL * (hi - lo).max_element() + coords
    } else {
        f64::INFINITY
    }
}

/// A node whose axis-aligned box is this many times larger (its largest face against the
/// area of its triangles) gets an oriented box too ([`thin_nodes`]).
const THIN_RATIO: f64 = 8.0;
/// ... and only when its triangles mostly face one way: the length of their summed normals is
/// at least this share of the sum of their lengths (a flat fan: 1).
const THIN_FLATNESS: f64 = 0.5;
/// The relative allowance of the oriented boxes for rounding: of their own extent and
/// coordinates when built, of the query's offset from their centre when measured.
const ORIENTED_REL: f64 = 1e-9;

/// A box along a node's own axes: the normal of its triangles and their principal direction in
/// that plane. Around a CAD fan (thousands of long slivers meeting at one vertex) the
/// axis-aligned boxes of a diagonal spoke's node cover most of the disk, so a query on the disk
/// would enter thousands of leaves; the oriented box of a wedge of spokes is as thin as the
/// wedge.
#[derive(Clone, Copy, Debug)]
struct OrientedBox {
    centre: DVec3,
    axes: [DVec3; 3],
    half: DVec3,
}

impl OrientedBox {
    /// A lower bound on the squared distance from `p` to anything in the box (0 inside).
    #[inline]
    fn distance_squared(&self, p: DVec3) -> f64 {
        let d = p - self.centre;
        let local = DVec3::new(
            d.dot(self.axes[0]),
            d.dot(self.axes[1]),
            d.dot(self.axes[2]),
        );
        // Looser by the rounding of the projections, so that the bound stays a lower bound.
        let slack = ORIENTED_REL * d.abs().max_element();
        (local.abs() - self.half - DVec3::splat(slack))
            .max(DVec3::ZERO)
            .length_squared()
    }

    /// The oriented box of the triangles `corners`, with normal along `normal` (not zero);
    /// `None` when it is not much tighter than the axis-aligned box `(lo, hi)`.
    fn of(corners: &[[DVec3; 3]], normal: DVec3, lo: DVec3, hi: DVec3) -> Option<Self> {
        let w = normal.normalize();
        let (u, v) = w.any_orthonormal_pair();
        let count = (3 * corners.len()) as f64;
        let mean = corners.iter().flatten().fold(DVec3::ZERO, |s, &c| s + c) / count;
        let (mut uu, mut uv, mut vv) = (0.0, 0.0, 0.0);
        for &c in corners.iter().flatten() {
            let (x, y) = ((c - mean).dot(u), (c - mean).dot(v));
            uu += x * x;
            uv += x * y;
            vv += y * y;
        }
        // The principal direction of the corners in the plane (of a wedge: its bisector).
        let angle = 0.5 * (2.0 * uv).atan2(uu - vv);
        let a = angle.cos() * u + angle.sin() * v;
        let axes = [a, w.cross(a), w];
        let (mut min, mut max) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for &c in corners.iter().flatten() {
            let d = c - mean;
            let l = DVec3::new(d.dot(axes[0]), d.dot(axes[1]), d.dot(axes[2]));
            min = min.min(l);
            max = max.max(l);
        }
        let mid = 0.5 * (min + max);
        let centre = mean + mid.x * axes[0] + mid.y * axes[1] + mid.z * axes[2];
        // Inflated for the rounding of the corners' projections and of the centre.
        let margin =
            ORIENTED_REL * ((max - min).max_element() + lo.abs().max(hi.abs()).max_element());
        let half = 0.5 * (max - min) + DVec3::splat(margin);
        let faces = |e: DVec3| (e.x * e.y).max(e.y * e.z).max(e.x * e.z);
        (faces(2.0 * half) * 4.0 < faces(hi - lo)).then_some(Self { centre, axes, half })
    }
}

/// The oriented boxes of the thin nodes: those whose axis-aligned box is [`THIN_RATIO`] times
/// the area of their triangles and whose triangles are nearly coplanar ([`THIN_FLATNESS`]),
/// where the oriented box is at least four times smaller ([`OrientedBox::of`]). Returns the
/// per-node index into the boxes (empty when there are none, so that queries on ordinary
/// meshes do not look) and the boxes.
///
/// # Performance
/// Area and normal sums go up the tree in one pass; each thin node then reads its subtree's
/// corners twice, `O(n log n)` at worst and in parallel. No node of the shared meshes or of
/// the generated spheres and tori is thin.
fn thin_nodes(
    nodes: &[Node],
    span: &[[u32; 2]],
    corners: &[[DVec3; 3]],
) -> (Vec<u32>, Vec<OrientedBox>) {
    // Per node: twice the area of its triangles and the sum of their (doubled-area) normals;
    // the leaves' in parallel, then the inner nodes' from their children.
    let mut sums: Vec<(f64, DVec3)> = nodes
        .par_iter()
        .with_min_len(PASS_CHUNK / LEAF_SIZE)
        .map(|nd| {
            let slots = nd.first as usize..(nd.first + nd.count) as usize;
            corners[if nd.count > 0 { slots } else { 0..0 }]
                .iter()
                .fold((0.0, DVec3::ZERO), |(a, s), &[p, q, r]| {
                    let m = (q - p).cross(r - p);
                    (a + m.length(), s + m)
                })
        })
        .collect();
    for (n, nd) in nodes.iter().enumerate().rev() {
        if nd.count == 0 {
            let (l, r) = (sums[n + 1], sums[nd.first as usize]);
            sums[n] = (l.0 + r.0, l.1 + r.1);
        }
    }
    let thin: Vec<usize> = (0..nodes.len())
        .filter(|&n| {
            let (area2, normal) = sums[n];
            let e = nodes[n].max - nodes[n].min;
            let face = (e.x * e.y).max(e.y * e.z).max(e.x * e.z);
            area2 > 0.0
                && face > THIN_RATIO * 0.5 * area2
                && normal.length() >= THIN_FLATNESS * area2
        })
        .collect();
    let boxes: Vec<(usize, OrientedBox)> = thin
        .par_iter()
        .filter_map(|&n| {
            let [a, b] = span[n];
            let nd = &nodes[n];
            OrientedBox::of(&corners[a as usize..b as usize], sums[n].1, nd.min, nd.max)
                .map(|o| (n, o))
        })
        .collect();
    if boxes.is_empty() {
        return (Vec::new(), Vec::new());
    }
    let mut of = vec![u32::MAX; nodes.len()];
    for (k, &(n, _)) in boxes.iter().enumerate() {
        of[n] = k as u32;
    }
    (of, boxes.into_iter().map(|(_, o)| o).collect())
}

/// Where the last query of a stream ended, for [`SurfaceDistance::distance_with_hint`].
/// Start from `QueryHint::default()`; a hint from another `SurfaceDistance` is harmless (it
/// only costs a wasted bound).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct QueryHint(Option<u32>);

/// What [`build`] reads about the triangles, by their index before reordering.
struct BuildInput<'a> {
    centroids: &'a [DVec3],
    corners: &'a [[DVec3; 3]],
    /// Whether each triangle is a sliver ([`is_sliver`]).
    sliver: &'a [bool],
}

/// Nodes with at least this many triangles, most of them slivers, are split along the
/// principal direction of their centroids instead of the longest axis of their box.
const SLIVER_SPLIT_MIN: usize = 32;

/// A triangle at most a tenth as high as its longest edge (a CAD fan's spoke, a strip of a
/// CAD cylinder's wall).
fn is_sliver([a, b, c]: [DVec3; 3]) -> bool {
    let longest = (b - a)
        .length_squared()
        .max((c - b).length_squared())
        .max((a - c).length_squared());
    // Twice the area over the longest edge squared: the height over that edge, relative.
    (b - a).cross(c - a).length() < 0.1 * longest
}

/// The principal direction of the centroids of `order` (power iteration on their covariance,
/// from `start`); `None` when they do not spread.
fn principal_direction(order: &[u32], centroids: &[DVec3], start: DVec3) -> Option<DVec3> {
    let n = order.len() as f64;
    let mean = order
        .iter()
        .fold(DVec3::ZERO, |s, &t| s + centroids[t as usize])
        / n;
    let mut cov = [DVec3::ZERO; 3];
    for &t in order {
        let d = centroids[t as usize] - mean;
        cov[0] += d * d.x;
        cov[1] += d * d.y;
        cov[2] += d * d.z;
    }
    let mut v = start;
    for _ in 0..16 {
        let w = cov[0] * v.x + cov[1] * v.y + cov[2] * v.z;
        v = w.try_normalize()?;
    }
    Some(v)
}

/// Builds the subtree over `order` into `nodes` (exactly `node_count(order.len())` long, its
/// root at `nodes[0]`, which has the global index `base`); `slot` is the global position of
/// `order[0]` in leaf order. Returns the subtree's bounds.
///
/// The split is at the median of the centroids along the longest axis of their box; a large
/// node of slivers is split along their principal direction instead. A CAD fan's centroids lie
/// on a circle, and a coordinate split of an arc that turns past that axis' extreme puts both
/// of its ends into one child, so leaves mixed spokes from the two ends, whose oriented box
/// ([`thin_nodes`]) is as wide as the gap; the principal direction of an arc of up to a half
/// circle runs along its chord, and splits it into two arcs.
fn build(
    nodes: &mut [Node],
    base: usize,
    order: &mut [u32],
    slot: usize,
    input: &BuildInput<'_>,
) -> (DVec3, DVec3) {
    let (centroids, corners) = (input.centroids, input.corners);
    let n = order.len();
    if n <= LEAF_SIZE {
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for &t in order.iter() {
            for &c in &corners[t as usize] {
                lo = lo.min(c);
                hi = hi.max(c);
            }
        }
        nodes[0] = Node {
            min: lo,
            max: hi,
            first: slot as u32,
            count: n as u32,
        };
        return (lo, hi);
    }
    let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    for &t in order.iter() {
        let c = centroids[t as usize];
        lo = lo.min(c);
        hi = hi.max(c);
    }
    let ext = hi - lo;
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    let mid = n / 2;
    let slivers = n >= SLIVER_SPLIT_MIN
        && 2 * order.iter().filter(|&&t| input.sliver[t as usize]).count() > n;
    let direction = slivers
        .then(|| principal_direction(order, centroids, DVec3::AXES[axis]))
        .flatten();
    match direction {
        Some(d) => order.select_nth_unstable_by(mid, |&a, &b| {
            centroids[a as usize]
                .dot(d)
                .total_cmp(&centroids[b as usize].dot(d))
        }),
        None => order.select_nth_unstable_by(mid, |&a, &b| {
            centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis])
        }),
    };
    let (left_order, right_order) = order.split_at_mut(mid);
    let (root, rest) = nodes.split_at_mut(1);
    let (left_nodes, right_nodes) = rest.split_at_mut(node_count(mid));
    let right_base = base + 1 + left_nodes.len();
    let (l, r) = if n >= PARALLEL_CUTOFF {
        rayon::join(
            || build(left_nodes, base + 1, left_order, slot, input),
            || build(right_nodes, right_base, right_order, slot + mid, input),
        )
    } else {
        (
            build(left_nodes, base + 1, left_order, slot, input),
            build(right_nodes, right_base, right_order, slot + mid, input),
        )
    };
    let (lo, hi) = (l.0.min(r.0), l.1.max(r.1));
    root[0] = Node {
        min: lo,
        max: hi,
        first: right_base as u32,
        count: 0,
    };
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    thread_local! {
        /// Closest-point tests run by this thread's queries.
        pub(super) static TESTED: Cell<u64> = const { Cell::new(0) };
    }

    /// The mean number of triangles tested per query, fresh and climbing from the last
    /// answer (a stream of nearby points).
    fn mean_tests(s: &SurfaceDistance, points: &[DVec3]) -> (f64, f64) {
        let per_query = |f: &mut dyn FnMut(DVec3)| {
            TESTED.with(|t| t.set(0));
            points.iter().for_each(|&p| f(p));
            TESTED.with(|t| t.get()) as f64 / points.len() as f64
        };
        let fresh = per_query(&mut |p| {
            s.closest_point(p);
        });
        let mut hint = QueryHint::default();
        let hinted = per_query(&mut |p| {
            s.distance_with_hint(p, &mut hint);
        });
        (fresh, hinted)
    }

    #[test]
    fn the_largest_distance_is_the_largest_of_the_distances() {
        // Points on a CAD cylinder up to rounding (centroids), above it, and inside it.
        let m = crate::generate::cad_cylinder(400, 3);
        let s = SurfaceDistance::new(&m);
        let mut points: Vec<DVec3> = m
            .triangles
            .iter()
            .map(|t| t.map(|i| v3(m.positions[i as usize])))
            .map(|[a, b, c]| (a + b + c) / 3.0)
            .collect();
        let lifted: Vec<DVec3> = points
            .iter()
            .enumerate()
            .map(|(i, &p)| p * (1.0 + 1e-3 * ((i * 7919) % 13) as f64))
            .collect();
        points.extend(lifted);
        let plain = points.iter().map(|&p| s.distance(p)).fold(0.0, f64::max);
        assert!(plain > 0.0);
        assert_eq!(s.largest_distance(&points), plain);
        assert_eq!(
            s.largest_distance(&points[..100]),
            points[..100]
                .iter()
                .map(|&p| s.distance(p))
                .fold(0.0, f64::max)
        );
        assert_eq!(s.largest_distance(&[]), 0.0);
    }

    #[test]
    fn a_query_over_a_cad_fan_tests_few_triangles() {
        // Every cap of the cylinder is one fan of 3998 slivers from a rim vertex; the boxes of
        // a diagonal spoke's nodes cover most of the cap. Points 1e-3 above the caps, at the
        // centroids of every fifth cap triangle.
        let m = crate::generate::cad_cylinder(4000, 1);
        let s = SurfaceDistance::new(&m);
        let points: Vec<DVec3> = m
            .triangles
            .iter()
            .skip(8000)
            .step_by(5)
            .map(|t| {
                let [a, b, c] = t.map(|i| v3(m.positions[i as usize]));
                let mid = (a + b + c) / 3.0;
                mid + DVec3::Z * 1e-3 * mid.z.signum()
            })
            .collect();
        let (with, with_hint) = mean_tests(&s, &points);
        let mut plain = s.clone();
        plain.oriented_of.clear();
        let (without, _) = mean_tests(&plain, &points);
        // Most points test a few leaves; those near the fan's apex, where every spoke's box
        // passes, test hundreds (about 100 per query on average; 920 without).
        assert!(
            with < 150.0 && with_hint < 150.0,
            "{with} / {with_hint} tests per query ({without} without oriented boxes)"
        );
        assert!(
            without > 6.0 * with,
            "without oriented boxes: {without}, with: {with}"
        );
        // The answers are the same with and without.
        for &p in &points {
            assert_eq!(s.closest_point(p), plain.closest_point(p));
        }
    }
}

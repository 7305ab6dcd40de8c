//! The one-sided Hausdorff distance from one triangle mesh to another, certified: a lower and
//! an upper bound within [`HAUSDORFF_TOLERANCE`] of each other, by branch and bound over
//! subdivisions of the first mesh's triangles.
//!
//! # Why not samples
//!
//! The largest distance between two meshes is seldom at a vertex: it sits where the nearest
//! triangle of the other surface changes, often on an edge (a simplified mesh's edge over a
//! groove of its input). Random points land there by chance only: on the simplification
//! benchmark's outputs the sampled estimate of [`super::compare`] (every vertex plus at least
//! 100 000 random points per surface) was up to 18% below this module's bound on ours (bunny.off
//! at 50%: 0.274% -> 0.323% of the diagonal) and up to 41% on a QEM tool's (docs/metrics.md).
//!
//! # The bounds over a piece of a triangle
//!
//! `d(p)`, the distance from `p` to the other surface `B`, is the smallest of the distances
//! `dist(p, t)` to `B`'s triangles `t`, and each of those is convex in `p` (the distance to a
//! convex set). So over a triangle piece `P` with corners `c_i`, for any triangle `t` of `B`,
//!
//! ```text
//! max_{p in P} d(p) <= max_{p in P} dist(p, t) = max_i dist(c_i, t)      (convexity)
//! max_{p in P} d(p) <= max_i d(c_i) + |longest edge of P| / sqrt(3)     (d is 1-Lipschitz)
//! ```
//!
//! (every point of a triangle is within its longest edge over `sqrt(3)` of a corner: the
//! circumradius of an acute triangle is at most that, and an obtuse one is within half its
//! longest edge). The first, over `t` the nearest triangle of each corner, is exact when the
//! corners share their nearest triangle. Where they do not, two more:
//!
//! - two nearest triangles `s`, `t` sharing an edge: the plane through that edge that bisects
//!   their dihedral angle cuts `P` into two convex parts; `d <= dist(., s)` on one and
//!   `<= dist(., t)` on the other, each largest at a corner of its part (a corner of `P` or
//!   where an edge of `P` crosses the plane). Any plane would do; that one is where the nearest
//!   of the two changes, so a piece across an edge of `B` is bounded at once;
//! - a vertex `v` of `B` in every nearest triangle: `d(p) <= |p - v|` (convex); and when the
//!   star of `v` lies within `delta` of a plane, projects onto it without folding and holds the
//!   projection of `P`, `d(p) <= ` the distance from `p` to that plane `+ delta` (affine in `p`).
//!
//! The least of them is the piece's bound. Without the last two, a piece across an edge of `B`
//! had to shrink below the tolerance of the level, a line of splits along every edge (a 1M-face
//! sphere against its simplification took 70 s instead of 8 s).
//!
//! ```text
//! lower <- max over the referenced vertices v of d(v)
//! for each triangle T (in parallel, each on its own):
//!     pieces <- [T, with its corners' distances and nearest triangles]
//!     while a piece P is left:
//!         if bound(P) <= max(lower, lower_T) * (1 + HAUSDORFF_TOLERANCE) + rounding,
//!            or P is MAX_DEPTH splits deep, or T has split PIECE_BUDGET times:
//!             upper_T <- max(upper_T, bound(P))
//!         else: split P at its edge midpoints into four; lower_T <- max(lower_T, d there)
//! return (max(lower, lower_T over T), max(lower, upper_T over T))
//! ```
//!
//! Every triangle's work depends only on its own pieces and the vertices' `lower`, so the
//! result does not depend on the number of threads. The caps keep a pathological pair of
//! surfaces from running long ([`PIECE_BUDGET`] splits per triangle, and
//! [`CHUNK_BUDGET_PER_TRIANGLE`] per triangle over each chunk of triangles): the upper bound
//! is still an upper bound then, only looser ([`OneSided::converged`] says whether it is
//! within the tolerance).
//!
//! # Performance
//!
//! One exact nearest-triangle query per referenced vertex and three per split; a few
//! point-triangle distances per piece bound (the star's triangles for the last one, for stars
//! of at most [`STAR_LIMIT`] triangles). The splits gather where a piece of the first surface
//! spans several triangles of the second and where the distance comes within the tolerance of
//! the maximum. Measured in docs/metrics.md ("The certified Hausdorff distance"): 0.07-0.34 s
//! on the benchmark's shared meshes, 8.7 s on a 1M-face sphere against its simplification to
//! 10% (the sampled estimate: 0.9 s), and no convergence on CAD fans of slivers.

use super::compare::{near_origin, relative};
use super::{is_valid_triangle, par_chunked, SurfaceDistance};
use crate::geom::{v3, DVec3};
use crate::IndexedMesh;
use serde::Serialize;

/// The relative gap allowed between the certified lower and upper bounds: the reported
/// distance (the upper bound) is at most this fraction above the true one.
pub const HAUSDORFF_TOLERANCE: f64 = 1e-3;
/// Splits of a piece at most (its edges `2^-MAX_DEPTH` of the triangle's).
pub const MAX_DEPTH: u32 = 24;
/// Splits per triangle at most.
pub const PIECE_BUDGET: usize = 4096;
/// Splits per triangle on average over a chunk of triangles at most: the chunk's triangles
/// share a budget of this many per triangle, spent in their order (the total work is then
/// linear in the mesh's size, and the same on any number of threads).
pub const CHUNK_BUDGET_PER_TRIANGLE: usize = 64;
/// Triangles per chunk of parallel work.
const TRIANGLE_CHUNK: usize = 1 << 12;
/// `1 / sqrt(3)`, rounded up: the covering radius of a triangle by its corners, per unit of its
/// longest edge.
const COVER_PER_EDGE: f64 = 0.577_350_269_189_626;

/// The certified one-sided distance from a surface `A` to a surface `B`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OneSided {
    /// A distance from a point of `A` to `B` that was measured: at most the true one.
    pub lower: f64,
    /// At least the distance from every point of `A` to `B`.
    pub upper: f64,
    /// Whether every piece was bounded within the tolerance (no cap was reached), so that
    /// `upper <= lower * (1 + HAUSDORFF_TOLERANCE)` up to rounding.
    pub converged: bool,
    /// Pieces split, over all triangles (the work beyond the vertices' queries).
    pub splits: usize,
}

/// The certified symmetric Hausdorff distance between a mesh and a reference
/// ([`certified_hausdorff`]): the JSON keys `hausdorff_certified_*` of `delmesh inspect --ref
/// --certified`. Relative values are fractions of the reference's bounding-box diagonal.
#[derive(Serialize, Clone, Copy, Debug, PartialEq)]
pub struct CertifiedHausdorff {
    /// A distance between the surfaces that was measured: at most the Hausdorff distance.
    #[serde(rename = "hausdorff_certified_lower")]
    pub lower: f64,
    /// At least the Hausdorff distance.
    #[serde(rename = "hausdorff_certified_upper")]
    pub upper: f64,
    /// `lower / bbox_diagonal(reference)`.
    #[serde(rename = "hausdorff_certified_lower_rel")]
    pub lower_rel: f64,
    /// `upper / bbox_diagonal(reference)`.
    #[serde(rename = "hausdorff_certified_upper_rel")]
    pub upper_rel: f64,
    /// Whether both directions converged: `upper` within [`HAUSDORFF_TOLERANCE`] of `lower`.
    #[serde(rename = "hausdorff_certified_converged")]
    pub converged: bool,
}

/// The symmetric Hausdorff distance between `mesh` and `reference`, certified from both sides
/// ([`one_sided`] each way, near the origin as [`super::compare`] works). Never panics; invalid
/// triangles are skipped. Infinite when exactly one surface is empty.
///
/// # Performance
/// Both hierarchies and one query per vertex each way, plus the splits: on the benchmark's
/// simplified shared meshes 0.1 to 0.4 s on two cores, on a 1M-face sphere against its
/// simplification to 10% about 9 s (docs/metrics.md, "The certified Hausdorff distance").
pub fn certified_hausdorff(mesh: &IndexedMesh, reference: &IndexedMesh) -> CertifiedHausdorff {
    near_origin(mesh, reference, |mesh, reference| {
        let (dm, dr) = rayon::join(
            || SurfaceDistance::new(mesh),
            || SurfaceDistance::new(reference),
        );
        let diag = super::compute(reference).bbox_diagonal;
        certified_with_parts(mesh, &dm, reference, &dr, diag)
    })
}

/// [`certified_hausdorff`] for callers that hold both hierarchies (built on these arrays) and
/// the diagonal `diag` that the relative values divide by; no shift.
pub fn certified_with_parts(
    mesh: &IndexedMesh,
    dm: &SurfaceDistance,
    reference: &IndexedMesh,
    dr: &SurfaceDistance,
    diag: f64,
) -> CertifiedHausdorff {
    let (a, b) = rayon::join(
        || one_sided(mesh, reference, dr),
        || one_sided(reference, mesh, dm),
    );
    let rel = |x: f64| relative(x, diag);
    let (lower, upper) = (a.lower.max(b.lower), a.upper.max(b.upper));
    CertifiedHausdorff {
        lower,
        upper,
        lower_rel: rel(lower),
        upper_rel: rel(upper),
        converged: a.converged && b.converged,
    }
}

/// A point of `A` with its distance to `B` and `B`'s triangle nearest to it.
#[derive(Clone, Copy, Debug)]
struct Probe {
    p: DVec3,
    d: f64,
    near: u32,
}

/// The surface `B` the distances are measured to: its hierarchy, its arrays, and each vertex's
/// triangles (for the bound around a vertex).
struct Target<'a> {
    dist: &'a SurfaceDistance,
    mesh: &'a IndexedMesh,
    /// `star_tris[star_start[v]..star_start[v + 1]]`: the valid triangles at vertex `v`.
    star_start: Vec<u32>,
    star_tris: Vec<u32>,
}

impl<'a> Target<'a> {
    fn new(mesh: &'a IndexedMesh, dist: &'a SurfaceDistance) -> Self {
        let n = mesh.positions.len();
        let valid = |t: &[u32; 3]| is_valid_triangle(t, n);
        let mut star_start = vec![0u32; n + 1];
        for t in mesh.triangles.iter().filter(|t| valid(t)) {
            for &v in t {
                star_start[v as usize + 1] += 1;
            }
        }
        for v in 0..n {
            star_start[v + 1] += star_start[v];
        }
        let mut fill = star_start.clone();
        let mut star_tris = vec![0u32; star_start[n] as usize];
        for (i, t) in mesh.triangles.iter().enumerate().filter(|(_, t)| valid(t)) {
            for &v in t {
                star_tris[fill[v as usize] as usize] = i as u32;
                fill[v as usize] += 1;
            }
        }
        Self {
            dist,
            mesh,
            star_start,
            star_tris,
        }
    }

    fn star(&self, v: u32) -> &[u32] {
        let v = v as usize;
        &self.star_tris[self.star_start[v] as usize..self.star_start[v + 1] as usize]
    }

    fn position(&self, v: u32) -> DVec3 {
        v3(self.mesh.positions[v as usize])
    }
}

/// The certified largest distance from the valid triangles of `from` (and their vertices) to the
/// surface `to` (whose hierarchy is `to_dist`), by the branch and bound of the module docs of
/// `metrics::hausdorff` (in its source). 0 when `from` has no valid triangle with finite
/// corners, infinite when `to` is empty and `from` is not.
pub fn one_sided(from: &IndexedMesh, to: &IndexedMesh, to_dist: &SurfaceDistance) -> OneSided {
    let pos = &from.positions;
    let n = pos.len();
    let finite = |i: u32| pos[i as usize].iter().all(|c| c.is_finite());
    let tris: Vec<[u32; 3]> = from
        .triangles
        .iter()
        .filter(|t| is_valid_triangle(t, n) && t.iter().all(|&i| finite(i)))
        .copied()
        .collect();
    let mut used = vec![false; n];
    for t in &tris {
        for &i in t {
            used[i as usize] = true;
        }
    }
    let empty = OneSided {
        lower: 0.0,
        upper: 0.0,
        converged: true,
        splits: 0,
    };
    if tris.is_empty() {
        return empty;
    }
    if to_dist.is_empty() {
        return OneSided {
            lower: f64::INFINITY,
            upper: f64::INFINITY,
            ..empty
        };
    }
    let target = Target::new(to, to_dist);
    // Each referenced vertex's distance and nearest triangle; a chunk's queries climb from the
    // previous answer (the same answer as from the root).
    const VERTEX_CHUNK: usize = 1 << 14;
    let probes: Vec<Option<Probe>> = par_chunked(n, VERTEX_CHUNK, |_, range| {
        let mut near = u32::MAX;
        range
            .map(|i| {
                if !used[i] {
                    return None;
                }
                let p = v3(pos[i]);
                let (_, d, t) = to_dist.closest_point_near(p, near)?;
                near = t;
                Some(Probe { p, d, near: t })
            })
            .collect::<Vec<_>>()
    })
    .into_iter()
    .flatten()
    .collect();
    let lower = probes.iter().flatten().map(|q| q.d).fold(0.0, f64::max);
    let start = OneSided {
        lower,
        upper: lower,
        ..empty
    };
    let parts = par_chunked(tris.len(), TRIANGLE_CHUNK, |_, range| {
        let mut part = start;
        let mut budget = CHUNK_BUDGET_PER_TRIANGLE * range.len();
        for t in &tris[range] {
            let [Some(a), Some(b), Some(c)] = t.map(|i| probes[i as usize]) else {
                continue;
            };
            let r = triangle(&target, [a, b, c], lower, budget);
            budget -= r.splits;
            part = merge(part, r);
        }
        part
    });
    parts.into_iter().fold(start, merge)
}

fn merge(a: OneSided, b: OneSided) -> OneSided {
    OneSided {
        lower: a.lower.max(b.lower),
        upper: a.upper.max(b.upper),
        converged: a.converged && b.converged,
        splits: a.splits + b.splits,
    }
}

/// The branch and bound of one triangle (corners `c`), with the vertices' largest distance
/// `lower` as the level that pieces must be bounded under, in at most `budget` splits (and
/// [`PIECE_BUDGET`]).
fn triangle(to: &Target<'_>, c: [Probe; 3], lower: f64, budget: usize) -> OneSided {
    let mut out = OneSided {
        lower: c.iter().map(|q| q.d).fold(0.0, f64::max),
        upper: 0.0,
        converged: true,
        splits: 0,
    };
    let mut pieces = vec![(c, 0u32)];
    while let Some((p, depth)) = pieces.pop() {
        let level = lower.max(out.lower) * (1.0 + HAUSDORFF_TOLERANCE) + rounding(&p);
        let ub = piece_bound(to, &p, level);
        if ub <= level {
            out.upper = out.upper.max(ub);
            continue;
        }
        if depth >= MAX_DEPTH || out.splits >= PIECE_BUDGET.min(budget) {
            out.upper = out.upper.max(ub);
            out.converged = false;
            continue;
        }
        out.splits += 1;
        let mid = |a: Probe, b: Probe| -> Probe {
            let m = (a.p + b.p) * 0.5;
            // Searched from the corner's nearest triangle: the same answer as from the root.
            // `to` is not empty, so a finite point has one.
            match to.dist.closest_point_near(m, a.near) {
                Some((_, d, t)) => Probe { p: m, d, near: t },
                None => Probe {
                    p: m,
                    d: f64::INFINITY,
                    near: a.near,
                },
            }
        };
        let [a, b, cc] = p;
        let (ab, bc, ca) = (mid(a, b), mid(b, cc), mid(cc, a));
        out.lower = out.lower.max(ab.d).max(bc.d).max(ca.d);
        for q in [[a, ab, ca], [ab, b, bc], [ca, bc, cc], [bc, ca, ab]] {
            pieces.push((q, depth + 1));
        }
    }
    out
}

/// An upper bound of the distance to `to` over the piece with corners `p` (module docs): the
/// least of the Lipschitz bound, the convex bound over each corner's nearest triangle, the
/// bound of an edge pair and the bound around a shared vertex, the later ones tried only
/// while the bound is above `level`.
fn piece_bound(to: &Target<'_>, p: &[Probe; 3], level: f64) -> f64 {
    let far = p.iter().map(|q| q.d).fold(0.0, f64::max);
    let longest = [(0, 1), (1, 2), (2, 0)]
        .iter()
        .map(|&(i, j)| (p[i].p - p[j].p).length())
        .fold(0.0, f64::max);
    let mut best = far + longest * COVER_PER_EDGE;
    let near = [p[0].near, p[1].near, p[2].near];
    let mut distinct = near;
    distinct.sort_unstable();
    let count = dedup_sorted(&mut distinct);
    let distinct = &distinct[..count];
    for &t in distinct {
        let mut worst = 0.0f64;
        for q in p {
            let d = if q.near == t {
                q.d
            } else {
                to.dist.triangle_distance(q.p, t).unwrap_or(f64::INFINITY)
            };
            worst = worst.max(d);
            if worst >= best {
                break;
            }
        }
        best = best.min(worst);
    }
    if best <= level {
        return best;
    }
    for (i, &s) in distinct.iter().enumerate() {
        for &t in &distinct[i + 1..] {
            if let Some(ub) = pair_bound(to.dist, p, s, t, best) {
                best = best.min(ub);
            }
        }
    }
    if best <= level {
        return best;
    }
    // The vertices of `to` shared by every nearest triangle (a piece around such a vertex).
    let corners_of = |t: u32| to.mesh.triangles.get(t as usize).copied();
    if let (Some(t0), Some(t1), Some(t2)) = (
        corners_of(near[0]),
        corners_of(near[1]),
        corners_of(near[2]),
    ) {
        for v in t0 {
            if t1.contains(&v) && t2.contains(&v) {
                best = best.min(vertex_bound(to, p, v, best));
            }
        }
    }
    best
}

/// Moves the distinct values of the sorted `a` to its front; returns how many there are.
fn dedup_sorted(a: &mut [u32; 3]) -> usize {
    let mut n = 1;
    for i in 1..3 {
        if a[i] != a[n - 1] {
            a[n] = a[i];
            n += 1;
        }
    }
    n
}

/// Stars of more triangles than this are not tried as a flat patch (a CAD fan's centre: every
/// piece near it would scan its thousands of triangles); the pieces there are split instead.
pub const STAR_LIMIT: usize = 64;

/// The bound over the piece `p` around the vertex `v` of `to`: the distance to `v` itself
/// (convex), and, where `v`'s star is within `delta` of a plane, projects onto it without
/// folding and holds the projection of the whole piece, the distance to that plane (affine)
/// plus `delta`. Returns `best` when neither is smaller.
fn vertex_bound(to: &Target<'_>, p: &[Probe; 3], v: u32, best: f64) -> f64 {
    let c = to.position(v);
    let mut bound = p
        .iter()
        .map(|q| (q.p - c).length())
        .fold(0.0, f64::max)
        .min(best);
    let star = to.star(v);
    if star.is_empty() || star.len() > STAR_LIMIT {
        return bound;
    }
    let tri = |t: u32| to.mesh.triangles[t as usize].map(|i| to.position(i));
    let mut area = DVec3::ZERO;
    for &t in star {
        let [a, b, cc] = tri(t);
        area += (b - a).cross(cc - a);
    }
    let n = area.normalize_or_zero();
    if n == DVec3::ZERO {
        return bound;
    }
    let mut delta = 0.0f64;
    for &t in star {
        for q in tri(t) {
            delta = delta.max(n.dot(q - c).abs());
        }
    }
    let flat = p.iter().map(|q| n.dot(q.p - c).abs()).fold(0.0, f64::max) + delta;
    if flat >= bound {
        return bound;
    }
    // In the plane: a frame (x, y) with x, y square to n.
    let x = n.any_orthonormal_vector();
    let y = n.cross(x);
    let flat2 = |q: DVec3| glam::DVec2::new(x.dot(q - c), y.dot(q - c));
    let cross2 = |o: glam::DVec2, a: glam::DVec2, b: glam::DVec2| (a - o).perp_dot(b - o);
    // No folding: every projected star triangle keeps its orientation, by a margin.
    let scale = star
        .iter()
        .flat_map(|&t| tri(t))
        .map(|q| (q - c).length_squared())
        .fold(0.0, f64::max);
    let margin = 1e-12 * scale;
    let mut boundary: Vec<(u32, u32)> = Vec::new();
    for &t in star {
        let [a, b, cc] = tri(t).map(flat2);
        if cross2(a, b, cc) <= margin {
            return bound;
        }
        let ids = to.mesh.triangles[t as usize];
        for k in 0..3 {
            let (u, w) = (ids[k], ids[(k + 1) % 3]);
            // An edge seen once among the star's triangles bounds the star (by its reverse
            // being absent; the star's triangles are consistently oriented if projection kept
            // every one positive).
            let twin = star.iter().any(|&o| {
                let oi = to.mesh.triangles[o as usize];
                (0..3).any(|m| oi[m] == w && oi[(m + 1) % 3] == u)
            });
            if !twin {
                boundary.push((u, w));
            }
        }
    }
    // The angles at `v` of the projected star add up to one turn at most: it does not wrap.
    let mut turn = 0.0;
    for &t in star {
        let ids = to.mesh.triangles[t as usize];
        let k = ids.iter().position(|&i| i == v).unwrap_or(0);
        let (a, b) = (
            flat2(to.position(ids[(k + 1) % 3])),
            flat2(to.position(ids[(k + 2) % 3])),
        );
        turn += a.perp_dot(b).atan2(a.dot(b));
    }
    if turn > std::f64::consts::TAU * (1.0 + 1e-9) {
        return bound;
    }
    // The piece's projection inside the star: its corners in some star triangle, and no
    // boundary edge of the star meeting it.
    let corners = p.map(|q| flat2(q.p));
    let inside = |q: glam::DVec2| {
        star.iter().any(|&t| {
            let [a, b, cc] = tri(t).map(flat2);
            cross2(a, b, q) > margin && cross2(b, cc, q) > margin && cross2(cc, a, q) > margin
        })
    };
    if !corners.iter().all(|&q| inside(q)) {
        return bound;
    }
    let meets = |u: glam::DVec2, w: glam::DVec2| {
        (0..3).any(|k| {
            let (a, b) = (corners[k], corners[(k + 1) % 3]);
            let s1 = cross2(a, b, u);
            let s2 = cross2(a, b, w);
            let s3 = cross2(u, w, a);
            let s4 = cross2(u, w, b);
            s1 * s2 <= margin * margin && s3 * s4 <= margin * margin
        })
    };
    if boundary
        .iter()
        .any(|&(u, w)| meets(flat2(to.position(u)), flat2(to.position(w))))
    {
        return bound;
    }
    bound = bound.min(flat);
    bound
}

/// The bound over the piece `p` from two triangles `s` and `t` of `to` that share an edge: the
/// piece is cut by the plane through that edge that bisects the pair's dihedral angle, each
/// part bounded by its triangle at its corners (the distance to a triangle is convex and the
/// parts are convex polygons); any plane would give a bound, that one is where the nearest
/// of the two changes. `None` when the two share no edge, or when the bound cannot beat
/// `best`.
fn pair_bound(to: &SurfaceDistance, p: &[Probe; 3], s: u32, t: u32, best: f64) -> Option<f64> {
    let (cs, ct) = (to.triangle_corners(s)?, to.triangle_corners(t)?);
    let mut shared = (0..3).filter(|&k| ct.contains(&cs[k]));
    let (Some(k0), Some(k1), None) = (shared.next(), shared.next(), shared.next()) else {
        return None;
    };
    let (a, b) = (cs[k0], cs[k1]);
    let far_s = cs[3 - k0 - k1];
    let far_t = *ct.iter().find(|q| **q != a && **q != b)?;
    let e = (b - a).normalize_or_zero();
    let across = |c: DVec3| (c - a - e * e.dot(c - a)).normalize_or_zero();
    let (us, ut) = (across(far_s), across(far_t));
    let mut w = us + ut;
    if w.length_squared() < 1e-12 {
        // A flat pair: the plane through the edge, square to both triangles.
        w = e.cross(us);
    }
    let m = e.cross(w).normalize_or_zero();
    if m == DVec3::ZERO || e == DVec3::ZERO {
        return None;
    }
    let sign = if m.dot(far_s - a) >= 0.0 { 1.0 } else { -1.0 };
    let h = |x: DVec3| sign * m.dot(x - a);
    let f = |x: DVec3, tri: u32, q: Option<&Probe>| match q {
        Some(q) if q.near == tri => Some(q.d),
        _ => to.triangle_distance(x, tri),
    };
    let mut worst = 0.0f64;
    for k in 0..3 {
        let (q, r) = (&p[k], &p[(k + 1) % 3]);
        let (hq, hr) = (h(q.p), h(r.p));
        let d = if hq >= 0.0 {
            f(q.p, s, Some(q))?
        } else {
            f(q.p, t, Some(q))?
        };
        worst = worst.max(d);
        if (hq >= 0.0) != (hr >= 0.0) {
            // The edge crosses the plane: its crossing point ends both parts.
            let x = q.p + (r.p - q.p) * (hq / (hq - hr));
            worst = worst.max(f(x, s, None)?).max(f(x, t, None)?);
        }
        if worst >= best {
            return None;
        }
    }
    Some(worst)
}

/// What the rounding of the distances at the piece's corners may add: a few units in the last
/// place of its largest coordinate (a piece on the other surface measures about that, not 0).
fn rounding(p: &[Probe; 3]) -> f64 {
    let scale = p
        .iter()
        .flat_map(|q| q.p.to_array())
        .map(f64::abs)
        .fold(0.0, f64::max);
    16.0 * f64::EPSILON * scale
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(z: f64) -> IndexedMesh {
        IndexedMesh {
            positions: vec![[0., 0., z], [1., 0., z], [1., 1., z], [0., 1., z]],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
        }
    }

    #[test]
    fn parallel_planes_measure_their_gap() {
        let to = square(0.0);
        let r = one_sided(&square(0.25), &to, &SurfaceDistance::new(&to));
        assert!(r.converged);
        assert!(
            (r.lower - 0.25).abs() < 1e-15 && (r.upper - 0.25).abs() < 1e-15,
            "{r:?}"
        );
    }

    #[test]
    fn a_distance_inside_the_triangles_is_found() {
        // A tent over the unit square, its ridge (y = 0.5) at height h. From the square to the
        // tent every vertex of the square is on the tent (distance 0): the largest distance is
        // under the ridge, inside the square's triangles, from (x, 0.5, 0) to either slope.
        let h = 0.3;
        let tent = IndexedMesh {
            positions: vec![
                [0., 0., 0.],
                [1., 0., 0.],
                [1., 0.5, h],
                [0., 0.5, h],
                [1., 1., 0.],
                [0., 1., 0.],
            ],
            triangles: vec![[0, 1, 2], [0, 2, 3], [3, 2, 4], [3, 4, 5]],
        };
        let r = one_sided(&square(0.0), &tent, &SurfaceDistance::new(&tent));
        let exact = 0.5 * h / (0.25 + h * h).sqrt();
        assert!(r.converged, "{r:?}");
        assert!(
            r.lower <= exact + 1e-15 && r.upper >= exact - 1e-15,
            "{r:?} {exact}"
        );
        assert!(
            r.upper <= exact * (1.0 + HAUSDORFF_TOLERANCE) + 1e-15,
            "{r:?} {exact}"
        );
        // The other way the ridge's vertices are the farthest points: h exactly.
        let flat = square(0.0);
        let up = one_sided(&tent, &flat, &SurfaceDistance::new(&flat));
        assert_eq!((up.lower, up.upper), (h, h), "{up:?}");
    }

    #[test]
    fn a_surface_measures_about_zero_from_itself() {
        let s = square(3.0);
        let r = one_sided(&s, &s, &SurfaceDistance::new(&s));
        assert!(r.upper < 1e-14, "{r:?}");
    }

    #[test]
    fn empty_surfaces() {
        let s = square(0.0);
        let none = IndexedMesh {
            positions: vec![[0.0; 3]],
            triangles: vec![],
        };
        assert_eq!(one_sided(&none, &s, &SurfaceDistance::new(&s)).upper, 0.0);
        assert_eq!(
            one_sided(&s, &none, &SurfaceDistance::new(&none)).upper,
            f64::INFINITY
        );
    }
}

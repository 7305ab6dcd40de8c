//! The cheap shape bound behind `max_hausdorff_rel` (see the module docs of [`super`]).
//!
//! Every face carries `err(f)`, an estimate of how far it may lie from the input surface (0 on
//! the input). Removing `v` replaces its star `S` by a patch `P`; each patch face gets
//! `max_{s in S} err(s) + delta`, where `delta` is the local move: the larger of the distance
//! from `v` to the patch and the distances from the patch's sample points (centroids and edge
//! midpoints; the midpoints of hole boundary edges lie on the star and are skipped) to the old
//! star. The sum accumulates along chains of removals, like the error
//! quadrics' bounds do, and costs `O(|S| |P|)` per removal. It is an estimate, not a proof (the
//! samples can miss the farthest point), which is why the exact Hausdorff distance is measured at
//! the end and reported.

use super::predicates::succ;
use crate::geom::DVec3;

/// The point of a triangle closest to a point (robust to slivers): the shared kernel.
pub use crate::geom::closest_point_on_triangle;

/// The distance from `p` to triangle (a, b, c).
#[inline]
pub fn point_triangle_distance(p: DVec3, t: [DVec3; 3]) -> f64 {
    (closest_point_on_triangle(p, t[0], t[1], t[2]) - p).length()
}

/// The local move of replacing the star of `center` (cone over `ring`) by `patch`: the larger
/// of the distance from `center` to the patch and the largest distance from a patch sample
/// (centroid, diagonal midpoints) to the star. See the [module docs](self).
///
/// # Performance
///
/// `O(|S| |P|)` point-triangle distances at worst, but nearly always one per sample, with the
/// same result bit for bit (tested against the plain double loop): a sample's distance to the
/// star only matters when it exceeds the largest found so far (which starts as the centre's
/// distance to the patch, nearly always the answer), so it suffices to find one star triangle
/// at most that far. The candidate is the star triangle whose wedge around the centre holds the
/// sample, found by walking the spokes from one of the sample's corners in a 2-D projection
/// along the star normal (a few multiplications per spoke). Its distance is the plain loop's
/// own, so accepting it is exact; when it is too far (a sample that moved more, or a ring that
/// is not star-shaped in the projection) the sample takes `SpokePlanes::star_distance2`, the full
/// pruned scan. The walk replaced a scan of spoke-plane bounds that was half of this
/// function's instructions. The centre's distance to the patch measures first the patch
/// triangles whose projection holds the centre and skips most others by a lateral bound (one
/// point-triangle distance per call instead of `|P|`, nearly always).
pub fn local_move(center: DVec3, ring: &[DVec3], patch: &[[u32; 3]]) -> f64 {
    local_move_or_bound(center, ring, patch, true)
}

/// The first term of [`local_move`] alone: the distance from `center` to the patch, or 0 when
/// it is not finite. A lower bound of [`local_move`] (its maximum starts there), equal to it bit
/// for bit when no sample is farther, which is nearly always; the simplifier queues a re-keyed
/// vertex with it and measures the samples only when the vertex reaches the top.
pub fn patch_distance(center: DVec3, ring: &[DVec3], patch: &[[u32; 3]]) -> f64 {
    local_move_or_bound(center, ring, patch, false)
}

/// [`local_move`], or with `samples = false` [`patch_distance`].
#[inline]
fn local_move_or_bound(center: DVec3, ring: &[DVec3], patch: &[[u32; 3]], samples: bool) -> f64 {
    let n = ring.len();
    if n > MAX_PRUNED_RING {
        return local_move_plain(center, ring, patch, samples);
    }
    let tri = |t: &[u32; 3]| {
        [
            ring[t[0] as usize],
            ring[t[1] as usize],
            ring[t[2] as usize],
        ]
    };
    let mut n_star = DVec3::ZERO;
    for i in 0..n {
        n_star += (ring[i] - center).cross(ring[succ(i, n)] - center);
    }
    // The ring projected along the star normal, in the orthonormal frame (u, w) with u x w
    // along `n_star`. The walks read only signs of 2-D cross products, and a sample's
    // projection is the sum of its corners' (a positive multiple of their mean). A degenerate
    // frame (zero or NaN) makes every walk fail, so those samples take the full scan.
    // The frame is normalised, so that the projection is 1-Lipschitz for the patch bounds.
    let u = n_star.cross(ring[0] - center);
    let w = n_star.cross(u);
    let (u, w) = (u / u.length(), w / w.length());
    let mut flat = [(0.0f64, 0.0f64); MAX_PRUNED_RING];
    let mut extent2 = 0.0f64;
    for (f, &r) in flat.iter_mut().zip(ring) {
        let e = r - center;
        *f = (u.dot(e), w.dot(e));
        extent2 = extent2.max(e.length_squared());
    }
    let cross2 = |a: (f64, f64), b: (f64, f64)| a.0 * b.1 - a.1 * b.0;
    // Squared distances throughout: `sqrt` is monotone and correctly rounded, so the max of the
    // mins of squares, rooted at the end, is the plain loop's value bit for bit.
    //
    // The centre's distance to the patch: first the patch triangles whose projection holds
    // the centre (the origin), then the others unless an edge's line separates them from the
    // origin by more than the nearest so far. The projection is 1-Lipschitz, so that lateral
    // distance is a lower bound; the margin (relative 1e-9 and 1e-9 of the ring's extent)
    // covers the rounding of both it and the kernel, so a skipped triangle is farther in floating
    // point too and the minimum is the plain loop's.
    let to_patch2 = if patch.len() > MAX_PRUNED_RING {
        patch
            .iter()
            .map(|t| point_triangle_distance2(center, tri(t)))
            .fold(f64::INFINITY, f64::min)
    } else {
        // Per triangle, the squared length and 2-D cross product of one edge whose line
        // separates it from the origin (length 0: none, the projection holds the origin or is
        // degenerate or NaN; never skipped).
        let mut sep = [(0.0f64, 0.0f64); MAX_PRUNED_RING];
        let mut best2 = f64::INFINITY;
        for (sp, t) in sep.iter_mut().zip(patch) {
            let [a, b, c] = t.map(|k| flat[k as usize]);
            let o = cross2((b.0 - a.0, b.1 - a.1), (c.0 - a.0, c.1 - a.1));
            let edge = |p: (f64, f64), q: (f64, f64)| {
                let s = cross2(p, q);
                (o * s < 0.0).then(|| ((q.0 - p.0).powi(2) + (q.1 - p.1).powi(2), s * s))
            };
            match edge(a, b).or_else(|| edge(b, c)).or_else(|| edge(c, a)) {
                Some(e) => *sp = e,
                None => best2 = best2.min(point_triangle_distance2(center, tri(t))),
            }
        }
        let slack = 1e-9 * extent2.sqrt();
        let threshold = |best2: f64| {
            let b = (best2.sqrt() + slack) * (1.0 + 1e-9);
            b * b
        };
        let mut thr = threshold(best2);
        for (&(len2, s2), t) in sep.iter().zip(patch) {
            // Held (len2 == 0: already measured), or separated by more than the nearest.
            if len2 == 0.0 || s2 > thr * len2 {
                continue;
            }
            let d = point_triangle_distance2(center, tri(t));
            if d < best2 {
                best2 = d;
                thr = threshold(best2);
            }
        }
        best2
    };
    let wrap = |i: usize| if i >= n { i - n } else { i };
    // The wedge (star triangle `i`, between spokes `i` and `i + 1`) holding `q`: where the
    // side of `q` to the spokes turns from left (>= 0) to right, walked from spoke `start`.
    let wedge = |q: (f64, f64), start: usize| -> Option<usize> {
        let left = |j: usize| flat[j].0 * q.1 - flat[j].1 * q.0 >= 0.0;
        if left(start) {
            let mut i = start;
            for _ in 0..n {
                let j = wrap(i + 1);
                if !left(j) {
                    return Some(i);
                }
                i = j;
            }
        } else {
            let mut j = start;
            for _ in 0..n {
                j = if j == 0 { n - 1 } else { j - 1 };
                if left(j) {
                    return Some(j);
                }
            }
        }
        None
    };
    let mut worst2: f64 = if to_patch2.is_finite() {
        to_patch2
    } else {
        0.0
    };
    if !samples {
        return worst2.sqrt();
    }
    // Built on the first sample the walk does not settle (rare).
    let mut spokes: Option<SpokePlanes> = None;
    let mut to_star2 = |p: DVec3, q: (f64, f64), start: u32, worst2: f64| {
        if let Some(i) = wedge(q, start as usize) {
            let d = point_triangle_distance2(p, [center, ring[i], ring[wrap(i + 1)]]);
            if d <= worst2 {
                return d;
            }
        }
        spokes
            .get_or_insert_with(|| SpokePlanes::new(center, ring, n_star))
            .star_distance2(p, center, ring, worst2)
    };
    // Midpoints of hole boundary edges lie on the star (distance 0): only the diagonals'
    // midpoints are sampled, each once (from the triangle where it runs from low to high).
    let is_ring_edge = |x: u32, y: u32| {
        let (lo, hi) = (x.min(y), x.max(y));
        hi - lo == 1 || (lo == 0 && hi as usize == n - 1)
    };
    let add = |a: (f64, f64), b: (f64, f64)| (a.0 + b.0, a.1 + b.1);
    // Each patch triangle's samples, gathered first so that `to_star2` has one call site (it
    // is inlined then). The walk starts at the middle corner of a centroid and halfway between
    // the ends of a diagonal: near the wedge, in index order.
    let mut samples = [(DVec3::ZERO, (0.0f64, 0.0f64), 0u32); 4];
    for t in patch {
        let [a, b, c] = tri(t);
        let [fa, fb, fc] = t.map(|k| flat[k as usize]);
        samples[0] = ((a + b + c) / 3.0, add(add(fa, fb), fc), t[1]);
        let mut m = 1;
        for s in 0..3 {
            let (x, y) = (t[s], t[(s + 1) % 3]);
            if x < y && !is_ring_edge(x, y) {
                let mid = 0.5 * (ring[x as usize] + ring[y as usize]);
                let q = add(flat[x as usize], flat[y as usize]);
                samples[m] = (mid, q, (x + y) / 2);
                m += 1;
            }
        }
        for &(p, q, start) in &samples[..m] {
            worst2 = worst2.max(to_star2(p, q, start, worst2));
        }
    }
    worst2.sqrt()
}

/// The spoke planes of a star, for [`local_move`]'s full scan: plane `j` holds the spoke
/// (center, ring[j]) and the star normal. Star triangle `i` lies on one side of plane `i` and
/// of plane `i + 1` (the sides of its third corner), so a point strictly on the other side of
/// either is at least that plane's distance away from it.
struct SpokePlanes {
    planes: [DVec3; MAX_PRUNED_RING],
    /// The side of triangle i's third corner for plane i (`next`) and plane i + 1 (`prev`).
    sides: [(f64, f64); MAX_PRUNED_RING],
    /// The bounds of a scan's first pass, reused by its second (every one is computed in the
    /// first pass when it does not return).
    lbs: [f64; MAX_PRUNED_RING],
    /// Where the previous scan ended.
    hint: usize,
}

impl SpokePlanes {
    fn new(center: DVec3, ring: &[DVec3], n_star: DVec3) -> Self {
        let n = ring.len();
        let mut planes = [DVec3::ZERO; MAX_PRUNED_RING];
        for (j, pl) in planes.iter_mut().enumerate().take(n) {
            let w = n_star.cross(ring[j] - center);
            let len = w.length();
            *pl = if len > 0.0 { w / len } else { DVec3::ZERO };
        }
        let mut sides = [(0.0f64, 0.0f64); MAX_PRUNED_RING];
        for (i, sd) in sides.iter_mut().enumerate().take(n) {
            let j = succ(i, n);
            *sd = (
                planes[i].dot(ring[j] - center),
                planes[j].dot(ring[i] - center),
            );
        }
        SpokePlanes {
            planes,
            sides,
            lbs: [0.0; MAX_PRUNED_RING],
            hint: 0,
        }
    }

    /// The squared distance from `p` to the star, only as far as needed to tell whether it
    /// exceeds `worst2` (when it does not, the value returned is some distance <= worst2).
    ///
    /// The answer does not depend on the order of the scan (the nearest triangle is never
    /// pruned, so an early return happens exactly when the minimum is <= worst2), so each scan
    /// starts at the triangle where the previous one ended.
    fn star_distance2(&mut self, p: DVec3, center: DVec3, ring: &[DVec3], worst2: f64) -> f64 {
        let n = ring.len();
        let q = p - center;
        // Index wraps by compare, not `%`: an integer division per use was a visible cost.
        let wrap = |i: usize| if i >= n { i - n } else { i };
        let (planes, sides) = (&self.planes, &self.sides);
        let bound = |i: usize| {
            let j = wrap(i + 1);
            let (next, prev) = sides[i];
            let (di, dj) = (planes[i].dot(q), planes[j].dot(q));
            let mut lb = 0.0f64;
            if di * next < 0.0 {
                lb = lb.max(di.abs());
            }
            if dj * prev < 0.0 {
                lb = lb.max(dj.abs());
            }
            lb
        };
        let mut best2 = f64::INFINITY;
        // The triangles the sample is not separated from first (usually the one under it),
        // then the others unless their bound shows them farther than the nearest so far.
        for pass in 0..2 {
            for k in 0..n {
                let i = wrap(self.hint + k);
                let lb = if pass == 0 {
                    self.lbs[i] = bound(i);
                    self.lbs[i]
                } else {
                    self.lbs[i]
                };
                if (pass == 0) != (lb == 0.0) {
                    continue;
                }
                if lb > 0.0 && best2.is_finite() && lb * lb > best2 * (1.0 + 1e-9) {
                    continue;
                }
                best2 = best2.min(point_triangle_distance2(
                    p,
                    [center, ring[i], ring[wrap(i + 1)]],
                ));
                if best2 <= worst2 {
                    self.hint = i;
                    return best2;
                }
            }
        }
        best2
    }
}

/// Rings longer than this take the unpruned loop (same result; the worker patches at most 48,
/// and valences above 16 are rare): the pruned loop's arrays live on the stack and are
/// cleared per call.
const MAX_PRUNED_RING: usize = 16;

/// The squared distance from `p` to triangle (a, b, c).
#[inline]
fn point_triangle_distance2(p: DVec3, t: [DVec3; 3]) -> f64 {
    (closest_point_on_triangle(p, t[0], t[1], t[2]) - p).length_squared()
}

/// [`local_move`] without pruning: the definition (with `samples = false`, [`patch_distance`]).
fn local_move_plain(center: DVec3, ring: &[DVec3], patch: &[[u32; 3]], samples: bool) -> f64 {
    let n = ring.len();
    let tri = |t: &[u32; 3]| {
        [
            ring[t[0] as usize],
            ring[t[1] as usize],
            ring[t[2] as usize],
        ]
    };
    let to_patch = patch
        .iter()
        .map(|t| point_triangle_distance(center, tri(t)))
        .fold(f64::INFINITY, f64::min);
    let to_star = |p: DVec3| {
        (0..n)
            .map(|i| point_triangle_distance(p, [center, ring[i], ring[(i + 1) % n]]))
            .fold(f64::INFINITY, f64::min)
    };
    let mut worst: f64 = if to_patch.is_finite() { to_patch } else { 0.0 };
    if !samples {
        return worst;
    }
    let is_ring_edge = |x: u32, y: u32| {
        let (lo, hi) = (x.min(y), x.max(y));
        hi - lo == 1 || (lo == 0 && hi as usize == n - 1)
    };
    for t in patch {
        let [a, b, c] = tri(t);
        worst = worst.max(to_star((a + b + c) / 3.0));
        for s in 0..3 {
            let (x, y) = (t[s], t[(s + 1) % 3]);
            if x < y && !is_ring_edge(x, y) {
                worst = worst.max(to_star(0.5 * (ring[x as usize] + ring[y as usize])));
            }
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_points_in_every_voronoi_region() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        let cases = [
            (DVec3::new(0.2, 0.2, 1.0), DVec3::new(0.2, 0.2, 0.0)), // face
            (DVec3::new(-1.0, -1.0, 0.0), a),                       // vertex a
            (DVec3::new(2.0, -0.5, 0.0), b),                        // vertex b
            (DVec3::new(-0.5, 2.0, 0.0), c),                        // vertex c
            (DVec3::new(0.5, -1.0, 0.0), DVec3::new(0.5, 0.0, 0.0)), // edge ab
            (DVec3::new(-1.0, 0.5, 0.0), DVec3::new(0.0, 0.5, 0.0)), // edge ac
            (DVec3::new(1.0, 1.0, 0.0), DVec3::new(0.5, 0.5, 0.0)), // edge bc
        ];
        for (p, want) in cases {
            let got = closest_point_on_triangle(p, a, b, c);
            assert!((got - want).length() < 1e-12, "{p:?}: {got:?} vs {want:?}");
        }
        // Degenerate triangle: still the nearest point of the segment.
        let got = closest_point_on_triangle(DVec3::new(0.5, 1.0, 0.0), a, b, 2.0 * b);
        assert!((got - DVec3::new(0.5, 0.0, 0.0)).length() < 1e-12);
    }

    #[test]
    fn local_move_is_the_height_of_a_tent() {
        let ring = [
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(-1.0, 0.0, 0.0),
            DVec3::new(0.0, -1.0, 0.0),
        ];
        let patch = [[0, 1, 2], [0, 2, 3]];
        let d = local_move(DVec3::new(0.0, 0.0, 0.25), &ring, &patch);
        assert!((d - 0.25).abs() < 1e-12, "{d}");
        assert_eq!(local_move(DVec3::ZERO, &ring, &patch), 0.0);
    }

    #[test]
    fn pruned_local_move_and_its_bound_equal_the_plain_loop_bit_for_bit() {
        let mut r = crate::test_rng::unit(0x853c_49e6_748f_ea9b);
        let mut nonzero = 0;
        let mut tight = 0;
        for trial in 0..20_000 {
            let n = 3 + trial % 18; // past MAX_PRUNED_RING too
            let bump = 0.6 * (r() - 0.5);
            let center = DVec3::new(0.1 * (r() - 0.5), 0.1 * (r() - 0.5), bump);
            let ring: Vec<DVec3> = (0..n)
                .map(|i| {
                    let t = std::f64::consts::TAU * (i as f64 + 0.4 * r()) / n as f64;
                    let len = 0.5 + r();
                    DVec3::new(len * t.cos(), len * t.sin(), 0.5 * (r() - 0.5))
                })
                .collect();
            // A fan patch from a random corner: a valid triangulation of the ring's indices.
            let k = (r() * n as f64) as u32 % n as u32;
            let m = n as u32;
            let patch: Vec<[u32; 3]> = (1..m - 1)
                .map(|j| [k, (k + j) % m, (k + j + 1) % m])
                .collect();
            let pruned = local_move(center, &ring, &patch);
            let plain = local_move_plain(center, &ring, &patch, true);
            assert_eq!(pruned.to_bits(), plain.to_bits(), "trial {trial}");
            let bound = patch_distance(center, &ring, &patch);
            let plain_bound = local_move_plain(center, &ring, &patch, false);
            assert_eq!(bound.to_bits(), plain_bound.to_bits(), "trial {trial}");
            assert!(bound <= pruned, "trial {trial}: {bound} > {pruned}");
            if bound == pruned {
                tight += 1;
            }
            if plain > 0.0 {
                nonzero += 1;
            }
        }
        assert!(nonzero > 19_000);
        // Random rings are rougher than a mesh's stars, yet the bound is often the answer.
        assert!(tight > 5_000 && tight < 20_000, "{tight}");
    }

    /// Rings the walk can get wrong: saddles, non-convex and non-star-shaped rings (spokes
    /// out of angular order), slivers (spokes almost along each other, near-duplicate ring
    /// points, a centre almost on a spoke), nearly flat stars and patches that move more than
    /// the centre does; strip as well as fan patches.
    #[test]
    fn walked_local_move_equals_the_plain_loop_on_hard_rings() {
        let mut r = crate::test_rng::unit(0x2545_f491_4f6c_dd1d);
        let (mut beyond_centre, mut kinds_seen) = (0, [0usize; 6]);
        for trial in 0..30_000 {
            let n = 3 + trial % 14;
            let kind = (trial / 14) % 6;
            kinds_seen[kind] += 1;
            let m = n as u32;
            let ring: Vec<DVec3> = (0..n)
                .map(|i| {
                    let mut t = std::f64::consts::TAU * (i as f64 + 0.4 * r()) / n as f64;
                    let mut len = 0.5 + r();
                    let mut z = 0.3 * (r() - 0.5);
                    match kind {
                        0 => z = 0.4 * (2.0 * t).cos() + 0.01 * r(), // saddle
                        1 => z = 0.3 * (3.0 * t).cos(),              // monkey saddle
                        2 => len = if i % 2 == 0 { 1.5 } else { 0.15 + 0.1 * r() }, // non-convex
                        3 => t += 2.5 * (r() - 0.5) * std::f64::consts::TAU / n as f64, // out of order
                        4 => {
                            // Slivers: spokes in near-coincident pairs, some nearly duplicate.
                            t = std::f64::consts::TAU
                                * ((i / 2) as f64 + 1e-7 * r() * (i % 2) as f64)
                                / n.div_ceil(2) as f64;
                            if i % 3 == 0 {
                                len = 1.0 + 1e-9 * r();
                            }
                        }
                        _ => z = 1e-12 * (r() - 0.5), // nearly flat
                    }
                    DVec3::new(len * t.cos(), len * t.sin(), z)
                })
                .collect();
            let center = match kind {
                4 if trial % 2 == 0 => ring[0] * (1e-3 * r()), // almost on a spoke
                5 => DVec3::new(0.05 * (r() - 0.5), 0.05 * (r() - 0.5), 1e-12 * r()),
                _ => DVec3::new(0.1 * (r() - 0.5), 0.1 * (r() - 0.5), 0.4 * (r() - 0.5)),
            };
            let k = (r() * n as f64) as u32 % m;
            let patch: Vec<[u32; 3]> = if trial % 2 == 0 {
                (1..m - 1)
                    .map(|j| [k, (k + j) % m, (k + j + 1) % m])
                    .collect()
            } else {
                // A zigzag strip from corner k: lo, hi walk towards each other.
                let (mut lo, mut hi) = (k, (k + m - 1) % m);
                let mut tris = Vec::new();
                for s in 0..m - 2 {
                    if s % 2 == 0 {
                        let nlo = (lo + 1) % m;
                        tris.push([lo, nlo, hi]);
                        lo = nlo;
                    } else {
                        let nhi = (hi + m - 1) % m;
                        tris.push([lo, nhi, hi]);
                        hi = nhi;
                    }
                }
                tris
            };
            let pruned = local_move(center, &ring, &patch);
            let plain = local_move_plain(center, &ring, &patch, true);
            assert_eq!(
                pruned.to_bits(),
                plain.to_bits(),
                "trial {trial} kind {kind}"
            );
            let to_patch = patch
                .iter()
                .map(|t| point_triangle_distance(center, t.map(|v| ring[v as usize])))
                .fold(f64::INFINITY, f64::min);
            if plain > to_patch {
                beyond_centre += 1;
            }
        }
        // The full scan's path (a sample farther than the centre) is exercised too.
        assert!(beyond_centre > 1_000, "{beyond_centre}");
        assert!(kinds_seen.iter().all(|&c| c > 4_000));
    }
}

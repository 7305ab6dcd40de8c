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
/// `O(|S| |P|)` point-triangle distances at worst, but most are pruned, with the same result
/// (tested against the plain double loop): a sample's distance to the star only matters when it
/// exceeds the largest found so far, so its scan over the star stops as soon as one star
/// triangle is closer than that; and a star triangle separated from the sample by one of the
/// planes through a spoke and the star normal, farther than the nearest triangle found, is
/// skipped. The scan starts with the triangles no spoke plane separates from the sample
/// (usually the one under it). This was half of the instructions of a run.
pub fn local_move(center: DVec3, ring: &[DVec3], patch: &[[u32; 3]]) -> f64 {
    let n = ring.len();
    if n > MAX_PRUNED_RING {
        return local_move_plain(center, ring, patch);
    }
    let tri = |t: &[u32; 3]| {
        [
            ring[t[0] as usize],
            ring[t[1] as usize],
            ring[t[2] as usize],
        ]
    };
    // Squared distances throughout: `sqrt` is monotone and correctly rounded, so the max of the
    // mins of squares, rooted at the end, is the plain loop's value bit for bit.
    let to_patch2 = patch
        .iter()
        .map(|t| point_triangle_distance2(center, tri(t)))
        .fold(f64::INFINITY, f64::min);
    // Spoke planes: plane j holds the spoke (center, ring[j]) and the star normal. Star
    // triangle i lies on one side of plane i and of plane i + 1 (the sides of its third
    // corner), so a point strictly on the other side of either is at least that plane's
    // distance away from it.
    let mut n_star = DVec3::ZERO;
    for i in 0..n {
        n_star += (ring[i] - center).cross(ring[succ(i, n)] - center);
    }
    let mut planes = [DVec3::ZERO; MAX_PRUNED_RING];
    for (j, pl) in planes.iter_mut().enumerate().take(n) {
        let w = n_star.cross(ring[j] - center);
        let len = w.length();
        *pl = if len > 0.0 { w / len } else { DVec3::ZERO };
    }
    // The side of triangle i's third corner for plane i (`next`) and plane i + 1 (`prev`).
    let mut sides = [(0.0f64, 0.0f64); MAX_PRUNED_RING];
    for (i, sd) in sides.iter_mut().enumerate().take(n) {
        let j = succ(i, n);
        *sd = (
            planes[i].dot(ring[j] - center),
            planes[j].dot(ring[i] - center),
        );
    }
    let mut worst2: f64 = if to_patch2.is_finite() {
        to_patch2
    } else {
        0.0
    };
    // The sample's squared distance to the star, only as far as needed to tell whether it
    // exceeds `worst2` (when it does not, the value returned is some distance <= worst2).
    //
    // The answer does not depend on the order of the scan (the nearest triangle is never pruned,
    // so an early return happens exactly when the minimum is <= worst2), so each scan starts at
    // the triangle where the previous sample's ended: consecutive samples (a patch triangle's
    // centroid, then its diagonals' midpoints) lie over neighbouring star triangles.
    let mut hint = 0usize;
    // The bounds of the first pass, reused by the second (every one is computed in the first
    // pass when it does not return).
    let mut lbs = [0.0f64; MAX_PRUNED_RING];
    let mut to_star2 = |p: DVec3, worst2: f64| {
        let q = p - center;
        // Index wraps by compare, not `%`: an integer division per use was a visible cost.
        let wrap = |i: usize| if i >= n { i - n } else { i };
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
                let i = wrap(hint + k);
                let lb = if pass == 0 {
                    lbs[i] = bound(i);
                    lbs[i]
                } else {
                    lbs[i]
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
                    hint = i;
                    return best2;
                }
            }
        }
        best2
    };
    // Midpoints of hole boundary edges lie on the star (distance 0): only the diagonals'
    // midpoints are sampled, each once (from the triangle where it runs from low to high).
    let is_ring_edge = |x: u32, y: u32| {
        let (lo, hi) = (x.min(y), x.max(y));
        hi - lo == 1 || (lo == 0 && hi as usize == n - 1)
    };
    for t in patch {
        let [a, b, c] = tri(t);
        worst2 = worst2.max(to_star2((a + b + c) / 3.0, worst2));
        for s in 0..3 {
            let (x, y) = (t[s], t[(s + 1) % 3]);
            if x < y && !is_ring_edge(x, y) {
                let mid = 0.5 * (ring[x as usize] + ring[y as usize]);
                worst2 = worst2.max(to_star2(mid, worst2));
            }
        }
    }
    worst2.sqrt()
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

/// [`local_move`] without pruning: the definition.
fn local_move_plain(center: DVec3, ring: &[DVec3], patch: &[[u32; 3]]) -> f64 {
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
    fn pruned_local_move_equals_the_plain_loop_bit_for_bit() {
        let mut x = 0x853c_49e6_748f_ea9bu64;
        let mut r = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut nonzero = 0;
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
            let plain = local_move_plain(center, &ring, &patch);
            assert_eq!(pruned.to_bits(), plain.to_bits(), "trial {trial}");
            if plain > 0.0 {
                nonzero += 1;
            }
        }
        assert!(nonzero > 19_000);
    }
}

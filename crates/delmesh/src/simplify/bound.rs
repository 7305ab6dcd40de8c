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
/// (centroid, edge midpoints) to the star. See the [module docs](self).
pub fn local_move(center: DVec3, ring: &[DVec3], patch: &[[u32; 3]]) -> f64 {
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
    // Midpoints of hole boundary edges lie on the star (distance 0): only the diagonals'
    // midpoints are sampled, each once (from the triangle where it runs from low to high).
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
}

//! The local Delaunay test of the simplifier's hot loop, without trigonometry.
//!
//! An interior edge `(i, j)` with apexes `k` and `g` is NLD when the opposite angles satisfy
//! `alpha + beta > pi + NLD_TOLERANCE` ([`crate::geom::is_nld`] of
//! [`crate::geom::opposite_angle_sum`], two `atan2` per edge, which were a fifth of a run's time).
//! Both angles lie in `[0, pi]`, so the sign of `sin(alpha + beta)` decides the comparison with
//! `pi` everywhere except close to it, and
//!
//! ```text
//! sin(alpha + beta) = (|a x b| (c . d) + (a . b) |c x d|) / (|a| |b| |c| |d|)
//! ```
//!
//! with `a, b` the sides at `k` and `c, d` the sides at `g`. When `|sin| > GUARD` the answer is
//! certain (`sin x <= x`, so the sum is at least `GUARD` away from `pi`, far more than both the
//! tolerance and the rounding of this expression); inside the guard band, and for degenerate
//! input (a zero side), the exact angle test is run. The result is therefore the same as
//! `is_nld(opposite_angle_sum(..))`, which a test checks on random and cocircular quads.

use crate::geom::{doubled_area_vector, is_nld, opposite_angle_sum, DVec3};
use crate::mesh::{FaceId, Mesh, VertexId};

/// Whether moving `v` to `p` keeps its star proper and Delaunay: no star triangle degenerate
/// or turned further than `acos(cos_turn)` from `normal[f]` (its normal before the pass),
/// `face_ok(f, p_u, p_w)` for each star triangle `(v, u, w)`, and every spoke and link edge
/// locally Delaunay. The move test of the vertex fit and of the tangential relaxation, which
/// differ only in `face_ok` (an angle floor; collecting the star's smallest angle).
pub fn star_move_ok(
    mesh: &Mesh,
    normal: &[DVec3],
    cos_turn: f64,
    v: VertexId,
    p: DVec3,
    mut face_ok: impl FnMut(FaceId, DVec3, DVec3) -> bool,
) -> bool {
    for h in mesh.outgoing_halfedges(v) {
        let u = mesh.head(h);
        let pu = mesh.position(u);
        // The star triangle (v, u, w) left of spoke v -> u.
        if let Some(f) = mesh.face(h) {
            let w = mesh.head(mesh.next(h));
            let pw = mesh.position(w);
            if mesh.is_degenerate_triangle(p, pu, pw) {
                return false;
            }
            let n = doubled_area_vector(p, pu, pw).normalize_or_zero();
            if n.dot(normal[f.index()]) < cos_turn || !face_ok(f, pu, pw) {
                return false;
            }
            // Link edge (u, w): apexes v (moved) and the vertex beyond it.
            if let Some(g) = mesh.opposite_vertex(mesh.next(h).twin()) {
                if is_nld_quad(pu, pw, p, mesh.position(g)) {
                    return false;
                }
            }
        }
        // Spoke (v, u): both apexes are in the star.
        if let [Some(k), Some(g)] = mesh.opposite_vertices(h.edge()) {
            if is_nld_quad(p, pu, mesh.position(k), mesh.position(g)) {
                return false;
            }
        }
    }
    true
}

/// Below this `|sin(alpha + beta)|` the angle test decides.
const GUARD: f64 = 1e-7;

/// Whether the edge `(i, j)` with apexes `k` and `g` is NLD: the same answer as
/// `is_nld(opposite_angle_sum(i, j, k, g))`, mostly without `atan2` (see the [module
/// docs](self)).
#[inline]
pub fn is_nld_quad(i: DVec3, j: DVec3, k: DVec3, g: DVec3) -> bool {
    let (a, b) = (i - k, j - k);
    let (c, d) = (i - g, j - g);
    let l2 = a.length_squared() * b.length_squared() * c.length_squared() * d.length_squared();
    let num = a.cross(b).length() * c.dot(d) + a.dot(b) * c.cross(d).length();
    let s = num / l2.sqrt();
    if s > GUARD {
        false
    } else if s < -GUARD {
        true
    } else {
        // Near pi, or degenerate (NaN lands here too).
        is_nld(opposite_angle_sum(i, j, k, g))
    }
}

/// `(i + 1) % n` for `i < n`, without the integer division (ring walks run per evaluation).
#[inline]
pub(crate) fn succ(i: usize, n: usize) -> usize {
    if i + 1 == n {
        0
    } else {
        i + 1
    }
}

/// `(i + n - 1) % n` for `i < n`, without the integer division.
#[inline]
pub(crate) fn pred(i: usize, n: usize) -> usize {
    if i == 0 {
        n - 1
    } else {
        i - 1
    }
}

/// Relative band around `tan(floor)` inside which [`has_angle_below`] runs the `atan2` test.
const ANGLE_GUARD: f64 = 1e-9;

/// Whether triangle (a, b, c) has an interior angle below `floor` (radians, in `(0, pi/2)`;
/// `tan_floor = floor.tan()`): the same answer as `min(triangle_angles(a, b, c)) < floor`,
/// mostly without `atan2`.
///
/// A corner's angle is `atan2(|u x w|, u . w)`; for `u . w > 0` it is below `floor` exactly when
/// `|u x w| < (u . w) tan(floor)`, which decides outside a relative band of `ANGLE_GUARD` (1e-9)
/// (far wider than the rounding of `atan2` and of `tan`); a corner with `u . w <= 0` and a
/// nonzero cross product is at least `pi / 2`. Inside the band, and for degenerate corners,
/// the `atan2` of [`crate::geom::angle_between`] decides. Three trig calls per triangle were a
/// fifth of the pop-time checks.
#[inline]
pub fn has_angle_below(a: DVec3, b: DVec3, c: DVec3, floor: f64, tan_floor: f64) -> bool {
    let corner = |apex: DVec3, p: DVec3, q: DVec3| {
        let (u, w) = (p - apex, q - apex);
        let cr = u.cross(w).length();
        let d = u.dot(w);
        if d > 0.0 && cr > 0.0 {
            let t = d * tan_floor;
            if cr < t * (1.0 - ANGLE_GUARD) {
                return true;
            }
            if cr > t * (1.0 + ANGLE_GUARD) {
                return false;
            }
        } else if d <= 0.0 && cr > 0.0 {
            return false;
        }
        // In the band, degenerate, or NaN: the angle itself.
        cr.atan2(d) < floor
    };
    corner(a, b, c) || corner(b, c, a) || corner(c, a, b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::triangle_angles;

    #[test]
    fn angle_below_agrees_with_the_angle_test() {
        let mut u = crate::test_rng::unit(0x9e37_79b9_7f4a_7c15);
        let mut r = || u() * 2.0 - 1.0;
        let (mut below, mut total) = (0, 0);
        for floor_deg in [1.0f64, 10.0, 13.5, 30.0] {
            let floor = floor_deg.to_radians();
            let tf = floor.tan();
            let plain = |a: DVec3, b: DVec3, c: DVec3| {
                triangle_angles(a, b, c)
                    .into_iter()
                    .fold(f64::INFINITY, f64::min)
                    < floor
            };
            for _ in 0..50_000 {
                let p = |r: &mut dyn FnMut() -> f64| DVec3::new(r(), r(), 0.3 * r());
                let (a, b, c) = (p(&mut r), p(&mut r), p(&mut r));
                let want = plain(a, b, c);
                assert_eq!(
                    has_angle_below(a, b, c, floor, tf),
                    want,
                    "{a:?} {b:?} {c:?}"
                );
                below += usize::from(want);
                total += 1;
            }
            // Triangles whose smallest angle is the floor up to rounding, on both sides.
            for n in 0..2000 {
                let u = n as f64 * 1e-3;
                for eps in [0.0, 1e-15, -1e-15, 1e-12, -1e-12, 1e-9, -1e-9, 1e-7, -1e-7] {
                    let t = floor * (1.0 + eps);
                    let a = DVec3::new(u, 0.3 * u, 0.0);
                    let b = a + DVec3::new(1.0 + u, 0.0, 0.0);
                    let c = a + 0.8 * DVec3::new(t.cos(), t.sin(), 0.0);
                    assert_eq!(has_angle_below(a, b, c, floor, tf), plain(a, b, c));
                    total += 1;
                }
            }
        }
        // Degenerate: a repeated corner (atan2(0, 0) = 0) and a flat triangle.
        let z = DVec3::ZERO;
        for (a, b, c) in [(z, z, DVec3::X), (z, DVec3::X, 2.0 * DVec3::X)] {
            let floor = 0.1f64;
            let want = triangle_angles(a, b, c)
                .into_iter()
                .fold(f64::INFINITY, f64::min)
                < floor;
            assert_eq!(has_angle_below(a, b, c, floor, floor.tan()), want);
        }
        assert!(below > 1000 && total > 200_000, "{below} of {total}");
    }

    #[test]
    fn agrees_with_the_angle_test_on_random_and_cocircular_quads() {
        let mut u = crate::test_rng::unit(0x2545_f491_4f6c_dd1d);
        let mut r = || u() * 2.0 - 1.0;
        let mut checked = 0;
        for _ in 0..200_000 {
            let p = |r: &mut dyn FnMut() -> f64| DVec3::new(r(), r(), 0.3 * r());
            let (i, j, k, g) = (p(&mut r), p(&mut r), p(&mut r), p(&mut r));
            assert_eq!(
                is_nld_quad(i, j, k, g),
                is_nld(opposite_angle_sum(i, j, k, g)),
                "{i:?} {j:?} {k:?} {g:?}"
            );
            checked += 1;
        }
        // Four points on a circle: the sum is pi up to rounding, on both sides of the tolerance.
        for n in 0..2000 {
            let t = |u: f64| DVec3::new(u.cos(), u.sin(), 0.0);
            let u = n as f64 * 0.001;
            let (i, j) = (t(0.1 + u), t(2.0 + u));
            for eps in [0.0, 1e-12, -1e-12, 1e-9, -1e-9, 2e-9, 1e-8, -1e-8, 1e-6] {
                let (k, g) = (t(3.0 + u) * (1.0 + eps), t(5.0 + u));
                assert_eq!(
                    is_nld_quad(i, j, k, g),
                    is_nld(opposite_angle_sum(i, j, k, g))
                );
                checked += 1;
            }
        }
        // Degenerate: coincident points.
        let z = DVec3::ZERO;
        assert_eq!(
            is_nld_quad(z, DVec3::X, z, DVec3::Y),
            is_nld(opposite_angle_sum(z, DVec3::X, z, DVec3::Y))
        );
        assert!(checked > 200_000);
    }
}

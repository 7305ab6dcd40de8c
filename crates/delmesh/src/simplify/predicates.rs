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

use crate::geom::{is_nld, opposite_angle_sum, DVec3};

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_the_angle_test_on_random_and_cocircular_quads() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut r = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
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

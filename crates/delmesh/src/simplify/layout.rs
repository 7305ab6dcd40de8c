//! The local planar layout of a vertex star (paper section 3.3 works "in the plane" of the hole):
//! a discrete exponential map centred at the removed vertex.
//!
//! Ring vertex `u_i` goes to polar coordinates `(|u_i - v|, phi_i)`, where `phi_i` accumulates the
//! star's corner angles at `v`, rescaled so that they add up to `2 pi`. The map keeps every spoke
//! length and the ccw order of the ring, and (unlike a projection onto a plane) cannot fold a
//! strongly curved star over itself: when every rescaled corner angle is below `pi` the ring is a
//! polygon star-shaped around the origin, hence simple. It distorts distances between ring
//! vertices when the star is far from flat, which is why the patch is checked again in 3D.

use super::predicates::succ;
use crate::geom::{angle_between, DVec3};
use glam::DVec2;
use std::f64::consts::TAU;

/// Lays out the ring of an interior vertex at `center` (ring positions ccw, as the one-ring
/// gives them) by the discrete exponential map; see the [module docs](self). Writes one point per
/// ring vertex into `out`.
///
/// Returns `false` (and leaves `out` unspecified) when a spoke has zero length or the star's
/// angle sum is zero, i.e. the star is degenerate.
pub fn exp_map_layout(center: DVec3, ring: &[DVec3], out: &mut Vec<DVec2>) -> bool {
    out.clear();
    let n = ring.len();
    if n < 3 {
        return false;
    }
    // One pass for the corner angles (kept in `out` as (spoke length, angle)), one to place.
    let mut total = 0.0;
    for i in 0..n {
        let a = angle_between(ring[i] - center, ring[succ(i, n)] - center);
        total += a;
        out.push(DVec2::new((ring[i] - center).length(), a));
    }
    if total.is_nan() || total <= 0.0 || !total.is_finite() {
        return false;
    }
    let scale = TAU / total;
    let mut phi: f64 = 0.0;
    for p in out.iter_mut() {
        let (r, a) = (p.x, p.y);
        if r.is_nan() || r <= 0.0 {
            return false;
        }
        let (sin, cos) = phi.sin_cos();
        *p = DVec2::new(r * cos, r * sin);
        phi += scale * a;
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simplify::patch::doubled_signed_area;

    #[test]
    fn flat_star_is_laid_out_isometrically() {
        let ring: Vec<DVec3> = (0..7)
            .map(|i| {
                let t = TAU * i as f64 / 7.0 + 0.1 * (i as f64).sin();
                DVec3::new(
                    (1.0 + 0.1 * i as f64) * t.cos(),
                    (1.0 + 0.1 * i as f64) * t.sin(),
                    0.0,
                )
            })
            .collect();
        let mut out = Vec::new();
        assert!(exp_map_layout(DVec3::ZERO, &ring, &mut out));
        for i in 0..7 {
            for j in 0..7 {
                let d2 = (out[i] - out[j]).length();
                let d3 = (ring[i] - ring[j]).length();
                assert!((d2 - d3).abs() < 1e-12, "{i},{j}: {d2} vs {d3}");
            }
        }
    }

    #[test]
    fn cone_apex_unfolds_to_a_ccw_star() {
        // A sharp cone apex: corner angles add up to far less than 2 pi.
        let ring: Vec<DVec3> = (0..5)
            .map(|i| {
                let t = TAU * i as f64 / 5.0;
                DVec3::new(0.2 * t.cos(), 0.2 * t.sin(), -1.0)
            })
            .collect();
        let mut out = Vec::new();
        assert!(exp_map_layout(DVec3::ZERO, &ring, &mut out));
        assert!(doubled_signed_area(&out) > 0.0);
        for (p, q) in out.iter().zip(&ring) {
            assert!(
                (p.length() - q.length()).abs() < 1e-12,
                "spoke lengths kept"
            );
        }
    }

    #[test]
    fn degenerate_stars_are_refused() {
        let mut out = Vec::new();
        let ring = [DVec3::X, DVec3::Y, DVec3::ZERO];
        assert!(!exp_map_layout(DVec3::ZERO, &ring, &mut out));
        assert!(!exp_map_layout(
            DVec3::ZERO,
            &[DVec3::X, DVec3::Y],
            &mut out
        ));
    }
}

//! Removal of a boundary vertex, when `lock_boundary` is off (not in the paper, whose meshes are
//! closed; meshoptimizer's "border" vertices are the model).
//!
//! The star of a boundary vertex `v` is an open fan: its ring starts at `r_0`, across `v`'s
//! boundary halfedge, then `r_1`, its other boundary neighbour, and its faces are
//! `(v, r_i, r_i+1)` for `i = 1 .. k-1`. Removing `v` leaves the polygon `r_0, r_1, ..., r_k-1`
//! whose edge `r_0 r_1` becomes boundary ([`Mesh::remove_vertex`] on an open fan). Everything
//! else is the interior removal:
//!
//! - **Layout.** The fan is unrolled isometrically (each corner angle kept, `r_1` at angle 0),
//!   not scaled to a full turn as [`exp_map_layout`] does: the boundary's turn at `v` stays
//!   visible. The fan must turn by less than a full circle and the new boundary edge must not
//!   cross the link in the layout.
//! - **Patch and checks.** The same constrained Delaunay patch and 3D acceptance test, with the
//!   star normal over the real faces only; the new boundary edge, like every mesh boundary edge,
//!   is Delaunay by definition.
//! - **Cost.** Volume destroyed times the cube of the local move, as inside, with two boundary
//!   terms: the local move also counts the distance from `v` to the new boundary edge (how far
//!   the boundary curve moves), and the volume adds the corner's area times that distance
//!   ([`boundary_sweep`]), since cutting a corner off a flat sheet destroys no volume. Straight
//!   runs of the boundary are cheap, corners expensive.
//! - **Features.** A boundary vertex on a feature edge is locked.

use super::*;
use crate::geom::{angle_between, closest_point_on_triangle};
use crate::simplify::patch::segments_meet;
use std::f64::consts::TAU;

/// Fans turning by more than this (radians) are refused: the unrolled polygon would overlap
/// itself.
const MAX_FAN_TURN: f64 = TAU - 1e-3;

/// Evaluates boundary vertex `v` (star loaded into `s` here), like [`evaluate`] does for an
/// interior one.
pub(super) fn evaluate(
    ctx: &Ctx<'_>,
    mesh: &Mesh,
    v: VertexId,
    s: &mut Scratch,
    full: bool,
) -> Eval {
    load_star(mesh, v, s);
    let (nld_spokes, nld_link) = star_nld(ctx, mesh, v, s);
    let center = mesh.position(v);
    let locked = ctx
        .features
        .is_some_and(|f| feature_degree(f, v, &s.ring).0 > 0);
    let patched = !locked
        && s.ring.len() <= MAX_PATCH_VALENCE
        && mesh.is_boundary_halfedge(s.out[0])
        && mesh.find_halfedge(s.ring[0], s.ring[1]).is_none()
        && open_fan_layout(center, &s.pos, &mut s.uv)
        && delaunay_patch(&s.uv, None, &mut s.patch, &mut s.tris).is_ok();
    let refuse = |r: Refusal| {
        if nld_link > 0 {
            // Queued for insertion on its link; the key only orders it among the type-I ones.
            Eval::TypeI {
                priority: Priority {
                    nld: nld_spokes + nld_link,
                    volume: f64::INFINITY,
                    height: 1.0,
                },
            }
        } else {
            Eval::Refused(r)
        }
    };
    if locked {
        return refuse(Refusal::Locked);
    }
    if !patched {
        return refuse(Refusal::Patch);
    }
    let n_star = open_star_normal(center, &s.pos);
    flip_patch_3d(mesh, &s.pos, n_star, None, &mut s.tris, &mut s.diags);
    if full && !check_flipped_patch_3d(ctx, mesh, center, n_star, s) {
        return refuse(Refusal::Patch);
    }
    let volume =
        removal_volume(center, &s.pos, &s.tris) + boundary_sweep(center, s.pos[0], s.pos[1]);
    let mv = open_local_move(center, &s.pos, &s.tris);
    let mut new_err = 0.0;
    if full && ctx.h_abs.is_finite() {
        new_err = star_err(ctx, mesh, v) + mv;
        if new_err > ctx.h_abs {
            return refuse(Refusal::Hausdorff);
        }
    }
    Eval::Collapsible {
        priority: Priority {
            nld: nld_spokes + nld_link,
            volume,
            height: mv,
        },
        new_err,
        bound: false,
    }
}

/// The open fan unrolled into the plane, one point per ring vertex: `r_1` on the positive x
/// axis, each next ring vertex turned by the fan's corner angle, spoke lengths kept. Returns
/// `false` when a spoke has zero length, the fan turns by a full circle or more, or the new
/// boundary edge `r_0 r_1` crosses a link edge in the layout.
fn open_fan_layout(center: DVec3, ring: &[DVec3], out: &mut Vec<DVec2>) -> bool {
    out.clear();
    let k = ring.len();
    if k < 3 {
        return false;
    }
    out.resize(k, DVec2::ZERO);
    let mut phi = 0.0f64;
    for step in 0..k {
        let i = (1 + step) % k; // r_1, r_2, ..., r_k-1, r_0
        let r = (ring[i] - center).length();
        if r.is_nan() || r <= 0.0 {
            return false;
        }
        let (sin, cos) = phi.sin_cos();
        out[i] = DVec2::new(r * cos, r * sin);
        if i != 0 {
            phi += angle_between(ring[i] - center, ring[(i + 1) % k] - center);
        }
    }
    if !(phi > 0.0 && phi < MAX_FAN_TURN) {
        return false;
    }
    // The new boundary edge r_0 r_1 against the link edges not touching it.
    let (a, b) = (out[0], out[1]);
    !(2..k - 1).any(|i| segments_meet(a, b, out[i], out[i + 1]))
}

/// The boundary's share of the cost, in the volume's units: the area of the corner `(r_0, v,
/// r_1)` cut off (or filled in) by the new boundary edge times how far the boundary moves.
/// Without it a corner of a flat sheet destroys no volume and would cost nothing.
fn boundary_sweep(center: DVec3, r0: DVec3, r1: DVec3) -> f64 {
    let corner = 0.5 * (r0 - center).cross(r1 - center).length();
    corner * (closest_point_on_triangle(center, r0, r1, r1) - center).length()
}

/// Twice the vector area of the real faces of the open fan (`(center, r_i, r_i+1)`, `i >= 1`).
fn open_star_normal(center: DVec3, ring: &[DVec3]) -> DVec3 {
    let k = ring.len();
    (1..k)
        .map(|i| doubled_area_vector(center, ring[i], ring[(i + 1) % k]))
        .sum()
}

/// The local move of an open fan's removal: the largest of the distance from `center` to the
/// patch, the distance from `center` to the new boundary edge (how far the boundary moves), and
/// the distances from the patch's samples (centroids, midpoints of edges that are not link
/// edges) to the real faces of the old star. The plain double loop: boundary vertices are few.
fn open_local_move(center: DVec3, ring: &[DVec3], patch: &[[u32; 3]]) -> f64 {
    let k = ring.len();
    let dist =
        |p: DVec3, t: [DVec3; 3]| (closest_point_on_triangle(p, t[0], t[1], t[2]) - p).length();
    let tri = |t: &[u32; 3]| t.map(|i| ring[i as usize]);
    let to_star = |p: DVec3| {
        (1..k)
            .map(|i| dist(p, [center, ring[i], ring[(i + 1) % k]]))
            .fold(f64::INFINITY, f64::min)
    };
    let to_patch = patch
        .iter()
        .map(|t| dist(center, tri(t)))
        .fold(f64::INFINITY, f64::min);
    let (a, b) = (ring[0], ring[1]);
    let to_new_boundary = dist(center, [a, b, b]);
    let is_link_edge = |x: u32, y: u32| {
        let (lo, hi) = (x.min(y), x.max(y));
        (hi - lo == 1 && lo >= 1) || (lo == 0 && hi as usize == k - 1)
    };
    let mut worst = to_new_boundary.max(if to_patch.is_finite() { to_patch } else { 0.0 });
    for t in patch {
        let [p, q, r] = tri(t);
        worst = worst.max(to_star((p + q + r) / 3.0));
        for e in 0..3 {
            let (x, y) = (t[e], t[(e + 1) % 3]);
            if x < y && !is_link_edge(x, y) {
                worst = worst.max(to_star(0.5 * (ring[x as usize] + ring[y as usize])));
            }
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A half disk around the origin: ring r_0 = (-1, 0), r_1 = (1, 0), then the upper arc.
    fn half_disk(n_arc: usize) -> Vec<DVec3> {
        let mut ring = vec![DVec3::new(-1.0, 0.0, 0.0)];
        for j in 0..=n_arc {
            let t = std::f64::consts::PI * j as f64 / n_arc as f64;
            ring.push(DVec3::new(t.cos(), t.sin(), 0.0));
        }
        ring.remove(ring.len() - 1); // (-1, 0) is r_0 already
        ring
    }

    #[test]
    fn a_flat_half_disk_unrolls_isometrically_and_costs_nothing() {
        let ring = half_disk(5);
        let mut uv = Vec::new();
        assert!(open_fan_layout(DVec3::ZERO, &ring, &mut uv));
        for (p, q) in ring.iter().zip(&uv) {
            assert!((p.truncate() - *q).length() < 1e-12, "{p} laid out at {q}");
        }
        let mut scratch = PatchScratch::default();
        let mut tris = Vec::new();
        assert!(delaunay_patch(&uv, None, &mut scratch, &mut tris).is_ok());
        assert_eq!(tris.len(), ring.len() - 2);
        // The centre lies on the new boundary edge, in the plane: nothing moves.
        assert!(open_local_move(DVec3::ZERO, &ring, &tris) < 1e-12);
        assert!(removal_volume(DVec3::ZERO, &ring, &tris) < 1e-12);
    }

    #[test]
    fn a_boundary_corner_costs_its_distance_to_the_new_edge() {
        // A quarter disk: the boundary turns by 90 degrees at the centre.
        let ring = vec![
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.8, 0.6, 0.0),
            DVec3::new(0.6, 0.8, 0.0),
        ];
        let mut uv = Vec::new();
        assert!(open_fan_layout(DVec3::ZERO, &ring, &mut uv));
        let mut scratch = PatchScratch::default();
        let mut tris = Vec::new();
        assert!(delaunay_patch(&uv, None, &mut scratch, &mut tris).is_ok());
        let mv = open_local_move(DVec3::ZERO, &ring, &tris);
        assert!((mv - 0.5f64.sqrt()).abs() < 1e-12, "{mv}");
    }

    #[test]
    fn a_fan_turning_a_full_circle_is_refused() {
        // Eight corners of 0.9 rad: 7.2 rad, more than a turn (the unrolled fan overlaps).
        let ring: Vec<DVec3> = (0..9)
            .map(|i| {
                let step = (i + 8) % 9; // r_1 first at angle 0, r_0 last
                let t = 0.9 * step as f64;
                DVec3::new(t.cos(), t.sin(), 0.02 * step as f64)
            })
            .collect();
        let mut uv = Vec::new();
        assert!(!open_fan_layout(DVec3::ZERO, &ring, &mut uv));
        // The same fan cut to five corners (4.5 rad) unrolls.
        let short: Vec<DVec3> = (0..6)
            .map(|i| {
                let step = (i + 5) % 6;
                let t = 0.9 * step as f64;
                DVec3::new(t.cos(), t.sin(), 0.0)
            })
            .collect();
        assert!(open_fan_layout(DVec3::ZERO, &short, &mut uv));
    }
}

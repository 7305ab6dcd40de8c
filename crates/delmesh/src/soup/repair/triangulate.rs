//! Ear-clipping triangulation of one polygon in its best-fit plane.
//!
//! The polygon is projected onto the plane of its Newell normal (robust for non-planar and
//! concave polygons, unlike the normal of any one corner), oriented so that it winds
//! counter-clockwise there, and ears are clipped: a corner is an ear when it is strictly convex
//! and no other remaining corner lies inside or on its triangle. An ear test is O(n), so a
//! polygon costs O(n^2) (convex) to O(n^3) (pathological); polygons in files are small.
//! The output triangles keep the polygon's own winding.

use crate::geom::{v3, DVec3};

/// The Newell normal of a polygon: twice its vector area, well defined for non-planar loops.
pub(crate) fn newell_normal(positions: &[[f64; 3]], poly: &[u32]) -> DVec3 {
    let mut n = DVec3::ZERO;
    let o = v3(positions[poly[0] as usize]);
    for w in 0..poly.len() {
        let a = v3(positions[poly[w] as usize]) - o;
        let b = v3(positions[poly[(w + 1) % poly.len()] as usize]) - o;
        n += a.cross(b);
    }
    n
}

/// Appends the triangles of `poly` (at least 4 distinct vertices) to `out`.
///
/// Returns `false` when ear clipping got stuck (a self-intersecting or zero-area polygon) and
/// the rest of the polygon was triangulated as a fan from its first remaining corner instead.
/// `scratch` is reused between calls to avoid allocating per polygon.
pub(crate) fn triangulate_polygon(
    positions: &[[f64; 3]],
    poly: &[u32],
    out: &mut Vec<[u32; 3]>,
    scratch: &mut Scratch,
) -> bool {
    let n = poly.len();
    let normal = newell_normal(positions, poly);
    if normal.length_squared() <= 0.0 || !normal.is_finite() {
        fan(poly, out);
        return false;
    }
    // An orthonormal frame (u, w) of the plane with u x w along the normal: the polygon winds
    // counter-clockwise in (u, w) coordinates.
    let nz = normal.normalize();
    let u = nz.any_orthonormal_vector();
    let w = nz.cross(u);
    let o = v3(positions[poly[0] as usize]);
    scratch.xy.clear();
    scratch.xy.extend(poly.iter().map(|&i| {
        let d = v3(positions[i as usize]) - o;
        [d.dot(u), d.dot(w)]
    }));
    // Scale-aware tolerance for "strictly convex".
    let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
    for p in &scratch.xy {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    let eps = 1e-14 * extent * extent;

    // A circular doubly linked list of the remaining corners.
    scratch.prev.clear();
    scratch.next.clear();
    scratch
        .prev
        .extend((0..n).map(|i| ((i + n - 1) % n) as u32));
    scratch.next.extend((0..n).map(|i| ((i + 1) % n) as u32));
    let xy = &scratch.xy;
    let (prev, next) = (&mut scratch.prev, &mut scratch.next);
    let cross = |a: usize, b: usize, c: usize| -> f64 {
        let (pa, pb, pc) = (xy[a], xy[b], xy[c]);
        (pb[0] - pa[0]) * (pc[1] - pa[1]) - (pb[1] - pa[1]) * (pc[0] - pa[0])
    };

    let mut remaining = n;
    let mut cur = 0usize;
    // Corners examined since the last clip: a full lap without an ear means we are stuck.
    let mut since_clip = 0usize;
    while remaining > 3 {
        let (a, b) = (prev[cur] as usize, next[cur] as usize);
        if is_ear(a, cur, b, next, eps, &cross) {
            out.push([poly[a], poly[cur], poly[b]]);
            next[a] = b as u32;
            prev[b] = a as u32;
            remaining -= 1;
            since_clip = 0;
            cur = a;
        } else {
            since_clip += 1;
            if since_clip > remaining {
                // Stuck: fan the rest from `cur`.
                let start = cur;
                let mut x = next[start] as usize;
                while next[x] as usize != start {
                    out.push([poly[start], poly[x], poly[next[x] as usize]]);
                    x = next[x] as usize;
                }
                return false;
            }
            cur = b;
        }
    }
    let (a, b) = (prev[cur] as usize, next[cur] as usize);
    out.push([poly[a], poly[cur], poly[b]]);
    true
}

/// Whether corner `c` (between `a` and `b`) is an ear of the remaining polygon.
fn is_ear(
    a: usize,
    c: usize,
    b: usize,
    next: &[u32],
    eps: f64,
    cross: &impl Fn(usize, usize, usize) -> f64,
) -> bool {
    if cross(a, c, b) <= eps {
        return false;
    }
    // No other remaining corner may lie in or on the triangle (coincident positions count as
    // inside too: clipping there could fold the polygon over itself).
    let mut x = next[b] as usize;
    while x != a {
        if cross(a, c, x) >= 0.0 && cross(c, b, x) >= 0.0 && cross(b, a, x) >= 0.0 {
            return false;
        }
        x = next[x] as usize;
    }
    true
}

/// A fan from the polygon's first corner.
pub(crate) fn fan(poly: &[u32], out: &mut Vec<[u32; 3]>) {
    for k in 1..poly.len() - 1 {
        out.push([poly[0], poly[k], poly[k + 1]]);
    }
}

/// Buffers reused across polygons.
#[derive(Default)]
pub(crate) struct Scratch {
    xy: Vec<[f64; 2]>,
    prev: Vec<u32>,
    next: Vec<u32>,
}

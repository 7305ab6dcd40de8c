//! Hollow patching (paper section 3.3, Figure 5b): the Delaunay triangulation of the hole left by
//! removing a vertex, computed on the hole polygon laid out in the plane.
//!
//! # The rule, as read here
//!
//! The paper takes each directed hole edge `e_ij` (the hole on its left) and picks, among the hole
//! vertices on its left, the vertex `v_k` whose triangle `t_ijk` has its circumcentre `O` nearest
//! `e_ij`, so that the circumcircle is empty. We read "nearest" as *signed*: the distance of `O`
//! from `e_ij` measured along the edge's left normal, which is negative when `O` lies to the
//! right of the edge (an obtuse angle at `v_k`). Minimising the signed distance
//! `|e_ij| / 2 * cot(angle at v_k)` is the same as maximising the angle at `v_k`, and the triangle
//! with the largest angle over `e_ij` is the one whose circumcircle contains no other candidate on
//! the left of `e_ij` -- the empty-circumcircle property the paper asks for. (An unsigned distance
//! would prefer a circumcentre far on the right over one slightly on the left, which is not
//! Delaunay.)
//!
//! "On the left" alone does not keep the triangle inside a concave hole (the paper's `v_k` of
//! Figure 5b is the warning), so candidates are also required to be *visible* from the edge: the
//! triangle's two new sides cross no hole edge, and no other hole vertex lies inside or on it.
//! With visibility the rule is the classic recursive construction of the constrained Delaunay
//! triangulation of a simple polygon: the chosen triangle splits the polygon into at most two
//! smaller polygons, each a contiguous run of the ring closed by the new diagonal, which is their
//! next base edge. Each step emits one triangle, so a ring of `n` vertices takes exactly `n - 2`
//! steps: the loop is bounded by construction.
//!
//! A *forced* diagonal (a feature line through the removed vertex, see the module docs of
//! [`super`]) is handled by splitting the ring along it first and patching both halves.
//!
//! # Performance
//!
//! `O(n^3)` for a ring of `n` vertices (`n - 2` steps, `n` candidates, `O(n)` visibility test),
//! with no allocation once the [`PatchScratch`] has grown: rings are one-ring boundaries, `n` is
//! the valence (6 on average, rarely above 20).
//!
//! # Numerics
//!
//! Plain `f64` orientation tests with a relative tolerance: a candidate triangle whose area is
//! below `DEGENERATE_SIN` times the square of its longest side is rejected as degenerate, which
//! also rejects three collinear ring vertices. Exact predicates would not help here: a patch
//! triangle that is nearly flat in the layout is refused anyway, and the final word is the 3D check
//! made by the caller.

use super::predicates::{pred, succ};
use glam::DVec2;

/// Triangles whose doubled area is below this times their longest side squared count as
/// degenerate (a smallest angle of about 1e-9 rad).
pub const DEGENERATE_SIN: f64 = 1e-9;

/// Corner sines above this make a ring strictly convex for the visibility shortcut.
const CONVEX_SIN: f64 = 1e-6;

/// Why a ring could not be patched.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PatchError {
    /// Fewer than three ring vertices.
    #[error("a hole needs at least 3 vertices, got {0}")]
    TooSmall(usize),
    /// The ring is not counter-clockwise with a positive area in the layout.
    #[error("the hole polygon is not counter-clockwise (signed area {0})")]
    NotCounterClockwise(String),
    /// No visible, non-degenerate vertex on the left of a hole edge: the layout is not a simple
    /// polygon, or the hole is degenerate there.
    #[error("no valid triangle on hole edge ({0}, {1})")]
    NoCandidate(u32, u32),
    /// The forced diagonal is not a diagonal of the ring (adjacent or equal ends, out of range, or
    /// not inside the polygon).
    #[error("forced diagonal ({0}, {1}) is not an interior diagonal of the hole")]
    BadDiagonal(u32, u32),
}

/// Reusable buffers of [`delaunay_patch`], so that patching allocates nothing in the hot loop.
#[derive(Clone, Debug, Default)]
pub struct PatchScratch {
    stack: Vec<(u32, u32)>,
}

/// `(b - a) x (c - a)`: twice the signed area of triangle (a, b, c), positive when ccw.
#[inline]
pub fn orient(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

/// Twice the signed area of a closed polygon (positive when ccw).
pub fn doubled_signed_area(ring: &[DVec2]) -> f64 {
    let n = ring.len();
    (0..n).map(|i| ring[i].perp_dot(ring[succ(i, n)])).sum()
}

/// Whether triangle (a, b, c) is ccw and not degenerate by the relative tolerance.
#[inline]
fn is_proper_ccw(a: DVec2, b: DVec2, c: DVec2) -> bool {
    let o = orient(a, b, c);
    let l2 = (b - a)
        .length_squared()
        .max((c - b).length_squared())
        .max((a - c).length_squared());
    o > DEGENERATE_SIN * l2
}

/// Whether the open segments (p, q) and (r, s) intersect or touch (collinear overlap included).
/// Shared endpoints must be excluded by the caller.
#[inline]
pub(crate) fn segments_meet(p: DVec2, q: DVec2, r: DVec2, s: DVec2) -> bool {
    let d1 = orient(p, q, r);
    let d2 = orient(p, q, s);
    let d3 = orient(r, s, p);
    let d4 = orient(r, s, q);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |a: DVec2, b: DVec2, x: DVec2, d: f64| {
        d == 0.0 && x.x >= a.x.min(b.x) && x.x <= a.x.max(b.x) && x.y >= a.y.min(b.y) && {
            x.y <= a.y.max(b.y)
        }
    };
    on(p, q, r, d1) || on(p, q, s, d2) || on(r, s, p, d3) || on(r, s, q, d4)
}

/// Whether `x` lies inside or on the ccw triangle (a, b, c), with a tolerance that counts points
/// within a relative hair of a side as on it.
#[inline]
fn in_closed_triangle(a: DVec2, b: DVec2, c: DVec2, x: DVec2) -> bool {
    let tol = -DEGENERATE_SIN
        * (b - a)
            .length_squared()
            .max((c - b).length_squared())
            .max((a - c).length_squared());
    orient(a, b, x) >= tol && orient(b, c, x) >= tol && orient(c, a, x) >= tol
}

/// Triangulates the hole polygon `ring` (counter-clockwise, simple) by the paper's rule; see the
/// [module docs](self). Appends `ring.len() - 2` triangles to `out`, each as three indices into
/// `ring`, counter-clockwise in the layout; `out` is cleared first.
///
/// `forced`, when given, is a pair of ring indices that must be joined by an edge of the patch
/// (a feature line crossing the hole).
///
/// # Errors
/// [`PatchError`] when the ring is too small, not ccw, not simple enough for every hole edge to
/// see a non-degenerate triangle, or when the forced diagonal is not an interior diagonal. `out`
/// is then left empty.
pub fn delaunay_patch(
    ring: &[DVec2],
    forced: Option<(u32, u32)>,
    scratch: &mut PatchScratch,
    out: &mut Vec<[u32; 3]>,
) -> Result<(), PatchError> {
    patch_impl(ring, forced, scratch, out, true)
}

/// [`delaunay_patch`]; `lazy_visibility = false` tests every candidate's visibility (the
/// definition, kept for the test that the lazy order gives the same patch).
fn patch_impl(
    ring: &[DVec2],
    forced: Option<(u32, u32)>,
    scratch: &mut PatchScratch,
    out: &mut Vec<[u32; 3]>,
    lazy_visibility: bool,
) -> Result<(), PatchError> {
    out.clear();
    let n = ring.len();
    if n < 3 {
        return Err(PatchError::TooSmall(n));
    }
    let area = doubled_signed_area(ring);
    let extent = ring
        .iter()
        .fold(0.0f64, |m, p| m.max((*p - ring[0]).length_squared()));
    if area.is_nan() || area <= DEGENERATE_SIN * extent {
        return Err(PatchError::NotCounterClockwise(format!("{:e}", 0.5 * area)));
    }
    let n32 = n as u32;
    scratch.stack.clear();
    match forced {
        None => scratch.stack.push((0, n32 - 1)),
        Some((p, q)) => {
            let (p, q) = (p.min(q), p.max(q));
            if q >= n32 || q - p < 2 || (p == 0 && q == n32 - 1) {
                return Err(PatchError::BadDiagonal(p, q));
            }
            if !diagonal_is_interior(ring, p as usize, q as usize) {
                return Err(PatchError::BadDiagonal(p, q));
            }
            // Both halves are contiguous runs: p..=q, and q..=p+n (indices taken mod n).
            scratch.stack.push((p, q));
            scratch.stack.push((q, p + n32));
        }
    }
    // In a strictly convex hole every triangle of ring vertices lies inside it: the O(n)
    // visibility test (the patch's hot spot) is skipped. The margin (corner sines above
    // CONVEX_SIN) keeps every other vertex clearly off each candidate triangle.
    let convex = (0..n).all(|t| {
        let (p, q, r) = (ring[pred(t, n)], ring[t], ring[succ(t, n)]);
        orient(p, q, r) > CONVEX_SIN * (q - p).length() * (r - q).length()
    });
    // Run indices are below 2n (a forced diagonal's second half runs past n): wrapped by a
    // compare, not `%` (an integer division per candidate in the hot loop).
    let wrap = |t: u32| if t >= n32 { t - n32 } else { t };
    let at = |t: u32| ring[wrap(t) as usize];
    // Each pop emits one triangle and pushes at most two strictly smaller runs, so this runs
    // exactly n - 2 times on success.
    while let Some((i, j)) = scratch.stack.pop() {
        if j - i < 2 {
            continue;
        }
        // Base edge j -> i (the run's closing edge), interior on its left.
        let (a, b) = (at(j), at(i));
        // The best proper candidate (smallest cot, then smallest k) among those not `rejected`
        // (bit k - i - 1), testing visibility only when `check` says so.
        let best_of = |rejected: u64, check: bool| {
            let mut best: Option<(f64, u32)> = None;
            for k in i + 1..j {
                if (rejected >> ((k - i - 1) & 63)) & 1 == 1 {
                    continue;
                }
                let c = at(k);
                if !is_proper_ccw(a, b, c) {
                    continue;
                }
                if check && !is_visible(ring, i, j, k) {
                    continue;
                }
                // cot of the angle at c: |e|/2 * cot is the circumcentre's signed distance
                // from e.
                let (ca, cb) = (a - c, b - c);
                let cot = ca.dot(cb) / ca.perp_dot(cb).abs();
                if best.is_none_or(|(bc, _)| cot < bc) {
                    best = Some((cot, k));
                }
            }
            best
        };
        let best = if convex {
            best_of(0, false)
        } else if lazy_visibility && j - i - 1 <= 64 {
            // The visible candidate with the best cot is the best candidate that is visible:
            // test the candidates in order of cot and stop at the first visible one, instead
            // of testing every candidate's visibility (O(n) each).
            let mut rejected = 0u64;
            loop {
                match best_of(rejected, false) {
                    Some((_, k)) if !is_visible(ring, i, j, k) => rejected |= 1 << (k - i - 1),
                    found => break found,
                }
            }
        } else {
            best_of(0, true)
        };
        let Some((_, k)) = best else {
            out.clear();
            return Err(PatchError::NoCandidate(j % n32, i % n32));
        };
        out.push([wrap(j), wrap(i), wrap(k)]);
        scratch.stack.push((i, k));
        scratch.stack.push((k, j));
    }
    Ok(())
}

/// Whether the triangle (run end `j`, run start `i`, candidate `k`) lies inside the run
/// `i..=j` (indices mod n): its new sides cross no edge of the run's polygon and no other run
/// vertex lies inside or on it.
fn is_visible(ring: &[DVec2], i: u32, j: u32, k: u32) -> bool {
    let n = ring.len() as u32;
    let at = |t: u32| ring[if t >= n { t - n } else { t } as usize];
    let (a, b, c) = (at(j), at(i), at(k));
    for t in i..=j {
        if t == i || t == j || t == k {
            continue;
        }
        if in_closed_triangle(a, b, c, at(t)) {
            return false;
        }
    }
    // Polygon edges of the run: (t, t+1) for t in i..j, and the closing edge (j, i).
    for t in i..j {
        let (u, w) = (t, t + 1);
        let (pu, pw) = (at(u), at(w));
        // Side (a = j, c = k) against edges not touching j or k.
        if u != j && w != j && u != k && w != k && segments_meet(a, c, pu, pw) {
            return false;
        }
        // Side (b = i, c = k) against edges not touching i or k.
        if u != i && w != i && u != k && w != k && segments_meet(b, c, pu, pw) {
            return false;
        }
    }
    true
}

/// Whether the segment between ring vertices `p < q` is an interior diagonal: it crosses no ring
/// edge, no ring vertex lies on it, and both sub-polygons it cuts off are ccw.
fn diagonal_is_interior(ring: &[DVec2], p: usize, q: usize) -> bool {
    let n = ring.len();
    let (a, b) = (ring[p], ring[q]);
    for u in 0..n {
        let w = succ(u, n);
        if u == p || u == q || w == p || w == q {
            continue;
        }
        if segments_meet(a, b, ring[u], ring[w]) {
            return false;
        }
    }
    for (t, x) in ring.iter().enumerate() {
        if t != p && t != q && segments_meet(a, b, *x, *x) {
            return false;
        }
    }
    let half = |from: usize, to: usize| {
        let mut s = 0.0;
        let mut t = from;
        while t != to {
            let u = succ(t, n);
            s += ring[t].perp_dot(ring[u]);
            t = u;
        }
        s + ring[to].perp_dot(ring[from])
    };
    half(p, q) > 0.0 && half(q, p) > 0.0
}

/// The diagonals of a patch: its edges that join two non-adjacent ring vertices, each once, as
/// `(min, max)` ring indices.
pub fn patch_diagonals(n: usize, tris: &[[u32; 3]], out: &mut Vec<(u32, u32)>) {
    out.clear();
    let n = n as u32;
    for t in tris {
        for s in 0..3 {
            let (a, b) = (t[s], t[(s + 1) % 3]);
            let (lo, hi) = (a.min(b), a.max(b));
            let is_ring_edge = hi - lo == 1 || (lo == 0 && hi == n - 1);
            if !is_ring_edge && !out.contains(&(lo, hi)) {
                out.push((lo, hi));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    fn patch(ring: &[DVec2]) -> Result<Vec<[u32; 3]>, PatchError> {
        let mut out = Vec::new();
        delaunay_patch(ring, None, &mut PatchScratch::default(), &mut out)?;
        Ok(out)
    }

    /// Checks that `tris` triangulates `ring`: n - 2 ccw proper triangles whose areas add up to
    /// the polygon's, every ring edge used once in its direction, every diagonal twice (once each
    /// way), and no two diagonals crossing.
    fn assert_triangulates(ring: &[DVec2], tris: &[[u32; 3]]) {
        let n = ring.len();
        assert_eq!(
            tris.len(),
            n - 2,
            "a triangulation of an n-gon has n-2 triangles"
        );
        let mut sum = 0.0;
        let mut directed = std::collections::HashMap::new();
        for t in tris {
            let (a, b, c) = (
                ring[t[0] as usize],
                ring[t[1] as usize],
                ring[t[2] as usize],
            );
            assert!(orient(a, b, c) > 0.0, "triangle {t:?} is not ccw");
            sum += orient(a, b, c);
            for s in 0..3 {
                *directed.entry((t[s], t[(s + 1) % 3])).or_insert(0) += 1;
            }
        }
        let area = doubled_signed_area(ring);
        assert!(
            (sum - area).abs() <= 1e-9 * area.abs(),
            "areas {sum} vs {area}: overlapping triangles"
        );
        for i in 0..n as u32 {
            let j = (i + 1) % n as u32;
            assert_eq!(directed.get(&(i, j)), Some(&1), "ring edge ({i},{j})");
            assert_eq!(directed.get(&(j, i)), None, "ring edge ({j},{i}) reversed");
        }
        for (&(a, b), &count) in &directed {
            assert_eq!(count, 1, "directed edge ({a},{b}) used {count} times");
            let ring_edge = (a + 1) % n as u32 == b;
            if !ring_edge {
                assert_eq!(
                    directed.get(&(b, a)),
                    Some(&1),
                    "diagonal ({a},{b}) unpaired"
                );
            }
        }
    }

    /// The constrained-Delaunay check: every diagonal's two opposite angles sum to at most pi.
    fn assert_locally_delaunay(ring: &[DVec2], tris: &[[u32; 3]]) {
        let opp = |a: u32, b: u32| {
            tris.iter().find_map(|t| {
                (0..3).find_map(|s| (t[s] == a && t[(s + 1) % 3] == b).then_some(t[(s + 2) % 3]))
            })
        };
        let angle = |apex: DVec2, p: DVec2, q: DVec2| {
            let (u, w) = (p - apex, q - apex);
            u.perp_dot(w).abs().atan2(u.dot(w))
        };
        for t in tris {
            for s in 0..3 {
                let (a, b) = (t[s], t[(s + 1) % 3]);
                if let (Some(k), Some(g)) = (opp(a, b), opp(b, a)) {
                    let (pa, pb) = (ring[a as usize], ring[b as usize]);
                    let sum = angle(ring[k as usize], pa, pb) + angle(ring[g as usize], pa, pb);
                    assert!(
                        sum <= std::f64::consts::PI + 1e-9,
                        "diagonal ({a},{b}) has opposite angle sum {sum}"
                    );
                }
            }
        }
    }

    fn regular(n: usize, r: f64) -> Vec<DVec2> {
        (0..n)
            .map(|i| {
                let t = TAU * i as f64 / n as f64;
                DVec2::new(r * t.cos(), r * t.sin())
            })
            .collect()
    }

    #[test]
    fn convex_rings_of_every_valence_are_delaunay_triangulated() {
        // Jitter the radii so the rings are convex but not cocircular.
        for n in 3..=20 {
            let ring: Vec<DVec2> = regular(n, 1.0)
                .into_iter()
                .enumerate()
                .map(|(i, p)| p * (1.0 + 0.05 * ((i * 7 % 5) as f64) / 5.0))
                .collect();
            let tris = patch(&ring).expect("convex ring");
            assert_triangulates(&ring, &tris);
            assert_locally_delaunay(&ring, &tris);
        }
    }

    #[test]
    fn cocircular_rings_are_triangulated_and_on_the_threshold() {
        for n in 3..=20 {
            let ring = regular(n, 2.0);
            let tris = patch(&ring).expect("regular polygon");
            assert_triangulates(&ring, &tris);
            assert_locally_delaunay(&ring, &tris);
        }
    }

    #[test]
    fn star_shaped_concave_rings_stay_inside() {
        // Alternate long and short spokes: every other vertex is reflex.
        for n in (6..=20).step_by(2) {
            let ring: Vec<DVec2> = regular(n, 1.0)
                .into_iter()
                .enumerate()
                .map(|(i, p)| if i % 2 == 0 { p } else { p * 0.35 })
                .collect();
            let tris = patch(&ring).expect("star-shaped ring");
            assert_triangulates(&ring, &tris);
            assert_locally_delaunay(&ring, &tris);
        }
    }

    #[test]
    fn paper_figure_5b_concave_vertex_is_not_used_across_the_hole() {
        // A hole with a deep notch: the notch vertex 2 is on the left of edge (0, 1) and its
        // circumcircle is small, but the triangle (0, 1, 2) would be fine; the dangerous choice is
        // a vertex hidden behind the notch. The result must stay inside the polygon.
        let ring = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(4.0, 0.0),
            DVec2::new(4.0, 3.0),
            DVec2::new(2.0, 0.5), // reflex notch
            DVec2::new(0.0, 3.0),
        ];
        let tris = patch(&ring).expect("notched ring");
        assert_triangulates(&ring, &tris);
        assert_locally_delaunay(&ring, &tris);
        // The notch vertex must be joined to both bottom corners: no diagonal 2-4 passes over it.
        let has = |a: u32, b: u32| {
            tris.iter()
                .any(|t| (0..3).any(|s| t[s] == a && t[(s + 1) % 3] == b))
        };
        assert!(!has(2, 4) && !has(4, 2), "diagonal (2,4) crosses the notch");
    }

    #[test]
    fn collinear_ring_vertices_give_no_degenerate_triangle() {
        // A square with extra vertices along two sides.
        let ring = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(3.0, 0.0),
            DVec2::new(3.0, 3.0),
            DVec2::new(1.5, 3.0),
            DVec2::new(0.0, 3.0),
        ];
        let tris = patch(&ring).expect("square with collinear vertices");
        assert_triangulates(&ring, &tris);
        assert_locally_delaunay(&ring, &tris);
        for t in &tris {
            let (a, b, c) = (
                ring[t[0] as usize],
                ring[t[1] as usize],
                ring[t[2] as usize],
            );
            assert!(is_proper_ccw(a, b, c), "degenerate triangle {t:?}");
        }
    }

    #[test]
    fn nearly_degenerate_rings_either_triangulate_properly_or_refuse() {
        // Slivers: a ring squashed towards a segment, by factors down to 1e-12.
        for e in 1..=12 {
            let eps = 10f64.powi(-e);
            let ring: Vec<DVec2> = regular(8, 1.0)
                .into_iter()
                .map(|p| DVec2::new(p.x, p.y * eps))
                .collect();
            match patch(&ring) {
                Ok(tris) => {
                    assert_triangulates(&ring, &tris);
                    assert_locally_delaunay(&ring, &tris);
                }
                Err(err) => assert!(eps < 1e-6, "refused a ring squashed only by {eps}: {err}"),
            }
        }
        // A vertex a hair off the line of its neighbours (an almost-straight angle).
        let ring = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 1e-13),
            DVec2::new(2.0, 0.0),
            DVec2::new(1.0, 1.0),
        ];
        let tris = patch(&ring).expect("one proper triangulation exists");
        assert_triangulates(&ring, &tris);
    }

    #[test]
    fn bad_rings_are_refused_with_a_reason() {
        assert_eq!(
            patch(&[DVec2::ZERO, DVec2::X]),
            Err(PatchError::TooSmall(2))
        );
        // Clockwise.
        let mut ring = regular(6, 1.0);
        ring.reverse();
        assert!(matches!(
            patch(&ring),
            Err(PatchError::NotCounterClockwise(_))
        ));
        // A self-overlapping layout (a bow tie inside a hexagon): some edge sees nothing.
        let bow = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(2.0, 2.0),
            DVec2::new(1.0, -1.0),
            DVec2::new(0.0, 2.0),
            DVec2::new(-0.5, 1.0),
        ];
        let r = patch(&bow);
        if let Ok(tris) = &r {
            // If it found something, it must at least not overlap.
            assert_triangulates(&bow, tris);
        }
    }

    #[test]
    fn forced_diagonal_is_an_edge_of_the_patch() {
        for n in 4..=20u32 {
            let ring = regular(n as usize, 1.0);
            for q in 2..n - 1 {
                let mut out = Vec::new();
                delaunay_patch(&ring, Some((0, q)), &mut PatchScratch::default(), &mut out)
                    .expect("convex ring, any diagonal");
                assert_triangulates(&ring, &out);
                let mut d = Vec::new();
                patch_diagonals(n as usize, &out, &mut d);
                assert!(d.contains(&(0, q)), "n={n} q={q}: {d:?}");
            }
        }
        let ring = regular(6, 1.0);
        let mut out = Vec::new();
        let mut s = PatchScratch::default();
        assert!(delaunay_patch(&ring, Some((0, 1)), &mut s, &mut out).is_err());
        assert!(delaunay_patch(&ring, Some((0, 5)), &mut s, &mut out).is_err());
        assert!(delaunay_patch(&ring, Some((0, 9)), &mut s, &mut out).is_err());
        // Through the notch of a star-shaped ring: outside the polygon.
        let star: Vec<DVec2> = regular(8, 1.0)
            .into_iter()
            .enumerate()
            .map(|(i, p)| if i % 2 == 0 { p } else { p * 0.2 })
            .collect();
        assert!(delaunay_patch(&star, Some((0, 2)), &mut s, &mut out).is_err());
        delaunay_patch(&star, Some((1, 5)), &mut s, &mut out).expect("through the centre");
        assert_triangulates(&star, &out);
    }

    #[test]
    fn random_star_shaped_rings_are_constrained_delaunay() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for trial in 0..2000 {
            let n = 3 + trial % 18;
            // Random angles sorted, random radii: a star-shaped polygon around the origin.
            let mut th: Vec<f64> = (0..n).map(|_| rng.random::<f64>() * TAU).collect();
            th.sort_by(f64::total_cmp);
            let ring: Vec<DVec2> = th
                .iter()
                .map(|t| DVec2::new(t.cos(), t.sin()) * (0.2 + rng.random::<f64>()))
                .collect();
            // Star-shaped only when every sector is below pi; otherwise the ring may still be
            // simple or not, and a refusal is acceptable.
            let max_gap = (0..n)
                .map(|i| {
                    let d = th[(i + 1) % n] - th[i];
                    if d < 0.0 {
                        d + TAU
                    } else {
                        d
                    }
                })
                .fold(0.0, f64::max);
            match patch(&ring) {
                Ok(tris) => {
                    assert_triangulates(&ring, &tris);
                    assert_locally_delaunay(&ring, &tris);
                }
                Err(e) => assert!(
                    max_gap >= std::f64::consts::PI - 1e-6 || doubled_signed_area(&ring) <= 0.0,
                    "trial {trial}: star-shaped ring refused: {e}"
                ),
            }
        }
    }

    #[test]
    fn lazy_visibility_gives_the_same_patch_on_random_concave_rings() {
        let mut r = crate::test_rng::unit(0x1234_5678_9abc_def1);
        let mut concave = 0;
        let mut patched = 0;
        for trial in 0..20_000 {
            let n = 4 + trial % 14;
            // Star-shaped around the origin, radii varying a lot: mostly concave.
            let ring: Vec<DVec2> = (0..n)
                .map(|i| {
                    let t = TAU * (i as f64 + 0.45 * r()) / n as f64;
                    let len = 0.2 + r();
                    DVec2::new(len * t.cos(), len * t.sin())
                })
                .collect();
            let convex = (0..n).all(|t| {
                let (p, q, w) = (ring[pred(t, n)], ring[t], ring[succ(t, n)]);
                orient(p, q, w) > 0.0
            });
            if !convex {
                concave += 1;
            }
            let (mut a, mut b) = (Vec::new(), Vec::new());
            let ra = patch_impl(&ring, None, &mut PatchScratch::default(), &mut a, true);
            let rb = patch_impl(&ring, None, &mut PatchScratch::default(), &mut b, false);
            assert_eq!(ra, rb, "trial {trial}");
            assert_eq!(a, b, "trial {trial}");
            if ra.is_ok() {
                assert_triangulates(&ring, &a);
                patched += 1;
            }
        }
        assert!(concave > 15_000 && patched > 19_000, "{concave} {patched}");
    }
}

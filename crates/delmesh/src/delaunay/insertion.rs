//! Where to insert the new vertex on a non-locally-Delaunay edge (paper section 3.2, Figure 3).
//!
//! Pure functions of the four points of an edge's two triangles:
//!
//! ```text
//!              k
//!            /   \
//!          /  t_ijk \
//!        i ----s---- j      s = i + t (j - i),  0 < t < 1
//!          \  t_ijg /
//!            \   /
//!              g
//! ```
//!
//! Splitting `e_ij` at `s` replaces it by `e_is` and `e_sj`. The angles opposite `e_is` are
//! `angle(i k s)` and `angle(i g s)`, whose sum `sum1(t)` grows from 0 to the old sum as `t`
//! goes from 0 to 1; the angles opposite `e_sj` sum to `sum2(t) = old sum - sum1(t)`, which
//! shrinks. So the set where both halves are locally Delaunay, `{t : sum1 <= pi, sum2 <= pi}`,
//! is one interval `[t2, t1]`, non-empty whenever the old sum is below `2 pi`.
//!
//! Its ends are found in closed form: unfold `t_ijg` into the plane of `t_ijk` about the line
//! `ij` (angles in each triangle are unchanged, because `s` lies on their shared edge). Then
//! `sum1 = pi` exactly when `i, k, s, g'` are concyclic, so `t1` is where the circle through
//! `i, k, g'` meets the line `ij` again; `t2` is the same from `j`'s side. The chosen point is
//! then checked by evaluating the two sums directly; if round-off spoils the closed form
//! (nearly degenerate triangles), a bisection on the monotone `sum1 - sum2` finds the point of
//! largest margin instead.
//!
//! The new edges `e_sk`, `e_sg` are always locally Delaunay: their opposite angles are the
//! angles of the old triangles at `i` and `j`, which sum to `pi - angle(i k j) < pi`.

use crate::geom::{angle_at, DVec3};
use std::f64::consts::PI;

/// The four points of an interior edge `(i, j)` and its two triangles: `k` is the apex of
/// `t_ijk`, `g` the apex of `t_ijg`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad {
    /// The edge's first endpoint: the parameter `t = 0`.
    pub i: DVec3,
    /// The edge's second endpoint: the parameter `t = 1`.
    pub j: DVec3,
    /// The apex of one triangle.
    pub k: DVec3,
    /// The apex of the other triangle.
    pub g: DVec3,
}

/// How an insertion point was chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Choice {
    /// The paper's choice: the midpoint of the overlap of the two shortest-edge ranges
    /// (`[l_i/2, l_i]` from `v_i`, `[l_j/2, l_j]` from `v_j`), which lies inside `[t2, t1]`.
    PaperOverlap,
    /// The ranges do not overlap: the midpoint of `[t2, t1]` clipped to the spacing window
    /// `[l_i/2, L - l_j/2]`. Both halves are Delaunay in one step, where the paper would
    /// repeat (section 3.2) and converge into this same set.
    ExactInterval,
    /// Round-off spoilt the closed form: the point where `sum1 = sum2` (largest margin), found
    /// by bisection and clipped to the spacing window.
    Balanced,
    /// Look-ahead: the midpoint of the part of `[t2, t1]` (in the spacing window) where the
    /// quad's four outer edges stay Delaunay too, or, when no point keeps all four, where the
    /// fewest of them become NLD. `violations` is that number.
    Lookahead {
        /// How many of the four outer edges the split makes NLD (by the closed form).
        violations: u8,
    },
}

/// The vertices across the quad's four outer edges, `None` for a boundary edge (Delaunay by
/// definition): across `(i, k)`, `(k, j)`, `(i, g)` and `(g, j)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outer {
    /// Across the edge `(i, k)`.
    pub ik: Option<DVec3>,
    /// Across the edge `(k, j)`.
    pub kj: Option<DVec3>,
    /// Across the edge `(i, g)`.
    pub ig: Option<DVec3>,
    /// Across the edge `(g, j)`.
    pub gj: Option<DVec3>,
}

/// A chosen insertion point on the edge `(i, j)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Insertion {
    /// The parameter: `s = i + t (j - i)`, strictly inside `(0, 1)`.
    pub t: f64,
    /// The angles opposite the new edge `(i, s)` sum to this.
    pub sum1: f64,
    /// The angles opposite the new edge `(s, j)` sum to this.
    pub sum2: f64,
    /// How it was chosen.
    pub choice: Choice,
}

impl Insertion {
    /// `pi - max(sum1, sum2)`: how far both new halves are from the Delaunay threshold.
    pub fn margin(&self) -> f64 {
        PI - self.sum1.max(self.sum2)
    }
}

impl Quad {
    /// The point at parameter `t` on the edge.
    #[inline]
    pub fn point(&self, t: f64) -> DVec3 {
        self.i.lerp(self.j, t)
    }

    /// The edge's opposite-angle sum `angle(i k j) + angle(i g j)`.
    #[inline]
    pub fn angle_sum(&self) -> f64 {
        angle_at(self.k, self.i, self.j) + angle_at(self.g, self.i, self.j)
    }

    /// `sum1(t) = angle(i k s) + angle(i g s)`: the opposite-angle sum of the new edge `(i, s)`.
    #[inline]
    pub fn sum1(&self, t: f64) -> f64 {
        let s = self.point(t);
        angle_at(self.k, self.i, s) + angle_at(self.g, self.i, s)
    }

    /// `sum2(t) = angle(s k j) + angle(s g j)`: the opposite-angle sum of the new edge `(s, j)`.
    #[inline]
    pub fn sum2(&self, t: f64) -> f64 {
        let s = self.point(t);
        angle_at(self.k, s, self.j) + angle_at(self.g, s, self.j)
    }

    /// The interval `[t2, t1]` of parameters where both halves of the split edge are locally
    /// Delaunay (`sum2 <= pi` from `t2` on, `sum1 <= pi` up to `t1`), clamped to `[0, 1]`.
    ///
    /// `None` when a triangle is degenerate (an apex on the line `ij`, or a zero-length edge)
    /// or when the unfolded quad is not convex at `i` or `j`, which cannot happen for an NLD
    /// edge: its four base angles sum to less than `pi`.
    pub fn delaunay_interval(&self) -> Option<(f64, f64)> {
        let d = self.j - self.i;
        let len = d.length();
        if !(len > 0.0 && len.is_finite()) {
            return None;
        }
        let u = d / len;
        // Planar coordinates in each triangle: x along ij from i, y the height over ij.
        let (kx, ky) = planar(self.k - self.i, u);
        let (gx, gy) = planar(self.g - self.i, u);
        let t1 = circle_crossing(kx, ky, gx, gy)? / len;
        let t2 = 1.0 - circle_crossing(len - kx, ky, len - gx, gy)? / len;
        let (t2, t1) = (t2.clamp(0.0, 1.0), t1.clamp(0.0, 1.0));
        (t2 <= t1).then_some((t2, t1))
    }

    /// Chooses where to split this edge (paper section 3.2).
    ///
    /// `shortest_i` and `shortest_j` are the lengths of the shortest edges incident to `v_i`
    /// and `v_j` (each at most this edge's length). The paper keeps `s` between `l/2` and `l`
    /// from each endpoint; when those two ranges overlap the midpoint of the overlap is taken
    /// ([`Choice::PaperOverlap`]), otherwise the midpoint of the exact interval clipped to the
    /// window `[l_i/2, L - l_j/2]` ([`Choice::ExactInterval`]), and if round-off left that
    /// empty or without margin, the balanced point ([`Choice::Balanced`]).
    ///
    /// The returned sums are evaluated at the returned point, not taken from the closed form;
    /// callers may rely on them. `None` only for a degenerate quad (zero-length edge,
    /// non-finite points).
    pub fn choose_insertion(&self, shortest_i: f64, shortest_j: f64) -> Option<Insertion> {
        let len = (self.j - self.i).length();
        if !(len > 0.0 && len.is_finite() && self.k.is_finite() && self.g.is_finite()) {
            return None;
        }
        let la = (shortest_i / len).clamp(0.0, 1.0);
        let lb = (shortest_j / len).clamp(0.0, 1.0);
        // The spacing window: never nearer an endpoint than half its shortest star edge.
        let (w_lo, w_hi) = (0.5 * la, 1.0 - 0.5 * lb);
        let evaluate = |t: f64, choice| Insertion {
            t,
            sum1: self.sum1(t),
            sum2: self.sum2(t),
            choice,
        };
        let good = |ins: &Insertion| ins.margin() >= MIN_MARGIN;

        // The paper's overlap of [l_i/2, l_i] from i and [l_j/2, l_j] from j.
        let (p_lo, p_hi) = (w_lo.max(1.0 - lb), la.min(w_hi));
        let mut candidate = None;
        if p_lo <= p_hi {
            let ins = evaluate(0.5 * (p_lo + p_hi), Choice::PaperOverlap);
            if good(&ins) {
                return Some(ins);
            }
            candidate = Some(ins);
        }
        if let Some((t2, t1)) = self.delaunay_interval() {
            let (lo, hi) = (t2.max(w_lo), t1.min(w_hi));
            if lo <= hi {
                let ins = evaluate(0.5 * (lo + hi), Choice::ExactInterval);
                if good(&ins) {
                    return Some(ins);
                }
                candidate = better(candidate, ins);
            }
        }
        let t = self.balanced_point().clamp(w_lo, w_hi);
        let ins = evaluate(interior(t), Choice::Balanced);
        better(candidate, ins)
    }

    /// Bounds on `t` that keep the outer edges Delaunay after the split: `t >= lower[m]`
    /// keeps `(i, k)` (m = 0) and `(i, g)` (m = 1), `t <= upper[m]` keeps `(k, j)` and `(g, j)`.
    ///
    /// After the split the angle opposite `(i, k)` inside the quad is `angle(i s k)`, which
    /// shrinks as `s` moves towards `j`; the edge is Delaunay once `s` leaves the circle
    /// through `i`, `k` and the vertex across `(i, k)` (unfolded into the triangle's plane).
    pub fn outer_bounds(&self, outer: &Outer) -> ([f64; 2], [f64; 2]) {
        let lo = |apex, across: Option<DVec3>| {
            across.map_or(0.0, |a| outer_bound(self.i, self.j, apex, a))
        };
        let hi = |apex, across: Option<DVec3>| {
            across.map_or(1.0, |a| 1.0 - outer_bound(self.j, self.i, apex, a))
        };
        (
            [lo(self.k, outer.ik), lo(self.g, outer.ig)],
            [hi(self.k, outer.kj), hi(self.g, outer.gj)],
        )
    }

    /// [`Quad::choose_insertion`] with look-ahead: prefer, inside the exact interval and the
    /// spacing window, the points that also keep the four outer edges Delaunay (so the split
    /// does not cascade), or the fewest of them NLD ([`Choice::Lookahead`]). Falls back to
    /// [`Quad::choose_insertion`] when that point lacks margin.
    pub fn choose_insertion_with(
        &self,
        shortest_i: f64,
        shortest_j: f64,
        outer: &Outer,
    ) -> Option<Insertion> {
        let len = (self.j - self.i).length();
        if !(len > 0.0 && len.is_finite() && self.k.is_finite() && self.g.is_finite()) {
            return None;
        }
        let la = (shortest_i / len).clamp(0.0, 1.0);
        let lb = (shortest_j / len).clamp(0.0, 1.0);
        if let Some((t2, t1)) = self.delaunay_interval() {
            let (lo0, hi0) = (t2.max(0.5 * la), t1.min(1.0 - 0.5 * lb));
            if lo0 < hi0 {
                let (lower, upper) = self.outer_bounds(outer);
                let mut cuts = [lo0, hi0, lower[0], lower[1], upper[0], upper[1]];
                cuts.sort_by(f64::total_cmp);
                // The old triangles' own smallest angle: a split that keeps every new angle at
                // least this loses no quality locally.
                let target = sin_min_angle(self.i, self.j, self.k)
                    .min(sin_min_angle(self.j, self.i, self.g))
                    * (1.0 - 1e-9);
                let (fk0, fg0) = (
                    foot_parameter(self.i, self.j, self.k),
                    foot_parameter(self.i, self.j, self.g),
                );
                // Lexicographic: keeps the local angles, fewer outer edges made NLD, larger
                // smallest angle.
                let mut best: Option<(bool, u8, f64, f64)> = None;
                for w in cuts.windows(2) {
                    let (a, b) = (w[0].max(lo0), w[1].min(hi0));
                    if b <= a || b.is_nan() || a.is_nan() {
                        continue;
                    }
                    let m = 0.5 * (a + b);
                    let violations = (lower.iter().filter(|&&x| x > m).count()
                        + upper.iter().filter(|&&x| x < m).count())
                        as u8;
                    // Candidates: the piece's midpoint and the apexes' feet (a split at an
                    // apex's foot keeps that side's angles no smaller than the old ones).
                    let (fa, fb) = (a + 0.1 * (b - a), b - 0.1 * (b - a));
                    let (fk, fg) = (fk0.clamp(fa, fb), fg0.clamp(fa, fb));
                    for t in [m, fk, fg, 0.5 * (fk + fg)] {
                        let t = interior(t);
                        let q = self.split_min_angle(t);
                        let cand = (q >= target, violations, q, t);
                        let better = match best {
                            None => true,
                            Some(b) => {
                                (cand.0, std::cmp::Reverse(cand.1)) > (b.0, std::cmp::Reverse(b.1))
                                    || ((cand.0, cand.1) == (b.0, b.1) && cand.2 > b.2)
                            }
                        };
                        if better {
                            best = Some(cand);
                        }
                    }
                }
                if let Some((_, violations, _, t)) = best {
                    let ins = Insertion {
                        t,
                        sum1: self.sum1(t),
                        sum2: self.sum2(t),
                        choice: Choice::Lookahead { violations },
                    };
                    if ins.margin() >= MIN_MARGIN {
                        return Some(ins);
                    }
                }
            }
        }
        self.choose_insertion(shortest_i, shortest_j)
    }

    /// The sine of the smallest angle of the four triangles a split at `t` makes (monotone in
    /// the angle, which is at most 60 degrees; see [`sin_min_angle`]).
    pub fn split_min_angle(&self, t: f64) -> f64 {
        let s = self.point(t);
        sin_min_angle(self.i, s, self.k)
            .min(sin_min_angle(s, self.j, self.k))
            .min(sin_min_angle(s, self.i, self.g))
            .min(sin_min_angle(self.j, s, self.g))
    }

    /// The parameter where `sum1 = sum2`: the split with the largest margin on both halves.
    /// Bisection on the monotone `sum1 - sum2`.
    pub fn balanced_point(&self) -> f64 {
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if self.sum1(mid) < self.sum2(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}

/// The smallest margin `pi - max(sum1, sum2)` accepted without trying the next rule: well
/// above round-off in the angle computation (about 1e-15 rad) and above the NLD tolerance.
pub const MIN_MARGIN: f64 = 1e-8;

/// Keeps a parameter strictly inside the edge, so no zero-length half is made.
fn interior(t: f64) -> f64 {
    t.clamp(1e-6, 1.0 - 1e-6)
}

fn better(a: Option<Insertion>, b: Insertion) -> Option<Insertion> {
    match a {
        Some(a) if a.margin() >= b.margin() => Some(a),
        _ => Some(b),
    }
}

/// Coordinates of `p` (relative to `i`) along the unit direction `u` and its distance from
/// the line: the unfolded 2-D position in its own triangle's plane.
#[inline]
fn planar(p: DVec3, u: DVec3) -> (f64, f64) {
    (p.dot(u), p.cross(u).length())
}

/// With `i` at the origin, `ij` along +x, `k = (kx, ky)` above and the unfolded `g' = (gx, -gy)`
/// below: where the circle through `i`, `k`, `g'` meets the x-axis again. The circle is
/// `x^2 + y^2 + D x + E y = 0`; eliminating `E` gives `x = -D` below.
#[inline]
fn circle_crossing(kx: f64, ky: f64, gx: f64, gy: f64) -> Option<f64> {
    let den = kx * gy + gx * ky;
    let num = gy * (kx * kx + ky * ky) + ky * (gx * gx + gy * gy);
    let x = num / den;
    (den > 0.0 && ky > 0.0 && gy > 0.0 && x.is_finite()).then_some(x)
}

/// The fraction of the way from `from` to `to` beyond which the outer edge `(from, apex)` is
/// Delaunay after a split at `s`: `angle(from s apex) + angle(from across apex) <= pi`. The
/// triangle `(from, to, apex)` is laid out in 2-D with `from` at the origin and `to` on +x;
/// `across` is unfolded about the line `(from, apex)` to the side away from `to`; the circle
/// through `from`, `apex`, `across'` meets the x-axis again at the returned distance. 0 when
/// the edge stays Delaunay everywhere or the layout is degenerate.
fn outer_bound(from: DVec3, to: DVec3, apex: DVec3, across: DVec3) -> f64 {
    let d = to - from;
    let len = d.length();
    if len.is_nan() || len <= 0.0 {
        return 0.0;
    }
    let (ax, ay) = planar(apex - from, d / len);
    let la = (ax * ax + ay * ay).sqrt();
    if !(ay > 0.0 && la > 0.0) {
        return 0.0;
    }
    let c = across - from;
    let e = (apex - from) / la;
    let cpar = c.dot(e);
    let cperp = (c - cpar * e).length();
    let (cx, cy) = ((cpar * ax - cperp * ay) / la, (cpar * ay + cperp * ax) / la);
    let den = ax * cy - cx * ay;
    let num = la * la * cy - (cx * cx + cy * cy) * ay;
    let x = num / den;
    if den > 0.0 && x.is_finite() {
        (x / len).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// The sine of the smallest angle of triangle `(a, b, c)`: twice its area over the product of
/// its two longest sides (the smallest angle lies between them). No `atan2`; 0 when degenerate.
#[inline]
pub fn sin_min_angle(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let dbl_area = (b - a).cross(c - a).length();
    let (x, y, z) = ((b - c).length(), (c - a).length(), (a - b).length());
    let (lo, hi) = if x < y { (x, y) } else { (y, x) };
    let (mid, max) = if z > hi {
        (hi, z)
    } else if z > lo {
        (z, hi)
    } else {
        (lo, hi)
    };
    let den = mid * max;
    if den > 0.0 {
        (dbl_area / den).min(1.0)
    } else {
        0.0
    }
}

/// The shortest of the new edges from an insertion point `s` to the two apexes, `d_k` and
/// `d_g` of Algorithm 1 (paper section 3.2): each is at least the apex's height over `e_ij`.
#[inline]
pub fn apex_distances(q: &Quad, t: f64) -> (f64, f64) {
    let s = q.point(t);
    ((q.k - s).length(), (q.g - s).length())
}

/// The parameter of the foot of `p` on the line through `a`, `b` (unclamped).
#[inline]
pub fn foot_parameter(a: DVec3, b: DVec3, p: DVec3) -> f64 {
    let d = b - a;
    let l2 = d.length_squared();
    if l2 > 0.0 {
        (p - a).dot(d) / l2
    } else {
        0.5
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad(k: [f64; 3], g: [f64; 3]) -> Quad {
        Quad {
            i: DVec3::ZERO,
            j: DVec3::new(2.0, 0.0, 0.0),
            k: DVec3::from_array(k),
            g: DVec3::from_array(g),
        }
    }

    #[test]
    fn symmetric_diamond_has_the_circle_crossings_in_closed_form() {
        // Circle through (0,0), (1, .5), (1, -.5) has centre (.625, 0): crosses at 1.25.
        let q = quad([1.0, 0.5, 0.0], [1.0, -0.5, 0.0]);
        let (t2, t1) = q.delaunay_interval().expect("NLD quad");
        assert!((t1 - 0.625).abs() < 1e-14, "{t1}");
        assert!((t2 - 0.375).abs() < 1e-14, "{t2}");
        assert!((q.sum1(t1) - PI).abs() < 1e-12);
        assert!((q.sum2(t2) - PI).abs() < 1e-12);
    }

    #[test]
    fn sums_are_monotone_and_add_up_to_the_edge_sum() {
        let q = quad([0.7, 0.3, 0.1], [1.4, -0.2, -0.3]);
        let total = q.angle_sum();
        let mut prev = (0.0, f64::INFINITY);
        for n in 1..100 {
            let t = n as f64 / 100.0;
            let (a, b) = (q.sum1(t), q.sum2(t));
            assert!(a > prev.0 && b < prev.1, "not monotone at {t}");
            assert!((a + b - total).abs() < 1e-12);
            prev = (a, b);
        }
    }

    /// Many random NLD quads, planar and folded: the closed-form ends agree with the sums,
    /// and the chosen point makes both halves Delaunay with margin.
    #[test]
    fn chosen_point_is_delaunay_with_margin_on_random_quads() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut tested = 0;
        while tested < 20_000 {
            let k = [
                rng.random_range(-0.5..2.5),
                rng.random_range(1e-4..1.0),
                rng.random_range(-0.5..0.5),
            ];
            let g = [
                rng.random_range(-0.5..2.5),
                -rng.random_range(1e-4..1.0),
                rng.random_range(-0.5..0.5),
            ];
            let q = quad(k, g);
            let total = q.angle_sum();
            if total <= PI + 1e-6 {
                continue;
            }
            tested += 1;
            let (t2, t1) = q.delaunay_interval().expect("an NLD quad has an interval");
            assert!(t2 < t1);
            if t1 < 1.0 {
                assert!((q.sum1(t1) - PI).abs() < 1e-9, "sum1(t1) {}", q.sum1(t1));
            }
            if t2 > 0.0 {
                assert!((q.sum2(t2) - PI).abs() < 1e-9, "sum2(t2) {}", q.sum2(t2));
            }
            let li = (q.k - q.i).length().min((q.g - q.i).length()).min(2.0);
            let lj = (q.k - q.j).length().min((q.g - q.j).length()).min(2.0);
            let ins = q.choose_insertion(li, lj).expect("valid quad");
            assert!(ins.t > 0.0 && ins.t < 1.0);
            assert!(ins.margin() > 0.0, "{ins:?} total {total}");
            assert!((ins.sum1 - q.sum1(ins.t)).abs() == 0.0);
            if total < 2.0 * PI - 1e-3 {
                assert!(ins.margin() >= MIN_MARGIN, "{ins:?} total {total}");
            }
            // The spacing window.
            let d_i = ins.t * 2.0;
            let d_j = (1.0 - ins.t) * 2.0;
            assert!(d_i >= 0.5 * li - 1e-12 && d_j >= 0.5 * lj - 1e-12);
        }
    }

    #[test]
    fn overlapping_ranges_give_the_paper_midpoint() {
        let q = quad([1.0, 0.5, 0.0], [1.0, -0.5, 0.0]);
        // Shortest edges 1.6 at both ends (edge length 2): ranges [0.4, 0.8] from i and
        // [1.2, 1.6] from i measured from j; overlap in t: [max(.4, .2), min(.8, .6)]/...
        let ins = q.choose_insertion(1.6, 1.6).expect("valid");
        assert_eq!(ins.choice, Choice::PaperOverlap);
        // Ranges in t: from i [0.4, 0.8], from j [0.2, 0.6]: overlap [0.4, 0.6], midpoint 0.5.
        assert!((ins.t - 0.5).abs() < 1e-15);
        assert!(ins.margin() > 0.1);
    }

    #[test]
    fn disjoint_ranges_use_the_exact_interval() {
        // Shortest edges 0.4 at both ends: ranges [0.1, 0.2] and [0.8, 0.9] do not overlap.
        let q = quad([1.0, 0.5, 0.0], [1.0, -0.5, 0.0]);
        let ins = q.choose_insertion(0.4, 0.4).expect("valid");
        assert_eq!(ins.choice, Choice::ExactInterval);
        assert!((ins.t - 0.5).abs() < 1e-14);
        // An asymmetric case: the interval is off-centre and still contains the point.
        let q = quad([0.3, 0.2, 0.0], [0.5, -0.25, 0.0]);
        let (t2, t1) = q.delaunay_interval().expect("NLD");
        let ins = q.choose_insertion(0.2, 0.2).expect("valid");
        assert!(ins.t >= t2 && ins.t <= t1);
        assert!(ins.sum1 < PI && ins.sum2 < PI);
    }

    #[test]
    fn nearly_degenerate_apex_puts_the_interval_at_its_foot() {
        // k almost on the edge at x = 0.5: the interval shrinks to a neighbourhood of its foot.
        let q = quad([0.5, 1e-7, 0.0], [1.0, -1.0, 0.0]);
        let (t2, t1) = q.delaunay_interval().expect("NLD");
        assert!(t2 <= 0.25 + 1e-6 && t1 >= 0.25 - 1e-6);
        assert!(t1 - t2 < 1e-5);
        let ins = q.choose_insertion(1e-7, 1.0).expect("valid");
        assert!(ins.sum1 <= PI + 1e-9 && ins.sum2 <= PI + 1e-9, "{ins:?}");
        let (dk, _) = apex_distances(&q, ins.t);
        assert!(dk < 1e-5);
    }

    #[test]
    fn degenerate_quads_are_rejected() {
        let q = Quad {
            i: DVec3::ONE,
            j: DVec3::ONE,
            k: DVec3::X,
            g: DVec3::Y,
        };
        assert!(q.delaunay_interval().is_none());
        assert!(q.choose_insertion(0.0, 0.0).is_none());
        let q = quad([1.0, 0.0, 0.0], [1.0, -1.0, 0.0]);
        assert!(q.delaunay_interval().is_none());
        // Still a usable point: the balanced split.
        let ins = q.choose_insertion(1.0, 1.0).expect("non-degenerate edge");
        assert!(ins.t > 0.0 && ins.t < 1.0);
    }

    #[test]
    fn outer_bound_matches_a_hand_computed_circle() {
        // Apex (1, 1), across (0, 1) sees (i, k) at 90 degrees: angle(i s k) <= 90 needs x >= 1.
        let b = outer_bound(
            DVec3::ZERO,
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        );
        assert!((b - 0.5).abs() < 1e-14, "{b}");
    }

    /// On random folded configurations, the closed-form outer bounds agree with the angles.
    #[test]
    fn outer_bounds_agree_with_the_angles() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut r = |lo: f64, hi: f64| rng.random_range(lo..hi);
        let mut checked = 0;
        for _ in 0..5000 {
            let q = quad(
                [r(0.2, 1.8), r(0.05, 1.0), r(-0.3, 0.3)],
                [r(0.2, 1.8), -r(0.05, 1.0), r(-0.3, 0.3)],
            );
            // Across (i, k): beyond the line ik, away from j.
            let ik = q.i
                + (q.k - q.i) * r(0.2, 0.8)
                + DVec3::new(-r(0.05, 1.0), r(0.0, 0.5), r(-0.3, 0.3));
            let outer = Outer {
                ik: Some(ik),
                ..Outer::default()
            };
            let (lower, upper) = q.outer_bounds(&outer);
            assert_eq!(upper, [1.0, 1.0]);
            let phi = angle_at(ik, q.i, q.k);
            // The condition is intrinsic: the across triangle is unfolded to the far side.
            checked += 1;
            for n in 1..40 {
                let t = n as f64 / 40.0;
                let ok = angle_at(q.point(t), q.i, q.k) + phi <= PI + 1e-9;
                if (t - lower[0]).abs() > 1e-6 {
                    assert_eq!(ok, t > lower[0], "t {t} bound {}", lower[0]);
                }
            }
        }
        assert!(checked > 1000);
    }

    #[test]
    fn lookahead_keeps_outer_edges_delaunay_when_it_can() {
        let q = quad([1.0, 0.5, 0.0], [1.0, -0.5, 0.0]);
        // Across (i, k) forces t >= 0.55; nothing else constrains.
        let ik = DVec3::new(0.0, 1.2, 0.0);
        let outer = Outer {
            ik: Some(ik),
            ..Outer::default()
        };
        let (lower, _) = q.outer_bounds(&outer);
        let ins = q.choose_insertion_with(1.0, 1.0, &outer).expect("valid");
        assert_eq!(ins.choice, Choice::Lookahead { violations: 0 });
        assert!(ins.t >= lower[0] && ins.margin() > 0.0);
        assert!(angle_at(q.point(ins.t), q.i, q.k) + angle_at(ik, q.i, q.k) <= PI);
    }

    #[test]
    fn sin_min_angle_is_the_sine_of_the_smallest_angle() {
        use crate::geom::triangle_angles;
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..1000 {
            let mut p = || DVec3::new(rng.random(), rng.random(), rng.random());
            let (a, b, c) = (p(), p(), p());
            let m = triangle_angles(a, b, c)
                .into_iter()
                .fold(f64::INFINITY, f64::min);
            assert!((sin_min_angle(a, b, c) - m.sin()).abs() < 1e-9);
        }
    }

    #[test]
    fn foot_parameter_projects() {
        let t = foot_parameter(DVec3::ZERO, DVec3::X * 4.0, DVec3::new(1.0, 3.0, 0.0));
        assert!((t - 0.25).abs() < 1e-15);
    }
}

//! Small geometric kernels shared by metrics, construction and simplification.
//!
//! Angles are computed with `atan2(|a x b|, a . b)`, which stays accurate for the nearly flat
//! and nearly degenerate triangles that CAD exports are full of (`acos` of a dot product loses
//! all precision near 0 and pi).

pub use glam::DVec3;

/// The tolerance of the local Delaunay test: an interior edge is non-locally-Delaunay (NLD)
/// when the two angles opposite it sum to more than `PI + NLD_TOLERANCE`.
pub const NLD_TOLERANCE: f64 = 1e-9;

/// Converts a position array to a vector.
#[inline]
pub fn v3(p: [f64; 3]) -> DVec3 {
    DVec3::from_array(p)
}

/// The angle between two vectors, in [0, pi]; 0 when either is zero.
#[inline]
pub fn angle_between(a: DVec3, b: DVec3) -> f64 {
    // `+ 0.0` turns a dot product of -0.0 (a zero vector against one with a negative
    // component) into +0.0: atan2(0, -0.0) is pi, which counted an edge whose apex
    // coincides with an end as NLD.
    a.cross(b).length().atan2(a.dot(b) + 0.0)
}

/// The interior angle at `apex` of the triangle (`apex`, `b`, `c`).
#[inline]
pub fn angle_at(apex: DVec3, b: DVec3, c: DVec3) -> f64 {
    angle_between(b - apex, c - apex)
}

/// The three interior angles of triangle (a, b, c), at a, b and c.
#[inline]
pub fn triangle_angles(a: DVec3, b: DVec3, c: DVec3) -> [f64; 3] {
    [angle_at(a, b, c), angle_at(b, c, a), angle_at(c, a, b)]
}

/// Twice the vector area of triangle (a, b, c): its direction is the normal, counter-clockwise.
#[inline]
pub fn doubled_area_vector(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    (b - a).cross(c - a)
}

/// The area of triangle (a, b, c).
#[inline]
pub fn triangle_area(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    0.5 * doubled_area_vector(a, b, c).length()
}

/// The cotangent of the angle at `apex` of triangle (`apex`, `b`, `c`); infinite when the
/// triangle is degenerate.
#[inline]
pub fn cot_at(apex: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (u, w) = (b - apex, c - apex);
    u.dot(w) / u.cross(w).length()
}

/// The sum of the angles that the apexes `k` and `g` subtend over the edge (`i`, `j`): the
/// local Delaunay test's quantity.
#[inline]
pub fn opposite_angle_sum(i: DVec3, j: DVec3, k: DVec3, g: DVec3) -> f64 {
    angle_at(k, i, j) + angle_at(g, i, j)
}

/// Whether an interior edge with this opposite-angle sum is non-locally-Delaunay.
#[inline]
pub fn is_nld(angle_sum: f64) -> bool {
    angle_sum > std::f64::consts::PI + NLD_TOLERANCE
}

/// The shape quality `2 sqrt(3) A / (p h)` of a triangle: `A` its area, `p` its half-perimeter,
/// `h` its longest edge; 1 for an equilateral triangle, 0 for a degenerate one.
#[inline]
pub fn shape_quality(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (la, lb, lc) = ((b - c).length(), (c - a).length(), (a - b).length());
    let p = 0.5 * (la + lb + lc);
    let h = la.max(lb).max(lc);
    if p * h == 0.0 {
        return 0.0;
    }
    2.0 * 3f64.sqrt() * triangle_area(a, b, c) / (p * h)
}

/// The circumcentre of triangle (a, b, c) in its plane; `None` when it is degenerate.
#[inline]
pub fn circumcenter(a: DVec3, b: DVec3, c: DVec3) -> Option<DVec3> {
    let (u, w) = (b - a, c - a);
    let n = u.cross(w);
    let d = 2.0 * n.length_squared();
    if d == 0.0 {
        return None;
    }
    Some(a + (u.length_squared() * w.cross(n) + w.length_squared() * n.cross(u)) / d)
}

/// The signed volume of the tetrahedron (origin, a, b, c), `(a x b) . c / 6`.
#[inline]
pub fn signed_volume(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    a.cross(b).dot(c) / 6.0
}

/// The point of the closed segment (`a`, `b`) closest to `p`; `a` when the segment is a point.
#[inline]
pub fn closest_point_on_segment(p: DVec3, a: DVec3, b: DVec3) -> DVec3 {
    let ab = b - a;
    let l2 = ab.length_squared();
    if l2 <= 0.0 {
        return a;
    }
    a + ab * ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
}

/// The point of the closed triangle (`a`, `b`, `c`) closest to `p`.
///
/// Well-shaped triangles take Ericson's Voronoi-region method (Real-Time Collision Detection,
/// 5.1.5). Its region tests divide by `|ab x ac|^2`, which cancels for slivers, so a triangle
/// whose smallest angle has `sin^2 <= 1e-8` (the angle between its two longest sides: a test
/// of the angle at `a` alone let needles with a short edge at `a` through, 2.6e4 off on an
/// edge of 1.1e6, or NaN) is handled by projecting on its plane and testing the projection
/// against each edge with the explicit normal, else taking the nearest point of the three
/// edges. Degenerate triangles (segments, points) thus get their exact nearest point, and the
/// answer is finite for finite input.
#[inline]
pub fn closest_point_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let (ab2, bc2, ca2) = (
        (b - a).length_squared(),
        (c - b).length_squared(),
        (a - c).length_squared(),
    );
    // The normal from the corner opposite the longest side (between the two shortest): from
    // a needle's sharp corner, two nearly parallel long sides cancel in the cross product and
    // tilt the normal (a point on the needle projected 0.09 away on sides of 1).
    let [corner, u, w] = if ab2 >= bc2 && ab2 >= ca2 {
        [c, a, b]
    } else if bc2 >= ca2 {
        [a, b, c]
    } else {
        [b, c, a]
    };
    let n = (u - corner).cross(w - corner);
    let n2 = n.length_squared();
    // The two longest sides' product: the largest of the three pairwise products.
    let longest_two = (ab2 * bc2).max(bc2 * ca2).max(ca2 * ab2);
    if n2 > 1e-8 * longest_two {
        // A needle (sin^2 of its angle below 1e-4) gets its inside answer by projection.
        let needle = n2 <= 1e-4 * longest_two;
        let q = closest_point_ericson(p, [a, b, c], needle.then_some((corner, n, n2)));
        if q.is_finite() {
            return q;
        }
    }
    closest_point_sliver(p, [a, b, c], corner, n, n2)
}

/// Ericson's region method; `a`, `b`, `c` must not be nearly collinear. With `needle` (a
/// corner, the normal from it and its squared length) the answer inside the face is the
/// projection along that normal: the barycentric form lost 1e-11 on a needle of aspect 300
/// (a point of the face put that far from its own face), the projection only the rounding of
/// `p`. Only for needles: elsewhere the two agree to the last bits, and the simplifier's
/// outputs follow those bits.
#[inline]
fn closest_point_ericson(
    p: DVec3,
    [a, b, c]: [DVec3; 3],
    needle: Option<(DVec3, DVec3, f64)>,
) -> DVec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    if let Some((corner, n, n2)) = needle {
        return p - n * (n.dot(p - corner) / n2);
    }
    let den = va + vb + vc;
    a + ab * (vb / den) + ac * (vc / den)
}

/// The nearest point of a sliver or degenerate triangle with normal `n` (`n2 = |n|^2`) taken
/// at its corner `corner`.
#[inline]
fn closest_point_sliver(
    p: DVec3,
    [a, b, c]: [DVec3; 3],
    corner: DVec3,
    n: DVec3,
    n2: f64,
) -> DVec3 {
    if n2 > 0.0 {
        let q = p - n * (n.dot(p - corner) / n2);
        let inside = (b - a).cross(q - a).dot(n) >= 0.0
            && (c - b).cross(q - b).dot(n) >= 0.0
            && (a - c).cross(q - c).dot(n) >= 0.0;
        if inside && q.is_finite() {
            return q;
        }
    }
    let candidates = [
        closest_point_on_segment(p, a, b),
        closest_point_on_segment(p, b, c),
        closest_point_on_segment(p, c, a),
    ];
    let mut best = candidates[0];
    for q in &candidates[1..] {
        if (*q - p).length_squared() < (best - p).length_squared() {
            best = *q;
        }
    }
    best
}

/// The barycentric coordinates of `p` (assumed in or near the triangle's plane) with respect to
/// triangle (a, b, c), clamped into the triangle and summing to 1; `None` when it is degenerate.
pub fn barycentric_in_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> Option<[f64; 3]> {
    let n = doubled_area_vector(a, b, c);
    let nn = n.length_squared();
    if nn == 0.0 || !nn.is_finite() {
        return None;
    }
    let wa = doubled_area_vector(p, b, c).dot(n) / nn;
    let wb = doubled_area_vector(a, p, c).dot(n) / nn;
    let w = [wa.max(0.0), wb.max(0.0), (1.0 - wa - wb).max(0.0)];
    let sum = w[0] + w[1] + w[2];
    (sum > 0.0).then(|| w.map(|x| x / sum))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Needles whose tiny angle is not at the first corner went through the region method and
    /// cancelled: a point on an edge came back 2.6e4 away on an edge of 1.1e6 (and NaN for a
    /// corner 1e-16 from another). Found by a fuzz sweep.
    #[test]
    fn a_needle_in_any_corner_order_gives_the_point_itself_for_a_point_on_it() {
        let needles = [
            [
                DVec3::new(0.0, 0.0, -1e-12),
                DVec3::new(999999.0000009999, -499999.5, 6.123233995736766e-23),
                DVec3::new(0.0, -9.999778782798785e-13, 6.123233995736766e-29),
            ],
            [
                DVec3::ZERO,
                DVec3::new(0.6, 0.48, 0.64),
                DVec3::new(8e-17, -3.6e-17, -4.8e-17),
            ],
        ];
        for [a, b, c] in needles {
            for [x, y, z] in [[a, b, c], [b, c, a], [c, a, b]] {
                for t in [0.0, 0.13, 0.5, 0.674_723_256, 0.99, 1.0] {
                    let p = a + t * (b - a);
                    let q = closest_point_on_triangle(p, x, y, z);
                    let off = (q - p).length();
                    assert!(
                        off <= 1e-12 * (b - a).length(),
                        "t {t}: {q} is {off} from {p}"
                    );
                }
            }
        }
    }

    /// A point inside a needle of aspect about 300 (sin^2 of its angle 4e-6, above the sliver
    /// path) is its own closest point: the barycentric form put it up to 1.1e-11 away, which
    /// `metrics_props` found as a mesh 6.7e-12 of its diagonal from itself.
    #[test]
    fn a_point_inside_a_needle_is_its_own_closest_point() {
        let a = DVec3::new(1.4388107646425883, -1.0229662326305344, 1.1575126532152245);
        let b = DVec3::new(-1.810579588470768, -1.028691278130292, -0.6344979895969998);
        let c = DVec3::new(1.882887490197366, -1.0271869730489283, 1.405883523879214);
        let mut worst = 0.0f64;
        for i in 1..20 {
            for j in 1..20 - i {
                let k = 20 - i - j;
                let p = (a * i as f64 + b * j as f64 + c * k as f64) / 20.0;
                for [x, y, z] in [[a, b, c], [b, c, a], [c, a, b]] {
                    worst = worst.max((closest_point_on_triangle(p, x, y, z) - p).length());
                }
            }
        }
        assert!(worst < 1e-14, "{worst}");
    }

    #[test]
    fn the_angle_with_a_zero_vector_is_zero_whatever_the_signs() {
        for b in [
            DVec3::new(-1.0, -1.0, -0.5),
            DVec3::X,
            DVec3::new(0.0, -2.0, 0.0),
        ] {
            assert_eq!(angle_between(DVec3::ZERO, b), 0.0, "{b}");
            assert_eq!(angle_between(b, DVec3::ZERO), 0.0, "{b}");
            assert_eq!(angle_between(-DVec3::ZERO, b), 0.0, "{b}");
        }
        assert!((angle_between(DVec3::X, -DVec3::X) - PI).abs() < 1e-15);
    }

    #[test]
    fn equilateral_triangle_has_unit_quality_and_sixty_degree_angles() {
        let (a, b, c) = (
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(0.5, 3f64.sqrt() / 2.0, 0.0),
        );
        assert!((shape_quality(a, b, c) - 1.0).abs() < 1e-12);
        for t in triangle_angles(a, b, c) {
            assert!((t - PI / 3.0).abs() < 1e-12);
        }
        let o = circumcenter(a, b, c).expect("not degenerate");
        assert!(((o - a).length() - (o - b).length()).abs() < 1e-12);
        assert!(((o - a).length() - (o - c).length()).abs() < 1e-12);
    }

    #[test]
    fn square_diagonal_is_on_the_delaunay_threshold() {
        let (i, j) = (DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0));
        let (k, g) = (DVec3::X, DVec3::Y);
        let s = opposite_angle_sum(i, j, k, g);
        assert!((s - PI).abs() < 1e-12);
        assert!(!is_nld(s));
        // Pull the apexes towards the diagonal: the opposite angles open up beyond pi.
        assert!(is_nld(opposite_angle_sum(
            i,
            j,
            DVec3::new(0.7, 0.3, 0.0),
            DVec3::new(0.3, 0.7, 0.0)
        )));
    }

    #[test]
    fn barycentric_coordinates_reproduce_the_point() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        let p = DVec3::new(0.2, 0.3, 0.0);
        let w = barycentric_in_triangle(p, a, b, c).expect("not degenerate");
        assert!(((w[0] * a + w[1] * b + w[2] * c) - p).length() < 1e-15);
        assert_eq!(
            barycentric_in_triangle(DVec3::new(2.0, 0.0, 0.0), a, b, c),
            Some([0.0, 1.0, 0.0])
        );
        assert!(barycentric_in_triangle(p, a, b, 2.0 * b).is_none());
    }

    #[test]
    fn degenerate_triangle_has_no_circumcenter() {
        assert!(circumcenter(DVec3::ZERO, DVec3::X, 2.0 * DVec3::X).is_none());
        assert_eq!(shape_quality(DVec3::ZERO, DVec3::X, 2.0 * DVec3::X), 0.0);
    }
}

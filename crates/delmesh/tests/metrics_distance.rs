//! Point-to-surface distances and the Hausdorff comparison.

mod metrics_fixtures;

use delmesh::geom::{closest_point_on_triangle, DVec3};
use delmesh::metrics::{compare, CompareOptions, QueryHint, SurfaceDistance};
use delmesh::IndexedMesh;
use metrics_fixtures::*;

fn p3(p: [f64; 3]) -> DVec3 {
    DVec3::from_array(p)
}

fn opts(samples: usize, seed: u64) -> CompareOptions {
    CompareOptions { samples, seed }
}

#[test]
fn closest_point_on_triangle_is_never_beaten_by_a_dense_sample() {
    let mut k = 0u64;
    let mut rnd = || {
        k += 1;
        4.0 * hash01(k) - 2.0
    };
    for case in 0..400 {
        let mut tri = [DVec3::ZERO; 3];
        for c in &mut tri {
            *c = DVec3::new(rnd(), rnd(), rnd());
        }
        // Some triangles are degenerate (collinear, coincident corners) or slivers.
        match case % 8 {
            1 => tri[2] = tri[0] + 0.4 * (tri[1] - tri[0]) + DVec3::new(0.0, 0.0, 1e-6),
            3 => tri[2] = tri[0] + 0.7 * (tri[1] - tri[0]),
            5 => tri[2] = tri[0] + 1.6 * (tri[1] - tri[0]) + DVec3::new(1e-9, 0.0, 0.0),
            7 => tri[2] = tri[1],
            _ => {}
        }
        let p = DVec3::new(rnd(), rnd(), rnd());
        let q = closest_point_on_triangle(p, tri[0], tri[1], tri[2]);
        assert!(q.is_finite());
        let d = (q - p).length();
        let n = 60;
        let mut best = f64::INFINITY;
        for i in 0..=n {
            for j in 0..=n - i {
                let (u, v) = (i as f64 / n as f64, j as f64 / n as f64);
                let s = tri[0] + u * (tri[1] - tri[0]) + v * (tri[2] - tri[0]);
                let ds = (s - p).length();
                assert!(d <= ds + 1e-12, "case {case}: {d} > sampled {ds}");
                best = best.min(ds);
            }
        }
        // The grid is within a spacing of the true closest point.
        let longest = (tri[1] - tri[0]).length().max((tri[2] - tri[0]).length());
        assert!(best - d <= 2.0 * longest / n as f64 + 1e-12, "case {case}");
    }
}

/// The brute-force distance to a mesh.
fn brute(m: &IndexedMesh, p: DVec3) -> f64 {
    m.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| p3(m.positions[i as usize]));
            (closest_point_on_triangle(p, a, b, c) - p).length()
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn bvh_query_matches_brute_force() {
    let mut sphere = jitter(&uv_sphere(20, 30, 1.0, [0.3, 0.0, -0.2]), 0.02);
    // Degenerate triangles belong to the surface too: collinear, and with two equal corners.
    sphere.positions.push([3.0, 0.0, 0.0]);
    sphere.positions.push([4.0, 0.0, 0.0]);
    sphere.positions.push([3.25, 0.0, 0.0]);
    sphere.positions.push([4.0, 0.0, 0.0]);
    let n = sphere.positions.len() as u32;
    let (a, b, c, d) = (n - 4, n - 3, n - 2, n - 1);
    sphere.triangles.push([a, b, c]);
    sphere.triangles.push([a, b, d]);
    let surface = SurfaceDistance::new(&sphere);
    assert_eq!(surface.len(), sphere.triangles.len());
    for k in 0..2000u64 {
        let scale = if k % 2 == 0 { 1.5 } else { 6.0 };
        let p = DVec3::new(
            scale * (2.0 * hash01(3 * k) - 1.0),
            scale * (2.0 * hash01(3 * k + 1) - 1.0),
            scale * (2.0 * hash01(3 * k + 2) - 1.0),
        );
        let (q, d, f) = surface.closest_point(p).expect("not empty");
        let expected = brute(&sphere, p);
        assert!((d - expected).abs() <= 1e-14, "{d} vs {expected} at {p}");
        assert!(((q - p).length() - d).abs() <= 1e-14);
        let [ta, tb, tc] = sphere.triangles[f as usize].map(|i| p3(sphere.positions[i as usize]));
        let on = closest_point_on_triangle(p, ta, tb, tc);
        assert!(
            ((on - p).length() - d).abs() <= 1e-14,
            "triangle {f} is not the nearest"
        );
    }
    // The points of the segment-like triangles are on the surface.
    assert_eq!(surface.distance(DVec3::new(3.5, 0.0, 0.0)), 0.0);
}

/// The smallest squared distance over every triangle, each computed as the hierarchy does.
fn brute_d2(m: &IndexedMesh, p: DVec3) -> f64 {
    m.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| p3(m.positions[i as usize]));
            (closest_point_on_triangle(p, a, b, c) - p).length_squared()
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn culled_triangles_never_hold_the_nearest_point() {
    // The query skips a triangle whose own box is farther than the best so far (with a
    // rounding margin; slivers are never skipped). The answer must be the brute-force minimum
    // to the bit, near the surface (where most triangles of a leaf are skipped), far from it,
    // for a mesh far from the origin, and with slivers around the threshold of the skip.
    let base = jitter(&uv_sphere(16, 24, 1.0, [0.3, 0.0, -0.2]), 0.02);
    let far = map_positions(&base, |p| p.map(|c| c + 1.0e4));
    let mut slivers = base.clone();
    for k in 0..40u32 {
        // Thinner and thinner triangles: apex offsets from 1e-1 to 1e-9 of the edge.
        let h = 10f64.powf(-1.0 - 8.0 * f64::from(k) / 39.0);
        let x = 1.5 + 0.05 * f64::from(k);
        let n = slivers.positions.len() as u32;
        slivers.positions.push([x, 0.0, 0.0]);
        slivers.positions.push([x + 0.04, 0.0, 0.01]);
        slivers.positions.push([x + 0.02, h, 0.005]);
        slivers.triangles.push([n, n + 1, n + 2]);
    }
    // CAD fans: thousands of slivers meeting at one vertex, bounded by oriented boxes.
    let fan = delmesh::generate::cad_cylinder(400, 1);
    let holed = delmesh::generate::cad_box_with_hole(300);
    for m in [base, far, slivers, fan, holed] {
        let surface = SurfaceDistance::new(&m);
        let centre = p3(m.positions[0]);
        for k in 0..3000u64 {
            let p = if k % 2 == 0 {
                // Near a vertex, at distances from 1e-7 to 1e-1.
                let v = p3(m.positions[(k as usize * 7) % m.positions.len()]);
                let dir = DVec3::new(hash01(3 * k), hash01(3 * k + 1), hash01(3 * k + 2))
                    - DVec3::splat(0.5);
                v + dir * 10f64.powf(-7.0 + 6.0 * hash01(5 * k + 11))
            } else {
                centre
                    + 3.0
                        * DVec3::new(
                            2.0 * hash01(3 * k) - 1.0,
                            2.0 * hash01(3 * k + 1) - 1.0,
                            2.0 * hash01(3 * k + 2) - 1.0,
                        )
            };
            let (q, d, f) = surface.closest_point(p).expect("not empty");
            let expected = brute_d2(&m, p);
            assert_eq!(d, expected.sqrt(), "at {p}");
            let [a, b, c] = m.triangles[f as usize].map(|i| p3(m.positions[i as usize]));
            assert_eq!(closest_point_on_triangle(p, a, b, c), q);
        }
    }
}

#[test]
fn query_from_a_near_triangle_gives_the_fresh_answer_ties_included() {
    // The climb from a start leaf must pick, on ties, the triangle a fresh query's depth-first
    // order reaches first. A flat grid ties often (a point over a vertex or an edge touches up
    // to six triangles at the same distance, bit for bit); the count below checks that the
    // cases do exercise ties.
    let sphere = jitter(&uv_sphere(20, 30, 1.0, [0.3, 0.0, -0.2]), 0.02);
    let mut ties = 0;
    let fan = delmesh::generate::cad_cylinder(300, 2);
    let holed = delmesh::generate::cad_box_with_hole(200);
    for m in [grid(12), sphere, grid(1), fan, holed] {
        let surface = SurfaceDistance::new(&m);
        let n = m.triangles.len();
        for k in 0..3000u64 {
            let p = if k % 3 == 0 {
                // Over a mesh vertex or the midpoint of an edge, on the surface or off it.
                let t = m.triangles[(k as usize / 3) % n];
                let [a, b, _] = t.map(|i| p3(m.positions[i as usize]));
                let lift = DVec3::new(0.0, 0.0, [0.0, 0.25, -1.0][(k as usize / 3) % 3]);
                if k % 2 == 0 {
                    a + lift
                } else {
                    0.5 * (a + b) + lift
                }
            } else {
                DVec3::new(
                    1.5 * (2.0 * hash01(3 * k) - 1.0) + 0.5,
                    1.5 * (2.0 * hash01(3 * k + 1) - 1.0),
                    1.5 * (2.0 * hash01(3 * k + 2) - 1.0),
                )
            };
            let fresh = surface.closest_point(p).expect("not empty");
            let d2 = (fresh.0 - p).length_squared();
            let tied = m
                .triangles
                .iter()
                .filter(|t| {
                    let [a, b, c] = t.map(|i| p3(m.positions[i as usize]));
                    (closest_point_on_triangle(p, a, b, c) - p).length_squared() == d2
                })
                .count();
            ties += usize::from(tied > 1);
            // The answer's own triangle, an arbitrary one, every tied one: the fresh answer.
            for seed in [
                fresh.2 as usize,
                (7 * k as usize) % n,
                (k as usize * 131) % n,
            ] {
                let got = surface.closest_point_near(p, seed as u32);
                assert_eq!(got, Some(fresh), "seed {seed} at {p}");
            }
        }
        // A triangle that is not in the hierarchy: a fresh query.
        let p = DVec3::new(0.3, 0.2, 0.7);
        assert_eq!(
            surface.closest_point_near(p, n as u32),
            surface.closest_point(p)
        );
    }
    assert!(ties > 500, "only {ties} tied cases");
    let empty = SurfaceDistance::new(&IndexedMesh::default());
    assert_eq!(empty.closest_point_near(DVec3::ZERO, 0), None);
    let g = SurfaceDistance::new(&grid(2));
    assert_eq!(g.closest_point_near(DVec3::splat(f64::NAN), 0), None);
}

#[test]
fn bounded_query_gives_the_fresh_answer_ties_included() {
    // A flat grid has many exact ties (a point on a vertex or an edge touches several
    // triangles at distance 0); the bounded query must pick the same triangle as a fresh one.
    let sphere = jitter(&uv_sphere(20, 30, 1.0, [0.3, 0.0, -0.2]), 0.02);
    let fan = delmesh::generate::cad_cylinder(300, 2);
    for m in [grid(12), sphere, fan] {
        let surface = SurfaceDistance::new(&m);
        let corners = |f: usize| m.triangles[f].map(|i| p3(m.positions[i as usize]));
        for k in 0..3000u64 {
            let p = if k % 3 == 0 {
                // A mesh vertex, or the midpoint of a triangle's edge.
                let t = m.triangles[(k as usize / 3) % m.triangles.len()];
                let [a, b, _] = t.map(|i| p3(m.positions[i as usize]));
                if k % 2 == 0 {
                    a
                } else {
                    0.5 * (a + b)
                }
            } else {
                DVec3::new(
                    1.5 * (2.0 * hash01(3 * k) - 1.0),
                    1.5 * (2.0 * hash01(3 * k + 1) - 1.0),
                    1.5 * (2.0 * hash01(3 * k + 2) - 1.0),
                )
            };
            let fresh = surface.closest_point(p).expect("not empty");
            // Any triangle's distance bounds the answer; a near one (the answer's) and a far
            // one (an arbitrary triangle) must both give the fresh answer, bit for bit.
            for seed in [fresh.2 as usize, (7 * k as usize) % m.triangles.len()] {
                let [a, b, c] = corners(seed);
                let bound = (closest_point_on_triangle(p, a, b, c) - p).length();
                let got = surface.closest_point_within(p, bound);
                assert_eq!(got, Some(fresh), "seed {seed} at {p}");
            }
            // Below the distance there is nothing to find.
            if fresh.1 > 0.0 {
                assert_eq!(surface.closest_point_within(p, 0.5 * fresh.1), None);
            }
        }
    }
    let empty = SurfaceDistance::new(&IndexedMesh::default());
    assert_eq!(empty.closest_point_within(DVec3::ZERO, 1.0), None);
    assert_eq!(
        SurfaceDistance::new(&grid(2)).closest_point_within(DVec3::ZERO, f64::NAN),
        None
    );
}

#[test]
fn within_is_exactly_the_distance_compared_with_the_bound() {
    // `within_with_hint(p, b)` must be `distance(p) <= b` for every bound, the distance itself
    // and its neighbouring floats included: a search that skipped a node or a triangle it
    // should enter (a bound that is not a lower bound, a cull too tight) answers `false` at
    // `b = distance` where the nearest triangle is the only one within `b`. The CAD meshes
    // (fans of slivers, oriented boxes) and points on, over and near their vertices, edges and
    // hole, with hints from the stream, an arbitrary triangle and none.
    let sphere = jitter(&uv_sphere(20, 30, 1.0, [0.3, 0.0, -0.2]), 0.02);
    let fan = delmesh::generate::cad_cylinder(300, 2);
    let holed = delmesh::generate::cad_box_with_hole(400);
    let (mut checked, mut tight) = (0usize, 0usize);
    for m in [grid(12), sphere, fan, holed] {
        let surface = SurfaceDistance::new(&m);
        let n = m.triangles.len();
        let mut stream = QueryHint::default();
        for k in 0..3000u64 {
            let t = m.triangles[(k as usize / 3) % n];
            let [a, b, c] = t.map(|i| p3(m.positions[i as usize]));
            let off = 1e-3 * (2.0 * hash01(5 * k) - 1.0);
            let p = match k % 4 {
                0 => a + DVec3::new(0.0, 0.0, off),
                1 => 0.5 * (a + b) + DVec3::new(off, 0.0, 0.0),
                2 => (a + b + c) / 3.0 + DVec3::new(0.0, off, off),
                _ => DVec3::new(
                    1.5 * (2.0 * hash01(3 * k) - 1.0),
                    1.5 * (2.0 * hash01(3 * k + 1) - 1.0),
                    1.5 * (2.0 * hash01(3 * k + 2) - 1.0),
                ),
            };
            let d = surface.distance(p);
            let bounds = [
                d,
                d.next_up(),
                d.next_down(),
                0.5 * d,
                2.0 * d + 1e-12,
                0.0,
                f64::INFINITY,
                f64::NAN,
                -1.0,
            ];
            for bound in bounds {
                let expected = d <= bound;
                let far = QueryHint::default();
                let mut arbitrary = far;
                // A hint at an arbitrary triangle: one query of a stream there first.
                surface.within_with_hint(m.positions[0].into(), 0.0, &mut arbitrary);
                for mut hint in [QueryHint::default(), arbitrary, stream] {
                    assert_eq!(
                        surface.within_with_hint(p, bound, &mut hint),
                        expected,
                        "at {p}, distance {d:e}, bound {bound:e}"
                    );
                }
                assert_eq!(surface.within_with_hint(p, bound, &mut stream), expected);
                checked += 1;
            }
            // A positive distance: at `b = d` the nearest triangle (and its ties) is the only
            // one within `b`, so a skip of its node shows.
            tight += usize::from(d > 0.0);
        }
    }
    assert!(
        checked > 100_000 && tight > 5000,
        "{checked} checks, {tight} tight"
    );
    let empty = SurfaceDistance::new(&IndexedMesh::default());
    let mut hint = QueryHint::default();
    assert!(!empty.within_with_hint(DVec3::ZERO, 1e300, &mut hint));
    assert!(empty.within_with_hint(DVec3::ZERO, f64::INFINITY, &mut hint));
    let g = SurfaceDistance::new(&grid(2));
    assert!(!g.within_with_hint(DVec3::splat(f64::NAN), 1.0, &mut hint));
}

#[test]
fn only_thin_nodes_get_oriented_boxes() {
    // A CAD fan's nodes are thin wedges; a mesh of well-spread triangles has none, so its
    // queries take the same path as before oriented boxes existed (the same answers and ties).
    // The shared meshes have none either: their simplified outputs are byte-identical to those
    // of the hierarchy without oriented boxes (docs/simplification.md, "CAD fans").
    assert!(SurfaceDistance::new(&delmesh::generate::cad_cylinder(2000, 1)).oriented_boxes() > 100);
    assert!(SurfaceDistance::new(&delmesh::generate::cad_box_with_hole(500)).oriented_boxes() > 10);
    assert_eq!(SurfaceDistance::new(&grid(40)).oriented_boxes(), 0);
    let opts = delmesh::generate::GenerateOptions {
        faces: 20_000,
        ..Default::default()
    };
    for &kind in delmesh::generate::Kind::all() {
        use delmesh::generate::Kind;
        let m = delmesh::generate::generate(kind, &opts);
        let thin = SurfaceDistance::new(&m).oriented_boxes();
        match kind {
            Kind::CadCylinder | Kind::CadBoxWithHole => assert!(thin > 100, "{}", kind.name()),
            // A pole is a fan of as many slivers as there are segments: thin nodes there.
            Kind::UvSphere | Kind::PerturbedUvSphere => {}
            // The noise makes a few slivers.
            Kind::PerturbedIcosphere | Kind::PerturbedTorus => {
                assert!(100 * thin < m.triangles.len(), "{}: {thin}", kind.name())
            }
            Kind::Icosphere | Kind::Torus => assert_eq!(thin, 0, "{}", kind.name()),
        }
    }
}

#[test]
fn empty_surface_has_infinite_distance() {
    let s = SurfaceDistance::new(&IndexedMesh::default());
    assert!(s.is_empty());
    assert_eq!(s.distance(DVec3::ZERO), f64::INFINITY);
    assert!(s.closest_point(DVec3::ONE).is_none());
    // Out-of-range and repeated-index triangles are left out rather than read.
    let bad = mesh(vec![[0.0; 3], [1.0; 3]], vec![[0, 1, 2], [0, 1, 1]]);
    assert!(SurfaceDistance::new(&bad).is_empty());
    let c = compare(&unit_cube(), &IndexedMesh::default(), &opts(100, 1));
    assert_eq!(c.hausdorff, f64::INFINITY);
    let both = compare(
        &IndexedMesh::default(),
        &IndexedMesh::default(),
        &opts(100, 1),
    );
    assert_eq!((both.hausdorff, both.mean_distance), (0.0, 0.0));
}

#[test]
fn mesh_is_at_distance_zero_from_itself() {
    for m in [
        unit_cube(),
        jitter(&uv_sphere(30, 40, 2.0, [1.0, 2.0, 3.0]), 0.01),
        jitter(&torus(40, 16, 3.0, 1.0), 0.02),
    ] {
        let c = compare(&m, &m, &opts(20_000, 7));
        let diag = delmesh::metrics::compute(&m).bbox_diagonal;
        assert!(c.hausdorff <= 1e-12 * diag, "{}", c.hausdorff);
        assert!(c.mean_distance <= 1e-12 * diag);
        assert_eq!(c.delta_r, Some(0.0));
        assert_eq!(c.volume_change_rel, Some(0.0));
        assert_eq!(c.area_change_rel, 0.0);
        assert_eq!(c.samples_per_surface, 20_000);
    }
}

#[test]
fn cube_scaled_about_its_centre_is_at_the_corner_offset() {
    let cube = unit_cube();
    let s = 1.01;
    let big = map_positions(&cube, |p| p.map(|c| 0.5 + s * (c - 0.5)));
    let c = compare(&big, &cube, &opts(50_000, 3));
    // Big corners are 0.005 out along each axis from the small cube's corners: 0.005 sqrt 3.
    // From the small cube, every point is 0.005 from the big one: the max is the corners'.
    let expected = 0.005 * 3f64.sqrt();
    assert!((c.hausdorff - expected).abs() <= 1e-9, "{}", c.hausdorff);
    assert!((c.hausdorff_rel - expected / 3f64.sqrt()).abs() <= 1e-9);
    // Samples are at least 0.005 away (the face offset), at most the corner offset.
    assert!(c.mean_distance >= 0.005 - 1e-12 && c.mean_distance < expected);
    assert!((c.delta_r.expect("closed") - (1.0 - 1.0 / s)).abs() <= 1e-12);
    assert!((c.volume_change_rel.expect("closed") - (s * s * s - 1.0)).abs() <= 1e-12);
    assert!((c.area_change_rel - (s * s - 1.0)).abs() <= 1e-12);
    // Swapping the roles keeps the Hausdorff distance, changes the normalisation.
    let r = compare(&cube, &big, &opts(50_000, 3));
    assert!((r.hausdorff - expected).abs() <= 1e-9);
    assert!((r.hausdorff_rel - expected / (s * 3f64.sqrt())).abs() <= 1e-9);
}

#[test]
fn plane_patch_translated_along_its_normal_is_at_that_distance() {
    let patch = grid(10);
    for d in [1e-3, 0.25, 3.0] {
        let moved = map_positions(&patch, |p| [p[0], p[1], p[2] + d]);
        let c = compare(&moved, &patch, &opts(10_000, 11));
        assert!((c.hausdorff - d).abs() <= 1e-12, "{} vs {d}", c.hausdorff);
        assert!(
            (c.mean_distance - d).abs() <= 1e-12,
            "{} vs {d}",
            c.mean_distance
        );
        let diag = 200f64.sqrt();
        assert!((c.mean_distance_rel - d / diag).abs() <= 1e-12);
        assert_eq!(c.delta_r, None);
        assert_eq!(c.volume_change_rel, None);
        assert!(c.area_change_rel.abs() <= 1e-12);
    }
}

#[test]
fn same_seed_same_numbers_any_thread_count() {
    let a = jitter(&uv_sphere(24, 32, 1.0, [0.0; 3]), 0.03);
    let b = uv_sphere(24, 32, 1.0, [0.0; 3]);
    let o = opts(30_000, 42);
    let first = compare(&a, &b, &o);
    assert_eq!(first, compare(&a, &b, &o));
    let single = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("thread pool");
    assert_eq!(first, single.install(|| compare(&a, &b, &o)));
    assert_eq!(
        delmesh::metrics::compute(&a),
        single.install(|| delmesh::metrics::compute(&a))
    );
    // Another seed draws other points: the mean moves, the vertex-attained max may not.
    let other = compare(&a, &b, &opts(30_000, 43));
    assert_ne!(first.mean_distance, other.mean_distance);
    assert!((first.mean_distance - other.mean_distance).abs() < 0.05 * first.mean_distance);
}

#[test]
fn automatic_sample_count_follows_the_face_count() {
    let o = CompareOptions::default();
    assert_eq!(o.samples, 0);
    assert_eq!(o.samples_for(10, 20), delmesh::metrics::MIN_AUTO_SAMPLES);
    assert_eq!(o.samples_for(100_000, 30_000), 400_000);
    assert_eq!(o.samples_for(200_000, 30_000), 800_000);
    assert_eq!(
        o.samples_for(10_000_000, 1),
        delmesh::metrics::MAX_AUTO_SAMPLES
    );
    assert_eq!(opts(5, 0).samples_for(1_000_000, 1), 5);
    let c = compare(&unit_cube(), &unit_cube(), &o);
    assert_eq!(c.samples_per_surface, delmesh::metrics::MIN_AUTO_SAMPLES);
}

#[test]
fn the_hausdorff_distance_alone_is_the_comparisons() {
    use delmesh::generate::{cad_cylinder, icosphere, perturb};
    use delmesh::metrics::{compute, hausdorff_with_parts};
    // Two spheres apart, a CAD part against itself (every sample on the other surface up to
    // rounding) and against a perturbed copy, with the automatic and a fixed sample count.
    let sphere = icosphere(3);
    let cad = cad_cylinder(200, 2);
    let pairs = [
        (perturb(&sphere, 0.3, 7), sphere.clone()),
        (cad.clone(), cad.clone()),
        (perturb(&cad, 0.2, 3), cad.clone()),
    ];
    for (i, (mesh, reference)) in pairs.iter().enumerate() {
        for o in [CompareOptions::default(), opts(5000, 11)] {
            let full = compare(mesh, reference, &o);
            let (dm, dr) = (SurfaceDistance::new(mesh), SurfaceDistance::new(reference));
            let diag = compute(reference).bbox_diagonal;
            let (h, rel) = hausdorff_with_parts(mesh, &dm, reference, &dr, diag, &o);
            assert_eq!((h, rel), (full.hausdorff, full.hausdorff_rel), "pair {i}");
        }
    }
}

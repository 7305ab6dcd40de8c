//! Quick construction tests on tiny hand-made meshes and random height fields (debug-fast).

mod nld_support;
use nld_support::count_nld;

use delmesh::delaunay::{construct, ConstructOptions, Delta};
use delmesh::geom::DVec3;
use delmesh::mesh::Mesh;
use delmesh::metrics::{compare, CompareOptions};
use delmesh::IndexedMesh;
use proptest::prelude::*;

fn mesh_of(positions: Vec<[f64; 3]>, triangles: Vec<[u32; 3]>) -> Mesh {
    let im = IndexedMesh::new(positions, triangles).expect("valid arrays");
    Mesh::from_indexed(&im).expect("valid mesh")
}

/// The default options, with the whole mesh validated after every edit.
fn checked_defaults() -> ConstructOptions {
    ConstructOptions {
        check_invariants: true,
        ..Default::default()
    }
}

fn exact_opts() -> ConstructOptions {
    ConstructOptions {
        delta: Delta::Absolute(0.0),
        flip_coplanar: false,
        check_invariants: true,
        ..Default::default()
    }
}

#[test]
fn a_single_nld_quad_gets_exactly_one_insertion_at_the_expected_point() {
    // Flat diamond: the diagonal (0,1) sees two 136-degree angles.
    let mut m = mesh_of(
        vec![
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [1.0, 0.4, 0.0],
            [1.0, -0.4, 0.0],
        ],
        vec![[0, 1, 2], [1, 0, 3]],
    );
    let r = construct(&mut m, &exact_opts()).expect("runs");
    assert_eq!(r.nld_before, 1);
    assert_eq!(r.insertions, 1);
    assert_eq!(r.collapses, 0);
    assert_eq!(r.nld_after, 0);
    assert!(r.is_complete(), "{}", r.summary());
    // Shortest star edges |ik| = |jk| = 1.077 > L/2: the paper's ranges overlap around the
    // midpoint, which is the chosen point.
    let out = m.to_indexed();
    assert_eq!(out.positions.len(), 5);
    let s = DVec3::from_array(out.positions[4]);
    assert!((s - DVec3::new(1.0, 0.0, 0.0)).length() < 1e-12, "{s}");
    assert_eq!(count_nld(&out), 0);
}

#[test]
fn the_default_options_keep_boundary_apexes_and_flip_coplanar_quads() {
    let quad = || {
        mesh_of(
            vec![
                [0.0, 0.0, 0.0],
                [2.0, 0.0, 0.0],
                [1.0, 0.4, 0.0],
                [1.0, -0.4, 0.0],
            ],
            vec![[0, 1, 2], [1, 0, 3]],
        )
    };
    // Both apexes are within delta of the insertion point but lie on the boundary: no
    // collapse, a split.
    let mut m = quad();
    let opts = ConstructOptions {
        flip_coplanar: false,
        check_invariants: true,
        ..Default::default()
    };
    let r = construct(&mut m, &opts).expect("runs");
    assert!(r.delta > 0.4, "delta {}", r.delta);
    assert_eq!((r.insertions, r.collapses), (1, 0));
    assert_eq!(r.nld_after, 0);
    // With coplanar flips (default) the quad is flipped instead: no vertex is added.
    let mut m = quad();
    let r = construct(&mut m, &checked_defaults()).expect("runs");
    assert_eq!((r.insertions, r.collapses, r.flips), (0, 0, 1));
    assert_eq!(r.vertices_out, 4);
    assert_eq!(r.nld_after, 0);
}

#[test]
fn a_narrow_triangle_is_collapsed_once_onto_its_edge() {
    // k = 3 sits 0.1 above the edge (0, 1) and is interior (fan 0-1-4-5).
    //   5 ------- 4
    //   | \     / |
    //   |   3     |
    //   0 ------- 1
    //    \       /
    //        2
    let mut m = mesh_of(
        vec![
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [1.0, -1.0, 0.0],
            [1.0, 0.1, 0.0],
            [2.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ],
        vec![[0, 1, 3], [1, 0, 2], [1, 4, 3], [4, 5, 3], [5, 0, 3]],
    );
    let opts = ConstructOptions {
        delta: Delta::Absolute(0.5),
        flip_coplanar: false,
        check_invariants: true,
        ..Default::default()
    };
    let r = construct(&mut m, &opts).expect("runs");
    assert_eq!(r.nld_before, 1);
    assert_eq!((r.collapses, r.insertions), (1, 0), "{}", r.summary());
    assert_eq!(r.nld_after, 0);
    assert_eq!(r.vertices_out, 6);
    // The apex went to its foot on the edge.
    let out = m.to_indexed();
    assert!(out
        .positions
        .iter()
        .any(|p| (DVec3::from_array(*p) - DVec3::new(1.0, 0.0, 0.0)).length() < 1e-12));
    assert_eq!(count_nld(&out), 0);
    assert_eq!(m.euler_characteristic(), 1);
    assert_eq!(m.n_boundary_loops(), 1);
}

/// A random height field over a jittered grid: open, one boundary loop, many NLD edges.
fn height_field(n: usize, seed: u64, jitter: f64, amp: f64) -> IndexedMesh {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut positions = Vec::new();
    for y in 0..=n {
        for x in 0..=n {
            let (mut px, mut py) = (x as f64, y as f64);
            if jitter > 0.0 && x > 0 && x < n && y > 0 && y < n {
                px += rng.random_range(-jitter..jitter);
                py += rng.random_range(-jitter..jitter);
            }
            let z = amp * ((px * 0.7).sin() + (py * 0.5).cos());
            positions.push([px / n as f64, py / n as f64, z / n as f64]);
        }
    }
    let id = |x: usize, y: usize| (y * (n + 1) + x) as u32;
    let mut triangles = Vec::new();
    for y in 0..n {
        for x in 0..n {
            let (a, b, c, d) = (id(x, y), id(x + 1, y), id(x + 1, y + 1), id(x, y + 1));
            if rng.random_bool(0.5) {
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            } else {
                triangles.push([a, b, d]);
                triangles.push([b, c, d]);
            }
        }
    }
    IndexedMesh::new(positions, triangles).expect("valid grid")
}

fn point_segment_distance(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let d = b - a;
    let t = ((p - a).dot(d) / d.length_squared()).clamp(0.0, 1.0);
    (a + t * d - p).length()
}

fn point_triangle_distance(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let n = (b - a).cross(c - a);
    let n2 = n.length_squared();
    if n2 > 0.0 {
        // Barycentric coordinates of the projection.
        let q = p - n * ((p - a).dot(n) / n2);
        let u = (b - q).cross(c - q).dot(n) / n2;
        let v = (c - q).cross(a - q).dot(n) / n2;
        if u >= 0.0 && v >= 0.0 && u + v <= 1.0 {
            return (p - q).length();
        }
    }
    point_segment_distance(p, a, b)
        .min(point_segment_distance(p, b, c))
        .min(point_segment_distance(p, c, a))
}

/// Original vertices unmoved (bit for bit) and the new ones within `tol` of an input edge
/// (`on_edges`) or of an input triangle.
fn check_exact(input: &IndexedMesh, output: &IndexedMesh, on_edges: bool, tol: f64) {
    for (a, b) in input.positions.iter().zip(&output.positions) {
        assert_eq!(a, b, "an original vertex moved");
    }
    let p = |v: u32| DVec3::from_array(input.positions[v as usize]);
    for q in &output.positions[input.positions.len()..] {
        let q = DVec3::from_array(*q);
        let d = input
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(p);
                if on_edges {
                    point_segment_distance(q, a, b)
                        .min(point_segment_distance(q, b, c))
                        .min(point_segment_distance(q, c, a))
                } else {
                    point_triangle_distance(q, a, b, c)
                }
            })
            .fold(f64::INFINITY, f64::min);
        let what = if on_edges { "edge" } else { "triangle" };
        assert!(d < tol, "new vertex {q} is {d} off every input {what}");
    }
}

#[test]
fn height_field_exact_mode_keeps_the_surface_and_reaches_zero_nld() {
    // Jitter 0.24 folds no triangle over (min angle 13 degrees here).
    let input = height_field(12, 3, 0.24, 0.8);
    let mut m = Mesh::from_indexed(&input).expect("valid");
    let (chi, loops) = (m.euler_characteristic(), m.n_boundary_loops());
    let r = construct(&mut m, &exact_opts()).expect("runs");
    assert!(r.nld_before > 0);
    assert!(r.is_complete(), "{}", r.summary());
    assert_eq!(r.collapses, 0);
    m.validate().expect("valid mesh");
    assert_eq!(
        (m.euler_characteristic(), m.n_boundary_loops()),
        (chi, loops)
    );
    let out = m.to_indexed();
    assert_eq!(count_nld(&out), 0);
    // Splits of edges made by earlier splits put vertices inside input triangles.
    check_exact(&input, &out, false, 1e-12);
}

#[test]
fn with_coplanar_flips_exact_mode_puts_new_vertices_on_input_edges() {
    // Edges inside an input triangle have coplanar triangles: flipped, never split.
    let mut flips = 0;
    for seed in 0..8 {
        let input = height_field(12, seed, 0.4, 0.8);
        let mut m = Mesh::from_indexed(&input).expect("valid");
        let opts = ConstructOptions {
            flip_coplanar: true,
            ..exact_opts()
        };
        let r = construct(&mut m, &opts).expect("runs");
        assert!(r.is_complete(), "{}", r.summary());
        flips += r.flips;
        check_exact(&input, &m.to_indexed(), true, 1e-12);
    }
    assert!(flips > 0, "the flip path was not exercised");
}

#[test]
fn insert_on_edge_is_the_reusable_improved_insertion() {
    use delmesh::delaunay::{insert_on_edge, InsertOutcome, InsertParams};
    use delmesh::mesh::EdgeId;
    let mut m = mesh_of(
        vec![
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [1.0, 0.4, 0.0],
            [1.0, -0.4, 0.0],
        ],
        vec![[0, 1, 2], [1, 0, 3]],
    );
    let diagonal = m
        .find_halfedge(delmesh::mesh::VertexId(0), delmesh::mesh::VertexId(1))
        .expect("edge (0, 1)")
        .edge();
    let boundary = m
        .find_halfedge(delmesh::mesh::VertexId(1), delmesh::mesh::VertexId(2))
        .expect("edge (1, 2)")
        .edge();
    // A boundary edge and a dead id are refused, with the mesh unchanged.
    let before = m.clone();
    assert!(insert_on_edge(&mut m, boundary, &InsertParams::default()).is_err());
    assert!(insert_on_edge(&mut m, EdgeId(999), &InsertParams::default()).is_err());
    assert_eq!(m, before);
    let done = insert_on_edge(&mut m, diagonal, &InsertParams::default()).expect("splits");
    assert_eq!(done.outcome, InsertOutcome::Split);
    assert!((m.position(done.vertex) - DVec3::new(1.0, 0.0, 0.0)).length() < 1e-12);
    m.validate().expect("valid");
    assert_eq!(count_nld(&m.to_indexed()), 0);
}

#[test]
fn delta_factor_is_the_papers_k_lmin_sin_theta_min() {
    let input = height_field(4, 2, 0.2, 0.5);
    let mut l_min = f64::INFINITY;
    let mut theta_min = f64::INFINITY;
    for t in &input.triangles {
        let [a, b, c] = t.map(|v| DVec3::from_array(input.positions[v as usize]));
        l_min = l_min
            .min((a - b).length())
            .min((b - c).length())
            .min((c - a).length());
        for x in delmesh::geom::triangle_angles(a, b, c) {
            theta_min = theta_min.min(x);
        }
    }
    let mut m = Mesh::from_indexed(&input).expect("valid");
    let r = construct(
        &mut m,
        &ConstructOptions {
            delta: Delta::Factor(3.0),
            ..Default::default()
        },
    )
    .expect("runs");
    assert!((r.delta - 3.0 * l_min * theta_min.sin()).abs() < 1e-12 * r.delta.max(1.0));
    assert!(r.is_complete(), "{}", r.summary());
}

#[test]
fn a_too_small_budget_stops_short_and_says_so() {
    let input = height_field(12, 5, 0.4, 0.8);
    let mut m = Mesh::from_indexed(&input).expect("valid");
    let opts = ConstructOptions {
        max_insertions: Some(2),
        ..exact_opts()
    };
    let r = construct(&mut m, &opts).expect("runs");
    assert!(r.insertions <= 2);
    assert!(!r.is_complete());
    let why = r.stopped_short.as_deref().unwrap_or("");
    assert!(why.contains("budget"), "{why}");
    assert!(r.nld_after > 0);
    assert!(
        why.contains(&format!("{} NLD edges left", r.nld_after)),
        "{why}"
    );
    m.validate().expect("valid mesh");
}

/// Faces that all lie on a line have no surface to make Delaunay: an error, not an output
/// that looks done (it used to come back unchanged with 0 NLD edges). One face with area
/// among degenerate ones is a surface, and runs.
#[test]
fn a_mesh_without_area_is_refused_by_construct_and_simplify() {
    let line = || {
        mesh_of(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [2.0, 0.0, 0.0],
                [3.0, 0.0, 0.0],
            ],
            vec![[0, 1, 2], [1, 3, 2]],
        )
    };
    let mut m = line();
    assert!(m.is_all_degenerate());
    match construct(&mut m, &exact_opts()) {
        Err(e @ delmesh::delaunay::ConstructError::NoArea { faces: 2 }) => {
            assert!(e.to_string().contains("no area"), "{e}")
        }
        other => panic!("expected NoArea, got {other:?}"),
    }
    let mut m = line();
    let opts = delmesh::simplify::SimplifyOptions {
        target: delmesh::simplify::Target::Ratio(0.5),
        ..Default::default()
    };
    assert!(matches!(
        delmesh::simplify::simplify(&mut m, &opts),
        Err(delmesh::simplify::SimplifyError::NoArea { faces: 2 })
    ));
    let mut with_area = mesh_of(
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
        ],
        vec![[0, 1, 2], [0, 3, 1]],
    );
    assert!(!with_area.is_all_degenerate());
    construct(&mut with_area, &exact_opts()).expect("a surface with a degenerate face runs");
}

/// A pinned id that is no vertex is an error (`u32::MAX` aborted the process: the tracking
/// arrays grew to it).
#[test]
fn a_pinned_id_beyond_the_mesh_is_refused() {
    let mut m = Mesh::from_indexed(&delmesh::generate::icosphere(1)).expect("valid");
    for id in [u32::MAX, 1_000_000, m.n_vertices() as u32] {
        let opts = ConstructOptions {
            pinned: vec![delmesh::mesh::VertexId(0), delmesh::mesh::VertexId(id)],
            ..exact_opts()
        };
        assert!(matches!(
            construct(&mut m, &opts),
            Err(delmesh::delaunay::ConstructError::PinnedNotAVertex(v)) if v == id
        ));
    }
}

/// Jittered grids with a nearly collinear triangle folded over in the plane (min angle 0.04
/// degrees): with no collapses and no flips, splitting alone may refine towards the fold
/// without end. The split floor and the insertion budget stop it: it terminates, says why if
/// it stopped short, the mesh stays valid and the surface unmoved.
#[test]
fn folded_inputs_terminate_in_exact_mode() {
    for (n, seed, jitter) in [(7, 3076, 0.427881755368582), (12, 3, 0.35)] {
        let input = height_field(n, seed, jitter, 1.0);
        let mut m = Mesh::from_indexed(&input).expect("valid");
        let r = construct(&mut m, &exact_opts()).expect("runs");
        assert!(r.insertions <= 8 * input.positions.len() + 1000);
        assert_eq!(
            r.is_complete(),
            r.stopped_short.is_none() && r.nld_after == 0
        );
        if r.nld_after > 0 {
            assert!(r.stopped_short.is_some(), "{}", r.summary());
        }
        m.validate().expect("valid mesh");
        check_exact(&input, &m.to_indexed(), false, 1e-12);
    }
    let input = height_field(7, 3076, 0.427881755368582, 1.0);
    // The default options (coplanar flips, collapses) handle it.
    let mut m = Mesh::from_indexed(&input).expect("valid");
    let r = construct(&mut m, &checked_defaults()).expect("runs");
    assert!(r.is_complete(), "{}", r.summary());
}

/// A flat mesh folded over itself (triangles of both orientations in one plane, from a fuzz
/// sweep). A collapse here keeps every triangle's own orientation and every new point on the
/// old fan, yet covers less of the plane: the guard must also measure the old fan against the
/// new one. Without that, construct moved this surface by 4% of its diagonal.
#[test]
fn a_folded_flat_fan_is_not_collapsed_past_the_guard() {
    let input = IndexedMesh::new(
        vec![
            [0.2858301701599617, -0.8622995425938021, 0.0],
            [-0.7414244277928363, 0.6668099784176634, 0.0],
            [-0.50225723633136, 0.82078895520782, 0.0],
            [-0.6086209406176083, 0.6267237694494422, 0.0],
            [0.18092511847277012, -0.5054566633977221, 0.0],
            [0.6851409742681187, 0.3524803720103657, 0.0],
            [-0.7494955753730033, 0.4245726947407376, 0.0],
            [-0.671900533711578, 0.21515287101338504, 0.0],
            [-0.8765131981546351, 0.48217233799241127, 0.0],
            [-0.8279196520346213, 0.5234270905522238, 0.0],
        ],
        vec![
            [0, 1, 2],
            [2, 3, 4],
            [3, 5, 4],
            [3, 6, 5],
            [6, 0, 5],
            [5, 0, 4],
            [6, 7, 0],
            [0, 2, 4],
            [0, 8, 1],
            [0, 9, 8],
        ],
    )
    .expect("valid arrays");
    let mut m = Mesh::from_indexed(&input).expect("valid mesh");
    let opts = checked_defaults();
    let r = construct(&mut m, &opts).expect("runs");
    assert!(r.is_complete(), "{}", r.summary());
    let moved = compare(&m.to_indexed(), &input, &CompareOptions::default()).hausdorff_rel;
    assert!(
        moved <= opts.max_hausdorff_rel,
        "moved {moved:e}: {}",
        r.summary()
    );
}

/// A perturbed torus projected flat (folds everywhere): the collapses that moved it by 2.3e-3 of
/// its diagonal were seen only by the points a quarter along their old spokes.
#[test]
fn a_flattened_torus_keeps_its_shape_within_the_goal() {
    let mut input = delmesh::generate::perturb(&delmesh::generate::torus(1.0, 0.3, 12, 8), 0.3, 14);
    let (c, s) = (9.8f64.cos(), 9.8f64.sin());
    for p in input.positions.iter_mut() {
        let d = p[0] * c + p[2] * s;
        p[0] -= d * c;
        p[2] -= d * s;
    }
    let mut m = Mesh::from_indexed(&input).expect("valid mesh");
    let r = construct(&mut m, &checked_defaults()).expect("runs");
    assert!(r.is_complete(), "{}", r.summary());
    let moved = compare(&m.to_indexed(), &input, &CompareOptions::default()).hausdorff_rel;
    assert!(moved <= 1e-3, "moved {moved:e}: {}", r.summary());
}

#[test]
fn bad_options_are_errors_not_panics() {
    let mut m = Mesh::from_indexed(&height_field(3, 1, 0.2, 0.5)).expect("valid");
    for opts in [
        ConstructOptions {
            delta: Delta::Absolute(-1.0),
            ..Default::default()
        },
        ConstructOptions {
            delta: Delta::Factor(f64::NAN),
            ..Default::default()
        },
        ConstructOptions {
            max_hausdorff_rel: f64::INFINITY,
            ..Default::default()
        },
    ] {
        assert!(construct(&mut m, &opts).is_err());
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Random height fields with the default options: Delaunay, valid, same topology, and the
    /// shape guard's bound respected.
    #[test]
    fn random_height_fields_become_delaunay(seed in 0u64..1_000_000, n in 2usize..9,
                                             jitter in 0.0f64..0.45, amp in 0.0f64..1.5) {
        let input = height_field(n, seed, jitter, amp);
        let mut m = Mesh::from_indexed(&input).expect("valid");
        let (chi, loops) = (m.euler_characteristic(), m.n_boundary_loops());
        let opts = checked_defaults();
        let r = construct(&mut m, &opts).expect("runs");
        prop_assert!(r.is_complete(), "{}", r.summary());
        prop_assert_eq!(count_nld(&m.to_indexed()), 0);
        prop_assert_eq!(m.euler_characteristic(), chi);
        prop_assert_eq!(m.n_boundary_loops(), loops);
        prop_assert!(r.guard_error_rel <= opts.max_hausdorff_rel + 1e-15);
    }

    /// Exact mode on random height fields: the surface does not move. (Jitter below 0.24 cannot
    /// fold a triangle over in the plane; folded inputs are `a_folded_input_stops_short...`.)
    #[test]
    fn exact_mode_never_moves_the_surface(seed in 0u64..1_000_000, n in 2usize..8,
                                         jitter in 0.0f64..0.24) {
        let input = height_field(n, seed, jitter, 1.0);
        let mut m = Mesh::from_indexed(&input).expect("valid");
        let r = construct(&mut m, &exact_opts()).expect("runs");
        prop_assert!(r.is_complete(), "{}", r.summary());
        check_exact(&input, &m.to_indexed(), false, 1e-12);
    }
}

#[test]
fn empty_and_single_triangle_meshes_are_fine() {
    for im in [
        IndexedMesh::default(),
        IndexedMesh::new(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            vec![[0, 1, 2]],
        )
        .expect("valid arrays"),
    ] {
        let Ok(mut m) = Mesh::from_indexed(&im) else {
            continue; // an empty mesh may be refused by the builder: not ours to test
        };
        let r = construct(&mut m, &exact_opts()).expect("runs");
        assert!(r.is_complete(), "{}", r.summary());
        assert_eq!((r.insertions, r.nld_before), (0, 0));
        assert_eq!(r.vertices_out, im.positions.len());
    }
}

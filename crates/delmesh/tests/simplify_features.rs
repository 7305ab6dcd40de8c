//! Feature preservation on fandisk (a CAD part with sharp edges), and a property test on small
//! random perturbed spheres.

mod simplify_fixtures;
use delmesh::geom::DVec3;
use delmesh::mesh::Mesh;
use delmesh::simplify::{simplify, SimplifyOptions, Target};
use proptest::prelude::*;
use simplify_fixtures::*;

/// The edges whose dihedral angle (between face normals) exceeds `deg`, as segments.
fn sharp_edges(m: &Mesh, deg: f64) -> Vec<(DVec3, DVec3, [u32; 2])> {
    let c = deg.to_radians().cos();
    m.edges()
        .filter_map(|e| {
            let h = e.halfedge(0);
            let (f0, f1) = (m.face(h)?, m.face(h.twin())?);
            let n = |f| {
                let [a, b, c] = m.face_positions(f);
                (b - a).cross(c - a).normalize_or_zero()
            };
            (n(f0).dot(n(f1)) < c).then(|| {
                let [a, b] = m.edge_vertices(e);
                (m.position(a), m.position(b), [a.0, b.0])
            })
        })
        .collect()
}

fn point_segment(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let d = b - a;
    let t = ((p - a).dot(d) / d.length_squared().max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
    (a + t * d - p).length()
}

/// Feature corners of the input: vertices on 1 or 3+ sharp edges.
fn corners(sharp: &[(DVec3, DVec3, [u32; 2])], m: &Mesh) -> Vec<DVec3> {
    let mut deg = std::collections::HashMap::new();
    for (_, _, [a, b]) in sharp {
        *deg.entry(*a).or_insert(0) += 1;
        *deg.entry(*b).or_insert(0) += 1;
    }
    deg.into_iter()
        .filter(|&(_, d)| d != 2)
        .map(|(v, _)| m.position(delmesh::mesh::VertexId(v)))
        .collect()
}

#[test]
fn fandisk_keeps_its_sharp_edges_and_corners_with_the_feature_lock() {
    let Some(dir) = shared_meshes() else {
        return;
    };
    let path = dir.join("fandisk.off");
    if !path.exists() {
        eprintln!("SKIP: {} absent", path.display());
        return;
    }
    let angle = 45.0;
    let input = build(&read_shared(&path));
    let sharp_in = sharp_edges(&input, angle);
    let corners_in = corners(&sharp_in, &input);
    assert!(sharp_in.len() > 100, "fandisk has sharp edges");
    let diag = input.bounding_box_diagonal();
    for (ratio, locked) in [(0.2, true), (0.2, false)] {
        let mut mesh = input.clone();
        let opts = SimplifyOptions {
            target: Target::Ratio(ratio),
            feature_angle_deg: locked.then_some(angle),
            ..Default::default()
        };
        let r = simplify(&mut mesh, &opts).expect("runs");
        assert!(r.reached, "{}", r.summary());
        assert_eq!(nld(&mesh), 0);
        mesh.validate().expect("valid");
        // Definition: a sharp input edge is kept when its midpoint lies within 0.1% of the
        // diagonal of a sharp output edge (dihedral above half the feature angle); a corner is
        // kept when an output vertex sits exactly on it.
        let sharp_out = sharp_edges(&mesh, 0.5 * angle);
        let lost = sharp_in
            .iter()
            .filter(|(a, b, _)| {
                let mid = 0.5 * (*a + *b);
                !sharp_out
                    .iter()
                    .any(|(p, q, _)| point_segment(mid, *p, *q) <= 1e-3 * diag)
            })
            .count();
        let corners_lost = corners_in
            .iter()
            .filter(|c| !mesh.vertices().any(|v| mesh.position(v) == **c))
            .count();
        eprintln!(
            "fandisk {ratio} lock={locked}: {} | sharp edges lost {lost}/{} corners lost {corners_lost}/{} hausdorff {:.4}%",
            r.summary(),
            sharp_in.len(),
            corners_in.len(),
            100.0 * r.hausdorff_rel
        );
        if locked {
            assert_eq!(corners_lost, 0, "every feature corner survives");
            assert_eq!(
                lost, 0,
                "every sharp input edge is still on a sharp output edge"
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]
    #[test]
    fn random_perturbed_spheres_reach_the_target_delaunay_and_valid(
        rings in 5u32..10,
        segments in 8u32..16,
        amount in 0.0f64..0.04,
        seed in any::<u64>(),
        ratio in 0.25f64..0.95,
    ) {
        let m = jitter(&uv_sphere(rings, segments), amount, seed);
        let mut mesh = build(&m);
        let opts = SimplifyOptions {
            target: Target::Ratio(ratio),
            check_invariants: true,
            ..Default::default()
        };
        let r = simplify(&mut mesh, &opts).expect("runs");
        // Tiny spheres may stop short; then the report must say why and the mesh stay valid.
        if r.reached {
            prop_assert_eq!(mesh.n_vertices(), r.target);
        } else {
            prop_assert!(r.stopped_short.is_some());
        }
        prop_assert_eq!(nld(&mesh), 0);
        prop_assert!(mesh.validate().is_ok());
        prop_assert_eq!(mesh.euler_characteristic(), 2);
        prop_assert_eq!(mesh.n_boundary_loops(), 0);
    }
}

#[test]
fn a_locked_mesh_that_grows_to_become_delaunay_says_so() {
    // The decimated knight (137 NLD edges) with every edge over 20 degrees a feature: most
    // vertices are locked, and the insertions that make it Delaunay outnumber the removals.
    let Some(dir) = shared_meshes() else {
        return;
    };
    let path = dir.join("decimated-knight.off");
    if !path.exists() {
        eprintln!("SKIP: {} absent", path.display());
        return;
    }
    let mut mesh = build(&read_shared(&path));
    let n_in = mesh.n_vertices();
    let opts = SimplifyOptions {
        target: Target::Ratio(0.2),
        feature_angle_deg: Some(20.0),
        ..Default::default()
    };
    let r = simplify(&mut mesh, &opts).expect("runs");
    assert!(r.vertices_out > n_in, "{}", r.summary());
    assert!(!r.reached && r.nld_after == 0, "{}", r.summary());
    let why = r.stopped_short.as_deref().expect("a reason");
    assert!(
        why.contains("more vertices than the input") && why.contains("insertions"),
        "{why}"
    );
    mesh.validate().expect("valid");
}

/// Under a tight bound the knight's run is tried again on the input made Delaunay first; with a
/// feature angle that construction pins the feature vertices and is kept only if every corner
/// is still one: the output keeps every input corner where it was.
#[test]
fn a_construction_first_run_keeps_every_feature_corner() {
    let Some(knight) = shared_mesh("decimated-knight.off") else {
        return;
    };
    let angle = 40.0;
    let mut mesh = build(&knight);
    let input_corners = corners(&sharp_edges(&mesh, angle), &mesh);
    assert!(input_corners.len() > 100);
    let opts = SimplifyOptions {
        target: Target::Ratio(0.5),
        feature_angle_deg: Some(angle),
        max_hausdorff_rel: Some(1e-4),
        check_invariants: true,
        ..Default::default()
    };
    let r = simplify(&mut mesh, &opts).expect("runs");
    assert!(r.constructed_first, "{}", r.summary());
    assert_eq!(r.nld_after, 0, "{}", r.summary());
    assert!(!r.above_bound, "{}", r.summary());
    let out: std::collections::HashSet<[u64; 3]> = mesh
        .vertices()
        .map(|v| mesh.position(v).to_array().map(f64::to_bits))
        .collect();
    let lost = input_corners
        .iter()
        .filter(|p| !out.contains(&p.to_array().map(f64::to_bits)))
        .count();
    assert_eq!(lost, 0, "{lost} corners lost: {}", r.summary());
    mesh.validate().expect("valid");
}

/// The perturbed UV sphere under a tight bound with a feature angle: the direct run's
/// insertions storm (36 243 vertices, 2 872 NLD edges left), and the construction first used to
/// be refused, its re-measured pole slivers losing corners. The input's lines are now carried
/// through it. (No invariant checks after every edit: the storm's 35 000 edits would each
/// validate a 36 000-vertex mesh; the output is validated.)
#[test]
fn feature_lines_survive_the_construction_first_run_on_a_perturbed_uv_sphere() {
    let input = generated(delmesh::generate::Kind::PerturbedUvSphere, 5000);
    let angle = 60.0;
    let mut mesh = build(&input);
    let input_corners = corners(&sharp_edges(&mesh, angle), &mesh);
    assert!(!input_corners.is_empty());
    let r = simplify(
        &mut mesh,
        &SimplifyOptions {
            target: Target::Ratio(0.5),
            feature_angle_deg: Some(angle),
            max_hausdorff_rel: Some(1e-4),
            ..Default::default()
        },
    )
    .expect("runs");
    assert!(r.constructed_first, "{}", r.summary());
    assert_eq!(r.nld_after, 0, "{}", r.summary());
    assert_eq!(nld(&mesh), 0);
    assert!(r.vertices_out < 3 * r.vertices_in, "{}", r.summary());
    let out: std::collections::HashSet<[u64; 3]> = mesh
        .vertices()
        .map(|v| mesh.position(v).to_array().map(f64::to_bits))
        .collect();
    assert!(input_corners
        .iter()
        .all(|p| out.contains(&p.to_array().map(f64::to_bits))));
    mesh.validate().expect("valid");
}

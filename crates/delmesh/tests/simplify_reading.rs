//! Tests of the readings made of the paper (see the module docs of `delmesh::simplify`): tiny
//! meshes stay stuck with a clear report, non-Delaunay input comes out Delaunay, the cost order
//! is scale-invariant, the shape bound holds, bad options are refused.

mod simplify_fixtures;
use delmesh::mesh::Mesh;
use delmesh::simplify::{simplify, SimplifyError, SimplifyOptions, Target};
use delmesh::IndexedMesh;
use simplify_fixtures::*;

fn opts(target: Target) -> SimplifyOptions {
    SimplifyOptions {
        target,
        check_invariants: true,
        ..Default::default()
    }
}

#[test]
fn a_tetrahedron_and_an_octahedron_stay_stuck_and_say_why() {
    // A tetrahedron's vertex has valence 3: its patch is the opposite face, which already
    // exists. An octahedron's patch would close a doubled triangle pair.
    for (name, m, target) in [
        ("tetrahedron", tetrahedron(), 2),
        ("octahedron", octahedron(), 3),
    ] {
        let mut mesh = build(&m);
        let before = mesh.to_indexed();
        let r = simplify(&mut mesh, &opts(Target::Vertices(target))).expect("runs");
        assert!(!r.reached, "{name}");
        let why = r.stopped_short.as_deref().expect("a reason");
        assert!(why.contains("blocked"), "{name}: {why}");
        assert!(mesh.n_vertices() >= 4, "{name}: still a closed surface");
        mesh.validate().expect("valid");
        assert_eq!(mesh.euler_characteristic(), 2);
        if name == "tetrahedron" {
            assert_eq!(mesh.to_indexed(), before, "nothing changed");
            assert_eq!(r.collapses, 0);
        }
        assert!(r.summary().contains("stopped short"), "{}", r.summary());
    }
}

#[test]
fn a_target_above_the_input_count_changes_nothing_on_a_delaunay_mesh() {
    let mut mesh = build(&uv_sphere(8, 12));
    let n = mesh.n_vertices();
    let r = simplify(&mut mesh, &opts(Target::Vertices(n + 10))).expect("runs");
    assert!(!r.reached);
    assert_eq!(mesh.n_vertices(), n);
    assert!(r
        .stopped_short
        .as_deref()
        .is_some_and(|w| w.contains("fewer")));
}

#[test]
fn non_delaunay_input_comes_out_delaunay_at_the_input_count() {
    // Ratio 1: Algorithm 2 as a pure conversion. The count is met exactly: insertions are
    // balanced by removals.
    let m = jitter(&uv_sphere(14, 28), 0.02, 11);
    let mut mesh = build(&m);
    assert!(nld(&mesh) > 50, "the fixture is far from Delaunay");
    let n = mesh.n_vertices();
    let r = simplify(&mut mesh, &opts(Target::Ratio(1.0))).expect("runs");
    assert!(r.reached, "{}", r.summary());
    assert_eq!(mesh.n_vertices(), n);
    assert_eq!(nld(&mesh), 0);
    assert!(r.nld_before > 50 && r.nld_after == 0);
    mesh.validate().expect("valid");
    // The trace starts with the input's NLD count and ends at 0 (the paper's Figure 11).
    assert_eq!(r.trace.first().map(|t| t.nld_edges), Some(r.nld_before));
    assert_eq!(r.trace.last().map(|t| t.nld_edges), Some(0));
}

fn scaled(m: &IndexedMesh, s: f64) -> IndexedMesh {
    let mut out = m.clone();
    for p in &mut out.positions {
        for c in p.iter_mut() {
            *c *= s;
        }
    }
    out
}

#[test]
fn the_cost_order_does_not_depend_on_the_mesh_unit() {
    // "volume - num_of_NLD" read literally would rank differently in metres and millimetres;
    // the chosen reading (volume first, NLD count breaking ties) must not.
    let m = jitter(&uv_sphere(10, 20), 0.01, 5);
    let mut a = build(&m);
    let mut b = build(&scaled(&m, 1000.0));
    let ra = simplify(&mut a, &opts(Target::Ratio(0.4))).expect("runs");
    let rb = simplify(&mut b, &opts(Target::Ratio(0.4))).expect("runs");
    assert!(ra.reached && rb.reached);
    assert_eq!((ra.collapses, ra.insertions), (rb.collapses, rb.insertions));
    let (ia, ib) = (a.to_indexed(), b.to_indexed());
    assert_eq!(
        ia.triangles, ib.triangles,
        "same connectivity in both units"
    );
}

#[test]
fn removal_order_follows_the_destroyed_volume() {
    // A flat grid with one bump: the flat interior vertices destroy no volume and go first;
    // the bump's apex survives a light simplification.
    let mut m = bumpy_grid(10, 10);
    for p in &mut m.positions {
        p[2] = 0.0;
    }
    let apex = 5 * 11 + 5;
    m.positions[apex][2] = 0.3;
    let mut mesh = build(&m);
    let r = simplify(&mut mesh, &opts(Target::Vertices(100))).expect("runs");
    assert!(r.reached, "{}", r.summary());
    assert!(
        mesh.vertices().any(|v| mesh.position(v).z > 0.29),
        "the bump's apex was removed before free vertices"
    );
}

#[test]
fn the_shape_bound_is_respected() {
    let m = torus(30, 14, 1.0, 0.4);
    let mut free = build(&m);
    let r_free = simplify(&mut free, &opts(Target::Ratio(0.1))).expect("runs");
    let h = 0.5 * r_free.hausdorff_rel;
    let mut bounded = build(&m);
    let o = SimplifyOptions {
        max_hausdorff_rel: Some(h),
        ..opts(Target::Ratio(0.1))
    };
    let r = simplify(&mut bounded, &o).expect("runs");
    assert!(r.refused_hausdorff > 0, "the bound refused something");
    assert!(
        r.hausdorff_rel <= h * 1.05,
        "measured {} above the bound {h}",
        r.hausdorff_rel
    );
    if !r.reached {
        assert!(bounded.n_vertices() > r.target);
        assert!(r.stopped_short.is_some());
    }
    assert_eq!(nld(&bounded), 0);
}

/// The shape bound holds on the exact measurement, not only on the per-face estimate: a
/// generated perturbed torus (not Delaunay: the run inserts vertices) at 50% under 0.2% of
/// the diagonal came out at 0.28% before runs again were added; now the run starts again from
/// the input with the estimate's bound lowered until the measured distance is within it.
#[test]
fn the_shape_bound_holds_on_the_measured_distance() {
    let input = delmesh::generate::generate(
        delmesh::generate::Kind::PerturbedTorus,
        &delmesh::generate::GenerateOptions {
            faces: 2000,
            ..Default::default()
        },
    );
    let h = 0.002;
    let mut mesh = build(&input);
    let o = SimplifyOptions {
        max_hausdorff_rel: Some(h),
        check_invariants: true,
        ..opts(Target::Ratio(0.5))
    };
    let r = simplify(&mut mesh, &o).expect("runs");
    assert!(
        r.bound_retries > 0,
        "the first run was within the bound: {}",
        r.summary()
    );
    assert_within_the_bound(&mesh, &input, &r, h);
}

/// The report is within `h`, the output measured again is (up to the sampling), and the
/// output is valid and Delaunay.
fn assert_within_the_bound(
    mesh: &Mesh,
    input: &delmesh::IndexedMesh,
    r: &delmesh::simplify::SimplifyReport,
    h: f64,
) {
    assert!(!r.above_bound && r.hausdorff_rel <= h, "{}", r.summary());
    // The report's distance is the output's.
    let c = delmesh::metrics::compare(&mesh.to_indexed(), input, &Default::default());
    assert!(
        c.hausdorff_rel <= h * 1.05,
        "measured again {}",
        c.hausdorff_rel
    );
    mesh.validate().expect("valid");
    assert_eq!(nld(mesh), 0);
}

/// A perturbed UV sphere's pole fans under a tight bound: the loop's insertions fed on each
/// other (35 031 vertices from 2 522, 4 105 NLD edges left). The construction's guarded flips
/// and collapses converge there, so the input is made Delaunay first and that run kept.
#[test]
fn a_tight_bound_on_a_non_delaunay_input_still_gives_a_delaunay_output() {
    let input = delmesh::generate::generate(
        delmesh::generate::Kind::PerturbedUvSphere,
        &delmesh::generate::GenerateOptions {
            faces: 5000,
            ..Default::default()
        },
    );
    let h = 1e-4;
    let mut mesh = build(&input);
    let euler = mesh.euler_characteristic();
    let o = SimplifyOptions {
        max_hausdorff_rel: Some(h),
        ..opts(Target::Ratio(0.5))
    };
    let r = simplify(&mut mesh, &o).expect("runs");
    assert!(r.constructed_first, "{}", r.summary());
    assert_eq!(r.nld_after, 0, "{}", r.summary());
    assert_eq!(nld(&mesh), 0);
    assert!(!r.reached && r.stopped_short.is_some(), "{}", r.summary());
    // Bounded: the construction's few insertions, not a storm of them.
    assert!(r.vertices_out < 3 * r.vertices_in, "{}", r.summary());
    assert_eq!(r.vertices_in, input.positions.len());
    assert_within_the_bound(&mesh, &input, &r, h);
    assert_eq!(mesh.euler_characteristic(), euler);
}

#[test]
fn bad_options_are_refused() {
    let mut mesh: Mesh = build(&octahedron());
    for o in [
        SimplifyOptions {
            target: Target::Ratio(1.5),
            ..Default::default()
        },
        SimplifyOptions {
            max_hausdorff_rel: Some(f64::NAN),
            ..Default::default()
        },
        SimplifyOptions {
            feature_angle_deg: Some(200.0),
            ..Default::default()
        },
    ] {
        assert!(matches!(
            simplify(&mut mesh, &o),
            Err(SimplifyError::BadOption { .. })
        ));
    }
}

//! The certified Hausdorff distance (`metrics::certified_hausdorff`): its bounds hold against
//! dense samples of both surfaces, are within the tolerance of each other, do not depend on the
//! thread count or on where the meshes sit, and find the largest distance where the sampled
//! estimate of `compare` does not.

mod simplify_fixtures;
use delmesh::generate::{icosphere, perturb};
use delmesh::metrics::{certified_hausdorff, compare, SurfaceDistance, HAUSDORFF_TOLERANCE};
use delmesh::simplify::{simplify, SimplifyOptions, Target};
use delmesh::IndexedMesh;
use simplify_fixtures::*;

/// The largest distance from `k`-by-`k` barycentric grid points of every triangle of `from`
/// (corners and edges included) to `to`.
fn dense_max(from: &IndexedMesh, to: &SurfaceDistance, k: usize) -> f64 {
    let p = |i: u32| delmesh::geom::DVec3::from_array(from.positions[i as usize]);
    let mut max = 0.0f64;
    for t in &from.triangles {
        let (a, b, c) = (p(t[0]), p(t[1]), p(t[2]));
        for i in 0..=k {
            for j in 0..=k - i {
                let (u, w) = (i as f64 / k as f64, j as f64 / k as f64);
                max = max.max(to.distance(a * (1.0 - u - w) + b * u + c * w));
            }
        }
    }
    max
}

/// `input` simplified to `ratio` with the default options.
fn simplified(input: &IndexedMesh, ratio: f64) -> IndexedMesh {
    let mut mesh = delmesh::mesh::Mesh::from_indexed(input).expect("builds");
    let opts = SimplifyOptions {
        target: Target::Ratio(ratio),
        ..Default::default()
    };
    simplify(&mut mesh, &opts).expect("simplifies");
    mesh.to_indexed()
}

/// Checks the certified bounds of `mesh` against `reference` with dense samples both ways.
fn check_bounds(mesh: &IndexedMesh, reference: &IndexedMesh, k: usize) -> (f64, f64) {
    let h = certified_hausdorff(mesh, reference);
    let (dm, dr) = (SurfaceDistance::new(mesh), SurfaceDistance::new(reference));
    let dense = dense_max(mesh, &dr, k).max(dense_max(reference, &dm, k));
    assert!(h.converged, "{h:?}");
    assert!(h.lower <= h.upper, "{h:?}");
    assert!(
        dense <= h.upper * (1.0 + 1e-12),
        "dense {dense} above {h:?}"
    );
    assert!(
        h.upper <= h.lower * (1.0 + HAUSDORFF_TOLERANCE) + 1e-14,
        "{h:?}"
    );
    (h.upper, dense)
}

#[test]
fn bounds_hold_against_dense_samples_on_generated_meshes() {
    // A sphere against a perturbed copy; the same sphere simplified to 20% (fitted vertices,
    // exchanges), whose largest distance is inside faces and on edges.
    let sphere = icosphere(3);
    check_bounds(&perturb(&sphere, 0.3, 7), &sphere, 8);
    let bumpy = jitter(&icosphere(3), 0.01, 5);
    let (upper, dense) = check_bounds(&simplified(&bumpy, 0.2), &bumpy, 12);
    assert!(upper > 0.0 && dense > 0.0);
}

#[test]
fn the_same_bounds_on_one_thread_and_far_from_the_origin() {
    let sphere = icosphere(3);
    let other = perturb(&sphere, 0.2, 3);
    let h = certified_hausdorff(&other, &sphere);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    assert_eq!(pool.install(|| certified_hausdorff(&other, &sphere)), h);
    // Moved by 1e6 (the coordinates round to 1.2e-10 there; the measure shifts both back near
    // the origin exactly), the bounds stay within that rounding of the unmoved ones.
    let moved = |m: &IndexedMesh| IndexedMesh {
        positions: m.positions.iter().map(|p| p.map(|c| c + 1e6)).collect(),
        triangles: m.triangles.clone(),
    };
    let far = certified_hausdorff(&moved(&other), &moved(&sphere));
    assert!((far.upper - h.upper).abs() < 1e-9, "{far:?} {h:?}");
}

#[test]
fn a_mesh_is_certified_at_about_zero_from_itself() {
    let m = perturb(&icosphere(2), 0.3, 1);
    let h = certified_hausdorff(&m, &m);
    assert!(h.converged && h.upper < 1e-14, "{h:?}");
}

#[test]
fn the_certified_distance_finds_what_the_samples_miss() {
    // fertility.off at 50%: the sampled estimate (every vertex and 100 000 random points per
    // surface) measured 0.1798% of the diagonal, the largest distance sits on output edges
    // (0.1968%). The search must find farther points than the samples did.
    // Without the peak polish, which since session 21 lowers those edges' peaks (0.1602%
    // certified, 0.1554% sampled: a gap of 3%).
    let Some(dir) = shared_meshes() else { return };
    let input = read_shared(&dir.join("fertility.off"));
    let mut mesh = delmesh::mesh::Mesh::from_indexed(&input).expect("builds");
    let opts = SimplifyOptions {
        target: Target::Ratio(0.5),
        polish_peaks: false,
        ..Default::default()
    };
    simplify(&mut mesh, &opts).expect("simplifies");
    let output = mesh.to_indexed();
    let sampled = compare(&output, &input, &Default::default());
    let h = certified_hausdorff(&output, &input);
    assert!(h.converged, "{h:?}");
    assert!(
        h.lower_rel > sampled.hausdorff_rel * 1.05,
        "certified {h:?}, sampled {}",
        sampled.hausdorff_rel
    );
}

#[test]
fn a_shape_bound_holds_by_the_certified_distance() {
    // fertility.off at 20% under 0.16% of the diagonal: the sampled final measurement passed an
    // output at 0.168% (reported 0.136%); the certified one near the bound keeps the promise.
    let Some(dir) = shared_meshes() else { return };
    let input = read_shared(&dir.join("fertility.off"));
    let bound = 0.0016;
    let mut mesh = delmesh::mesh::Mesh::from_indexed(&input).expect("builds");
    let opts = SimplifyOptions {
        target: Target::Ratio(0.2),
        max_hausdorff_rel: Some(bound),
        ..Default::default()
    };
    let report = simplify(&mut mesh, &opts).expect("simplifies");
    assert!(!report.above_bound, "{}", report.summary());
    let h = certified_hausdorff(&mesh.to_indexed(), &input);
    assert!(h.converged, "{h:?}");
    assert!(h.upper_rel <= bound, "{h:?} above {bound}");
    assert!(
        report.hausdorff_rel >= h.lower_rel * (1.0 - 1e-9),
        "{h:?} {}",
        report.hausdorff_rel
    );
}

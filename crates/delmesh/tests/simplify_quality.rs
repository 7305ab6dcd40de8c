//! The triangle-quality floor of the simplification (`SimplifyOptions::min_angle_deg`): removals
//! never create a triangle sharper than the floor unless the star already had one, the check is
//! what keeps fandisk's smallest angle (it is 1.66 degrees without it), and out-of-range floors
//! are refused.

mod simplify_fixtures;
use delmesh::delaunay::{construct, ConstructOptions};
use delmesh::generate::{generate, GenerateOptions, Kind};
use delmesh::mesh::Mesh;
use delmesh::simplify::{simplify, SimplifyError, SimplifyOptions, SimplifyReport, Target};
use delmesh::IndexedMesh;
use simplify_fixtures::*;

fn min_angle(m: &IndexedMesh) -> f64 {
    delmesh::metrics::compute(m).min_angle_deg
}

fn simplified(input: &IndexedMesh, ratio: f64, floor: f64) -> (IndexedMesh, usize) {
    let mut mesh: Mesh = build(input);
    let opts = SimplifyOptions {
        target: Target::Ratio(ratio),
        min_angle_deg: floor,
        trace_every: 0,
        ..Default::default()
    };
    let report = simplify(&mut mesh, &opts).expect("simplify");
    assert!(
        report.reached,
        "target not reached: {:?}",
        report.stopped_short
    );
    assert_eq!(report.nld_after, 0);
    (mesh.to_indexed(), report.insertions)
}

#[test]
fn removals_keep_the_floor_on_a_torus() {
    // A well-shaped torus (smallest angle about 35 degrees) made Delaunay first, so that no
    // vertex is type I and every edit is a removal (insertions split triangles outside this
    // rule). Without a floor its removals go down to about 15 degrees.
    let raw = generate(
        Kind::Torus,
        &GenerateOptions {
            faces: 5000,
            seed: 3,
            perturb: 0.0,
        },
    );
    let mut mesh = build(&raw);
    construct(&mut mesh, &ConstructOptions::default()).expect("construct");
    let input = mesh.to_indexed();
    let a_in = min_angle(&input);
    let (unguarded, _) = simplified(&input, 0.2, 0.0);
    assert!(
        min_angle(&unguarded) < 20.0,
        "the test needs removals that go below 20 degrees without a floor"
    );
    for floor in [10.0, 20.0] {
        let (out, insertions) = simplified(&input, 0.2, floor);
        let a_out = min_angle(&out);
        assert_eq!(insertions, 0, "floor {floor}: insertions");
        assert!(
            a_out >= floor.min(a_in) - 1e-9,
            "floor {floor}: min angle {a_out} below min(floor, input {a_in})"
        );
    }
}

#[test]
fn fandisk_keeps_ten_degrees_with_the_default_floor_and_not_without() {
    let Some(dir) = shared_meshes() else { return };
    let input = read_shared(&dir.join("fandisk.off"));
    let (with_floor, _) = simplified(&input, 0.5, SimplifyOptions::default().min_angle_deg);
    let (without, _) = simplified(&input, 0.5, 0.0);
    let (a_with, a_without) = (min_angle(&with_floor), min_angle(&without));
    assert!(a_with >= 10.0 - 1e-9, "default floor: {a_with} deg");
    assert!(
        a_without < a_with,
        "the floor should matter on fandisk: {a_without} without, {a_with} with"
    );
}

#[test]
fn out_of_range_floors_are_refused() {
    let mut mesh = build(&uv_sphere(8, 16));
    for bad in [-1.0, 31.0, f64::NAN] {
        let opts = SimplifyOptions {
            target: Target::Ratio(0.5),
            min_angle_deg: bad,
            ..Default::default()
        };
        assert!(
            matches!(
                simplify(&mut mesh, &opts),
                Err(SimplifyError::BadOption {
                    name: "min_angle_deg",
                    ..
                })
            ),
            "floor {bad} accepted"
        );
    }
}

/// `input` simplified to `ratio` with the floor `floor` and the quality retry on or off.
fn run_retry(input: &IndexedMesh, ratio: f64, floor: f64, retry: bool) -> (Mesh, SimplifyReport) {
    let mut mesh = build(input);
    let opts = SimplifyOptions {
        target: Target::Ratio(ratio),
        min_angle_deg: floor,
        quality_retry: retry,
        trace_every: 0,
        ..Default::default()
    };
    let report = simplify(&mut mesh, &opts).expect("simplify");
    (mesh, report)
}

/// The shared mesh `name` at 50% with the default floor, without the quality retry and with
/// it; `None` (after a SKIP line) when the shared meshes are absent.
fn without_and_with_the_retry(
    name: &str,
) -> Option<((Mesh, SimplifyReport), (Mesh, SimplifyReport))> {
    let input = read_shared(&shared_meshes()?.join(name));
    let floor = SimplifyOptions::default().min_angle_deg;
    Some((
        run_retry(&input, 0.5, floor, false),
        run_retry(&input, 0.5, floor, true),
    ))
}

#[test]
fn the_quality_retry_keeps_a_well_shaped_cad_part_well_shaped() {
    // A gridded cube (45-degree right triangles, every removal coplanar or along an edge): the
    // default floor lets its creases' removals down to about 11 degrees, below 0.8 of the
    // input's smallest angle (capped at 15 degrees). The retry's output is exactly the run
    // with that floor, and kept: a larger smallest angle at no distance.
    let input = grid_cube(20);
    let floor = delmesh::simplify::QUALITY_RETRY_MAX_DEG;
    let default_floor = SimplifyOptions::default().min_angle_deg;
    let (first, r_first) = run_retry(&input, 0.5, default_floor, false);
    let (raised, r_raised) = run_retry(&input, 0.5, floor, false);
    let (out, r) = run_retry(&input, 0.5, default_floor, true);
    assert_eq!(r_first.quality_retry_floor_deg, None, "retry off");
    assert!(
        r_first.min_angle_after_deg < floor,
        "the case needs a first output below the retry's floor: {}",
        r_first.min_angle_after_deg
    );
    assert_eq!(r.quality_retry_floor_deg, Some(floor));
    assert!(r.quality_retry_kept, "{}", r.summary());
    assert_eq!(
        out.to_indexed(),
        raised.to_indexed(),
        "the retry is the raised floor's run"
    );
    assert_ne!(out.to_indexed(), first.to_indexed());
    assert!(r.min_angle_after_deg > r_first.min_angle_after_deg);
    assert!(r.hausdorff_rel <= r_first.hausdorff_rel * 1.01 + 1e-12);
    assert_eq!(r.min_angle_after_deg, r_raised.min_angle_after_deg);
    assert!(r.time_ms >= r_raised.time_ms.min(r_first.time_ms));
    assert_simplified("grid cube", &out, &r, 0, 2);
}

#[test]
fn a_quality_retry_that_is_not_better_leaves_the_first_output() {
    // bumpy.off at 50%: the first output's 10.7 degrees are below the retry's 15 (its input
    // has 36), but the retry's output is farther from the input (measured 0.243% against
    // 0.218% of the diagonal): the first output stays, bit for bit.
    let Some(((first, r_first), (out, r))) = without_and_with_the_retry("bumpy.off") else {
        return;
    };
    assert_eq!(r.quality_retry_floor_deg, Some(15.0));
    assert!(!r.quality_retry_kept, "{}", r.summary());
    assert_eq!(out.to_indexed(), first.to_indexed());
    assert_eq!(r.hausdorff_rel, r_first.hausdorff_rel);
    assert!(r.summary().contains("not kept"), "{}", r.summary());
}

#[test]
fn the_quality_retry_lifts_fandisk_above_the_best_qem_angle() {
    // Issue 4's goal row: fandisk at 50% above the best QEM tool's smallest angle (14.5
    // degrees in the table, 13.56 in bench/simplify/results.md), no farther.
    let Some(((_, r_first), (out, r))) = without_and_with_the_retry("fandisk.off") else {
        return;
    };
    assert!(r.quality_retry_kept, "{}", r.summary());
    assert!(r.min_angle_after_deg > 14.5, "{}", r.min_angle_after_deg);
    assert!(r.hausdorff_rel <= r_first.hausdorff_rel * 1.01);
    assert_simplified("fandisk", &out, &r, 0, 2);
}

#[test]
fn no_quality_retry_without_a_floor_under_a_bound_or_on_good_outputs() {
    let input = grid_cube(20);
    // Floor off: the user asked for no quality rule.
    let (_, r) = run_retry(&input, 0.5, 0.0, true);
    assert!(r.min_angle_after_deg < 15.0, "{}", r.min_angle_after_deg);
    assert_eq!(r.quality_retry_floor_deg, None);
    // Under a shape bound the floor is hard and the bounded runs have their own retries.
    let mut mesh = build(&input);
    let opts = SimplifyOptions {
        target: Target::Ratio(0.5),
        max_hausdorff_rel: Some(0.01),
        trace_every: 0,
        ..Default::default()
    };
    let r = simplify(&mut mesh, &opts).expect("simplify");
    assert!(r.min_angle_after_deg < 15.0, "{}", r.min_angle_after_deg);
    assert_eq!(r.quality_retry_floor_deg, None);
    // An output above the retry's floor (a well-shaped sphere's outputs stay above 15 degrees).
    let (_, r) = run_retry(&uv_sphere(16, 32), 0.5, 10.0, true);
    assert!(r.min_angle_after_deg >= 15.0, "{}", r.min_angle_after_deg);
    assert_eq!(r.quality_retry_floor_deg, None);
}

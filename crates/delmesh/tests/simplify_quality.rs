//! The triangle-quality floor of the simplification (`SimplifyOptions::min_angle_deg`): removals
//! never create a triangle sharper than the floor unless the star already had one, the check is
//! what keeps fandisk's smallest angle (it is 1.66 degrees without it), and out-of-range floors
//! are refused.

mod simplify_fixtures;
use delmesh::delaunay::{construct, ConstructOptions};
use delmesh::generate::{generate, GenerateOptions, Kind};
use delmesh::mesh::Mesh;
use delmesh::simplify::{simplify, SimplifyError, SimplifyOptions, Target};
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

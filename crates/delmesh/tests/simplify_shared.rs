//! Simplification of the shared closed meshes to 50% and 20%: target met exactly, 0 NLD edges
//! (recounted by the metrics module), valid, topology kept: the two small meshes, then every
//! closed shared mesh (about 6 s in the test profile).

mod simplify_fixtures;
use delmesh::simplify::{simplify, SimplifyOptions, Target};
use simplify_fixtures::*;

/// The closed shared meshes (the README's table).
const CLOSED: &[&str] = &[
    "bumpy.off",
    "decimated-knight.off",
    "cross.stl",
    "rounded_cube.stl",
    "3holes.off",
    "bunny.off",
    "fertility.off",
    "elephant.obj",
    "cheburashka.off",
    "fandisk.off",
];

fn check_mesh(name: &str, ratio: f64) {
    let Some(dir) = shared_meshes() else {
        return;
    };
    let path = dir.join(name);
    if !path.exists() {
        eprintln!("SKIP: {} absent", path.display());
        return;
    }
    let input = read_shared(&path);
    let mut mesh = build(&input);
    let (_, _, loops, chi) = topology(&mesh);
    let opts = SimplifyOptions {
        target: Target::Ratio(ratio),
        ..Default::default()
    };
    let r = simplify(&mut mesh, &opts).unwrap_or_else(|e| panic!("{name}: {e}"));
    eprintln!(
        "{name} {ratio}: {} | collapses {} insertions {} min angle {:.2} -> {:.2} delta_r {:?} hausdorff {:.4}%",
        r.summary(),
        r.collapses,
        r.insertions,
        r.min_angle_before_deg,
        r.min_angle_after_deg,
        r.delta_r,
        100.0 * r.hausdorff_rel
    );
    assert!(r.reached, "{name} {ratio}: {}", r.summary());
    assert_simplified(name, &mesh, &r, loops, chi);
}

#[test]
fn small_shared_meshes_reach_half_and_a_fifth() {
    for name in ["bumpy.off", "decimated-knight.off"] {
        for ratio in [0.5, 0.2] {
            check_mesh(name, ratio);
        }
    }
}

#[test]
fn every_closed_shared_mesh_reaches_half_and_a_fifth() {
    for name in CLOSED {
        for ratio in [0.5, 0.2] {
            check_mesh(name, ratio);
        }
    }
}

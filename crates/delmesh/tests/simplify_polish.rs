//! Peak polish (`SimplifyOptions::polish_peaks`, `simplify/polish.rs`): on generated meshes and
//! on the shared meshes of issue 4's Hausdorff rows, the polish lowers the certified Hausdorff
//! distance, and the output keeps the target count, the Delaunay property (recount), validity,
//! the topology, its smallest angle and `delta_r` within the polish's limit;
//! `polish_peaks = false` moves nothing.

mod simplify_fixtures;
use delmesh::mesh::Mesh;
use delmesh::metrics::certified_hausdorff;
use delmesh::simplify::{simplify, SimplifyOptions, SimplifyReport, Target};
use delmesh::IndexedMesh;
use simplify_fixtures::*;

/// `input` simplified to `ratio`, with or without the polish, without the quality retry (which
/// would pick between two runs on each side).
fn run(input: &IndexedMesh, ratio: f64, polish_peaks: bool) -> (Mesh, SimplifyReport) {
    let mut mesh = build(input);
    let opts = SimplifyOptions {
        target: Target::Ratio(ratio),
        trace_every: 0,
        quality_retry: false,
        polish_peaks,
        ..Default::default()
    };
    let report = simplify(&mut mesh, &opts).expect("simplify");
    (mesh, report)
}

/// Runs `input` at `ratio` both ways, checks both outputs, and returns the certified
/// distances (upper bounds, relative) without and with the polish.
fn compare(name: &str, input: &IndexedMesh, ratio: f64) -> (f64, f64) {
    let (plain, r0) = run(input, ratio, false);
    let (polished, r1) = run(input, ratio, true);
    let t_in = topology(&build(input));
    for (what, mesh, r) in [("without", &plain, &r0), ("with", &polished, &r1)] {
        assert_simplified(&format!("{name} {what}"), mesh, r, t_in.2, t_in.3);
    }
    assert_eq!(r0.polish_moved, 0, "{name}");
    assert!(r1.polish_moved > 0, "{name}: {}", r1.summary());
    // The polish runs last and never lowers the mesh's smallest angle.
    assert!(
        r1.min_angle_after_deg >= r0.min_angle_after_deg - 1e-9,
        "{name}: {} against {} degrees",
        r1.min_angle_after_deg,
        r0.min_angle_after_deg
    );
    // Its moves keep |ln(r / r_in)| within 1e-3 or where it was.
    if let (Some(d0), Some(d1)) = (r0.delta_r, r1.delta_r) {
        assert!(d1 <= d0.max(1e-3) * 1.01, "{name}: delta_r {d0} -> {d1}");
    }
    let h0 = certified_hausdorff(&plain.to_indexed(), input);
    let h1 = certified_hausdorff(&polished.to_indexed(), input);
    assert!(h0.converged && h1.converged, "{name}: {h0:?} {h1:?}");
    eprintln!(
        "{name}: certified Hausdorff {:.4}% -> {:.4}%, {} vertices moved",
        100.0 * h0.upper_rel,
        100.0 * h1.upper_rel,
        r1.polish_moved
    );
    (h0.upper_rel, h1.upper_rel)
}

#[test]
fn the_polish_lowers_the_certified_distance_on_a_generated_torus() {
    let input = generated(delmesh::generate::Kind::PerturbedTorus, 4000);
    let (without, with) = compare("perturbed torus 20%", &input, 0.2);
    assert!(with < 0.95 * without, "{without} -> {with}");
}

#[test]
fn the_polish_lowers_the_certified_distance_on_the_hausdorff_rows() {
    // Issue 4's two rows that missed the 1.5x goal on the certified distance (0.197% and
    // 0.145% of the diagonal; the best QEM tool 0.123% and 0.092%).
    let Some(dir) = shared_meshes() else {
        return;
    };
    for name in ["fertility.off", "elephant.obj"] {
        let input = read_shared(&dir.join(name));
        let (without, with) = compare(name, &input, 0.5);
        assert!(with < 0.9 * without, "{name}: {without} -> {with}");
    }
}

#[test]
fn the_polish_keeps_a_shape_bound() {
    // Under a bound the final measurement is certified near it; the polish is undone first
    // when it breaks it.
    let input = generated(delmesh::generate::Kind::PerturbedTorus, 4000);
    let bound = 4e-3;
    let mut mesh = build(&input);
    let opts = SimplifyOptions {
        target: Target::Ratio(0.2),
        max_hausdorff_rel: Some(bound),
        trace_every: 0,
        ..Default::default()
    };
    let r = simplify(&mut mesh, &opts).expect("simplify");
    assert!(r.polish_moved > 0, "{}", r.summary());
    mesh.validate().expect("valid");
    assert_eq!(nld(&mesh), 0);
    let h = certified_hausdorff(&mesh.to_indexed(), &input);
    assert!(h.upper_rel <= bound * (1.0 + 1e-9), "{h:?} {}", r.summary());
}

#[test]
fn the_polish_leaves_cad_fans_alone() {
    // A CAD box's hole is capped by fans of slivers from one vertex: the polish does not run
    // there (each query near a fan tests thousands of slivers; a 60k-face CAD cylinder took
    // 23.5 s to move nothing), so the output is the one without it. At 12 000 faces its
    // output keeps fans of more than 48 spokes (at 4000 faces none, and the polish runs).
    let input = generated(delmesh::generate::Kind::CadBoxWithHole, 12000);
    let (plain, _) = run(&input, 0.1, false);
    let (polished, r) = run(&input, 0.1, true);
    assert_eq!((r.polish_moved, r.polish_reverted), (0, false));
    assert_eq!(
        plain.to_indexed().positions,
        polished.to_indexed().positions
    );
    assert_eq!(
        plain.to_indexed().triangles,
        polished.to_indexed().triangles
    );
}

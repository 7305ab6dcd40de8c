//! Tangential relaxation (`SimplifyOptions::relax_angles`, `simplify/relax.rs`): on a generated
//! mesh and on a shared mesh it raises the smallest angle, keeps the vertex count, the mesh
//! valid and Delaunay, and the Hausdorff distance within a quarter (generated) or a tenth
//! (shared) of the run without it; with a shape bound the bound holds; and with a bound the
//! run cannot meet, the relaxation is undone bit for bit (`relax_reverted`).

mod simplify_fixtures;
use delmesh::generate::Kind;
use delmesh::mesh::Mesh;
use delmesh::simplify::{simplify, SimplifyOptions, SimplifyReport, Target};
use delmesh::IndexedMesh;
use simplify_fixtures::*;

fn run(input: &IndexedMesh, ratio: f64, relax: bool, bound: Option<f64>) -> (Mesh, SimplifyReport) {
    let mut mesh = build(input);
    let opts = SimplifyOptions {
        target: Target::Ratio(ratio),
        relax_angles: relax,
        max_hausdorff_rel: bound,
        trace_every: 0,
        ..Default::default()
    };
    let report = simplify(&mut mesh, &opts).expect("simplify");
    (mesh, report)
}

/// Both runs reach the target, stay valid and Delaunay; the relaxed one has a larger smallest
/// angle and a Hausdorff distance at most `factor` times the other's.
fn compare(name: &str, input: &IndexedMesh, ratio: f64, factor: f64) {
    let (plain, r0) = run(input, ratio, false, None);
    let (mesh, r1) = run(input, ratio, true, None);
    for (m, r, what) in [(&plain, &r0, "without"), (&mesh, &r1, "with")] {
        m.validate()
            .unwrap_or_else(|e| panic!("{name} {what} relaxation: invalid: {e}"));
        assert_eq!(nld(m), 0, "{name} {what}: NLD edges (recount)");
        assert!(r.reached, "{name} {what}: {}", r.summary());
    }
    assert_eq!(
        mesh.n_vertices(),
        plain.n_vertices(),
        "{name}: vertex count"
    );
    assert_eq!(r0.relax_moved, 0);
    assert!(r1.relax_moved > 0, "{name}: nothing relaxed");
    assert!(
        r1.relax_min_angle_after_deg > r1.relax_min_angle_before_deg,
        "{name}: {} -> {}",
        r1.relax_min_angle_before_deg,
        r1.relax_min_angle_after_deg
    );
    // The fit after it does not undo it.
    assert!(r1.min_angle_after_deg >= r1.relax_min_angle_after_deg - 1e-9);
    assert!(
        r1.min_angle_after_deg > r0.min_angle_after_deg,
        "{name}: min angle {} (relaxed) vs {}",
        r1.min_angle_after_deg,
        r0.min_angle_after_deg
    );
    assert!(
        r1.hausdorff_rel <= factor * r0.hausdorff_rel,
        "{name}: Hausdorff {} (relaxed) vs {}",
        r1.hausdorff_rel,
        r0.hausdorff_rel
    );
}

#[test]
fn relaxation_raises_the_smallest_angle_of_a_generated_torus() {
    let input = generated(Kind::PerturbedTorus, 6000);
    compare("perturbed torus", &input, 0.2, 1.25);
}

#[test]
fn the_shape_bound_holds_with_relaxation() {
    let input = generated(Kind::PerturbedTorus, 6000);
    let h = 0.004;
    let (mesh, r) = run(&input, 0.2, true, Some(h));
    mesh.validate().expect("valid");
    assert_eq!(nld(&mesh), 0);
    assert!(r.hausdorff_rel <= h, "{} > {h}", r.hausdorff_rel);
    // The bound binds the removals, and the relaxation still has work to do under it.
    assert!(r.refused_hausdorff > 0, "{}", r.summary());
    assert!(r.relax_moved > 0 && !r.relax_reverted, "{r:?}");
}

#[test]
fn relaxation_raises_the_smallest_angle_of_bunny_at_20_percent() {
    let Some(dir) = shared_meshes() else {
        return;
    };
    let path = dir.join("bunny.off");
    if !path.exists() {
        eprintln!("SKIP: {} absent", path.display());
        return;
    }
    compare("bunny", &read_shared(&path), 0.2, 1.1);
}

/// The undo path (`relax_reverted`): with a bound the run cannot meet, the exact distance at
/// the end is above it even after the fit is undone, so the relaxation is undone too, and the
/// output is bit-identical to the run with neither the relaxation nor the fit. On this torus
/// the run stops short (the bound refuses every remaining removal) and its removals and
/// insertions alone already end about 0.0015 of the diagonal from the input. (Without
/// `bound_retries: 0` the run would start again with a tighter estimate for the removals and
/// end within `h`: `the_shape_bound_holds_on_the_measured_distance`.)
#[test]
fn a_broken_bound_undoes_the_relaxation_bit_for_bit() {
    let input = generated(Kind::PerturbedTorus, 2000);
    let h = 0.001;
    let once = SimplifyOptions {
        target: Target::Ratio(0.5),
        max_hausdorff_rel: Some(h),
        trace_every: 0,
        bound_retries: 0,
        ..Default::default()
    };
    let mut mesh = build(&input);
    let r = simplify(&mut mesh, &once).expect("simplify");
    assert!(r.relax_reverted && r.fit_reverted, "{r:?}");
    assert_eq!(r.relax_moved, 0, "undone: nothing counts as moved");
    // (`relax_reverted` is only set when the pass had moved vertices; here they do not raise
    // the smallest angle, which sits on a triangle the pass cannot reach.)
    assert!(r.hausdorff_rel > h, "the bound must be out of reach: {r:?}");
    assert!(r.above_bound && r.bound_retries == 0, "{r:?}");
    // Undone: the smallest angle is the removals' one again.
    assert_eq!(r.min_angle_after_deg, r.relax_min_angle_before_deg);
    let mut plain = build(&input);
    let opts = SimplifyOptions {
        relax_angles: false,
        fit_vertices: false,
        ..once
    };
    let r0 = simplify(&mut plain, &opts).expect("simplify");
    let (a, b) = (mesh.to_indexed(), plain.to_indexed());
    assert_eq!(a.triangles, b.triangles);
    let bits = |m: &IndexedMesh| -> Vec<[u64; 3]> {
        m.positions.iter().map(|p| p.map(f64::to_bits)).collect()
    };
    assert_eq!(bits(&a), bits(&b), "positions differ after the undo");
    assert_eq!(r.hausdorff_rel, r0.hausdorff_rel);
    mesh.validate().expect("valid");
    assert_eq!(nld(&mesh), 0);
}

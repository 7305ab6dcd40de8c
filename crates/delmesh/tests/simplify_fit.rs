//! Vertex fitting (`SimplifyOptions::fit_vertices`, `simplify/fit.rs`): the output stays
//! Delaunay and valid, locked vertices stay bit-identical, `fit_vertices = false` keeps the
//! input's positions, fitting lowers the Hausdorff distance on a sphere, and the shape bound
//! holds.

mod simplify_fixtures;
use delmesh::generate::icosphere;
use delmesh::mesh::Mesh;
use delmesh::simplify::{simplify, SimplifyOptions, SimplifyReport, Target};
use delmesh::IndexedMesh;
use simplify_fixtures::*;
use std::collections::HashSet;

fn run(input: &IndexedMesh, ratio: f64, fit: bool) -> (Mesh, SimplifyReport) {
    let mut mesh = build(input);
    let opts = SimplifyOptions {
        target: Target::Ratio(ratio),
        fit_vertices: fit,
        trace_every: 0,
        ..Default::default()
    };
    let report = simplify(&mut mesh, &opts).expect("simplify");
    (mesh, report)
}

fn assert_delaunay_valid(mesh: &Mesh, report: &SimplifyReport, what: &str) {
    mesh.validate()
        .unwrap_or_else(|e| panic!("{what}: invalid after fitting: {e}"));
    assert_eq!(
        nld(mesh),
        0,
        "{what}: NLD edges after fitting (metrics recount)"
    );
    assert_eq!(report.nld_after, 0, "{what}: report NLD");
    for f in mesh.faces() {
        assert!(!mesh.is_degenerate_face(f), "{what}: degenerate face {f:?}");
    }
}

#[test]
fn fitting_lowers_the_hausdorff_distance_of_a_sphere_at_20_percent() {
    let input = icosphere(4);
    let (plain, r0) = run(&input, 0.2, false);
    let (fitted, r1) = run(&input, 0.2, true);
    assert_delaunay_valid(&plain, &r0, "sphere without fit");
    assert_delaunay_valid(&fitted, &r1, "sphere with fit");
    assert!(r1.fit_moved > 0, "no vertex moved");
    assert!(!r1.fit_reverted);
    assert!(
        r1.hausdorff_rel < 0.8 * r0.hausdorff_rel,
        "fit {} vs plain {}",
        r1.hausdorff_rel,
        r0.hausdorff_rel
    );
    assert!(r1.min_angle_after_deg >= r0.min_angle_after_deg - 1e-9);
    assert!(r1.fit_ms <= r1.time_ms);
}

#[test]
fn fitted_torus_and_jittered_sphere_stay_delaunay_and_valid() {
    for (name, input) in [
        ("torus", torus(48, 24, 1.0, 0.35)),
        ("jittered sphere", jitter(&icosphere(3), 0.002, 7)),
    ] {
        for ratio in [0.5, 0.2] {
            let (mesh, report) = run(&input, ratio, true);
            assert_delaunay_valid(&mesh, &report, name);
            assert!(report.reached, "{name} {ratio}: {}", report.summary());
        }
    }
}

#[test]
fn without_fit_and_relaxation_every_output_position_is_an_input_position() {
    let input = icosphere(4);
    // The relaxation pass slides vertices along the input too: both off.
    let mut mesh = build(&input);
    let opts = SimplifyOptions {
        target: Target::Ratio(0.2),
        fit_vertices: false,
        relax_angles: false,
        trace_every: 0,
        ..Default::default()
    };
    let report = simplify(&mut mesh, &opts).expect("simplify");
    assert_eq!((report.fit_moved, report.relax_moved), (0, 0));
    let positions: HashSet<[u64; 3]> = input
        .positions
        .iter()
        .map(|p| p.map(f64::to_bits))
        .collect();
    for v in mesh.vertices() {
        let p = mesh.position(v).to_array().map(f64::to_bits);
        assert!(positions.contains(&p), "{v:?} is not an input position");
    }
    // And with the fit, some are not.
    let (fitted, _) = run(&input, 0.2, true);
    let off = fitted
        .vertices()
        .filter(|&v| !positions.contains(&fitted.position(v).to_array().map(f64::to_bits)))
        .count();
    assert!(off > 0);
}

#[test]
fn boundary_vertices_do_not_move() {
    let input = bumpy_grid(30, 30);
    let before = build(&input);
    let (mesh, report) = run(&input, 0.3, true);
    assert_delaunay_valid(&mesh, &report, "bumpy grid");
    let mut boundary = 0;
    for v in mesh.vertices().filter(|&v| mesh.is_boundary_vertex(v)) {
        assert_eq!(
            mesh.position(v).to_array().map(f64::to_bits),
            before.position(v).to_array().map(f64::to_bits),
            "boundary vertex {v:?} moved"
        );
        boundary += 1;
    }
    assert_eq!(boundary, 4 * 30);
    assert!(report.fit_moved > 0, "no interior vertex moved");
}

#[test]
fn the_shape_bound_holds_with_fitting() {
    let input = icosphere(4);
    let bound = 0.004;
    let mut mesh = build(&input);
    let opts = SimplifyOptions {
        target: Target::Ratio(0.1),
        max_hausdorff_rel: Some(bound),
        trace_every: 0,
        ..Default::default()
    };
    let report = simplify(&mut mesh, &opts).expect("simplify");
    assert!(
        report.hausdorff_rel <= bound,
        "{} > {bound}: {}",
        report.hausdorff_rel,
        report.summary()
    );
    assert_delaunay_valid(&mesh, &report, "bounded sphere");
}

#[test]
fn shared_meshes_stay_delaunay_and_valid_after_fitting() {
    let Some(dir) = shared_meshes() else {
        return;
    };
    for name in ["bunny.off", "fandisk.off", "bumpy.off"] {
        let path = dir.join(name);
        if !path.exists() {
            eprintln!("SKIP: {} absent", path.display());
            continue;
        }
        let input = read_shared(&path);
        let (mesh, report) = run(&input, 0.2, true);
        assert_delaunay_valid(&mesh, &report, name);
        assert!(report.reached, "{name}: {}", report.summary());
    }
}

#[test]
fn fitting_keeps_the_area_to_volume_ratio_of_a_closed_mesh() {
    // A torus at 20%: the inscribed output's r is off by about 5e-2; the fit's r correction
    // (kept when it costs at most 10% of the distance estimate) brings it close to the input's.
    let input = torus(48, 24, 1.0, 0.35);
    let (plain, r0) = run(&input, 0.2, false);
    let (fitted, r1) = run(&input, 0.2, true);
    assert_delaunay_valid(&plain, &r0, "torus without fit");
    assert_delaunay_valid(&fitted, &r1, "torus with fit");
    let (d0, d1) = (r0.delta_r.expect("closed"), r1.delta_r.expect("closed"));
    eprintln!(
        "torus 20%: delta_r {d0:.2e} -> {d1:.2e}, Hausdorff {:.3e} -> {:.3e}",
        r0.hausdorff_rel, r1.hausdorff_rel
    );
    assert!(!r1.fit_reverted);
    assert!(d1 < 0.1 * d0, "delta_r {d0} -> {d1}");
    assert!(r1.hausdorff_rel < r0.hausdorff_rel);
}

#[test]
fn a_fit_that_undoes_itself_still_keeps_the_area_to_volume_ratio() {
    // cross.stl at 50%: the fit raises its distance estimate, so it undoes itself; the ratio
    // step alone, from the unfitted output, is kept (it raised the estimate by 0.03%): delta_r
    // 3.4e-3 without it, 6.5e-4 with it, the same Hausdorff distance.
    let Some(dir) = shared_meshes() else {
        return;
    };
    let input = read_shared(&dir.join("cross.stl"));
    let (plain, r0) = run(&input, 0.5, false);
    let (fitted, r1) = run(&input, 0.5, true);
    assert_delaunay_valid(&plain, &r0, "cross without fit");
    assert_delaunay_valid(&fitted, &r1, "cross with fit");
    let (d0, d1) = (r0.delta_r.expect("closed"), r1.delta_r.expect("closed"));
    eprintln!(
        "cross 50%: delta_r {d0:.2e} -> {d1:.2e}, Hausdorff {:.3e} -> {:.3e}, reverted {}, moved {}",
        r0.hausdorff_rel, r1.hausdorff_rel, r1.fit_reverted, r1.fit_moved
    );
    assert!(r1.fit_reverted, "the case needs a fit that undoes itself");
    assert!(r1.fit_moved > 0, "the ratio step alone is kept");
    assert!(d1 < 0.5 * d0, "delta_r {d0} -> {d1}");
    assert!(r1.hausdorff_rel <= 1.1 * r0.hausdorff_rel);
}

#[test]
fn an_output_on_the_input_is_neither_fitted_nor_exchanged() {
    let input = grid_cube(24);
    let (mesh, r) = run(&input, 0.1, true);
    assert_delaunay_valid(&mesh, &r, "grid cube");
    assert!(r.reached, "{:?}", r.stopped_short);
    assert_eq!(topology(&mesh).3, 2, "Euler characteristic of a sphere");
    assert!(
        r.hausdorff_rel <= 1e-7,
        "not on the input: {}",
        r.hausdorff_rel
    );
    assert!(
        r.fit_on_input,
        "the fit should have found the output on the input"
    );
    assert_eq!((r.fit_moved, r.exchanges), (0, 0));
    // A curved surface is not on the input: the fit runs (and moves vertices).
    let (_, r) = run(&icosphere(4), 0.2, true);
    assert!(!r.fit_on_input && r.fit_moved > 0, "{r:?}");
}

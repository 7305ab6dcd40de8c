//! Vertex exchange (`SimplifyOptions::exchange_vertices`, `simplify/exchange.rs`): on generated
//! meshes where the removals leave a place far from the input, exchanges are made and lower the
//! Hausdorff distance, and the output keeps the target count, the Delaunay property (recount),
//! validity, the topology and the boundary; without the fit and the relaxation every output
//! vertex is still an input vertex; a shape bound holds; `exchange_vertices = false` makes none.

mod simplify_fixtures;
use delmesh::mesh::Mesh;
use delmesh::simplify::{simplify, SimplifyOptions, SimplifyReport, Target};
use delmesh::IndexedMesh;
use simplify_fixtures::*;

/// `input` simplified to `ratio` under `opts`, without the quality retry: these tests compare
/// one run with the exchange against one without, and the retry would pick between two runs on
/// each side (bumpy 50% without the exchange keeps its retry, with it not).
fn run(input: &IndexedMesh, ratio: f64, opts: SimplifyOptions) -> (Mesh, SimplifyReport) {
    let mut mesh = build(input);
    let opts = SimplifyOptions {
        target: Target::Ratio(ratio),
        trace_every: 0,
        quality_retry: false,
        ..opts
    };
    let report = simplify(&mut mesh, &opts).expect("simplify");
    (mesh, report)
}

fn off() -> SimplifyOptions {
    SimplifyOptions {
        exchange_vertices: false,
        ..Default::default()
    }
}

/// The output is a valid Delaunay mesh at the target with the input's topology.
fn check(name: &str, input: &IndexedMesh, mesh: &Mesh, r: &SimplifyReport) {
    mesh.validate()
        .unwrap_or_else(|e| panic!("{name}: invalid: {e}"));
    assert!(r.reached, "{name}: {}", r.summary());
    assert_eq!(mesh.n_vertices(), r.target, "{name}: vertex count");
    assert_eq!(nld(mesh), 0, "{name}: NLD edges (recount)");
    let t_in = topology(&build(input));
    let t_out = topology(mesh);
    assert_eq!((t_in.2, t_in.3), (t_out.2, t_out.3), "{name}: topology");
}

#[test]
fn exchanges_lower_the_distance_on_a_sphere() {
    // A UV sphere at 20%: the removals leave spots far from the input (measured: 0.49% of the
    // diagonal without the exchange, 0.46% with it).
    let input = uv_sphere(24, 48);
    let (plain, r0) = run(&input, 0.2, off());
    let (mesh, r1) = run(&input, 0.2, SimplifyOptions::default());
    check("without", &input, &plain, &r0);
    check("with", &input, &mesh, &r1);
    assert_eq!(r0.exchanges, 0);
    assert!(r1.exchanges > 0, "{}", r1.summary());
    assert!(
        r1.hausdorff_rel < r0.hausdorff_rel,
        "with {} without {}",
        r1.hausdorff_rel,
        r0.hausdorff_rel
    );
    assert!(r1.exchange_ms > 0.0);
}

#[test]
fn exchanges_pass_the_invariant_checks() {
    let input = uv_sphere(24, 48);
    let opts = SimplifyOptions {
        check_invariants: true,
        ..Default::default()
    };
    let (mesh, r) = run(&input, 0.2, opts);
    check("checked", &input, &mesh, &r);
    assert!(r.exchanges > 0, "{}", r.summary());
}

#[test]
fn exchanges_keep_the_boundary() {
    // An open height field at 30%: boundary vertices are locked, so every input boundary
    // vertex is still a boundary vertex, at its place.
    let input = bumpy_grid(24, 24);
    let (mesh, r) = run(&input, 0.3, SimplifyOptions::default());
    check("grid", &input, &mesh, &r);
    assert!(r.exchanges > 0, "{}", r.summary());
    let src = build(&input);
    let boundary_in: Vec<[f64; 3]> = src
        .vertices()
        .filter(|&v| src.is_boundary_vertex(v))
        .map(|v| src.position(v).to_array())
        .collect();
    let boundary_out: Vec<[f64; 3]> = mesh
        .vertices()
        .filter(|&v| mesh.is_boundary_vertex(v))
        .map(|v| mesh.position(v).to_array())
        .collect();
    assert_eq!(boundary_in.len(), boundary_out.len());
    for p in &boundary_in {
        assert!(boundary_out.contains(p), "boundary vertex {p:?} lost");
    }
}

#[test]
fn without_fit_and_relaxation_every_vertex_is_an_input_vertex() {
    let input = bumpy_grid(40, 40);
    let opts = SimplifyOptions {
        fit_vertices: false,
        relax_angles: false,
        ..Default::default()
    };
    let (mesh, r) = run(&input, 0.3, opts);
    check("paper positions", &input, &mesh, &r);
    assert!(r.exchanges > 0, "{}", r.summary());
    assert_input_vertices("paper positions", &input, &mesh);
}

fn assert_input_vertices(name: &str, input: &IndexedMesh, mesh: &Mesh) {
    for v in mesh.vertices() {
        let p = mesh.position(v).to_array();
        assert!(
            input.positions.contains(&p),
            "{name}: vertex at {p:?} is not an input vertex"
        );
    }
}

/// The angle lift (`simplify/exchange.rs`, "The angle lift"): rounded_cube.stl at 50% and 20%
/// kept faces of 7.07 and 9.43 degrees below the 10-degree floor (the input's blends have
/// 0.17); the lift replaces them, keeping the count, the Delaunay property, the topology and
/// the Hausdorff distance of the run without it (exchanges off: no lift either).
#[test]
fn the_angle_lift_brings_rounded_cube_up_to_the_floor() {
    let Some(dir) = shared_meshes() else {
        return;
    };
    let input = read_shared(&dir.join("rounded_cube.stl"));
    for ratio in [0.5, 0.2] {
        let name = format!("rounded_cube {ratio}");
        let checked = SimplifyOptions {
            check_invariants: true,
            ..Default::default()
        };
        let (mesh, r) = run(&input, ratio, checked);
        let (plain, r0) = run(&input, ratio, off());
        check(&name, &input, &mesh, &r);
        assert_eq!(r0.angle_lifts, 0, "{name}: no lift without exchanges");
        assert!(r.angle_lifts > 0, "{name}: {}", r.summary());
        assert!(
            r.min_angle_after_deg >= 10.0 && r0.min_angle_after_deg < 10.0,
            "{name}: {} degrees (without the exchanges {})",
            r.min_angle_after_deg,
            r0.min_angle_after_deg
        );
        assert!(
            r.hausdorff_rel <= r0.hausdorff_rel,
            "{name}: Hausdorff {} against {} without",
            r.hausdorff_rel,
            r0.hausdorff_rel
        );
        check(&format!("{name} without"), &input, &plain, &r0);
    }
}

#[test]
fn the_refit_lets_the_exchange_work_where_the_removals_spent_the_error_evenly() {
    // bumpy.off at 50%: the removal loop leaves its largest distances spread over the bumps,
    // and every removal's unfitted patch is above the level the fitted output has. Without
    // the refit and the slack (`exchange::REMOVAL_SLACK`) the exchange made no exchange
    // (0.278% of the diagonal either way); with them it moves vertices to the bumps
    // (0.218%; docs/simplification.md, "The exchange's refit").
    let Some(dir) = shared_meshes() else {
        return;
    };
    let input = read_shared(&dir.join("bumpy.off"));
    let checked = SimplifyOptions {
        check_invariants: true,
        ..Default::default()
    };
    let (mesh, r) = run(&input, 0.5, checked);
    let (plain, r0) = run(&input, 0.5, off());
    check("bumpy 0.5", &input, &mesh, &r);
    check("bumpy 0.5 without", &input, &plain, &r0);
    assert!(r.exchanges > 0, "{}", r.summary());
    assert!(
        r.hausdorff_rel < 0.9 * r0.hausdorff_rel,
        "Hausdorff {} against {} without the exchange",
        r.hausdorff_rel,
        r0.hausdorff_rel
    );
    // The exchanges keep the smallest angle (they never make a face sharper than the mesh's
    // sharpest).
    assert!(r.min_angle_after_deg >= r0.min_angle_after_deg - 1e-9);
}

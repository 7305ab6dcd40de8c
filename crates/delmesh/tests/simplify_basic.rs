//! Simplification on small generated meshes: target met exactly, Delaunay output, topology kept.

mod simplify_fixtures;
use delmesh::simplify::{simplify, SimplifyOptions, SimplifyReport, Target};
use simplify_fixtures::*;
use std::ops::ControlFlow;

fn run(name: &str, m: &delmesh::IndexedMesh, ratio: f64) {
    run_with(name, m, ratio, false);
}

fn run_with(name: &str, m: &delmesh::IndexedMesh, ratio: f64, lazy_rekey: bool) {
    let mut mesh = build(m);
    let (_, _, loops, chi) = topology(&mesh);
    let opts = SimplifyOptions {
        target: Target::Ratio(ratio),
        check_invariants: true,
        lazy_rekey,
        ..Default::default()
    };
    let r = simplify(&mut mesh, &opts).unwrap_or_else(|e| panic!("{name}: {e}"));
    eprintln!("{name} {ratio}: {}", r.summary());
    assert_simplified(name, &mesh, &r, loops, chi);
    assert_eq!(r.vertices_out, r.target);
}

#[test]
fn spheres_tori_and_grids_reach_half_and_a_fifth() {
    for (name, m) in [
        ("uv_sphere", uv_sphere(12, 24)),
        ("jittered_sphere", jitter(&uv_sphere(12, 24), 0.01, 3)),
        ("torus", torus(24, 12, 1.0, 0.35)),
        ("bumpy_grid", bumpy_grid(24, 20)),
    ] {
        for ratio in [0.5, 0.2] {
            run(name, &m, ratio);
        }
    }
}

#[test]
fn lazy_rekeying_keeps_every_invariant() {
    for (name, m) in [
        ("jittered_sphere", jitter(&uv_sphere(12, 24), 0.01, 3)),
        ("torus", torus(24, 12, 1.0, 0.35)),
        ("bumpy_grid", bumpy_grid(24, 20)),
    ] {
        for ratio in [0.5, 0.2] {
            run_with(name, &m, ratio, true);
        }
    }
}

#[test]
fn a_grid_whose_boundary_outnumbers_the_target_stops_short_and_says_why() {
    let mut mesh = build(&bumpy_grid(14, 12)); // 195 vertices, 52 on the boundary
                                               // No angle floor: the last interior vertices can only go by leaving slivers between the
                                               // boundary vertices, below the default floor (tested below).
    let opts = SimplifyOptions {
        target: Target::Vertices(39),
        check_invariants: true,
        min_angle_deg: 0.0,
        ..Default::default()
    };
    let r = simplify(&mut mesh, &opts).expect("runs");
    assert!(!r.reached);
    assert_eq!(
        mesh.n_vertices(),
        52,
        "every interior vertex removed, the boundary kept"
    );
    assert_eq!(r.locked, 52);
    let why = r.stopped_short.as_deref().expect("a reason");
    assert!(
        why.contains("blocked") && why.contains("52 locked"),
        "{why}"
    );
    assert_eq!(nld(&mesh), 0);
    mesh.validate().expect("valid");

    // With the default (soft) floor it gets as far, taking the last removals below the floor
    // (and saying so), still Delaunay and valid, and says why it stopped.
    let mut mesh = build(&bumpy_grid(14, 12));
    let r = simplify(
        &mut mesh,
        &SimplifyOptions {
            target: Target::Vertices(39),
            ..Default::default()
        },
    )
    .expect("runs");
    assert!(!r.reached);
    assert_eq!(mesh.n_vertices(), 52);
    assert!(r.min_angle_floor_deg < SimplifyOptions::default().min_angle_deg);
    let why = r.stopped_short.as_deref().expect("a reason");
    assert!(why.contains("blocked"), "{why}");
    assert_eq!(nld(&mesh), 0);
    mesh.validate().expect("valid");
}

/// A raw CAD tessellation (long slivers on flat faces, not made Delaunay first) converts and
/// simplifies without cascading: its NLD edges between coplanar triangles are flipped, not
/// split. Without the flips this mesh took 846 insertions (and a 20k-face one ran out its step
/// budget with 128 NLD edges left).
#[test]
fn a_raw_cad_mesh_is_converted_by_flips_not_a_cascade_of_splits() {
    use delmesh::generate::Kind;
    let m = generated(Kind::CadBoxWithHole, 2000);
    let mut mesh = build(&m);
    let (_, _, loops, chi) = topology(&mesh);
    let opts = SimplifyOptions {
        target: Target::Ratio(0.5),
        check_invariants: true,
        ..Default::default()
    };
    let r = simplify(&mut mesh, &opts).unwrap_or_else(|e| panic!("cad box: {e}"));
    eprintln!("cad box: {} (flips {})", r.summary(), r.flips);
    assert!(r.nld_before > 0, "the raw box should start non-Delaunay");
    assert!(r.reached, "{}", r.summary());
    assert_eq!(nld(&mesh), 0);
    assert!(r.flips > 0);
    assert!(
        r.insertions <= 2 * r.nld_before,
        "{} insertions for {} NLD edges: a cascade",
        r.insertions,
        r.nld_before
    );
    // The end game goes to the NLD edges directly instead of cycling through the queue.
    assert!(
        r.steps < 4 * r.collapses,
        "{} pops for {} removals",
        r.steps,
        r.collapses
    );
    mesh.validate().unwrap_or_else(|e| panic!("cad box: {e}"));
    assert_eq!(mesh.n_boundary_loops(), loops);
    assert_eq!(mesh.euler_characteristic(), chi);
}

/// The default run and the run without a quality floor, to `ratio`: their reports.
fn with_and_without_floor(
    m: &delmesh::IndexedMesh,
    ratio: f64,
) -> (
    delmesh::simplify::SimplifyReport,
    delmesh::simplify::SimplifyReport,
) {
    let run = |min_angle_deg: f64| {
        let mut mesh = build(m);
        let opts = SimplifyOptions {
            target: Target::Ratio(ratio),
            min_angle_deg,
            ..Default::default()
        };
        let r = simplify(&mut mesh, &opts).unwrap_or_else(|e| panic!("{e}"));
        assert!(r.reached, "{}", r.summary());
        assert_eq!(nld(&mesh), 0);
        mesh.validate().unwrap_or_else(|e| panic!("{e}"));
        r
    };
    (run(SimplifyOptions::default().min_angle_deg), run(0.0))
}

/// The default (soft) floor's run within 1.2 times the no-floor run's Hausdorff distance.
fn assert_soft_floor_close_to_none(what: &str, soft: &SimplifyReport, free: &SimplifyReport) {
    eprintln!(
        "{what}: default {:.4}% (floor kept {:.2} deg, {} breaks), no floor {:.4}%",
        100.0 * soft.hausdorff_rel,
        soft.min_angle_floor_deg,
        soft.floor_breaks,
        100.0 * free.hausdorff_rel
    );
    assert!(
        soft.hausdorff_rel <= 1.2 * free.hausdorff_rel,
        "{what}: default {} vs no floor {}",
        soft.hausdorff_rel,
        free.hausdorff_rel
    );
}

/// The quality floor is soft: a removal only the floor refuses waits at a penalised key
/// instead of being refused until the floor is lowered, so the greedy order does not cut the
/// shape first. On a raw CAD box with a hole at 20% the hard floor (refuse, then halve when
/// stuck) came out at 0.416% Hausdorff against 0.295% without a floor (1.41x); the soft floor
/// at 0.259%.
#[test]
fn the_soft_floor_keeps_a_cad_box_as_close_as_no_floor_at_a_fifth() {
    use delmesh::generate::Kind;
    let m = generated(Kind::CadBoxWithHole, 600);
    let (soft, free) = with_and_without_floor(&m, 0.2);
    assert_soft_floor_close_to_none("cad box 20%", &soft, &free);
    // The report says what the floor became: each removal taken below it lowers the floor
    // kept to its patch's sharpest angle.
    assert!(soft.floor_deferrals >= soft.floor_breaks);
    if soft.floor_breaks > 0 {
        assert!(soft.min_angle_floor_deg < SimplifyOptions::default().min_angle_deg);
    } else {
        assert_eq!(
            soft.min_angle_floor_deg,
            SimplifyOptions::default().min_angle_deg
        );
    }
}

/// The user-visible case: cross.stl (a CAD part) at 20% came out at 10.9% Hausdorff with the
/// hard floor (its arms cut while the floor blocked the cheap removals) against 1.76% without a
/// floor; the soft floor gives 1.51%.
#[test]
fn cross_stl_at_a_fifth_keeps_its_arms() {
    let Some(dir) = shared_meshes() else {
        return;
    };
    let m = read_shared(&dir.join("cross.stl"));
    let (soft, free) = with_and_without_floor(&m, 0.2);
    assert_soft_floor_close_to_none("cross 20%", &soft, &free);
}

/// A high floor breaks in tiers: a patch far below what the floor asks of it pays the penalty
/// once more per factor 4, so `--min-angle 25` does not let the sharpest patches through as
/// cheaply as mild breaks. fertility.off at 20% with a 25-degree floor kept 5.95 degrees with
/// one penalty for every break; with the tiers 8.89 (every break above a quarter of the floor).
#[test]
fn a_high_floor_breaks_mildly_first() {
    let Some(dir) = shared_meshes() else {
        return;
    };
    let mut mesh = build(&read_shared(&dir.join("fertility.off")));
    let opts = SimplifyOptions {
        target: Target::Ratio(0.2),
        min_angle_deg: 25.0,
        check_invariants: true,
        ..Default::default()
    };
    let r = simplify(&mut mesh, &opts).unwrap_or_else(|e| panic!("fertility: {e}"));
    eprintln!(
        "fertility 20%, floor 25: {} (floor kept {:.2} deg, {} breaks)",
        r.summary(),
        r.min_angle_floor_deg,
        r.floor_breaks
    );
    assert!(r.reached, "{}", r.summary());
    assert!(
        r.floor_breaks > 0,
        "the floor is broken at all: {}",
        r.summary()
    );
    assert!(
        r.min_angle_floor_deg >= 25.0 / 4.0,
        "floor kept {} deg",
        r.min_angle_floor_deg
    );
}

/// Under a shape bound the quality floor stays hard: never deferred below the floor, never
/// lowered. A run that the bound stops short keeps the floor the user asked for (and the
/// bound). (Before the soft floor this tested that the floor was not halved under a bound;
/// now it also tests that nothing was deferred or taken below it.)
#[test]
fn a_shape_bound_stops_short_without_lowering_the_floor() {
    let m = jitter(&uv_sphere(12, 24), 0.01, 3);
    let mut mesh = build(&m);
    let opts = SimplifyOptions {
        target: Target::Ratio(0.05),
        max_hausdorff_rel: Some(2e-3),
        check_invariants: true,
        ..Default::default()
    };
    let r = simplify(&mut mesh, &opts).unwrap_or_else(|e| panic!("bounded sphere: {e}"));
    eprintln!("bounded sphere: {}", r.summary());
    assert!(!r.reached, "{}", r.summary());
    assert!(r.stopped_short.is_some());
    assert_eq!(r.min_angle_floor_deg, opts.min_angle_deg);
    assert_eq!((r.floor_deferrals, r.floor_breaks), (0, 0));
    assert!(r.hausdorff_rel <= 2e-3, "{}", r.hausdorff_rel);
    assert_eq!(nld(&mesh), 0);
}

/// The progress callback names each phase as it starts, in order: the removals (many reports),
/// then one report per later phase that runs, the measurement last with the output's count.
#[test]
fn progress_names_each_phase_in_order() {
    use delmesh::simplify::{simplify_with_progress, Phase};
    let m = jitter(&uv_sphere(12, 24), 0.01, 3);
    let all = [
        Phase::Removing,
        Phase::Relaxing,
        Phase::Fitting,
        Phase::Exchanging,
        Phase::Polishing,
        Phase::Measuring,
    ];
    for (later, expected) in [
        (true, &all[..]),
        (false, &[Phase::Removing, Phase::Measuring][..]),
    ] {
        let mut mesh = build(&m);
        let opts = SimplifyOptions {
            target: Target::Ratio(0.3),
            relax_angles: later,
            fit_vertices: later,
            exchange_vertices: later,
            trace_every: 10,
            ..Default::default()
        };
        let mut seen = Vec::new();
        let r = simplify_with_progress(&mut mesh, &opts, &mut |p| {
            seen.push(p);
            ControlFlow::Continue(())
        })
        .expect("simplify runs");
        let mut phases: Vec<Phase> = seen.iter().map(|p| p.phase).collect();
        assert!(phases.windows(2).all(|w| w[0] <= w[1]), "{phases:?}");
        let removing = phases.iter().filter(|&&p| p == Phase::Removing).count();
        assert!(removing > 1, "{removing} removal reports");
        phases.dedup();
        assert_eq!(phases, expected);
        for p in [
            Phase::Relaxing,
            Phase::Fitting,
            Phase::Exchanging,
            Phase::Polishing,
            Phase::Measuring,
        ] {
            assert!(
                seen.iter().filter(|q| q.phase == p).count() <= 1,
                "{p:?} once"
            );
        }
        let last = seen.last().expect("a report");
        assert_eq!(
            (last.phase, last.vertices),
            (Phase::Measuring, r.vertices_out)
        );
    }
}

/// A callback that asks to stop, during the removals (serial or in pieces) or at a later
/// phase, ends the run with `Cancelled` at that report, and leaves a valid mesh.
#[test]
fn a_callback_that_asks_to_stop_cancels_the_run() {
    use delmesh::simplify::{simplify_with_progress, Phase, SimplifyError};
    let m = jitter(&uv_sphere(24, 48), 0.01, 3);
    for (pieces, stop_at) in [
        (false, Phase::Removing),
        (true, Phase::Removing),
        (false, Phase::Fitting),
        (false, Phase::Measuring),
    ] {
        let mut mesh = build(&m);
        let opts = SimplifyOptions {
            target: Target::Ratio(0.2),
            trace_every: 10,
            check_invariants: true,
            split_piece_vertices: if pieces { 300 } else { 0 },
            split_above_vertices: 0,
            ..Default::default()
        };
        if pieces {
            let r = simplify(&mut build(&m), &opts).expect("runs");
            assert!(r.pieces > 1, "{} pieces", r.pieces);
        }
        let (mut stopped, mut after) = (false, 0);
        let out = simplify_with_progress(&mut mesh, &opts, &mut |p| {
            if stopped {
                after += 1;
            } else if p.phase == stop_at && (stop_at != Phase::Removing || p.step >= 40) {
                stopped = true;
            }
            if stopped {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        });
        assert!(
            matches!(out, Err(SimplifyError::Cancelled)),
            "pieces {pieces}, stop at {stop_at:?}: {out:?}"
        );
        assert!(stopped);
        assert_eq!(after, 0, "reports after the stop");
        mesh.validate().expect("the mesh stays valid");
    }
}

/// A target above a non-Delaunay input's count: the report gives the user's count, not the one
/// after the insertions that made the mesh Delaunay (it said "the input has 424 vertices" of a
/// 362-vertex input).
#[test]
fn a_target_above_the_input_names_the_inputs_count() {
    let m = generated(delmesh::generate::Kind::PerturbedIcosphere, 800);
    let mut mesh = build(&m);
    let r = simplify(
        &mut mesh,
        &SimplifyOptions {
            target: Target::Vertices(1_000_000),
            check_invariants: true,
            ..Default::default()
        },
    )
    .expect("runs");
    let why = r.stopped_short.clone().expect("stopped short");
    assert!(r.insertions > 0, "{}", r.summary());
    assert!(
        why.starts_with(&format!("the input has {} vertices", m.positions.len())),
        "{why}"
    );
    assert_eq!(r.nld_after, 0, "{}", r.summary());
}

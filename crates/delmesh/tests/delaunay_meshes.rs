//! Construction on the mesh zoo: generated meshes by category (closed, genus > 0, CAD-like
//! slivers) and every shared mesh in `../shared/meshes` (skipped visibly when absent).
//!
//! Every run checks: 0 NLD edges recounted independently from the output arrays, `validate()`,
//! Euler characteristic and boundary loops unchanged, the report complete, and the symmetric
//! Hausdorff distance to the input within 0.1% of the bounding-box diagonal.

mod nld_support;
use nld_support::count_nld;
use std::ops::ControlFlow;

mod shared_support;
use shared_support::shared;

use delmesh::delaunay::{construct, ConstructOptions, ConstructReport, Delta};
use delmesh::generate::{cad_box_with_hole, cad_cylinder, generate, GenerateOptions, Kind};
use delmesh::geom::DVec3;
use delmesh::mesh::Mesh;
use delmesh::IndexedMesh;

fn check(name: &str, input: &IndexedMesh, opts: &ConstructOptions) -> ConstructReport {
    let mut m = Mesh::from_indexed(input).unwrap_or_else(|e| panic!("{name}: {e}"));
    let (chi, loops) = (m.euler_characteristic(), m.n_boundary_loops());
    let r = construct(&mut m, opts).unwrap_or_else(|e| panic!("{name}: {e}"));
    eprintln!("{name}: {}", r.summary());
    m.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
    assert!(r.is_complete(), "{name}: {}", r.summary());
    let out = m.to_indexed();
    assert_eq!(count_nld(&out), 0, "{name}");
    assert_eq!(
        delmesh::metrics::compute(&out).nld_edges,
        0,
        "{name}: metrics recount"
    );
    assert_eq!(r.nld_after, 0, "{name}");
    assert_eq!(
        m.euler_characteristic(),
        chi,
        "{name}: Euler characteristic"
    );
    assert_eq!(m.n_boundary_loops(), loops, "{name}: boundary loops");
    let h = r.hausdorff_rel.expect("measured by default");
    assert!(h <= 1e-3, "{name}: Hausdorff {h} of the diagonal");
    assert!(
        r.guard_error_rel <= opts.max_hausdorff_rel + 1e-15,
        "{name}"
    );
    r
}

fn checked() -> ConstructOptions {
    ConstructOptions {
        check_invariants: true,
        ..Default::default()
    }
}

fn gen(kind: Kind, faces: usize, seed: u64) -> IndexedMesh {
    generate(
        kind,
        &GenerateOptions {
            faces,
            seed,
            ..Default::default()
        },
    )
}

#[test]
fn closed_smooth_generated_meshes() {
    for (kind, seed) in [
        (Kind::PerturbedIcosphere, 1),
        (Kind::PerturbedIcosphere, 2),
        (Kind::PerturbedUvSphere, 3),
        (Kind::UvSphere, 0),
        (Kind::Icosphere, 0),
    ] {
        let r = check(kind.name(), &gen(kind, 1500, seed), &checked());
        if kind == Kind::Icosphere {
            assert_eq!(r.insertions + r.collapses + r.flips, 0, "already Delaunay");
        }
    }
}

#[test]
fn genus_one_generated_meshes() {
    check(
        "perturbed torus",
        &gen(Kind::PerturbedTorus, 1500, 4),
        &checked(),
    );
    check("torus", &gen(Kind::Torus, 1500, 0), &checked());
}

#[test]
fn cad_like_generated_meshes() {
    for (name, m) in [
        ("cad cylinder", cad_cylinder(24, 3)),
        ("cad box with hole", cad_box_with_hole(16)),
        ("cad cylinder via generate", gen(Kind::CadCylinder, 800, 0)),
        ("cad box via generate", gen(Kind::CadBoxWithHole, 800, 0)),
    ] {
        // The cylinder's fan caps are concyclic (every sum exactly pi): no NLD to fix there.
        let r = check(name, &m, &checked());
        if name.contains("box") {
            assert!(r.nld_before > 0, "{name}: expected slivers");
        }
    }
}

#[test]
fn exact_mode_on_a_perturbed_sphere_keeps_the_surface() {
    let input = gen(Kind::PerturbedIcosphere, 1500, 9);
    let opts = ConstructOptions {
        delta: Delta::Absolute(0.0),
        ..checked()
    };
    let mut m = Mesh::from_indexed(&input).expect("valid");
    let r = construct(&mut m, &opts).expect("runs");
    assert!(r.is_complete(), "{}", r.summary());
    assert_eq!(r.collapses, 0);
    let out = m.to_indexed();
    for (a, b) in input.positions.iter().zip(&out.positions) {
        assert_eq!(a, b, "an original vertex moved");
    }
    assert_eq!(count_nld(&out), 0);
    let h = r.hausdorff_rel.expect("measured by default");
    assert!(h < 1e-9, "exact mode moved the surface by {h}");
    // With coplanar flips (default) edges inside an input triangle are flipped, never split:
    // every new vertex lies on an input edge.
    let p = |v: u32| DVec3::from_array(input.positions[v as usize]);
    let seg = |q: DVec3, a: DVec3, b: DVec3| {
        let d = b - a;
        let t = ((q - a).dot(d) / d.length_squared()).clamp(0.0, 1.0);
        (a + t * d - q).length()
    };
    for q in &out.positions[input.positions.len()..] {
        let q = DVec3::from_array(*q);
        let d = input
            .triangles
            .iter()
            .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
            .map(|(a, b)| seg(q, p(a), p(b)))
            .fold(f64::INFINITY, f64::min);
        assert!(d < 1e-12, "new vertex {q} is {d} off every input edge");
    }
}

macro_rules! shared_mesh_tests {
    ($($test:ident => $file:literal),* $(,)?) => {$(
        #[test]
        fn $test() {
            if let Some(m) = shared($file) {
                // Per-edit validation is O(n) per edit: too slow for the bigger meshes in
                // debug builds; validate() still runs at the end.
                let opts = ConstructOptions { check_invariants: false, ..Default::default() };
                check($file, &m, &opts);
            }
        }
    )*};
}

shared_mesh_tests! {
    shared_3holes => "3holes.off",
    shared_bumpy => "bumpy.off",
    shared_bunny => "bunny.off",
    shared_camelhead => "camelhead.off",
    shared_cheburashka => "cheburashka.off",
    shared_cross => "cross.stl",
    shared_decimated_knight => "decimated-knight.off",
    shared_elephant => "elephant.obj",
    shared_fandisk => "fandisk.off",
    shared_fertility => "fertility.off",
    shared_halftunnel => "halftunnel.off",
    shared_rounded_cube => "rounded_cube.stl",
}

#[test]
fn small_shared_meshes_with_per_edit_validation() {
    for name in ["decimated-knight.off", "cross.stl", "halftunnel.off"] {
        if let Some(m) = shared(name) {
            check(name, &m, &checked());
        }
    }
}

/// A construction of several progress reports: 40k faces, by the insertion path.
fn a_long_construction() -> (Mesh, ConstructOptions) {
    let input = gen(Kind::PerturbedIcosphere, 40_000, 5);
    let opts = ConstructOptions {
        check_invariants: false,
        measure_hausdorff: false,
        // Near-coplanar flips fix this mesh in under 4096 pops; the insertion path needs more.
        flip_near_coplanar: false,
        ..Default::default()
    };
    (Mesh::from_indexed(&input).expect("valid"), opts)
}

#[test]
fn progress_is_reported_during_long_runs() {
    use delmesh::delaunay::{construct_with_progress, Progress};
    let (mut m, opts) = a_long_construction();
    let mut seen: Vec<Progress> = Vec::new();
    let r = construct_with_progress(&mut m, &opts, &mut |p| {
        seen.push(p);
        ControlFlow::Continue(())
    })
    .expect("runs");
    assert!(r.is_complete(), "{}", r.summary());
    assert!(r.hausdorff_rel.is_none());
    assert_eq!(seen.len(), r.queue_pops / 4096, "{}", r.queue_pops);
    assert!(!seen.is_empty(), "{} pops", r.queue_pops);
    assert!(seen.windows(2).all(|w| w[0].pops < w[1].pops));
}

/// A callback that asks to stop ends the construction at that report with `Cancelled`, the
/// mesh left valid part way.
#[test]
fn a_callback_that_asks_to_stop_cancels_the_construction() {
    use delmesh::delaunay::{construct_with_progress, ConstructError};
    let (mut m, opts) = a_long_construction();
    let mut reports = 0;
    let out = construct_with_progress(&mut m, &opts, &mut |_| {
        reports += 1;
        ControlFlow::Break(())
    });
    assert!(matches!(out, Err(ConstructError::Cancelled)), "{out:?}");
    assert_eq!(reports, 1);
    m.validate().expect("the mesh stays valid");
    assert!(
        delmesh::metrics::compute(&m.to_indexed()).nld_edges > 0,
        "stopped part way"
    );
}

/// The poles of a perturbed UV sphere are fans of needles around a high-valence vertex, where
/// splitting alone cascades toward the pole; concentric shells around the hub stop it. Without
/// near-coplanar flips too (the path that used to be the default).
#[test]
fn needle_fans_at_perturbed_uv_sphere_poles() {
    let input = gen(Kind::PerturbedUvSphere, 5000, 1);
    for always_shells in [false, true] {
        for flip_near_coplanar in [false, true] {
            let opts = ConstructOptions {
                check_invariants: false,
                always_shells,
                flip_near_coplanar,
                ..Default::default()
            };
            check(
                &format!("perturbed uv sphere 5k, always_shells {always_shells}, near flips {flip_near_coplanar}"),
                &input,
                &opts,
            );
        }
    }
}

/// The 20k-face perturbed UV sphere (pole valence ~140, needles of 0.05 degrees): with the
/// default options (near-coplanar flips) it becomes Delaunay with less than twice the
/// vertices; the insertion-and-collapse path alone needed 4.7 times as many.
#[test]
fn perturbed_uv_sphere_20k_stays_small() {
    let input = gen(Kind::PerturbedUvSphere, 20_000, 1);
    let opts = ConstructOptions {
        check_invariants: false,
        ..Default::default()
    };
    let r = check("perturbed uv sphere 20k", &input, &opts);
    assert!(
        r.vertices_out < 2 * r.vertices_in,
        "{} -> {} vertices",
        r.vertices_in,
        r.vertices_out
    );
    assert!(r.near_coplanar_flips > 0, "{}", r.summary());
    assert!(r.near_coplanar_flips <= r.flips);
    assert!(
        r.min_angle_after_deg >= r.min_angle_before_deg,
        "{}",
        r.summary()
    );
}

/// Near-coplanar flips move the surface, so they are off in exact mode (`delta = 0`) and
/// with `flip_coplanar` off, whatever `flip_near_coplanar` says.
#[test]
fn near_coplanar_flips_only_when_the_surface_may_move() {
    let input = gen(Kind::PerturbedUvSphere, 2000, 1);
    for opts in [
        ConstructOptions {
            delta: Delta::Absolute(0.0),
            check_invariants: false,
            ..Default::default()
        },
        ConstructOptions {
            flip_coplanar: false,
            check_invariants: false,
            ..Default::default()
        },
    ] {
        let mut m = Mesh::from_indexed(&input).expect("valid");
        let r = construct(&mut m, &opts).expect("runs");
        assert_eq!(r.near_coplanar_flips, 0, "{}", r.summary());
    }
    let mut m = Mesh::from_indexed(&input).expect("valid");
    let r = construct(
        &mut m,
        &ConstructOptions {
            check_invariants: false,
            ..Default::default()
        },
    )
    .expect("runs");
    assert!(r.near_coplanar_flips > 0, "{}", r.summary());
}

//! Meshes far from the origin (georeferenced scans, parts placed in an assembly) are made
//! Delaunay and simplified as they would be at the origin: the same output, shifted.

mod simplify_fixtures;
use delmesh::delaunay::{construct, ConstructOptions};
use delmesh::metrics::{self, compare, CompareOptions};
use delmesh::simplify::{simplify, SimplifyOptions, Target};
use delmesh::IndexedMesh;
use simplify_fixtures::*;

/// A 2-unit object 4000 km from the origin in metres (UTM-like coordinates).
const OFFSET: [f64; 3] = [512_345.0, 4_123_456.0, 87.0];
/// The grid the test meshes are put on: coarser than the spacing of f64s at 1e12.
const GRID: f64 = 1.0 / 4096.0;

fn translated(m: &IndexedMesh, by: [f64; 3]) -> IndexedMesh {
    let mut out = m.clone();
    for p in &mut out.positions {
        for (c, t) in p.iter_mut().zip(by) {
            *c += t;
        }
    }
    out
}

/// `m` on a grid of `step` (a power of two) with its bounding box centred on the origin
/// exactly, so that adding an integer offset whose spacing of f64s is at most `step` is exact
/// and gives a box centred on that offset.
fn centred_on_a_grid(m: &IndexedMesh, step: f64) -> IndexedMesh {
    let mut out = m.clone();
    for p in &mut out.positions {
        *p = p.map(|c| (c / step).round() * step);
    }
    for axis in 0..3 {
        let (lo, hi) = out
            .positions
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[axis]), hi.max(p[axis]))
            });
        let centre = 0.5 * (lo + hi);
        for p in &mut out.positions {
            p[axis] -= centre;
        }
    }
    out
}

/// A scan in georeferenced coordinates (UTM metres: a 2 m object 4000 km from the origin) is
/// simplified as it would be at the origin: the same output, shifted, the vertices it keeps
/// its own bit for bit, and a report that holds where its user gets it. (At these offsets
/// volumes summed about the origin lose their digits: the bunny's delta_r at 20% was 0.0098
/// there against 0.0002 at the origin.)
#[test]
fn a_mesh_far_from_the_origin_simplifies_as_near_it() {
    let offset = OFFSET;
    let near = centred_on_a_grid(&jitter(&uv_sphere(16, 32), 0.02, 7), GRID);
    let far = translated(&near, offset);
    let run = |m: &IndexedMesh, o: &SimplifyOptions| {
        let mut mesh = build(m);
        let r = simplify(&mut mesh, o).expect("runs");
        assert!(r.reached && r.nld_after == 0);
        (r, mesh.to_indexed())
    };
    let o = SimplifyOptions {
        target: Target::Ratio(0.2),
        check_invariants: true,
        ..Default::default()
    };
    let ((rn, on), (rf, of)) = (run(&near, &o), run(&far, &o));
    assert!(on.triangles == of.triangles, "the same connectivity");
    assert!(
        translated(&on, offset).positions == of.positions,
        "the same positions"
    );
    assert_eq!(
        (rn.delta_r, rn.min_angle_after_deg, rn.collapses),
        (rf.delta_r, rf.min_angle_after_deg, rf.collapses)
    );
    // The far report adds how far the rounding back moved a vertex (about 1e-10 here).
    let added = rf.hausdorff_rel - rn.hausdorff_rel;
    assert!((0.0..1e-8).contains(&added), "{added}");
    assert_eq!(metrics::compute(&of).nld_edges, 0);
    // Neither fitted nor relaxed, every output vertex is an input vertex.
    let o = SimplifyOptions {
        fit_vertices: false,
        relax_angles: false,
        exchange_vertices: false,
        ..o
    };
    let (_, out) = run(&far, &o);
    let input: std::collections::HashSet<[u64; 3]> =
        far.positions.iter().map(|p| p.map(f64::to_bits)).collect();
    assert!(out
        .positions
        .iter()
        .all(|p| input.contains(&p.map(f64::to_bits))));
}

/// The construction too does the work it does near the origin; its new vertices, rounded to
/// the coarser f64s out there, tip nearly cocircular edges, which are mended: the output is
/// Delaunay where its user gets it, and as close to the input as the report says.
#[test]
fn a_mesh_far_from_the_origin_is_made_delaunay_as_near_it() {
    let near = centred_on_a_grid(&jitter(&uv_sphere(16, 32), 0.05, 3), GRID);
    let far = translated(&near, OFFSET);
    let run = |m: &IndexedMesh| {
        let mut mesh = build(m);
        let opts = ConstructOptions {
            check_invariants: true,
            ..Default::default()
        };
        let r = construct(&mut mesh, &opts).expect("runs");
        assert!(r.is_complete(), "{}", r.summary());
        (r, mesh.to_indexed())
    };
    let ((rn, on), (rf, of)) = (run(&near), run(&far));
    assert!(
        rn.nld_before > 0 && rn.insertions + rn.collapses > 0,
        "{}",
        rn.summary()
    );
    assert_eq!(
        (rn.insertions, rn.collapses, rn.flips),
        (rf.insertions, rf.collapses, rf.flips)
    );
    assert_eq!(on.positions.len(), of.positions.len());
    assert!(
        on.triangles != of.triangles,
        "no edge was mended: the test lost its point"
    );
    assert_eq!(metrics::compute(&of).nld_edges, 0);
    let h = compare(&of, &far, &CompareOptions::default()).hausdorff_rel;
    let reported = rf.hausdorff_rel.expect("measured");
    assert!(
        h <= reported * 1.01 + 1e-9,
        "{h} measured, {reported} reported"
    );
}

/// The comparison of two meshes far out gives what it gives near the origin, to the bit: its
/// samples are taken near the origin. (At 1e12 a mesh measured 1.1e-4 of its diagonal from
/// itself, 1.1e-10 at the offset above.)
#[test]
fn a_comparison_far_from_the_origin_measures_as_near_it() {
    let reference = centred_on_a_grid(&jitter(&uv_sphere(16, 32), 0.02, 7), GRID);
    // Shrunk about the origin and put back on the grid: its box stays centred there.
    let mut mesh = reference.clone();
    for p in &mut mesh.positions {
        *p = p.map(|c| (0.995 * c / GRID).round() * GRID);
    }
    let opts = CompareOptions::default();
    let near = compare(&mesh, &reference, &opts);
    assert!(near.hausdorff_rel > 1e-3, "{near:?}");
    for offset in [OFFSET, [1e12, -1e12, 5e11]] {
        let far = compare(
            &translated(&mesh, offset),
            &translated(&reference, offset),
            &opts,
        );
        assert_eq!(
            (far.hausdorff, far.mean_distance, far.delta_r),
            (near.hausdorff, near.mean_distance, near.delta_r),
            "{offset:?}"
        );
        let itself = compare(
            &translated(&reference, offset),
            &translated(&reference, offset),
            &opts,
        );
        assert!(itself.hausdorff_rel < 1e-15, "{offset:?}: {itself:?}");
    }
}

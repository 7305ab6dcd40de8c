//! Boundary vertex removal (`lock_boundary = false`): meshes with boundary loops, generated and
//! shared, simplified below what the locked boundary allows, stay valid, Delaunay and of the
//! same topology, and the boundary keeps its shape.

mod simplify_fixtures;
use delmesh::geom::DVec3;
use delmesh::mesh::Mesh;
use delmesh::simplify::{simplify, SimplifyOptions, Target};
use simplify_fixtures::*;

fn unlocked(target: Target) -> SimplifyOptions {
    SimplifyOptions {
        target,
        lock_boundary: false,
        check_invariants: true,
        ..Default::default()
    }
}

fn boundary_positions(m: &Mesh) -> Vec<DVec3> {
    m.vertices()
        .filter(|&v| m.is_boundary_vertex(v))
        .map(|v| m.position(v))
        .collect()
}

/// A flat `n x n` grid of the unit square (z = 0), with `(n + 1)^2` vertices.
fn flat_square(n: u32) -> Mesh {
    let mut g = bumpy_grid(n, n);
    for p in &mut g.positions {
        p[2] = 0.0;
    }
    build(&g)
}

#[test]
fn a_flat_square_loses_boundary_vertices_but_keeps_its_corners_and_outline() {
    let mut m = flat_square(10);
    let before = boundary_positions(&m);
    assert_eq!(before.len(), 40);
    let (chi, loops) = (m.euler_characteristic(), m.n_boundary_loops());
    // 121 vertices, 81 interior: 30 is only reachable by removing boundary vertices.
    let report =
        simplify(&mut m, &unlocked(Target::Vertices(30))).unwrap_or_else(|e| panic!("{e}"));
    assert!(report.reached, "{report:?}");
    assert_eq!(m.n_vertices(), 30);
    assert_eq!(nld(&m), 0);
    assert!(m.validate().is_ok());
    assert_eq!(
        (m.euler_characteristic(), m.n_boundary_loops()),
        (chi, loops)
    );
    let after = boundary_positions(&m);
    assert!(
        after.len() < before.len(),
        "{} boundary vertices left",
        after.len()
    );
    // Every boundary vertex left is an input boundary vertex, and the four corners are there.
    for p in &after {
        assert!(before.contains(p), "{p} is not an input boundary vertex");
    }
    let (lo, hi) = bbox(&before);
    for corner in [
        DVec3::new(lo.x, lo.y, 0.0),
        DVec3::new(hi.x, lo.y, 0.0),
        DVec3::new(lo.x, hi.y, 0.0),
        DVec3::new(hi.x, hi.y, 0.0),
    ] {
        assert!(after.contains(&corner), "corner {corner} was removed");
    }
    // Corners kept and the outline straight between them: the area is the square's.
    let area: f64 = m
        .faces()
        .map(|f| {
            let [a, b, c] = m.face_positions(f);
            0.5 * (b - a).cross(c - a).length()
        })
        .sum();
    let square = (hi.x - lo.x) * (hi.y - lo.y);
    assert!((area - square).abs() < 1e-9 * square, "{area} vs {square}");
}

fn bbox(ps: &[DVec3]) -> (DVec3, DVec3) {
    ps.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    )
}

#[test]
fn a_bumpy_grid_unlocked_goes_below_the_locked_floor() {
    let input = bumpy_grid(16, 16);
    let mut locked = build(&input);
    let n_boundary = boundary_positions(&locked).len();
    let target = Target::Vertices(n_boundary / 2);
    let r_locked = simplify(
        &mut locked,
        &SimplifyOptions {
            target,
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(
        !r_locked.reached,
        "the locked boundary alone has {n_boundary} vertices"
    );
    let mut m = build(&input);
    let report = simplify(&mut m, &unlocked(target)).unwrap_or_else(|e| panic!("{e}"));
    assert!(report.reached, "{report:?}");
    assert_eq!(m.n_vertices(), n_boundary / 2);
    assert_eq!(nld(&m), 0);
    assert_eq!(m.n_boundary_loops(), 1);
    assert!(report.hausdorff_rel < 0.05, "{}", report.hausdorff_rel);
}

#[test]
fn shared_meshes_with_boundaries_simplify_unlocked() {
    let Some(dir) = shared_meshes() else {
        return;
    };
    for name in ["halftunnel.off", "camelhead.off"] {
        let path = dir.join(name);
        if !path.exists() {
            eprintln!("SKIP: {} absent", path.display());
            continue;
        }
        let mut m = build(&read_shared(&path));
        let (chi, loops) = (m.euler_characteristic(), m.n_boundary_loops());
        let n_boundary = boundary_positions(&m).len();
        let target = m.n_vertices() / 5;
        let mut opts = unlocked(Target::Vertices(target));
        opts.check_invariants = false; // validated once below; per edit is minutes in debug
        let report = simplify(&mut m, &opts).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(report.reached, "{name}: {report:?}");
        assert_eq!(m.n_vertices(), target, "{name}");
        assert_eq!(nld(&m), 0, "{name}");
        assert!(m.validate().is_ok(), "{name}");
        assert_eq!(
            (m.euler_characteristic(), m.n_boundary_loops()),
            (chi, loops),
            "{name}"
        );
        let left = boundary_positions(&m).len();
        eprintln!(
            "{name}: {} -> {} vertices, boundary {n_boundary} -> {left}, Hausdorff {:.3}%",
            report.vertices_in,
            report.vertices_out,
            100.0 * report.hausdorff_rel
        );
        assert!(
            report.hausdorff_rel < 0.02,
            "{name}: {}",
            report.hausdorff_rel
        );
    }
}

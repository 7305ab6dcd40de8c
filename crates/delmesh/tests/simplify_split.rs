//! The removals on independent pieces (`simplify/split.rs`), with a low piece size so that
//! small meshes split: valid, Delaunay, exact target, topology kept, and the same output with
//! one or two threads.

mod simplify_fixtures;
use delmesh::generate::Kind;
use delmesh::simplify::{simplify, SimplifyOptions, SimplifyReport, Target};
use simplify_fixtures::*;

/// Piece size of these tests: a 4k-vertex mesh gives 8 pieces.
const PIECE: usize = 500;

fn opts(ratio: f64) -> SimplifyOptions {
    SimplifyOptions {
        target: Target::Ratio(ratio),
        split_piece_vertices: PIECE,
        split_above_vertices: 0,
        check_invariants: true,
        ..Default::default()
    }
}

/// Simplifies `m` with `o` and checks every invariant; returns the report and the output.
fn run(name: &str, m: &delmesh::IndexedMesh, o: &SimplifyOptions) -> (SimplifyReport, Mesh) {
    let mut mesh = build(m);
    let (_, _, loops, chi) = topology(&mesh);
    let r = simplify(&mut mesh, o).unwrap_or_else(|e| panic!("{name}: {e}"));
    eprintln!("{name}: {} pieces, {}", r.pieces, r.summary());
    assert_simplified(name, &mesh, &r, loops, chi);
    (r, mesh)
}

use delmesh::mesh::Mesh;

#[test]
fn split_sphere_is_valid_delaunay_and_exact() {
    let m = generated(Kind::PerturbedIcosphere, 8000);
    for ratio in [0.5, 0.1] {
        let (split, _) = run("sphere split", &m, &opts(ratio));
        assert!(split.pieces >= 4, "{} pieces", split.pieces);
        assert!(split.collapses > 0 && split.steps > 0);
        let serial_opts = SimplifyOptions {
            split_piece_vertices: 0,
            ..opts(ratio)
        };
        let (serial, _) = run("sphere serial", &m, &serial_opts);
        assert_eq!(serial.pieces, 0);
        // The report covers the whole run: same input fields, and the pieces' removals are
        // counted (at least the input minus the target, net of insertions).
        assert_eq!(split.vertices_in, serial.vertices_in);
        assert_eq!(split.nld_before, serial.nld_before);
        assert_eq!(split.min_angle_before_deg, serial.min_angle_before_deg);
        // The pieces' removals are counted: the whole mesh's loop alone makes only a few.
        let (a, b) = (split.collapses as f64, serial.collapses as f64);
        assert!((a - b).abs() <= 0.2 * b, "collapses {a} against {b}");
        eprintln!(
            "ratio {ratio}: Hausdorff split {:.4}% serial {:.4}%, min angle {:.2} / {:.2}",
            100.0 * split.hausdorff_rel,
            100.0 * serial.hausdorff_rel,
            split.min_angle_after_deg,
            serial.min_angle_after_deg
        );
        // Eight pieces on a 4k-vertex mesh make a wide band; the shape stays close to serial.
        assert!(split.hausdorff_rel <= 1.5 * serial.hausdorff_rel + 1e-4);
        assert!(split.min_angle_after_deg >= 0.8 * serial.min_angle_after_deg);
    }
}

#[test]
fn split_keeps_boundaries_genus_and_features() {
    let grid = bumpy_grid(60, 50);
    let (r, _) = run("grid", &grid, &opts(0.2));
    assert!(r.pieces >= 4);
    let unlocked = SimplifyOptions {
        lock_boundary: false,
        ..opts(0.2)
    };
    let (r, _) = run("grid unlocked boundary", &grid, &unlocked);
    assert!(r.pieces >= 4);
    let (r, _) = run("torus", &torus(80, 30, 1.0, 0.35), &opts(0.2));
    assert!(r.pieces >= 4);
    let featured = SimplifyOptions {
        feature_angle_deg: Some(30.0),
        ..opts(0.3)
    };
    let (r, _) = run(
        "cad box with features",
        &generated(Kind::CadBoxWithHole, 8000),
        &featured,
    );
    assert!(r.pieces >= 2);
    // Fan centres shared by the pieces, edges from them to the pieces' vertices on the
    // sharp rims (split.rs, `HUB`).
    let (r, _) = run(
        "cad cylinder with features",
        &generated(Kind::CadCylinder, 8000),
        &featured,
    );
    assert!(r.pieces >= 2);
}

#[test]
fn split_uneven_detail_is_valid_and_near_serial() {
    // Flat on three eighths, bumpy beyond: the pieces' removal shares follow the detail
    // (split.rs, "Removal shares"), so the split output stays near the serial one.
    let m = uneven_grid(80, 40);
    let (split, _) = run("uneven split", &m, &opts(0.2));
    assert!(split.pieces >= 4, "{} pieces", split.pieces);
    let serial_opts = SimplifyOptions {
        split_piece_vertices: 0,
        ..opts(0.2)
    };
    let (serial, _) = run("uneven serial", &m, &serial_opts);
    eprintln!(
        "uneven: Hausdorff split {:.4}% serial {:.4}%, min angle {:.2} / {:.2}",
        100.0 * split.hausdorff_rel,
        100.0 * serial.hausdorff_rel,
        split.min_angle_after_deg,
        serial.min_angle_after_deg
    );
    assert!(split.hausdorff_rel <= 1.25 * serial.hausdorff_rel);
    assert!(split.min_angle_after_deg >= 0.8 * serial.min_angle_after_deg);
}

#[test]
fn split_output_is_the_same_with_one_or_two_threads() {
    let m = generated(Kind::PerturbedIcosphere, 8000);
    let o = SimplifyOptions {
        target: Target::Ratio(0.2),
        split_piece_vertices: PIECE,
        split_above_vertices: 0,
        ..Default::default()
    };
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a thread pool");
        pool.install(|| {
            let mut mesh = build(&m);
            let r = simplify(&mut mesh, &o).expect("simplify");
            (r, mesh.to_indexed())
        })
    };
    let (r1, m1) = on(1);
    let (r2, m2) = on(2);
    assert!(r1.pieces >= 4);
    assert_eq!(m1.triangles, m2.triangles);
    assert_eq!(m1.positions, m2.positions);
    assert_eq!(
        (
            r1.collapses,
            r1.insertions,
            r1.flips,
            r1.steps,
            r1.exchanges
        ),
        (
            r2.collapses,
            r2.insertions,
            r2.flips,
            r2.steps,
            r2.exchanges
        )
    );
    assert_eq!(r1.hausdorff_rel, r2.hausdorff_rel);
}

#[test]
fn below_the_piece_size_the_run_is_the_serial_one() {
    let m = generated(Kind::PerturbedIcosphere, 2000);
    let o = |piece: usize| SimplifyOptions {
        target: Target::Ratio(0.3),
        split_piece_vertices: piece,
        split_above_vertices: 0,
        ..Default::default()
    };
    let mut a = build(&m);
    let ra = simplify(&mut a, &o(m.positions.len())).expect("simplify");
    let mut b = build(&m);
    let rb = simplify(&mut b, &o(0)).expect("simplify");
    assert_eq!((ra.pieces, rb.pieces), (0, 0));
    assert_eq!(a.to_indexed().triangles, b.to_indexed().triangles);
    assert_eq!(a.to_indexed().positions, b.to_indexed().positions);
    // A shape bound keeps the serial path at any size (per-face error state).
    let mut c = build(&m);
    let bounded = SimplifyOptions {
        max_hausdorff_rel: Some(0.05),
        split_piece_vertices: 100,
        ..o(0)
    };
    assert_eq!(simplify(&mut c, &bounded).expect("simplify").pieces, 0);
}

/// A height field on `[0, 2] x [0, 1]` of `nx x ny` jittered quads (one boundary loop): flat
/// for `x < 0.75` and bumpy beyond (`z = 0.03 sin(6 pi (x - 0.75)) sin(4 pi y)`), so that the
/// detail is uneven across the pieces (the "statue on a flat base" case of split.rs).
fn uneven_grid(nx: u32, ny: u32) -> delmesh::IndexedMesh {
    let pi = std::f64::consts::PI;
    height_field(nx, ny, |x, y| {
        if x < 0.75 {
            0.0
        } else {
            0.03 * (6.0 * pi * (x - 0.75)).sin() * (4.0 * pi * y).sin()
        }
    })
}

/// `z(x, y)` on `[0, 2] x [0, 1]`, `nx x ny` quads, interior vertices jittered in the plane by
/// up to 0.3 of the spacing (deterministic).
fn height_field(nx: u32, ny: u32, z: impl Fn(f64, f64) -> f64) -> delmesh::IndexedMesh {
    delmesh::generate::height_field(nx, ny, [2.0, 1.0], 0.3, z)
}

/// Not a test: the pieces' shape and time on a large mesh, for docs/simplification.md
/// ("pieces' shares"). `DELMESH_SPLIT_MESH` is `sphere` (the generated 1M-face perturbed
/// icosphere), `uneven` (a 1M-face [`uneven_grid`]), `bumpy` (a 1M-face bumpy
/// [`height_field`]) or a mesh file; `DELMESH_SPLIT_MODES` a
/// comma list of `pieces`, `pieces=<vertices per piece>` and `serial` (default `pieces,serial`); ratio 0.1 or `DELMESH_SPLIT_RATIO`.
/// `cargo test --release -p delmesh --test simplify_split bench_pieces -- --ignored --nocapture`
#[test]
#[ignore = "benchmark driver"]
fn bench_pieces() {
    let which = std::env::var("DELMESH_SPLIT_MESH").unwrap_or_else(|_| "uneven".into());
    let input = match which.as_str() {
        "sphere" => generated(Kind::PerturbedIcosphere, 1_000_000),
        "uneven" => uneven_grid(1000, 500),
        // The bumpy grid of speed round 7 (docs/simplification.md), jittered.
        "bumpy" => height_field(1000, 500, |x, y| 0.05 * (6.0 * x).sin() * (4.0 * y).cos()),
        // Bumps three times higher on one half than on the other (no flat part).
        "twobump" => height_field(1000, 500, |x, y| {
            let pi = std::f64::consts::PI;
            let a = if x < 1.0 { 0.01 } else { 0.03 };
            a * (6.0 * pi * x).sin() * (4.0 * pi * y).sin()
        }),
        path => read_shared(std::path::Path::new(path)),
    };
    if let Ok(path) = std::env::var("DELMESH_SPLIT_WRITE") {
        write_off(&input, &path);
    }
    let ratio: f64 = std::env::var("DELMESH_SPLIT_RATIO")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.1);
    let modes = std::env::var("DELMESH_SPLIT_MODES").unwrap_or_else(|_| "pieces,serial".into());
    for mode in modes.split(',') {
        let o = SimplifyOptions {
            target: Target::Ratio(ratio),
            trace_every: 0,
            split_piece_vertices: match mode.strip_prefix("pieces=") {
                Some(n) => n.parse().expect("pieces=<vertices per piece>"),
                None if mode == "serial" => 0,
                None => SimplifyOptions::default().split_piece_vertices,
            },
            ..Default::default()
        };
        let mut mesh = build(&input);
        let r = simplify(&mut mesh, &o).expect("simplify runs");
        // Where the output's vertices are: per quarter of the input's x range.
        let (lo, hi) = input
            .positions
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| {
                (a.0.min(p[0]), a.1.max(p[0]))
            });
        let mut quarters = [0usize; 4];
        let out = mesh.to_indexed();
        // The input vertex farthest from the output (where the Hausdorff distance sits).
        let d = delmesh::metrics::SurfaceDistance::new(&out);
        let worst = input
            .positions
            .iter()
            .map(|&p| (d.distance(delmesh::geom::DVec3::from_array(p)), p))
            .fold((0.0, [0.0; 3]), |a, b| if b.0 > a.0 { b } else { a });
        println!("WORST {which} {mode}: {:.4e} at {:?}", worst.0, worst.1);
        for p in &out.positions {
            let q = ((p[0] - lo) / (hi - lo) * 4.0).floor().clamp(0.0, 3.0) as usize;
            quarters[q] += 1;
        }
        println!(
            "PIECES {which} {mode}: faces {} pieces {} reached {} hausdorff {:.5e} min_angle {:.3} \
             time_ms {:.0} loop_ms {:.0} pieces_ms {:.0} x-quarters {quarters:?}",
            input.triangles.len(),
            r.pieces,
            r.reached,
            r.hausdorff_rel,
            r.min_angle_after_deg,
            r.time_ms,
            r.loop_ms,
            r.pieces_ms
        );
    }
}

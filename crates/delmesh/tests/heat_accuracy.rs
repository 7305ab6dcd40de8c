//! Heat method: operator identities, accuracy against the exact sphere geodesic, reuse of the
//! factorization, several sources, boundaries, components and bad input.

mod heat_support;

use delmesh::error::IndexError;
use delmesh::heat::{
    cotan_laplacian, heat_distance, Boundary, HeatError, HeatOptions, HeatSolver, Source,
};
use delmesh::IndexedMesh;
use heat_support::{flip_edges, grid, icosphere, mean_relative_error, sphere_geodesic, strip};

fn exact_from(mesh: &IndexedMesh, src: usize, r: f64) -> Vec<f64> {
    let q = mesh.positions[src];
    mesh.positions
        .iter()
        .map(|&p| sphere_geodesic(p, q, r))
        .collect()
}

#[test]
fn laplacian_kills_constants_is_psd_and_mass_is_the_area() {
    let mesh = icosphere(2, 1.0);
    let lap = cotan_laplacian(&mesh).expect("valid mesh");
    let n = mesh.positions.len();
    let ones = lap.apply(&vec![1.0; n]).expect("length");
    assert!(ones.iter().all(|v| v.abs() < 1e-12), "L 1 != 0");
    // x^T L x >= 0 for a few non-constant fields.
    for k in 1..4 {
        let x: Vec<f64> = mesh
            .positions
            .iter()
            .map(|p| (k as f64 * p[0]).sin() + p[2] * p[1])
            .collect();
        let lx = lap.apply(&x).expect("length");
        let q: f64 = x.iter().zip(&lx).map(|(a, b)| a * b).sum();
        assert!(q > 0.0, "x^T L x = {q}");
    }
    let area: f64 = lap.mass.iter().sum();
    // The inscribed polyhedron's area is a little under 4 pi.
    assert!(area < 4.0 * std::f64::consts::PI && area > 0.97 * 4.0 * std::f64::consts::PI);
    assert_eq!(lap.negative_weights, 0, "an icosphere is Delaunay");
    assert_eq!(lap.boundary_edges, 0);
    assert_eq!(lap.n_edges, 3 * mesh.triangles.len() / 2);
    assert!(lap.apply(&[1.0]).is_err());
}

#[test]
fn laplacian_has_linear_precision_inside_a_flat_grid() {
    let mesh = grid(6);
    let lap = cotan_laplacian(&mesh).expect("valid mesh");
    let x: Vec<f64> = mesh
        .positions
        .iter()
        .map(|p| 2.0 * p[0] - 3.0 * p[1] + 0.5)
        .collect();
    let lx = lap.apply(&x).expect("length");
    for (v, y) in lx.iter().enumerate() {
        if !lap.is_boundary_vertex[v] {
            assert!(y.abs() < 1e-12, "vertex {v}: (L x) = {y}");
        }
    }
    assert_eq!(lap.boundary_edges, 24);
    assert_eq!(lap.is_boundary_vertex.iter().filter(|&&b| b).count(), 24);
}

#[test]
fn flipped_edges_have_negative_cotan_weights() {
    let (mesh, flipped) = flip_edges(&icosphere(2, 1.0), 7);
    assert_eq!(flipped, 7);
    let lap = cotan_laplacian(&mesh).expect("valid mesh");
    assert!(
        lap.negative_weights >= 7,
        "{} negative",
        lap.negative_weights
    );
    let solver = HeatSolver::new(&mesh, &HeatOptions::default()).expect("factor");
    assert_eq!(solver.negative_cotan_weights(), lap.negative_weights);
}

#[test]
fn sphere_error_falls_with_refinement() {
    let r = 2.0;
    let mut errors = Vec::new();
    for k in 2..=4 {
        let mesh = icosphere(k, r);
        let d = heat_distance(&mesh, &[Source::Vertex(0)], &HeatOptions::default()).expect("solve");
        let exact = exact_from(&mesh, 0, r);
        assert_eq!(d[0], 0.0);
        let e = mean_relative_error(&d, &exact);
        let max_abs = d
            .iter()
            .zip(&exact)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        println!(
            "icosphere {k}: {} faces, mean relative error {e:.5}, max abs error {max_abs:.5} (R = {r})",
            mesh.triangles.len()
        );
        errors.push(e);
    }
    assert!(errors[0] > errors[1] && errors[1] > errors[2], "{errors:?}");
    assert!(errors[2] < 0.02, "{errors:?}");
}

#[test]
fn solver_answers_many_sources_like_the_one_off_helper() {
    let mesh = icosphere(3, 1.0);
    let opts = HeatOptions::default();
    let solver = HeatSolver::new(&mesh, &opts).expect("factor");
    let a = solver.distance(&[Source::Vertex(5)]).expect("solve");
    let b = solver.distance(&[Source::Vertex(300)]).expect("solve");
    let a1 = heat_distance(&mesh, &[Source::Vertex(5)], &opts).expect("solve");
    let b1 = heat_distance(&mesh, &[Source::Vertex(300)], &opts).expect("solve");
    assert_ne!(a, b);
    for (x, y) in a.iter().zip(&a1).chain(b.iter().zip(&b1)) {
        assert!((x - y).abs() <= 1e-12, "{x} vs {y}");
    }
    // Asking again gives the same bits.
    assert_eq!(solver.distance(&[Source::Vertex(5)]).expect("solve"), a);
    let h = solver.mean_edge_length();
    assert!((solver.time_step() - h * h).abs() < 1e-15);
}

#[test]
fn two_sources_give_the_distance_to_the_nearer() {
    let mesh = icosphere(3, 1.0);
    let solver = HeatSolver::new(&mesh, &HeatOptions::default()).expect("factor");
    // Vertices 0 and 3 of the icosahedron are antipodal.
    let both = solver
        .distance(&[Source::Vertex(0), Source::Vertex(3)])
        .expect("solve");
    let (e0, e3) = (exact_from(&mesh, 0, 1.0), exact_from(&mesh, 3, 1.0));
    let exact: Vec<f64> = e0.iter().zip(&e3).map(|(a, b)| a.min(*b)).collect();
    let e = mean_relative_error(&both, &exact);
    println!("two antipodal sources: mean relative error {e:.5}");
    assert!(e < 0.05, "{e}");
    assert!(both[3].abs() < 1e-9 && both[0].abs() < 1e-9);
}

#[test]
fn point_sources_are_barycentric_deltas() {
    let mesh = icosphere(3, 1.0);
    let solver = HeatSolver::new(&mesh, &HeatOptions::default()).expect("factor");
    let t = mesh.triangles[10];
    let at_corner = solver
        .distance(&[Source::Point {
            triangle: 10,
            barycentric: [1.0, 0.0, 0.0],
        }])
        .expect("solve");
    assert_eq!(
        at_corner,
        solver.distance(&[Source::Vertex(t[0])]).expect("solve")
    );
    let third = 1.0 / 3.0;
    let centre = solver
        .distance(&[Source::Point {
            triangle: 10,
            barycentric: [third, third, 1.0 - 2.0 * third],
        }])
        .expect("solve");
    let p: Vec<[f64; 3]> = t.iter().map(|&v| mesh.positions[v as usize]).collect();
    let c = [0, 1, 2].map(|k| (p[0][k] + p[1][k] + p[2][k]) / 3.0);
    let cl = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    let c = c.map(|x| x / cl);
    let exact: Vec<f64> = mesh
        .positions
        .iter()
        .map(|&q| sphere_geodesic(q, c, 1.0))
        .collect();
    let e = mean_relative_error(&centre, &exact);
    println!("centroid source: mean relative error {e:.5}");
    assert!(e < 0.05, "{e}");
}

#[test]
fn flat_grid_distance_is_euclidean_for_every_boundary_condition() {
    let mesh = grid(24);
    // The centre vertex (12, 12).
    let src = 12 * 25 + 12;
    let q = mesh.positions[src];
    let exact: Vec<f64> = mesh
        .positions
        .iter()
        .map(|p| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt())
        .collect();
    for boundary in [Boundary::Neumann, Boundary::Dirichlet, Boundary::Average] {
        let opts = HeatOptions {
            t_coef: 1.0,
            boundary,
        };
        let d = heat_distance(&mesh, &[Source::Vertex(src as u32)], &opts).expect("solve");
        let e = mean_relative_error(&d, &exact);
        println!("grid 24 {boundary:?}: mean relative error {e:.5}");
        assert!(e < 0.05, "{boundary:?}: {e}");
    }
    // A corner source: Dirichlet refuses it, Average falls back to Neumann.
    let corner = [Source::Vertex(0)];
    let dirichlet = HeatOptions {
        t_coef: 1.0,
        boundary: Boundary::Dirichlet,
    };
    assert!(matches!(
        heat_distance(&mesh, &corner, &dirichlet),
        Err(HeatError::SourceOnDirichletBoundary {
            index: 0,
            vertex: 0
        })
    ));
    let avg = heat_distance(&mesh, &corner, &HeatOptions::default()).expect("solve");
    let neu = heat_distance(
        &mesh,
        &corner,
        &HeatOptions {
            t_coef: 1.0,
            boundary: Boundary::Neumann,
        },
    )
    .expect("solve");
    assert_eq!(avg, neu);
}

#[test]
fn components_without_a_source_are_infinitely_far() {
    let a = icosphere(2, 1.0);
    let mut mesh = a.clone();
    let off = a.positions.len() as u32;
    mesh.positions
        .extend(a.positions.iter().map(|p| [p[0] + 5.0, p[1], p[2]]));
    mesh.triangles
        .extend(a.triangles.iter().map(|t| t.map(|v| v + off)));
    // And one vertex in no triangle.
    mesh.positions.push([9.0, 9.0, 9.0]);
    let isolated = mesh.positions.len() as u32 - 1;
    let solver = HeatSolver::new(&mesh, &HeatOptions::default()).expect("factor");
    assert_eq!(solver.n_components(), 3);
    let d = solver.distance(&[Source::Vertex(0)]).expect("solve");
    assert!(d[..off as usize].iter().all(|x| x.is_finite()));
    assert!(d[off as usize..].iter().all(|x| *x == f64::INFINITY));
    // The same field on the first sphere as when it is alone.
    let alone = heat_distance(&a, &[Source::Vertex(0)], &HeatOptions::default()).expect("solve");
    let diff = alone
        .iter()
        .zip(&d)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(diff < 1e-6, "{diff}");
    // A source on each sphere: both finite; the isolated vertex is its own source.
    let d = solver
        .distance(&[
            Source::Vertex(0),
            Source::Vertex(off),
            Source::Vertex(isolated),
        ])
        .expect("solve");
    assert!(d.iter().all(|x| x.is_finite()));
    assert_eq!(d[isolated as usize], 0.0);
}

#[test]
fn bad_input_is_rejected_with_the_culprit() {
    let opts = HeatOptions::default();
    let empty = IndexedMesh::default();
    assert_eq!(
        heat_distance(&empty, &[Source::Vertex(0)], &opts),
        Err(HeatError::EmptyMesh)
    );
    let mesh = icosphere(1, 1.0);
    let n = mesh.positions.len();
    let solver = HeatSolver::new(&mesh, &opts).expect("factor");
    assert_eq!(solver.distance(&[]), Err(HeatError::NoSources));
    assert_eq!(
        solver.distance(&[Source::Vertex(0), Source::Vertex(n as u32)]),
        Err(HeatError::VertexOutOfRange {
            index: 1,
            vertex: n as u32,
            n_vertices: n
        })
    );
    assert!(matches!(
        solver.distance(&[Source::Point {
            triangle: 80,
            barycentric: [1.0, 0.0, 0.0]
        }]),
        Err(HeatError::TriangleOutOfRange {
            index: 0,
            triangle: 80,
            n_triangles: 80
        })
    ));
    for bary in [[0.5, 0.6, 0.0], [1.5, -0.5, 0.0], [f64::NAN, 0.5, 0.5]] {
        assert!(matches!(
            solver.distance(&[Source::Point {
                triangle: 0,
                barycentric: bary
            }]),
            Err(HeatError::BadBarycentric { index: 0, .. })
        ));
    }
    for t_coef in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e-300, 1e20, 1e300] {
        assert!(matches!(
            HeatSolver::new(&mesh, &HeatOptions { t_coef, ..opts }),
            Err(HeatError::InvalidTimeCoefficient { .. })
        ));
    }
    let mut degenerate = mesh.clone();
    degenerate.positions[degenerate.triangles[7][0] as usize] =
        degenerate.positions[degenerate.triangles[7][1] as usize];
    assert!(matches!(
        HeatSolver::new(&degenerate, &opts),
        Err(HeatError::DegenerateTriangle { .. })
    ));
    let mut repeated = mesh.clone();
    repeated.triangles[3] = [1, 1, 2];
    assert!(matches!(
        HeatSolver::new(&repeated, &opts),
        Err(HeatError::DegenerateTriangle { triangle: 3, .. })
    ));
    let mut bad_index = mesh.clone();
    bad_index.triangles[4][2] = 1000;
    assert!(matches!(
        HeatSolver::new(&bad_index, &opts),
        Err(HeatError::Input(IndexError::OutOfRange { row: 4, .. }))
    ));
    let mut nan = mesh.clone();
    nan.positions[2][1] = f64::NAN;
    assert!(matches!(
        HeatSolver::new(&nan, &opts),
        Err(HeatError::Input(IndexError::NonFinite { row: 2, .. }))
    ));
}

#[test]
fn heat_that_underflows_far_away_still_gives_the_distance() {
    // 600 cells long, t = 0.01 h^2: the heat underflows a few hundred edges from the source
    // (exp(-d/sqrt(t))), and the longer time steps take over there.
    let mesh = strip(600, 2);
    let opts = HeatOptions {
        t_coef: 0.01,
        boundary: Boundary::Neumann,
    };
    let d = heat_distance(&mesh, &[Source::Vertex(0)], &opts).expect("solve");
    let far = d[600];
    for x in [10usize, 50, 100, 150, 200, 300, 400, 500, 600] {
        println!("x = {x}: {:.3}", d[x]);
    }
    // t this small resolves the source poorly (d(10) is about 7.4), but the distance must keep
    // growing at unit rate where the first heat solve has underflowed (beyond x = 170, found
    // by printing u) instead of going flat.
    for (a, b) in [(100usize, 200usize), (200, 400), (400, 600)] {
        let slope = (d[b] - d[a]) / (b - a) as f64;
        println!("slope {a}..{b}: {slope:.4}");
        assert!((slope - 1.0).abs() < 0.02, "{a}..{b}: {slope}");
    }
    assert!((far - 600.0).abs() < 0.03 * 600.0, "{far}");
}

/// 1.3M faces: run with `cargo test --release -p delmesh --test heat_accuracy -- --ignored
/// --nocapture`.
#[test]
#[ignore = "scale check, seconds in release"]
fn scale_icosphere_8() {
    let mesh = icosphere(8, 1.0);
    let t0 = std::time::Instant::now();
    let solver = HeatSolver::new(&mesh, &HeatOptions::default()).expect("factor");
    let t1 = t0.elapsed();
    println!("{:?}", solver.timings());
    let d = solver.distance(&[Source::Vertex(0)]).expect("solve");
    let t2 = t0.elapsed() - t1;
    let d2 = solver.distance(&[Source::Vertex(3)]).expect("solve");
    let t3 = t0.elapsed() - t1 - t2;
    let e = mean_relative_error(&d, &exact_from(&mesh, 0, 1.0));
    let e2 = mean_relative_error(&d2, &exact_from(&mesh, 3, 1.0));
    println!(
        "icosphere 8: {} faces, {} vertices: factor {:.2?}, solve {:.2?}, second solve {:.2?}, \
         mean relative error {e:.5} / {e2:.5}",
        mesh.triangles.len(),
        mesh.positions.len(),
        t1,
        t2,
        t3
    );
    assert!(e < 0.01 && e2 < 0.01, "{e} {e2}");
}

#[test]
fn symmetric_vertices_get_equal_distances_on_a_tetrahedron() {
    // The face opposite the source has equal heat at its corners: its gradient is rounding
    // only, and must carry no direction (it used to be scaled to unit length: 0.43/1.05/0.64).
    let tet = IndexedMesh {
        positions: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    };
    for boundary in [Boundary::Neumann, Boundary::Dirichlet, Boundary::Average] {
        let opts = HeatOptions {
            boundary,
            ..HeatOptions::default()
        };
        let d = heat_distance(&tet, &[Source::Vertex(0)], &opts).expect("solve");
        assert_eq!(d[0], 0.0);
        for v in 2..4 {
            assert!((d[v] - d[1]).abs() <= 1e-12 * d[1], "{boundary:?}: {d:?}");
        }
        assert!(d[1] > 0.5 && d[1] <= 1.0 + 1e-12, "{boundary:?}: {d:?}");
    }
}

//! The heat method and the renderer on the library's own generators: the icosphere (Delaunay)
//! against its perturbed copy (many NLD edges, the paper's "poor" input).

use delmesh::generate::{icosphere, perturb};
use delmesh::heat::{cotan_laplacian, HeatOptions, HeatSolver, Source};
use delmesh::render::{render, RenderOptions, NLD_RED};
use delmesh::IndexedMesh;

fn mean_relative_error_from(mesh: &IndexedMesh, d: &[f64], src: usize) -> f64 {
    let q = mesh.positions[src];
    let (mut s, mut n) = (0.0, 0usize);
    for (p, x) in mesh.positions.iter().zip(d) {
        // The perturbed vertices stay on their tangent planes, close to the unit sphere: use
        // the angle between the directions.
        let (lp, lq) = (
            (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt(),
            (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt(),
        );
        let c = (p[0] * q[0] + p[1] * q[1] + p[2] * q[2]) / (lp * lq);
        let exact = c.clamp(-1.0, 1.0).acos();
        if exact > 1e-9 {
            s += (x - exact).abs() / exact;
            n += 1;
        }
    }
    s / n.max(1) as f64
}

#[test]
fn generated_icosphere_is_accurate_and_its_perturbed_copy_has_negative_weights() {
    let sphere = icosphere(4);
    let noisy = perturb(&sphere, 0.3, 7);
    let lap = cotan_laplacian(&sphere).expect("valid");
    let lap_noisy = cotan_laplacian(&noisy).expect("valid");
    println!(
        "negative cotan weights: icosphere {} / {} edges, perturbed {} / {}",
        lap.negative_weights, lap.n_edges, lap_noisy.negative_weights, lap_noisy.n_edges
    );
    assert_eq!(lap.negative_weights, 0);
    assert!(lap_noisy.negative_weights > 0);
    let mut errors = Vec::new();
    for mesh in [&sphere, &noisy] {
        let solver = HeatSolver::new(mesh, &HeatOptions::default()).expect("factor");
        let d = solver.distance(&[Source::Vertex(0)]).expect("solve");
        errors.push(mean_relative_error_from(mesh, &d, 0));
    }
    println!(
        "mean relative error: icosphere {:.5}, perturbed {:.5}",
        errors[0], errors[1]
    );
    assert!(errors[0] < 0.02, "{errors:?}");
    assert!(errors[1] < 0.1, "{errors:?}");
}

#[test]
fn perturbed_sphere_shows_red_and_the_clean_one_does_not() {
    let sphere = icosphere(3);
    let noisy = perturb(&sphere, 0.3, 7);
    let opts = RenderOptions {
        size: (256, 256),
        highlight_nld: true,
        ..RenderOptions::default()
    };
    let red = |m: &IndexedMesh| {
        render(m, &opts)
            .expect("render")
            .pixels()
            .filter(|&p| p == NLD_RED)
            .count()
    };
    assert_eq!(red(&sphere), 0);
    // The renderer and delmesh::metrics agree on which mesh has NLD edges.
    assert_eq!(delmesh::metrics::compute(&sphere).nld_edges, 0);
    assert!(delmesh::metrics::compute(&noisy).nld_edges > 0);
    let r = red(&noisy);
    println!("{r} red pixels on the perturbed icosphere");
    assert!(r > 0);
}

/// A fuzz sweep's 10-vertex mesh (two near-coincident vertex triples, so slivers with negative
/// cotan weights): `M + tL` is not positive definite. The error says what in the mesh causes
/// it and what removes it, not only the factorization's pivot.
#[test]
fn an_indefinite_heat_matrix_names_the_negative_weights() {
    let mesh = IndexedMesh::new(
        vec![
            [-0.7741264563979577, 0.5422622761724578, 0.3319798093955039],
            [-0.5304112154929453, 0.3475300646294464, -0.7755111457350038],
            [
                0.8789123310694746,
                0.009859545678049631,
                -0.4800030077884971,
            ],
            [-0.7741264561542425, 0.5422622759777256, 0.331979808288013],
            [
                -0.5304112157366606,
                0.34753006482417864,
                -0.7755111446275128,
            ],
            [0.8789123296601511, 0.00985954601572015, -0.4800030080840052],
            [-0.5304112140836218, 0.3475300642917759, -0.7755111454394956],
            [0.4653825843577414, -0.27507770072282, 0.8433753904654946],
            [-0.5304112154929453, 0.3475300646294464, -0.7755111457350038],
            [
                0.8789123310694746,
                0.009859545678049631,
                -0.4800030077884971,
            ],
        ],
        vec![
            [1, 0, 4],
            [0, 3, 4],
            [2, 3, 5],
            [5, 3, 1],
            [3, 2, 4],
            [4, 2, 5],
            [4, 5, 1],
            [8, 6, 9],
            [6, 7, 9],
            [6, 8, 7],
        ],
    )
    .expect("valid arrays");
    let negative = cotan_laplacian(&mesh).expect("assembles").negative_weights;
    assert!(negative > 0);
    let err = match HeatSolver::new(&mesh, &HeatOptions::default()) {
        Ok(_) => panic!("factored an indefinite matrix"),
        Err(e) => e.to_string(),
    };
    assert!(err.contains("Cholesky factorization"), "{err}");
    assert!(
        err.contains(&format!("{negative} edges with negative cotan weights")),
        "{err}"
    );
    assert!(err.contains("construct"), "{err}");
}

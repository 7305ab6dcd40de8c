//! Timings of `compute` and `compare` on one-million-face meshes. Ignored by default; run with
//! `cargo test --release -p delmesh --test metrics_timing -- --ignored --nocapture`.
//! Nothing here asserts a time: it prints them, and checks the counts are right.

mod metrics_fixtures;

use delmesh::metrics::{compare, compare_with_metrics, compute, CompareOptions, SurfaceDistance};
use metrics_fixtures::*;
use std::time::Instant;

#[test]
#[ignore = "timing run on 1M faces; use --release --ignored --nocapture"]
fn time_compute_and_compare_on_a_million_faces() {
    let t = Instant::now();
    let a = torus(1000, 500, 3.0, 1.0);
    let b = jitter(&torus(1000, 500, 3.0, 1.0), 1e-3);
    eprintln!(
        "made two tori of {} faces in {:?}",
        a.triangles.len(),
        t.elapsed()
    );

    for round in 0..2 {
        let t = Instant::now();
        let m = compute(&a);
        eprintln!("compute #{round}: {:?}", t.elapsed());
        assert_eq!(
            (m.euler_characteristic, m.genus, m.faces),
            (0, Some(1), 1_000_000)
        );
        assert!(m.closed && m.manifold);
    }

    let t = Instant::now();
    let surface = SurfaceDistance::new(&b);
    eprintln!("SurfaceDistance::new: {:?}", t.elapsed());
    assert_eq!(surface.len(), 1_000_000);

    for samples in [0, 200_000] {
        let opts = CompareOptions {
            samples,
            ..CompareOptions::default()
        };
        let t = Instant::now();
        let c = compare(&b, &a, &opts);
        eprintln!(
            "compare (samples {} per surface + vertices): {:?}; hausdorff_rel {:.3e}, mean_distance_rel {:.3e}",
            c.samples_per_surface,
            t.elapsed(),
            c.hausdorff_rel,
            c.mean_distance_rel
        );
        // Vertices moved by at most sqrt(3) 1e-3.
        assert!(c.hausdorff > 0.0 && c.hausdorff <= 3f64.sqrt() * 1e-3 + 1e-12);
    }
    let (ma, mb) = (compute(&a), compute(&b));
    let t = Instant::now();
    let c = compare_with_metrics(&b, &mb, &a, &ma, &CompareOptions::default());
    eprintln!(
        "compare_with_metrics (samples {}): {:?}",
        c.samples_per_surface,
        t.elapsed()
    );
}

#[test]
#[ignore = "timing run; use --release --ignored --nocapture"]
fn time_single_thread_queries() {
    use delmesh::geom::DVec3;
    use delmesh::metrics::QueryHint;
    let a = torus(1000, 500, 3.0, 1.0);
    let b = jitter(&torus(1000, 500, 3.0, 1.0), 1e-3);
    let surface = SurfaceDistance::new(&a);
    let pts: Vec<DVec3> = b.positions.iter().map(|&p| DVec3::from_array(p)).collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    pool.install(|| {
        let t = Instant::now();
        let s: f64 = pts.iter().map(|&p| surface.distance(p)).sum();
        let e = t.elapsed();
        eprintln!(
            "{} vertex queries, no hint: {:?} ({:.0} ns each), sum {s:.6}",
            pts.len(),
            e,
            e.as_nanos() as f64 / pts.len() as f64
        );
        let t = Instant::now();
        let mut hint = QueryHint::default();
        let s: f64 = pts
            .iter()
            .map(|&p| surface.distance_with_hint(p, &mut hint))
            .sum();
        let e = t.elapsed();
        eprintln!(
            "{} vertex queries, hint: {:?} ({:.0} ns each), sum {s:.6}",
            pts.len(),
            e,
            e.as_nanos() as f64 / pts.len() as f64
        );
        let t = Instant::now();
        let c = compare(
            &b,
            &a,
            &CompareOptions {
                samples: 500_000,
                seed: 1,
            },
        );
        eprintln!(
            "compare, 1 thread, 500k samples: {:?} ({})",
            t.elapsed(),
            c.hausdorff
        );
        let t = Instant::now();
        let m = compute(&a);
        eprintln!("compute, 1 thread: {:?} ({})", t.elapsed(), m.edges);
    });
}

/// The scenario parry3d-f64 0.31 was timed on before choosing a hand-written hierarchy (see
/// `metrics/distance.rs`): a 708 x 708 height field, one million points 0.001 above it.
#[test]
#[ignore = "timing run; use --release --ignored --nocapture"]
fn time_height_field_queries() {
    use delmesh::geom::DVec3;
    use rayon::prelude::*;
    let n = 708usize;
    let mut positions = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            let (x, y) = (i as f64 / n as f64, j as f64 / n as f64);
            positions.push([x, y, 0.1 * (7.0 * x).sin() * (5.0 * y).cos()]);
        }
    }
    let id = |i: usize, j: usize| (i * (n + 1) + j) as u32;
    let mut triangles = Vec::new();
    for i in 0..n {
        for j in 0..n {
            triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    let m = mesh(positions, triangles);
    let t = Instant::now();
    let s = SurfaceDistance::new(&m);
    eprintln!("{} faces: build {:?}", m.triangles.len(), t.elapsed());
    let q: Vec<DVec3> = (0..1_000_000usize)
        .map(|k| {
            let (x, y) = ((k as f64 * 0.618034) % 1.0, (k as f64 * 0.7548777) % 1.0);
            DVec3::new(x, y, 0.1 * (7.0 * x).sin() * (5.0 * y).cos() + 0.001)
        })
        .collect();
    let t = Instant::now();
    let sum: f64 = q.par_iter().map(|&p| s.distance(p)).sum();
    eprintln!("1M queries {:?} sum {sum}", t.elapsed());
}

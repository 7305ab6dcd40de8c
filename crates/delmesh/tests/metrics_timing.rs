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

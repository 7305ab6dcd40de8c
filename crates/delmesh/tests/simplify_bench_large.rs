//! Not a test: the large-mesh speed benchmark of `bench/simplify/run.sh`. `#[ignore]`d; run with
//! `cargo test --release -p delmesh --test simplify_bench_large -- --ignored --nocapture`.
//! Generates a perturbed icosphere of about `DELMESH_BENCH_FACES` faces (default 1,000,000),
//! simplifies it to `DELMESH_BENCH_RATIO` (default 0.1) of its vertices and prints one
//! `LARGE {json}` line per mode (faces, times, faces/s, report). `DELMESH_BENCH_MODES` chooses
//! the modes: `eager` (the default options), `lazy` (`lazy_rekey`) or `both` (the default).
//! With `DELMESH_BENCH_OUT=dir` it writes the input as `dir/large.off` so that the QEM tools run
//! on the same mesh.
//!
//! `bench_growth` (run it alone: `... --test simplify_bench_large bench_growth -- --ignored
//! --nocapture`) times the default options on generated spheres of `DELMESH_BENCH_GROWTH`
//! faces (default `100000,1000000,2000000`) to 10% and prints one `GROWTH {json}` line per size,
//! with `ns_per_nlog2n` = `time_ms` in ns / (n log2 n), n the input faces (flat when the run
//! grows like n log n), and the fit's and the loop's share; with `DELMESH_BENCH_OUT=dir` each
//! input is written as `dir/growth_<faces_in>.off` for the fast-simplification baseline.
//!
//! `bench_cad` (`... bench_cad -- --ignored --nocapture`) simplifies the CAD-like generators
//! (`cad-box-with-hole`, `cad-cylinder`: fans of thousands of slivers, coplanar faces, sharp
//! edges) of `DELMESH_BENCH_CAD_FACES` faces (default 1,000,000) to 10% with the default options
//! and prints one `CAD {json}` line each, with the phases' times and the measured result; with
//! `DELMESH_BENCH_OUT=dir` each input is written as `dir/cad_<kind>.off`.

use delmesh::generate::{generate, GenerateOptions, Kind};
use delmesh::mesh::Mesh;
use delmesh::simplify::{simplify, SimplifyOptions, Target};
use std::time::Instant;

mod simplify_fixtures;
use simplify_fixtures::write_off;

/// The benchmark input: a generated perturbed icosphere of about `faces` faces.
fn perturbed_icosphere(faces: usize) -> delmesh::IndexedMesh {
    generate(
        Kind::PerturbedIcosphere,
        &GenerateOptions {
            faces,
            ..Default::default()
        },
    )
}

/// `input` simplified to 10% of its vertices with the default options (no trace).
fn to_a_tenth(input: &delmesh::IndexedMesh) -> (Mesh, delmesh::simplify::SimplifyReport) {
    let mut mesh = Mesh::from_indexed(input).expect("generated mesh builds");
    let opts = SimplifyOptions {
        target: Target::Ratio(0.1),
        trace_every: 0,
        ..Default::default()
    };
    let r = simplify(&mut mesh, &opts).expect("simplify runs");
    (mesh, r)
}

/// The environment variable `name` parsed, or `default` when unset or unparsable.
fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

#[test]
#[ignore = "benchmark driver"]
fn bench_large() {
    let faces: usize = env_or("DELMESH_BENCH_FACES", 1_000_000);
    let ratio: f64 = env_or("DELMESH_BENCH_RATIO", 0.1);
    let input = perturbed_icosphere(faces);
    if let Ok(d) = std::env::var("DELMESH_BENCH_OUT") {
        write_off(&input, &format!("{d}/large.off"));
    }
    // (lazy_rekey, pieces): the default, lazy re-keying, and the serial loop (no pieces) for
    // the pieces' gain in the same run.
    let modes: &[(bool, bool)] = match std::env::var("DELMESH_BENCH_MODES").as_deref() {
        Ok("eager") => &[(false, true)],
        Ok("lazy") => &[(true, true)],
        Ok("serial") => &[(false, false)],
        _ => &[(false, true), (true, true), (false, false)],
    };
    for &(lazy_rekey, pieces) in modes {
        let t0 = Instant::now();
        let mut mesh = Mesh::from_indexed(&input).expect("generated mesh builds");
        let build_ms = t0.elapsed().as_secs_f64() * 1e3;
        let opts = SimplifyOptions {
            target: Target::Ratio(ratio),
            trace_every: 0,
            lazy_rekey,
            // DELMESH_BENCH_NO_FIT=1: without the vertex fitting.
            fit_vertices: std::env::var("DELMESH_BENCH_NO_FIT").is_err(),
            split_piece_vertices: if pieces {
                SimplifyOptions::default().split_piece_vertices
            } else {
                0
            },
            ..Default::default()
        };
        let r = simplify(&mut mesh, &opts).expect("simplify runs");
        let faces_in = input.triangles.len();
        let mut json = serde_json::to_value(&r).unwrap_or_default();
        if let Some(o) = json.as_object_mut() {
            o.remove("trace");
            o.insert("faces_in".into(), faces_in.into());
            o.insert("faces_out".into(), mesh.n_faces().into());
            o.insert("ratio".into(), ratio.into());
            o.insert("lazy_rekey".into(), lazy_rekey.into());
            o.insert("build_ms".into(), build_ms.into());
            o.insert(
                "faces_per_s".into(),
                ((faces_in - mesh.n_faces()) as f64 / (r.time_ms / 1e3)).into(),
            );
            o.insert("valid".into(), mesh.validate().is_ok().into());
        }
        println!("LARGE {json}");
        assert!(mesh.validate().is_ok());
        assert!(r.reached && r.nld_after == 0, "{}", r.summary());
    }
}

#[test]
#[ignore = "benchmark driver"]
fn bench_growth() {
    let sizes: Vec<usize> = std::env::var("DELMESH_BENCH_GROWTH")
        .unwrap_or_else(|_| "100000,1000000,2000000".to_string())
        .split(',')
        .filter_map(|x| x.trim().parse().ok())
        .collect();
    for faces in sizes {
        let input = perturbed_icosphere(faces);
        if let Ok(d) = std::env::var("DELMESH_BENCH_OUT") {
            // Named by the faces the generator made (the JSON's `faces_in`).
            write_off(&input, &format!("{d}/growth_{}.off", input.triangles.len()));
        }
        let (mesh, r) = to_a_tenth(&input);
        let n = input.triangles.len() as f64;
        let per = |ms: f64| ms * 1e6 / (n * n.log2());
        let json = serde_json::json!({
            "faces_in": input.triangles.len(),
            "faces_out": mesh.n_faces(),
            "vertices_out": mesh.n_vertices(),
            "time_ms": r.time_ms,
            "fit_ms": r.fit_ms,
            "measure_ms": r.measure_ms,
            "ns_per_nlog2n": per(r.time_ms),
            "ns_per_nlog2n_without_fit": per(r.time_ms - r.fit_ms),
            "hausdorff_rel": r.hausdorff_rel,
            "nld_after": r.nld_after,
        });
        println!("GROWTH {json}");
        assert!(r.reached && r.nld_after == 0, "{}", r.summary());
    }
}

#[test]
#[ignore = "benchmark driver"]
fn bench_cad() {
    let faces: usize = env_or("DELMESH_BENCH_CAD_FACES", 1_000_000);
    for (name, kind) in [
        ("cad-box-with-hole", Kind::CadBoxWithHole),
        ("cad-cylinder", Kind::CadCylinder),
    ] {
        let input = generate(
            kind,
            &GenerateOptions {
                faces,
                ..Default::default()
            },
        );
        if let Ok(d) = std::env::var("DELMESH_BENCH_OUT") {
            write_off(&input, &format!("{d}/cad_{name}.off"));
        }
        let (mesh, r) = to_a_tenth(&input);
        let json = serde_json::json!({
            "kind": name,
            "faces_in": input.triangles.len(),
            "faces_out": mesh.n_faces(),
            "vertices_out": mesh.n_vertices(),
            "time_ms": r.time_ms,
            "loop_ms": r.loop_ms,
            "pieces_ms": r.pieces_ms,
            "relax_ms": r.relax_ms,
            "fit_ms": r.fit_ms,
            "exchange_ms": r.exchange_ms,
            "measure_ms": r.measure_ms,
            "hausdorff_rel": r.hausdorff_rel,
            "nld_before": r.nld_before,
            "nld_after": r.nld_after,
            "min_angle_before_deg": r.min_angle_before_deg,
            "min_angle_after_deg": r.min_angle_after_deg,
            "valid": mesh.validate().is_ok(),
        });
        println!("CAD {json}");
        assert!(mesh.validate().is_ok());
        assert!(r.reached && r.nld_after == 0, "{name}: {}", r.summary());
    }
}

//! Not a test: the benchmark driver of `bench/simplify/run.sh`. `#[ignore]`d; run with
//! `cargo test --release -p delmesh --test simplify_bench_rows -- --ignored --nocapture`.
//! Prints one `ROW {json}` line per (mesh, ratio) with the simplification report; set
//! `DELMESH_BENCH_MESHES=a.off,b.obj` to choose the meshes, `DELMESH_BENCH_OUT=dir` to write
//! the outputs as OFF for the external comparison, `DELMESH_BENCH_NO_FIT=1` to run without the
//! vertex fitting (`fit_vertices = false`), `DELMESH_BENCH_NO_EXCHANGE=1` to run without the vertex
//! exchange (`exchange_vertices = false`), `DELMESH_BENCH_NO_POLISH=1` to run without the peak
//! polish (`polish_peaks = false`), `DELMESH_BENCH_MIN_ANGLE=deg` to set the triangle
//! quality floor (`min_angle_deg`; 0 turns it off).

mod simplify_fixtures;
use delmesh::simplify::{simplify, SimplifyOptions, Target};
use simplify_fixtures::*;

#[test]
#[ignore = "benchmark driver"]
fn bench_rows() {
    let Some(dir) = shared_meshes() else {
        return;
    };
    let list = std::env::var("DELMESH_BENCH_MESHES").unwrap_or_else(|_| {
        "bumpy.off,elephant.obj,fertility.off,bunny.off,fandisk.off".to_string()
    });
    let ratios: Vec<f64> = std::env::var("DELMESH_BENCH_RATIOS")
        .ok()
        .map(|s| s.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_else(|| vec![0.5, 0.2]);
    let feature = std::env::var("DELMESH_BENCH_FEATURE")
        .ok()
        .and_then(|s| s.parse::<f64>().ok());
    let out_dir = std::env::var("DELMESH_BENCH_OUT").ok();
    let fit_vertices = std::env::var("DELMESH_BENCH_NO_FIT").is_err();
    let exchange_vertices = std::env::var("DELMESH_BENCH_NO_EXCHANGE").is_err();
    let polish_peaks = std::env::var("DELMESH_BENCH_NO_POLISH").is_err();
    let min_angle_deg = std::env::var("DELMESH_BENCH_MIN_ANGLE")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .unwrap_or(SimplifyOptions::default().min_angle_deg);
    for name in list.split(',') {
        let path = dir.join(name);
        if !path.exists() {
            eprintln!("SKIP: {} absent", path.display());
            continue;
        }
        let input = read_shared(&path);
        for &ratio in &ratios {
            let mut mesh = build(&input);
            let opts = SimplifyOptions {
                target: Target::Ratio(ratio),
                feature_angle_deg: feature,
                trace_every: 0,
                fit_vertices,
                exchange_vertices,
                polish_peaks,
                min_angle_deg,
                ..Default::default()
            };
            match simplify(&mut mesh, &opts) {
                Ok(r) => {
                    let valid = mesh.validate().is_ok();
                    let mut json = serde_json::to_value(&r).unwrap_or_default();
                    if let Some(o) = json.as_object_mut() {
                        o.remove("trace");
                        o.insert("mesh".into(), name.into());
                        o.insert("ratio".into(), ratio.into());
                        o.insert("valid".into(), valid.into());
                        o.insert("nld_recount".into(), nld(&mesh).into());
                    }
                    println!("ROW {json}");
                    if let Some(d) = &out_dir {
                        write_off(&mesh.to_indexed(), &format!("{d}/{name}.{ratio}.off"));
                    }
                }
                Err(e) => {
                    println!("ROW {{\"mesh\":\"{name}\",\"ratio\":{ratio},\"error\":\"{e}\"}}")
                }
            }
        }
    }
}

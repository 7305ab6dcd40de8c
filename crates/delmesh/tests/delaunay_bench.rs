//! The construction benchmark (`bench/construct/run.sh` runs it in release): every shared mesh
//! and generated perturbed spheres, one Markdown table row each. `#[ignore]`d: not part of the
//! quick suite.
//!
//! Environment: `DELMESH_BENCH_SIZES` (comma-separated face counts of the generated spheres,
//! default `100000,1000000,2000000`), `DELMESH_BENCH_OUT` (a file to append the rows to),
//! `DELMESH_BENCH_FLIP` (`0` turns coplanar flips off), `DELMESH_BENCH_DELTA` (an absolute
//! delta; `0` turns collapses off), `DELMESH_BENCH_SHARED` (`0` skips the shared meshes),
//! `DELMESH_BENCH_COPLANAR` (the coplanar-flip tolerance in radians), `DELMESH_BENCH_KINDS`
//! (comma-separated generator kinds, default `perturbed-icosphere`), `DELMESH_BENCH_SHELLS`
//! (`1` sets `always_shells`), `DELMESH_BENCH_SLIVERS` (`0` turns the sliver pass off).

mod nld_support;
use nld_support::count_nld;

mod shared_support;
use shared_support::{mesh_names, meshes_dir};

use delmesh::delaunay::{construct, ConstructOptions, ConstructReport, Delta};
use delmesh::mesh::Mesh;
use delmesh::IndexedMesh;
use std::io::Write;

/// The input as the CLI would read it, or `None` (with a SKIP line) when it does not read.
fn load(path: &std::path::Path) -> Option<IndexedMesh> {
    match delmesh::read_mesh(path, &delmesh::soup::RepairOptions::default()) {
        Ok((m, _)) => Some(m),
        Err(e) => {
            eprintln!("SKIP {}: {e}", path.display());
            None
        }
    }
}

/// Liu et al. 2015's splitting, as quoted in the issue: (vertices out, NLD left).
fn liu(name: &str) -> &'static str {
    match name {
        "bumpy.off" => "1250",
        "elephant.obj" => "7396",
        "fertility.off" => "7507",
        "bunny.off" => "5298",
        "fandisk.off" => "7306",
        "camelhead.off" => "42348",
        "cross.stl" => "12541",
        "rounded_cube.stl" => "31833 (199 NLD left)",
        _ => "",
    }
}

fn row(name: &str, r: &ConstructReport, nld_check: usize) -> String {
    let fps = r.faces_in as f64 / (r.time_ms / 1e3).max(1e-9);
    format!(
        "| {name} | {} | {} | {} | {} | {} ({}) | {} | {} / {} | {:.2} / {:.2} | {:.3} / {:.3} | {} | {:.1} | {:.2e} | {:.1} | {} |",
        r.vertices_in,
        r.vertices_out,
        liu(name),
        r.insertions,
        r.collapses,
        r.sliver_collapses,
        r.flips,
        r.nld_before,
        nld_check,
        r.min_angle_before_deg,
        r.min_angle_after_deg,
        100.0 * r.frac_below_5_before,
        100.0 * r.frac_below_5_after,
        r.hausdorff_rel.map_or("-".into(), |h| format!("{:.5}%", 100.0 * h)),
        r.time_ms,
        fps,
        r.max_angle_sum_after_deg,
        r.stopped_short.as_deref().unwrap_or(""),
    )
}

const HEADER: &str = "| mesh | V in | V out | Liu 2015 V out | insertions | collapses (sliver pass) | flips | NLD in / out | min angle in / out (deg) | % tris < 5 deg in / out | Hausdorff (% diag) | time (ms) | faces/s | max angle sum (deg) | stopped short |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|";

fn run_one(name: &str, input: &IndexedMesh, opts: &ConstructOptions, out: &mut Vec<String>) {
    let mut mesh = match Mesh::from_indexed(input) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("SKIP {name}: {e}");
            return;
        }
    };
    match construct(&mut mesh, opts) {
        Ok(r) => {
            let arrays = mesh.to_indexed();
            let nld = count_nld(&arrays);
            assert_eq!(nld, delmesh::metrics::compute(&arrays).nld_edges, "{name}");
            let line = row(name, &r, nld);
            println!("{line}");
            eprintln!("{name}: {}", r.summary());
            out.push(line);
        }
        Err(e) => eprintln!("FAIL {name}: {e}"),
    }
}

#[test]
#[ignore = "benchmark: run by bench/construct/run.sh in release"]
fn construct_benchmark() {
    let flip = std::env::var("DELMESH_BENCH_FLIP").map_or(true, |v| v != "0");
    let delta = std::env::var("DELMESH_BENCH_DELTA")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .map_or(Delta::Default, Delta::Absolute);
    let coplanar_tolerance = std::env::var("DELMESH_BENCH_COPLANAR")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or(ConstructOptions::default().coplanar_tolerance);
    let opts = ConstructOptions {
        check_invariants: false,
        flip_coplanar: flip,
        coplanar_tolerance,
        delta,
        always_shells: std::env::var("DELMESH_BENCH_SHELLS").is_ok_and(|v| v == "1"),
        collapse_slivers: std::env::var("DELMESH_BENCH_SLIVERS").map_or(true, |v| v != "0"),
        ..Default::default()
    };
    let mut rows = vec![HEADER.to_string()];
    println!("{HEADER}");
    let shared = std::env::var("DELMESH_BENCH_SHARED").map_or(true, |v| v != "0");
    if let Some(dir) = shared.then(meshes_dir).flatten() {
        for name in mesh_names(&dir) {
            if let Some(m) = load(&dir.join(&name)) {
                run_one(&name, &m, &opts, &mut rows);
            }
        }
    }
    let sizes =
        std::env::var("DELMESH_BENCH_SIZES").unwrap_or_else(|_| "100000,1000000,2000000".into());
    let kinds =
        std::env::var("DELMESH_BENCH_KINDS").unwrap_or_else(|_| "perturbed-icosphere".into());
    for kind in kinds
        .split(',')
        .filter_map(|k| delmesh::generate::Kind::from_name(k.trim()))
    {
        for faces in sizes
            .split(',')
            .filter_map(|s| s.trim().parse::<usize>().ok())
        {
            let m = delmesh::generate::generate(
                kind,
                &delmesh::generate::GenerateOptions {
                    faces,
                    ..Default::default()
                },
            );
            let name = format!("{} {}k faces", kind.name(), m.triangles.len() / 1000);
            run_one(&name, &m, &opts, &mut rows);
        }
    }
    if let Ok(path) = std::env::var("DELMESH_BENCH_OUT") {
        let written = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .and_then(|mut f| writeln!(f, "{}", rows.join("\n")));
        if let Err(e) = written {
            eprintln!("could not write {path}: {e}");
        }
    }
}

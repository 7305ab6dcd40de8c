//! Not a test: measures the benchmark outputs of `bench/simplify/run.sh` (ours and QEM's) with
//! the same metrics code. `#[ignore]`d; the script runs it with `DELMESH_BENCH_MEASURE=dir`.

mod simplify_fixtures;
use simplify_fixtures::*;

#[test]
#[ignore = "benchmark driver"]
fn bench_measure() {
    let Ok(out) = std::env::var("DELMESH_BENCH_MEASURE") else {
        eprintln!("SKIP: DELMESH_BENCH_MEASURE not set");
        return;
    };
    let Some(dir) = shared_meshes() else {
        return;
    };
    let Ok(entries) = std::fs::read_dir(&out) else {
        eprintln!("SKIP: cannot read {out}");
        return;
    };
    let mut files: Vec<_> = entries.filter_map(|e| e.ok()).map(|e| e.path()).collect();
    files.sort();
    for f in files {
        let Some(fname) = f.file_name().and_then(|n| n.to_str()).map(str::to_string) else {
            continue;
        };
        if !fname.ends_with(".off") {
            continue;
        }
        // <mesh>.<ratio>[.fs|.pml|.pmlq].off
        let stem = fname.trim_end_matches(".off");
        let (stem, tool) = if let Some(s) = stem.strip_suffix(".fs") {
            (s, "fast-simplification")
        } else if let Some(s) = stem.strip_suffix(".pmlq") {
            (s, "pymeshlab-quality")
        } else if let Some(s) = stem.strip_suffix(".pml") {
            (s, "pymeshlab")
        } else {
            (stem, "delmesh")
        };
        let Some(dot) = stem.rfind(".0.") else {
            continue;
        };
        let (mesh, ratio) = (&stem[..dot], &stem[dot + 1..]);
        let input = read_shared(&dir.join(mesh));
        let output = read_shared(&f);
        let m = delmesh::metrics::compute(&output);
        let c = delmesh::metrics::compare(&output, &input, &Default::default());
        let h = delmesh::metrics::certified_hausdorff(&output, &input);
        println!(
            "MEASURE {}",
            serde_json::json!({
                "mesh": mesh, "ratio": ratio.parse::<f64>().unwrap_or(0.0), "tool": tool,
                "vertices": m.vertices, "nld_edges": m.nld_edges, "min_angle_deg": m.min_angle_deg,
                "frac_min_angle_below_15": m.frac_min_angle_below_15,
                "delta_r": c.delta_r.unwrap_or(f64::NAN), "hausdorff_rel": c.hausdorff_rel,
                "mean_distance_rel": c.mean_distance_rel,
                "hausdorff_certified_lower_rel": h.lower_rel,
                "hausdorff_certified_upper_rel": h.upper_rel,
                "hausdorff_certified_converged": h.converged,
            })
        );
    }
}

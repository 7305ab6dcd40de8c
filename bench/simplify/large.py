"""fast-simplification on the generated 1M-face mesh written by simplify_bench_large, at the
face count delmesh reached; appends a JSON line to out/large.jsonl."""
import json, os, sys
from offmesh import read_off, time_fast_simplification

out = sys.argv[1]
rows = [json.loads(l[6:]) for l in open(os.path.join(out, "large_ours.txt")) if l.startswith("LARGE ")]
v, f = read_off(os.path.join(out, "large.off"))
nf = len(f)
with open(os.path.join(out, "large.jsonl"), "w") as fh:
    for r in rows:
        label = " (lazy_rekey)" if r["lazy_rekey"] else (" (serial, no pieces)" if not r.get("pieces") else "")
        fh.write(json.dumps({"tool": "delmesh" + label,
                             "faces_in": r["faces_in"], "faces_out": r["faces_out"],
                             "vertices_out": r["vertices_out"], "time_ms": r["time_ms"],
                             "nld_after": r["nld_after"], "hausdorff_rel": r["hausdorff_rel"]}) + "\n")
    try:
        import fast_simplification as fs
        want = rows[0]["faces_out"] if rows else nf // 10
        dt, vertices_out, faces_out = time_fast_simplification(fs, v, f, want, runs=1)
        fh.write(json.dumps({"tool": "fast-simplification", "faces_in": nf, "faces_out": faces_out,
                             "vertices_out": vertices_out, "time_ms": dt}) + "\n")
    except ImportError:
        print("fast-simplification absent: no large-mesh baseline")

"""fast-simplification on the generated 1M-face mesh written by simplify_bench_large, at the
face count delmesh reached; appends a JSON line to out/large.jsonl."""
import json, os, sys, time
import numpy as np

out = sys.argv[1]
rows = [json.loads(l[6:]) for l in open(os.path.join(out, "large_ours.txt")) if l.startswith("LARGE ")]
toks = open(os.path.join(out, "large.off")).read().split()
nv, nf = int(toks[1]), int(toks[2])
v = np.array(toks[4:4 + 3 * nv], float).reshape(nv, 3)
f = np.array(toks[4 + 3 * nv:4 + 3 * nv + 4 * nf], np.int64).reshape(nf, 4)[:, 1:]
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
        t = time.perf_counter()
        v2, f2 = fs.simplify(v, f, target_reduction=1.0 - want / nf)
        dt = (time.perf_counter() - t) * 1e3
        fh.write(json.dumps({"tool": "fast-simplification", "faces_in": nf, "faces_out": len(f2),
                             "vertices_out": len(v2), "time_ms": dt}) + "\n")
    except ImportError:
        print("fast-simplification absent: no large-mesh baseline")

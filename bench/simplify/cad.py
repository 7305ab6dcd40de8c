"""fast-simplification on the CAD-like meshes written by simplify_bench_large's bench_cad
(out/cad_<kind>.off), each to the face count delmesh reached; writes out/cad.jsonl with both
tools' rows (fast-simplification: its `simplify` call's time, best of two)."""
import json, os, sys, time
import numpy as np

out = sys.argv[1]
rows = [json.loads(l[4:]) for l in open(os.path.join(out, "cad_ours.txt")) if l.startswith("CAD ")]
try:
    import fast_simplification as fs
except ImportError:
    fs = None
    print("fast-simplification absent: CAD rows without a baseline")
with open(os.path.join(out, "cad.jsonl"), "w") as fh:
    for r in rows:
        r["tool"] = "delmesh"
        fh.write(json.dumps(r) + "\n")
        path = os.path.join(out, f"cad_{r['kind']}.off")
        if fs is None or not os.path.exists(path):
            continue
        toks = open(path).read().split()
        nv, nf = int(toks[1]), int(toks[2])
        v = np.array(toks[4:4 + 3 * nv], float).reshape(nv, 3)
        f = np.array(toks[4 + 3 * nv:4 + 3 * nv + 4 * nf], np.int64).reshape(nf, 4)[:, 1:]
        best = None
        for _ in range(2):  # best of two: the machine is shared
            t = time.perf_counter()
            v2, f2 = fs.simplify(v, f, target_reduction=1.0 - r["faces_out"] / nf)
            dt = (time.perf_counter() - t) * 1e3
            best = dt if best is None else min(best, dt)
        fh.write(json.dumps({"tool": "fast-simplification", "kind": r["kind"], "faces_in": nf,
                             "faces_out": len(f2), "time_ms": best}) + "\n")

"""fast-simplification on the generated spheres written by simplify_bench_large's bench_growth
(out/growth_<faces>.off), each to the face count delmesh reached; writes out/growth.jsonl with
both tools' times and ns per (n log2 n)."""
import json, math, os, sys
from offmesh import read_off, time_fast_simplification

out = sys.argv[1]
rows = [json.loads(l[7:]) for l in open(os.path.join(out, "growth_ours.txt")) if l.startswith("GROWTH ")]
try:
    import fast_simplification as fs
except ImportError:
    fs = None
    print("fast-simplification absent: growth rows without a baseline")
with open(os.path.join(out, "growth.jsonl"), "w") as fh:
    for r in rows:
        n = r["faces_in"]
        r["tool"] = "delmesh"
        fh.write(json.dumps(r) + "\n")
        path = os.path.join(out, f"growth_{n}.off")
        if fs is None or not os.path.exists(path):
            continue
        v, f = read_off(path)
        nf = len(f)
        best, _, faces_out = time_fast_simplification(fs, v, f, r["faces_out"], runs=2)
        fh.write(json.dumps({"tool": "fast-simplification", "faces_in": nf, "faces_out": faces_out,
                             "time_ms": best,
                             "ns_per_nlog2n": best * 1e6 / (nf * math.log2(nf))}) + "\n")

"""fast-simplification on the CAD-like meshes written by simplify_bench_large's bench_cad
(out/cad_<kind>.off), each to the face count delmesh reached; writes out/cad.jsonl with both
tools' rows. fast-simplification: one `simplify` call's time, only on meshes of at most
DELMESH_BENCH_CAD_FS_FACES faces (default 100,000): on these meshes it removed no face (20k-face
box: 0.56 s, 100k: 3.6 s), and on the 1M-face box it had not returned after 9 minutes."""
import json, os, sys
from offmesh import read_off, time_fast_simplification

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
        if r["faces_in"] > int(os.environ.get("DELMESH_BENCH_CAD_FS_FACES", "100000")):
            fh.write(json.dumps({"tool": "fast-simplification", "kind": r["kind"],
                                 "faces_in": r["faces_in"], "skipped": True}) + "\n")
            continue
        v, f = read_off(path)
        best, _, faces_out = time_fast_simplification(fs, v, f, r["faces_out"], runs=1)
        fh.write(json.dumps({"tool": "fast-simplification", "kind": r["kind"], "faces_in": len(f),
                             "faces_out": faces_out, "time_ms": best}) + "\n")

"""Formats bench/simplify/results.md from the measured outputs."""
import json, os, sys
out = sys.argv[1]
ours = {(r["mesh"], r["ratio"]): r for r in map(json.loads, open(os.path.join(out, "ours.jsonl"))) if "error" not in r}
meas = [json.loads(l) for l in open(os.path.join(out, "measured.jsonl")) if l.strip()]
times = {}
if os.path.exists(os.path.join(out, "qem_times.jsonl")):
    for t in map(json.loads, open(os.path.join(out, "qem_times.jsonl"))):
        times[(t["mesh"], t["ratio"], t["tool"])] = t["time_ms"]
print("# Simplification benchmark (measured)\n")
print("Command: `bash bench/simplify/run.sh` (release build; QEM tools installed by the script into")
print("`bench/.venv`). Every output is measured by the same code (`delmesh::metrics::compute` and")
print("`compare` against the input): NLD = interior edges with opposite angles > pi + 1e-9,")
print("delta_r = |r - r_in| / r_in (r = area / volume), Hausdorff as % of the input's bbox diagonal.\n")
print("| mesh | ratio | tool | vertices | NLD | min angle (deg) | delta_r | Hausdorff % | time ms |")
print("|---|---|---|---|---|---|---|---|---|")
for m in sorted(meas, key=lambda m: (m["mesh"], -m["ratio"], m["tool"])):
    t = ours[(m["mesh"], m["ratio"])]["time_ms"] if m["tool"] == "delmesh" else times.get((m["mesh"], m["ratio"], m["tool"]))
    ts = f"{t:.0f}" if t is not None else ""
    print(f"| {m['mesh']} | {m['ratio']} | {m['tool']} | {m['vertices']} | {m['nld_edges']} | {m['min_angle_deg']:.2f} | {m['delta_r']:.5f} | {100*m['hausdorff_rel']:.3f} | {ts} |")

lp = os.path.join(out, "large.jsonl")
if os.path.exists(lp):
    print("\n## Speed on a 1M-face mesh\n")
    print("Generated `PerturbedIcosphere` (`delmesh::generate`, about 1M faces, seed 1), simplified to 10%")
    print("of its vertices; time of the simplification call only (delmesh: `report.time_ms`, without")
    print("the final measurements; fast-simplification: its `simplify` call), same run, same machine.\n")
    print("| tool | faces in | faces out | time ms | faces removed / s | NLD after |")
    print("|---|---|---|---|---|---|")
    for r in map(json.loads, open(lp)):
        fps = (r["faces_in"] - r["faces_out"]) / (r["time_ms"] / 1e3)
        print(f"| {r['tool']} | {r['faces_in']} | {r['faces_out']} | {r['time_ms']:.0f} | {fps:.0f} | {r.get('nld_after', '')} |")

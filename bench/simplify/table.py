"""Formats bench/simplify/results.md from the measured outputs."""
import json, os, sys
out = sys.argv[1]
ours = {(r["mesh"], r["ratio"]): r for r in map(json.loads, open(os.path.join(out, "ours.jsonl"))) if "error" not in r}
meas = [json.loads(l) for l in open(os.path.join(out, "measured.jsonl")) if l.strip()]
times = {}
if os.path.exists(os.path.join(out, "qem_times.jsonl")):
    for t in map(json.loads, open(os.path.join(out, "qem_times.jsonl"))):
        times[(t["mesh"], t["ratio"], t["tool"])] = t["time_ms"]
def certified(m):
    """The certified upper bound as a table cell (% of the diagonal), `*` when not converged."""
    if "hausdorff_certified_upper_rel" not in m:
        return ""
    star = "" if m["hausdorff_certified_converged"] else "*"
    return f"{100*m['hausdorff_certified_upper_rel']:.3f}{star}"
print("# Simplification benchmark (measured)\n")
print("Command: `bash bench/simplify/run.sh` (release build; QEM tools installed by the script into")
print("`bench/.venv`). Every output is measured by the same code (`delmesh::metrics::compute` and")
print("`compare` against the input): NLD = interior edges with opposite angles > pi + 1e-9,")
print("delta_r = |r - r_in| / r_in (r = area / volume), Hausdorff (sampled: the largest distance of")
print("the samples of both surfaces, a lower bound) and mean distance (over the same samples) as % of")
print("the input's bbox diagonal; certified Hausdorff = the upper bound of")
print("`delmesh::metrics::certified_hausdorff`, at most 0.1% above the true distance (`*`: a work cap")
print("was reached and the bound is loose; docs/metrics.md); < 15 deg = % of triangles whose smallest")
print("angle is below 15 degrees.\n")
print("| mesh | ratio | tool | vertices | NLD | min angle (deg) | < 15 deg % | delta_r | Hausdorff % (sampled) | certified Hausdorff % | mean distance % | time ms |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for m in sorted(meas, key=lambda m: (m["mesh"], -m["ratio"], m["tool"])):
    t = ours[(m["mesh"], m["ratio"])]["time_ms"] if m["tool"] == "delmesh" else times.get((m["mesh"], m["ratio"], m["tool"]))
    ts = f"{t:.0f}" if t is not None else ""
    print(f"| {m['mesh']} | {m['ratio']} | {m['tool']} | {m['vertices']} | {m['nld_edges']} | {m['min_angle_deg']:.2f} | {100*m['frac_min_angle_below_15']:.1f} | {m['delta_r']:.5f} | {100*m['hausdorff_rel']:.3f} | {certified(m)} | {100*m['mean_distance_rel']:.4f} | {ts} |")

lp = os.path.join(out, "large.jsonl")
if os.path.exists(lp):
    print("\n## Speed on a 1M-face mesh\n")
    print("Generated `PerturbedIcosphere` (`delmesh::generate`, about 1M faces, seed 1), simplified to 10%")
    print("of its vertices; time of the simplification call only (delmesh: `report.time_ms`, without")
    print("the final measurements; fast-simplification: its `simplify` call), same run, same machine.")
    ld = os.path.join(out, "load.txt")
    if os.path.exists(ld):
        print("Load averages (1, 5, 15 min; 2 cores, shared machine: times vary with it): " +
              "; ".join(l.strip() for l in open(ld)) + ".")
    print()
    print("| tool | faces in | faces out | time ms | faces removed / s | NLD after |")
    print("|---|---|---|---|---|---|")
    for r in map(json.loads, open(lp)):
        fps = (r["faces_in"] - r["faces_out"]) / (r["time_ms"] / 1e3)
        print(f"| {r['tool']} | {r['faces_in']} | {r['faces_out']} | {r['time_ms']:.0f} | {fps:.0f} | {r.get('nld_after', '')} |")

gp = os.path.join(out, "growth.jsonl")
if os.path.exists(gp):
    print("\n## Growth (generated spheres to 10%, default options)\n")
    print("`simplify_bench_large` `bench_growth`: delmesh's `report.time_ms` (with the vertex fit; its share")
    print("in brackets) and fast-simplification's `simplify` call (best of two) on the same meshes, same run.")
    print("ns / (n log2 n), n = input faces: flat when the time grows like n log n.\n")
    print("| faces in | delmesh ms (fit ms) | ns / (n log2 n) | without the fit | fast-simplification ms | ns / (n log2 n) | ratio |")
    print("|---|---|---|---|---|---|---|")
    g = list(map(json.loads, open(gp)))
    fsg = {r["faces_in"]: r for r in g if r["tool"] == "fast-simplification"}
    for r in g:
        if r["tool"] != "delmesh":
            continue
        b = fsg.get(r["faces_in"])
        bcells = f"{b['time_ms']:.0f} | {b['ns_per_nlog2n']:.2f} | {r['time_ms'] / b['time_ms']:.1f}x" if b else " | | "
        print(f"| {r['faces_in']} | {r['time_ms']:.0f} ({r['fit_ms']:.0f}) | {r['ns_per_nlog2n']:.1f} | {r['ns_per_nlog2n_without_fit']:.1f} | {bcells} |")

cp = os.path.join(out, "cad.jsonl")
if os.path.exists(cp):
    print("\n## CAD-like meshes at 1M faces (generated, to 10%, default options)\n")
    print("`simplify_bench_large` `bench_cad`: `cad-box-with-hole` and `cad-cylinder` of `delmesh::generate`")
    print("(fans of thousands of slivers from one vertex, coplanar faces, sharp edges). delmesh: the")
    print("report's phases (`loop` includes the pieces), `measure` = the final exact comparison (outside")
    print("`time_ms`); fast-simplification: one `simplify` call on the same mesh, same run, only up to")
    print("100k faces: on these meshes it removed no face at 20k and 100k faces (0.56 s and 3.6 s), and on")
    print("the 1M-face box it had not returned after 9 minutes (bench/simplify/cad.py).\n")
    print("| mesh | faces in | faces out | delmesh time ms (loop / relax / fit / exchange) | measure ms | Hausdorff % | NLD before -> after | min angle before -> after (deg) | fast-simplification ms (faces out) |")
    print("|---|---|---|---|---|---|---|---|---|")
    c = list(map(json.loads, open(cp)))
    fsc = {r["kind"]: r for r in c if r["tool"] == "fast-simplification"}
    for r in c:
        if r["tool"] != "delmesh":
            continue
        b = fsc.get(r["kind"])
        bt = ("not run (see above)" if b.get("skipped") else f"{b['time_ms']:.0f} ({b['faces_out']})") if b else ""
        print(f"| {r['kind']} | {r['faces_in']} | {r['faces_out']} | {r['time_ms']:.0f} ({r['loop_ms']:.0f} / {r['relax_ms']:.0f} / {r['fit_ms']:.0f} / {r['exchange_ms']:.0f}) | {r['measure_ms']:.0f} | {100*r['hausdorff_rel']:.5f} | {r['nld_before']} -> {r['nld_after']} | {r['min_angle_before_deg']:.4f} -> {r['min_angle_after_deg']:.4f} | {bt} |")

# Against the issue's goals, computed from the table above ("best QEM" = the best QEM tool of
# this run per column): Hausdorff <= 1.5x best QEM and a larger minimum angle on every row,
# delta_r no worse than best QEM on the closed meshes with more than 2000 input vertices, 0 NLD.
print("\n## Against the goals (computed by table.py from the rows above)\n")
print("| mesh | ratio | Hausdorff / best QEM (<= 1.5) | certified Hausdorff / best QEM (<= 1.5) | delta_r ours / best QEM (goal if > 2000 V) | min angle ours / best QEM | NLD |")
print("|---|---|---|---|---|---|---|")
met = {"hausdorff": [0, 0], "certified": [0, 0], "delta_r": [0, 0], "angle": [0, 0]}
rows = {}
for m in meas:
    rows.setdefault((m["mesh"], m["ratio"]), {})[m["tool"]] = m
for (mesh, ratio), tools in sorted(rows.items(), key=lambda kv: (kv[0][0], -kv[0][1])):
    ours_m = tools.get("delmesh")
    qem = [t for name, t in tools.items() if name != "delmesh"]
    if ours_m is None or not qem:
        continue
    h_best = min(t["hausdorff_rel"] for t in qem)
    d_best = min(t["delta_r"] for t in qem)
    a_best = max(t["min_angle_deg"] for t in qem)
    h_ratio = ours_m["hausdorff_rel"] / h_best if h_best > 0 else float("inf")
    h_ok = ours_m["hausdorff_rel"] <= 1.5 * h_best
    key = "hausdorff_certified_upper_rel"
    if all(key in t for t in qem + [ours_m]):
        c_best = min(t[key] for t in qem)
        c_ratio = ours_m[key] / c_best if c_best > 0 else float("inf")
        c_ok = ours_m[key] <= 1.5 * c_best
        met["certified"][0] += c_ok; met["certified"][1] += 1
        c_cell = f"{c_ratio:.2f}x ({'met' if c_ok else 'not met'})"
    else:
        c_cell = ""
    v_in = ours.get((mesh, ratio), {}).get("vertices_in", 0)
    d_goal = v_in > 2000
    d_ok = ours_m["delta_r"] <= d_best
    a_ok = ours_m["min_angle_deg"] > a_best
    met["hausdorff"][0] += h_ok; met["hausdorff"][1] += 1
    met["angle"][0] += a_ok; met["angle"][1] += 1
    if d_goal:
        met["delta_r"][0] += d_ok; met["delta_r"][1] += 1
    yes = lambda ok: "met" if ok else "not met"
    d_cell = f"{ours_m['delta_r']:.5f} / {d_best:.5f}" + (f" ({yes(d_ok)})" if d_goal else " (no goal)")
    print(f"| {mesh} | {ratio} | {h_ratio:.2f}x ({yes(h_ok)}) | {c_cell} | {d_cell} | {ours_m['min_angle_deg']:.2f} / {a_best:.2f} ({yes(a_ok)}) | {ours_m['nld_edges']} |")
print()
print(f"Rows meeting the goal: Hausdorff {met['hausdorff'][0]} of {met['hausdorff'][1]} "
      f"(certified {met['certified'][0]} of {met['certified'][1]}), "
      f"delta_r {met['delta_r'][0]} of {met['delta_r'][1]}, min angle {met['angle'][0]} of {met['angle'][1]}.")
if os.path.exists(lp):
    large = list(map(json.loads, open(lp)))
    fs = [r for r in large if r["tool"] == "fast-simplification"]
    for r in large:
        if fs and r["tool"] != "fast-simplification":
            print(f"Speed, 1M faces: {r['tool']} {r['time_ms'] / fs[0]['time_ms']:.1f}x the time of fast-simplification (goal <= 2x).")

# Hand-written notes survive regeneration: they live beside this script.
notes = os.path.join(os.path.dirname(os.path.abspath(__file__)), "notes.md")
if os.path.exists(notes):
    print()
    print(open(notes).read().rstrip())

"""Table 1 analog: every closed shared mesh, simplified to 50% of its vertices by delmesh
(Algorithm 2, on the raw input: it also converts a non-Delaunay input) and by two QEM tools at
the same vertex count; every output measured by delmesh.metrics against the original.

Writes results/table1.md and results/table1.csv.
"""
from __future__ import annotations

import numpy as np

import delmesh
from common import RESULTS, Timer, all_shared_meshes, fmt, log, optional, skip, write_csv

RATIO = 0.5

# The paper's Table 1, copied from paper.md (section 4.3). Columns as printed there.
PAPER = [
    ("rocker_original", 9397, 0.0425, 1.2965, 30.4965, 0),
    ("rocker_our", 3000, 0.0423, 1.28926, 30.4283, 0.00223),
    ("rocker_qem [3]", 3000, 0.0424, 1.30145, 30.6283, 0.00432),
    ("rocker_liu [13]", 3000, 0.0423, 1.28805, 30.4141, 0.00270),
    ("elephant_original", 2775, 0.046201, 1.24496, 26.9465, 0),
    ("elephant_our", 1377, 0.045656, 1.22927, 26.925, 0.00079),
    ("elephant_qem [3]", 1377, 0.04609, 1.24725, 27.061, 0.00424),
    ("elephant_liu [13]", 1377, 0.045757, 1.24068, 27.11, 0.00606),
    ("horse_original", 2000, 0.157444, 2.49807, 15.8664, 0),
    ("horse_our", 878, 0.153055, 2.44337, 15.964, 0.00615),
    ("horse_qem [3]", 878, 0.156998, 2.50834, 15.9769, 0.00696),
    ("horse_liu [13]", 878, 0.153371, 2.46727, 16.087, 0.01390),
    ("head_original", 664, 5.62153, 0.183606, 0.032661, 0),
    ("head_our", 516, 5.60071, 0.181661, 0.032435, 0.00691),
    ("head_qem [3]", 516, 5.61976, 0.183612, 0.032673, 0.00035),
    ("head_liu [13]", 516, 5.5796, 0.18225, 0.032664, 0.00007),
]


def hit_vertex_count(run, target: int, chi: int):
    """QEM tools take a face budget; search it so that the output has `target` vertices.

    `run(faces) -> (V, F, seconds)`. Starts from 2 (target - chi) (closed surface, E = 3F/2)
    and corrects by twice the vertex miss; keeps the closest result (ties: the first)."""
    faces = max(4, 2 * (target - chi))
    best = None
    tried = set()
    for _ in range(12):
        if faces in tried:
            break
        tried.add(faces)
        V, F, s = run(faces)
        if best is None or abs(len(V) - target) < abs(len(best[0]) - target):
            best = (V, F, s)
        miss = len(V) - target
        if miss == 0:
            break
        faces = max(4, faces - 2 * miss)
    return best


def measure(name, tool, V, F, V0, F0, seconds, r0, extra=None):
    m = delmesh.metrics(V, F, ref=(V0, F0))
    r = m["r"]
    row = {
        "mesh": name,
        "tool": tool,
        "vertices": m["vertices"] - m["isolated_vertices"],
        "volume": m["volume"],
        "area": m["area"],
        "r": r,
        "delta_r": None if r is None or r0 is None else abs(r - r0) / abs(r0),
        "hausdorff_rel": m.get("hausdorff_rel"),
        "min_angle_deg": m["min_angle_deg"],
        "nld_edges": m["nld_edges"],
        "time_s": seconds,
    }
    if extra:
        row.update(extra)
    return row


def main() -> None:
    pymeshlab = optional("pymeshlab")
    fs = optional("fast_simplification")
    rows = []
    for path in all_shared_meshes():
        V0, F0 = delmesh.read_mesh(path)
        m0 = delmesh.metrics(V0, F0)
        if not m0["closed"]:
            skip(f"table1: {path.name} is not closed (volume and r undefined)")
            continue
        name = path.name
        r0 = m0["r"]
        rows.append(measure(name, "original", V0, F0, V0, F0, None, r0))
        target = int(round(RATIO * len(V0)))
        chi = m0["euler_characteristic"]

        with Timer() as t:
            V, F, info = delmesh.simplify(V0, F0, ratio=RATIO)
        rows.append(measure(name, "delmesh (ours)", V, F, V0, F0, t.s, r0,
                            {"reached": info.get("reached"), "measure_s": info.get("measure_ms", 0) / 1e3}))
        target = len(V)  # the QEM tools get exactly our count (ours may stop short)

        if pymeshlab is not None:
            def run_pml(faces):
                ms = pymeshlab.MeshSet()
                ms.add_mesh(pymeshlab.Mesh(V0, F0))
                with Timer() as tt:
                    # Defaults of the filter except the face budget.
                    ms.meshing_decimation_quadric_edge_collapse(targetfacenum=int(faces))
                m = ms.current_mesh()
                return m.vertex_matrix(), m.face_matrix(), tt.s
            Vq, Fq, s = hit_vertex_count(run_pml, target, chi)
            rows.append(measure(name, "QEM pymeshlab", Vq, Fq, V0, F0, s, r0))
        if fs is not None:
            def run_fs(faces):
                with Timer() as tt:
                    Vf, Ff = fs.simplify(V0, F0.astype(np.int32), target_count=int(faces))
                return Vf, Ff, tt.s
            Vf, Ff, s = hit_vertex_count(run_fs, target, chi)
            rows.append(measure(name, "QEM fast-simplification", Vf, Ff, V0, F0, s, r0))
        log(f"table1: {name} done ({len(V0)} -> {target} vertices)")

    write_csv(RESULTS / "table1.csv", rows)
    out = ["# Table 1 analog: simplification to 50% of the vertices", "",
           "Produced by `bash bench/paper/run.sh` (`bench/paper/table1.py`); every closed mesh of "
           "`../shared/meshes`. **ours** = `delmesh.simplify(V, F, ratio=0.5)` on the raw input "
           "(Algorithm 2 also converts the non-Delaunay input; default options: shape bound, "
           "feature lock). **QEM pymeshlab** = `meshing_decimation_quadric_edge_collapse` with "
           "its defaults except `targetfacenum`; **QEM fast-simplification** = "
           "`fast_simplification.simplify(..., target_count=...)` (defaults otherwise); each "
           "tool's face budget is searched so that it outputs the vertex count ours reached.",
           "",
           "All numbers are measured by `delmesh.metrics(V, F, ref=original)`: r = area / volume, "
           "delta_r = |r - r_original| / r_original (the paper's definition, checked against its "
           "table), Hausdorff = symmetric Hausdorff distance to the original as a fraction of its "
           "bounding-box diagonal, min angle in degrees, NLD = interior edges whose opposite "
           "angles sum to more than pi + 1e-9. Time = wall-clock seconds of the Python call "
           "(ours includes its own final report measurement, `measure_s`). A `-` for volume, r and "
           "delta_r: that output is not a closed surface, so its volume is undefined.", "",
           "| mesh | method | vertices | volume | area | r | delta_r | Hausdorff | min angle | NLD edges | time s |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append("| " + " | ".join([r["mesh"], r["tool"], fmt(r["vertices"]), fmt(r["volume"]), fmt(r["area"]),
                                      fmt(r["r"]), fmt(r["delta_r"], 3), fmt(r["hausdorff_rel"], 3),
                                      fmt(r["min_angle_deg"], 3), fmt(r["nld_edges"]), fmt(r["time_s"], 3)]) + " |")
    # Summary: how often ours has the smallest delta_r.
    meshes = sorted({r["mesh"] for r in rows})
    wins, lines = 0, []
    for m in meshes:
        rs = {r["tool"]: r for r in rows if r["mesh"] == m and r["tool"] != "original"}
        if "delmesh (ours)" not in rs or len(rs) < 2:
            continue
        ours = rs["delmesh (ours)"]["delta_r"]
        qs = [v["delta_r"] for k, v in rs.items() if k != "delmesh (ours)" and v["delta_r"] is not None]
        if ours is None or not qs:
            continue
        qem = min(qs)
        wins += ours <= qem
        lines.append(f"| {m} | {fmt(ours, 3)} | {fmt(qem, 3)} | {'ours' if ours <= qem else 'QEM'} |")
    if lines:
        out += ["", f"## delta_r: ours against the better QEM tool", "",
                f"Ours has the smaller delta_r on {wins} of {len(lines)} meshes (best QEM = the smaller "
                f"delta_r of the two QEM tools whose output is closed).", "",
                "| mesh | delta_r ours | delta_r best QEM | smaller |", "|---|---|---|---|"] + lines
    out += ["", "## From the paper (copied from paper.md, Table 1; not measured here)", "",
            "The paper's meshes (rocker, horse, head, its 2775-vertex elephant) are not in "
            "`../shared/meshes`, so these rows cannot be reproduced; they are printed as the paper "
            "gives them. The `head` rows as printed have volume 5.62 and area 0.184, which no "
            "closed surface can have (the isoperimetric inequality needs an area of at least "
            "(36 pi V^2)^(1/3) = 15.3 for that volume): the two columns look swapped, in which case "
            "its r column is volume / area.",
            "", "| mesh | vertices | volume | surface area | r | delta_r |", "|---|---|---|---|---|---|"]
    for p in PAPER:
        out.append("| " + " | ".join(str(x) for x in p) + " |")
    (RESULTS / "table1.md").write_text("\n".join(out) + "\n")
    log("table1: wrote results/table1.md")


if __name__ == "__main__":
    main()

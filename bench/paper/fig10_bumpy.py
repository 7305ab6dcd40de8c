"""Figure 10 analog: bumpy.off (a Delaunay mesh, 1250 vertices) simplified by delmesh to 80%,
40% and 20% of its vertices, rendered beside the original with r and delta_r in the captions.

Writes results/fig10_bumpy.png and results/fig10_bumpy.csv.
"""
from __future__ import annotations

import delmesh
from common import RESULTS, Timer, fmt, log, optional, shared_mesh, skip, write_csv

RATIOS = [0.8, 0.4, 0.2]


def main() -> None:
    p = shared_mesh("bumpy.off")
    if p is None:
        return
    V, F = delmesh.read_mesh(p)
    m0 = delmesh.metrics(V, F)
    panels = [("original", V, F, m0, None)]
    rows = [{"ratio": 1.0, "vertices": len(V), "r": m0["r"], "delta_r": 0.0, "nld_edges": m0["nld_edges"],
             "hausdorff_rel": 0.0, "min_angle_deg": m0["min_angle_deg"], "time_s": 0.0}]
    for ratio in RATIOS:
        with Timer() as t:
            Vs, Fs, info = delmesh.simplify(V, F, ratio=ratio)
        m = delmesh.metrics(Vs, Fs, ref=(V, F))
        dr = abs(m["r"] - m0["r"]) / abs(m0["r"])
        rows.append({"ratio": ratio, "vertices": len(Vs), "r": m["r"], "delta_r": dr, "nld_edges": m["nld_edges"],
                     "hausdorff_rel": m["hausdorff_rel"], "min_angle_deg": m["min_angle_deg"], "time_s": t.s,
                     "reached": info.get("reached")})
        panels.append((f"{int(ratio * 100)}%", Vs, Fs, m, dr))
        log(f"fig10: bumpy {ratio}: {len(Vs)} vertices, r {fmt(m['r'])}, delta_r {fmt(dr, 3)}")
    write_csv(RESULTS / "fig10_bumpy.csv", rows)
    plt = optional("matplotlib.pyplot")
    if plt is None:
        skip("fig10: matplotlib unavailable")
        return
    fig, ax = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 4.8))
    for a, (label, Vp, Fp, m, dr) in zip(ax, panels):
        a.imshow(delmesh.render(Vp, Fp, size=(600, 600), wireframe=True, highlight_nld=True, view=(30.0, 20.0)))
        a.set_xticks([]); a.set_yticks([])
        for sp in a.spines.values():
            sp.set_visible(False)
        cap = f"{label}: {len(Vp)} vertices\nr = {m['r']:.4f}"
        cap += "" if dr is None else f", delta_r = {dr:.4f}"
        cap += f"\nNLD edges {m['nld_edges']}, min angle {m['min_angle_deg']:.1f} deg"
        a.set_xlabel(cap, fontsize=10)
    fig.suptitle("bumpy.off simplified by delmesh (Algorithm 2) to 80%, 40%, 20% (Figure 10 analog)")
    fig.tight_layout()
    fig.savefig(RESULTS / "fig10_bumpy.png", dpi=100, bbox_inches="tight")
    log("fig10: wrote results/fig10_bumpy.png")


if __name__ == "__main__":
    main()

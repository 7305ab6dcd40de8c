"""Figure 11 analog: vertices and NLD edges against iteration for the hybrid construction +
simplification (Algorithm 2 on a non-Delaunay input) down to 30% of the vertices, from
delmesh.simplify's info['trace'] rows (step, vertices, nld_edges).

Inputs: bunny.off (shared) and a generated perturbed UV sphere of about 10k vertices.
Writes results/fig11_trace.csv and results/fig11_trace.png.
"""
from __future__ import annotations

import delmesh
from common import RESULTS, Timer, log, optional, shared_mesh, skip, write_csv

RATIO = 0.3


def inputs():
    p = shared_mesh("bunny.off")
    if p is not None:
        V, F = delmesh.read_mesh(p)
        yield "bunny.off", V, F
    V, F = delmesh.generate("perturbed-uv-sphere", faces=20000, seed=1)
    yield "perturbed-uv-sphere (generated)", V, F


def main() -> None:
    rows, runs = [], []
    for name, V, F in inputs():
        m0 = delmesh.metrics(V, F)
        with Timer() as t:
            Vs, Fs, info = delmesh.simplify(V, F, ratio=RATIO)
        trace = info.get("trace") or []
        if not trace:
            skip(f"fig11: {name}: simplify returned no trace")
            continue
        for tr in trace:
            step, nv, nld = (tr["step"], tr["vertices"], tr["nld_edges"]) if isinstance(tr, dict) else tr
            rows.append({"mesh": name, "step": step, "vertices": nv, "nld_edges": nld})
        runs.append((name, len(V), m0["nld_edges"], len(Vs), info, t.s))
        log(f"fig11: {name}: {len(V)} vertices, {m0['nld_edges']} NLD -> {len(Vs)} vertices, "
            f"{info.get('nld_after')} NLD in {t.s:.2f} s, {len(trace)} trace rows")
    write_csv(RESULTS / "fig11_trace.csv", rows)
    plt = optional("matplotlib.pyplot")
    if plt is None or not runs:
        skip("fig11: no plot")
        return
    fig, axes = plt.subplots(1, len(runs), figsize=(6.5 * len(runs), 4.6), squeeze=False)
    for ax, (name, nv0, nld0, nv1, info, s) in zip(axes[0], runs):
        rs = [r for r in rows if r["mesh"] == name]
        ax2 = ax.twinx()
        ax.plot([r["step"] for r in rs], [r["vertices"] for r in rs], color="tab:blue", label="vertices")
        ax2.plot([r["step"] for r in rs], [r["nld_edges"] for r in rs], color="tab:red", label="NLD edges")
        ax.set_xlabel("iteration (queue pops)")
        ax.set_ylabel("vertices", color="tab:blue")
        ax2.set_ylabel("NLD edges", color="tab:red")
        ax.set_title(f"{name}: {nv0} vertices, {nld0} NLD edges -> {nv1} vertices, "
                     f"{info.get('nld_after')} NLD ({s:.1f} s)", fontsize=9)
        last = rs[-1]
        ax2.annotate("last row: full recount\n(earlier rows: size of the\ntracked NLD set)",
                     (last["step"], last["nld_edges"]), xytext=(0.55, 0.45), textcoords="axes fraction",
                     fontsize=7, arrowprops=dict(arrowstyle="->", lw=0.6))
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, loc="upper right", fontsize=8)
    fig.suptitle("Hybrid construction and simplification to 30% of the vertices (Figure 11 analog)")
    fig.tight_layout()
    fig.savefig(RESULTS / "fig11_trace.png", dpi=100, bbox_inches="tight")
    log("fig11: wrote results/fig11_trace.png")


if __name__ == "__main__":
    main()

"""Figure 8 analog: delmesh.construct with the narrow-triangle threshold delta swept from the
paper's lower bound l_min sin(theta_min) to its default 2 mean_edge sin(15 deg), 7 log-spaced
values, on a CAD-like mesh (rounded_cube.stl) and a smooth one (bunny.off).

Each delta is run twice: with delmesh's default shape guard (a collapse that would move the
surface by more than 5e-4 of the bounding-box diagonal is refused and the edge split instead;
our addition, not in the paper) and with the guard off (max_hausdorff = 1, i.e. the paper's
algorithm as written).

Writes results/fig8_delta.csv and results/fig8_delta.png.
"""
from __future__ import annotations

import math

import numpy as np

import delmesh
from common import RESULTS, Timer, fmt, log, optional, shared_mesh, skip, write_csv

MESHES = ["rounded_cube.stl", "bunny.off"]
GUARDS = [("guard on (default)", None), ("guard off", 1.0)]


def main() -> None:
    rows = []
    for name in MESHES:
        p = shared_mesh(name)
        if p is None:
            continue
        V, F = delmesh.read_mesh(p)
        m = delmesh.metrics(V, F)
        lo = m["min_edge_length"] * math.sin(math.radians(m["min_angle_deg"]))
        hi = 2 * m["mean_edge_length"] * math.sin(math.radians(15))
        for delta in np.geomspace(lo, hi, 7):
            for guard, mh in GUARDS:
                with Timer() as t:
                    Vc, Fc, info = delmesh.construct(V, F, delta=float(delta), max_hausdorff=mh)
                mc = delmesh.metrics(Vc, Fc, ref=(V, F))
                rows.append({
                    "mesh": name, "guard": guard, "delta": float(delta), "delta_lo": lo, "delta_hi": hi,
                    "vertices_in": len(V), "r_in": m["r"], "vertices_out": len(Vc), "r_out": mc["r"],
                    "nld_out": mc["nld_edges"], "insertions": info.get("insertions"),
                    "collapses": info.get("collapses"), "hausdorff_rel": mc.get("hausdorff_rel"),
                    "stopped_short": info.get("stopped_short"), "time_s": t.s,
                })
                log(f"fig8: {name} delta={delta:.3g} {guard}: {len(V)} -> {len(Vc)} vertices, "
                    f"r {fmt(m['r'])} -> {fmt(mc['r'])}, NLD {mc['nld_edges']}")
    write_csv(RESULTS / "fig8_delta.csv", rows)
    plt = optional("matplotlib.pyplot")
    if plt is None or not rows:
        skip("fig8: no plot (matplotlib unavailable or no mesh)")
        return
    names = [n for n in MESHES if any(r["mesh"] == n for r in rows)]
    fig, axes = plt.subplots(1, len(names), figsize=(6.5 * len(names), 4.6), squeeze=False)
    for ax, name in zip(axes[0], names):
        ax2 = ax.twinx()
        for (guard, _), ls in zip(GUARDS, ["-", "--"]):
            rs = [r for r in rows if r["mesh"] == name and r["guard"] == guard]
            d = [r["delta"] for r in rs]
            ax.plot(d, [r["vertices_out"] for r in rs], "o" + ls, color="tab:red", label=f"vertices, {guard}")
            ax2.plot(d, [100 * (r["r_out"] / r["r_in"] - 1) for r in rs], "s" + ls, color="tab:blue",
                     label=f"r change, {guard}")
        r0 = next(r for r in rows if r["mesh"] == name)
        ax.axhline(r0["vertices_in"], color="tab:red", lw=0.8, alpha=0.5)
        ax2.axhline(0, color="tab:blue", lw=0.8, alpha=0.5, label="input vertices / r (thin lines)")
        ax2.ticklabel_format(axis="y", useOffset=False, style="plain")
        ax.set_xscale("log")
        ax.set_xlabel("delta (mesh units, log scale)")
        ax.set_ylabel("output vertices", color="tab:red")
        ax2.set_ylabel(f"r / r_input - 1 (%), r_input = {r0['r_in']:.4g}", color="tab:blue")
        lo, hi = r0["delta_lo"], r0["delta_hi"]
        ax.set_title(f"{name}: delta from l_min sin(theta_min) = {lo:.2g}\nto 2 mean_edge sin 15 = {hi:.2g}",
                     fontsize=10)
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, fontsize=7, loc="center left")
    fig.suptitle("Construction (Algorithm 1) against delta: output vertices and r (Figure 8 analog)")
    fig.tight_layout()
    fig.savefig(RESULTS / "fig8_delta.png", dpi=100, bbox_inches="tight")
    log("fig8: wrote results/fig8_delta.png")


if __name__ == "__main__":
    main()

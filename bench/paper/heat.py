"""Figure 9 / 11c analog and the geodesic-error table.

For every shared mesh and three generated sliver meshes: the heat method's mean relative error
against exact polyhedral geodesics (igl.exact_geodesic) from one source,
  (a) on the input, plain cotan Laplacian (delmesh.HeatSolver),
  (b) on the input, intrinsic Delaunay Laplacian (robust_laplacian + heatlib.HeatMethod),
  (c) on delmesh.construct's output, plain cotan Laplacian (delmesh.HeatSolver),
plus (a') the input with heatlib's own cotan Laplacian, a check that heatlib reproduces delmesh.

Writes results/heat_error.md, results/heat_error.csv and results/fig9_heat.png.
"""
from __future__ import annotations

import os

import numpy as np

import delmesh
from common import RESULTS, Timer, all_shared_meshes, fmt, log, optional, skip, write_csv

# Exact geodesics cost grows quickly with size: meshes above this many vertices (input or
# construction output) are left out of the exact-geodesic comparison, visibly.
MAX_EXACT_VERTICES = int(os.environ.get("DELMESH_PAPER_MAX_EXACT_VERTICES", "20000"))
# Figure 9 shows a mesh where construction lowers the error and one where it does not.
FIG9_MESHES = os.environ.get("DELMESH_PAPER_FIG9_MESHES", "cross.stl,rounded_cube.stl").split(",")

GENERATED = [
    ("uv-sphere (generated)", "uv-sphere", dict(faces=4000)),
    ("perturbed-uv-sphere (generated)", "perturbed-uv-sphere", dict(faces=4000, seed=1)),
    ("cad-box-with-hole (generated)", "cad-box-with-hole", dict(faces=2000)),
]


def inputs():
    for p in all_shared_meshes():
        V, F = delmesh.read_mesh(p)
        yield p.name, V, F
    for label, kind, kw in GENERATED:
        V, F = delmesh.generate(kind, **kw)
        yield label, V, F


def main() -> None:
    igl = optional("igl")
    rl = optional("robust_laplacian")
    pp3d = optional("potpourri3d")
    heatlib = None
    if optional("scipy") is not None:
        import heatlib as _h
        heatlib = _h
    if igl is None:
        skip("heat: no exact geodesics without libigl: the whole error table is skipped")
    rows, pictures = [], {}
    for name, V, F in inputs():
        m_in = delmesh.metrics(V, F)
        with Timer() as tc:
            Vc, Fc, info = delmesh.construct(V, F)
        m_out = delmesh.metrics(Vc, Fc)
        src = 0
        src_out = int(np.argmin(np.linalg.norm(Vc - V[src], axis=1)))
        row = {
            "mesh": name, "vertices": len(V), "closed": m_in["closed"], "nld_in": m_in["nld_edges"],
            "neg_cotan_in": m_in["negative_cotan_weights"], "min_angle_in": m_in["min_angle_deg"],
            "vertices_out": len(Vc), "nld_out": m_out["nld_edges"],
            "neg_cotan_out": m_out["negative_cotan_weights"], "min_angle_out": m_out["min_angle_deg"],
            "construct_s": tc.s, "construct_hausdorff_rel": info.get("hausdorff_rel"),
            "source_moved": float(np.linalg.norm(Vc[src_out] - V[src])),
        }
        d_in = d_out = None
        try:
            d_in = delmesh.HeatSolver(V, F).distance(src)
        except delmesh.DelmeshError as e:
            row["note_in"] = f"delmesh heat failed: {e}"
        try:
            d_out = delmesh.HeatSolver(Vc, Fc).distance(src_out)
        except delmesh.DelmeshError as e:
            row["note_out"] = f"delmesh heat failed: {e}"
        pictures[name] = (V, F, d_in, Vc, Fc, d_out)
        if igl is None:
            rows.append(row)
            continue
        if max(len(V), len(Vc)) > MAX_EXACT_VERTICES:
            skip(f"heat: {name}: {max(len(V), len(Vc))} vertices > {MAX_EXACT_VERTICES}, no exact geodesics")
            rows.append(row)
            continue
        with Timer() as te:
            ex_in = igl.exact_geodesic(V, F.astype(np.int64), VS=np.array([src]), VT=np.arange(len(V)))
            ex_out = igl.exact_geodesic(Vc, Fc.astype(np.int64), VS=np.array([src_out]), VT=np.arange(len(Vc)))
        row["exact_s"] = te.s
        if d_in is not None:
            row["err_cotan_in"] = heatlib.mean_relative_error(d_in, ex_in) if heatlib else None
        if d_out is not None:
            row["err_cotan_out"] = heatlib.mean_relative_error(d_out, ex_out) if heatlib else None
        if heatlib is not None:
            L, M = heatlib.cotan_laplacian(V, F)
            row["err_cotan_in_numpy"] = heatlib.mean_relative_error(
                heatlib.HeatMethod(V, F, L, M).distance(src), ex_in)
            if rl is not None:
                Li, Mi = rl.mesh_laplacian(np.ascontiguousarray(V), np.ascontiguousarray(F))
                row["err_idt_in"] = heatlib.mean_relative_error(
                    heatlib.HeatMethod(V, F, Li, Mi).distance(src), ex_in)
            if pp3d is not None:
                d_pp = pp3d.MeshHeatMethodDistanceSolver(V, F, t_coef=1.0, use_robust=True).compute_distance(src)
                row["err_idt_in_pp3d"] = heatlib.mean_relative_error(np.asarray(d_pp), ex_in)
        rows.append(row)
        log(f"heat: {name}: cotan in {fmt(row.get('err_cotan_in'))}, iDT in {fmt(row.get('err_idt_in'))}, "
            f"iDT in (potpourri3d) {fmt(row.get('err_idt_in_pp3d'))}, cotan out {fmt(row.get('err_cotan_out'))} (exact geodesics {te.s:.1f} s)")

    write_csv(RESULTS / "heat_error.csv", rows)
    write_table(rows, rl is not None and heatlib is not None)
    figure(pictures, rows)


def verdict(r):
    a, c = r.get("err_cotan_in"), r.get("err_cotan_out")
    if a is None or c is None:
        return "-"
    return "helps" if c < a else ("no change" if c == a else "hurts")


TIE = 1e-3  # relative difference below which two errors are reported as a tie


def goal(c, b):
    if b is None or c is None:
        return "-"
    if c <= b:
        return "met"
    return "tie (within 0.1%)" if c - b <= TIE * b else "NOT met"


def write_table(rows, have_idt):
    out = ["# Heat-method geodesic error before and after Delaunay construction", "",
           "Produced by `bash bench/paper/run.sh` (`bench/paper/heat.py`). Source: vertex 0 of the "
           "input; on the construction output, the output vertex nearest to it (`src moved` = "
           "their distance, 0 when construction kept it). Error = mean over vertices with exact "
           "distance > 0 of |d - d_exact| / d_exact, d_exact = `igl.exact_geodesic` on the same "
           "mesh (the output is compared with exact geodesics on the output). All heat methods "
           "use t = h^2 (m = 1), h = mean edge length of the mesh they run on.", "",
           "- **cotan in**: `delmesh.HeatSolver(V, F)` on the input (boundary condition: average of "
           "Neumann and Dirichlet, Neumann alone when the source is on the boundary);",
           "- **numpy check**: `bench/paper/heatlib.py`'s numpy/scipy heat method with its own cotan "
           "L and lumped M: it should match *cotan in*, so that the next column differs only by the "
           "Laplacian;",
           "- **iDT in (rl)**: heatlib with the intrinsic Delaunay Laplacian and mass of the input, "
           "`robust_laplacian.mesh_laplacian(V, F)` (default mollification 1e-5), same t and "
           "boundary handling. robust_laplacian returns only L and M, not the intrinsic "
           "triangulation, so the gradient and divergence steps stay on the input triangles: the "
           "intrinsic operator is in the two linear solves only;",
           "- **iDT in (pp3d)**: a fully intrinsic heat method for comparison, "
           "`potpourri3d.MeshHeatMethodDistanceSolver(V, F, t_coef=1, use_robust=True)` "
           "(geometry-central: gradient and divergence on the intrinsic Delaunay triangulation too; "
           "its boundary condition is geometry-central's, not checked here);",
           "- **cotan out**: `delmesh.HeatSolver` on `delmesh.construct(V, F)` (default options).", "",
           "| mesh | V in | NLD in | neg. cotan in | min angle in | cotan in | numpy check | iDT in (rl) | iDT in (pp3d) | V out | NLD out | neg. cotan out | min angle out | src moved | cotan out | construction | out <= iDT (rl) | out <= iDT (pp3d) |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    counts = {"rl": [0, 0, 0], "pp3d": [0, 0, 0]}
    helps = 0
    for r in rows:
        a, c = r.get("err_cotan_in"), r.get("err_cotan_out")
        b, bp = r.get("err_idt_in"), r.get("err_idt_in_pp3d")
        for key, val in (("rl", b), ("pp3d", bp)):
            g = goal(c, val)
            if g != "-":
                counts[key][1] += 1
                counts[key][0] += g == "met"
                counts[key][2] += g.startswith("tie")
        if a is not None and c is not None and c < a:
            helps += 1
        out.append("| " + " | ".join([
            r["mesh"], fmt(r["vertices"]), fmt(r["nld_in"]), fmt(r["neg_cotan_in"]), fmt(r["min_angle_in"], 3),
            fmt(a, 4), fmt(r.get("err_cotan_in_numpy"), 4), fmt(b, 4), fmt(bp, 4), fmt(r["vertices_out"]),
            fmt(r["nld_out"]), fmt(r["neg_cotan_out"]), fmt(r["min_angle_out"], 3), fmt(r["source_moved"], 3),
            fmt(c, 4), verdict(r), goal(c, b), goal(c, bp)]) + " |")
    notes = [f"- {r['mesh']}: {r[k]}" for r in rows for k in ("note_in", "note_out") if r.get(k)]
    skipped = [r["mesh"] for r in rows if r.get("exact_s") is None]
    out += [""]
    if notes:
        out += ["Failures:", ""] + notes + [""]
    if skipped:
        out += [f"No exact geodesics (too large for this run's budget, or libigl missing): "
                f"{', '.join(skipped)}; their rows give the construction only.", ""]
    n_cmp = sum(1 for r in rows if r.get("err_cotan_in") is not None and r.get("err_cotan_out") is not None)
    out += [f"Construction lowers the plain cotan error on {helps} of {n_cmp} meshes.", ""]
    if have_idt:
        for key, label in (("rl", "robust_laplacian in heatlib"), ("pp3d", "potpourri3d, fully intrinsic")):
            met, total, ties = counts[key]
            if total:
                out += [f"Goal (on every construction output the plain cotan heat method is at least as "
                        f"accurate as the intrinsic Delaunay Laplacian on the input), against {label}: "
                        f"met on {met} of {total} meshes, a tie within 0.1% on {ties}, not met on "
                        f"{total - met - ties}; **{'met' if met == total else 'not met'}** overall "
                        f"(strictly).", ""]
    else:
        out += ["Goal not evaluated: robust_laplacian or scipy unavailable (see SKIP lines of the run)."]
    (RESULTS / "heat_error.md").write_text("\n".join(out) + "\n")
    log("heat: wrote results/heat_error.md")


def view_towards(V, p):
    """Azimuth / elevation (degrees) of a camera looking at point p from outside the mesh
    (delmesh.render: azimuth about +y from +z, elevation towards +y)."""
    d = p - V.mean(axis=0)
    d = d / (np.linalg.norm(d) or 1.0)
    return float(np.degrees(np.arctan2(d[0], d[2]))), float(np.degrees(np.arcsin(np.clip(d[1], -1, 1))))


def figure(pictures, rows):
    plt = optional("matplotlib.pyplot")
    if plt is None:
        skip("fig9: matplotlib unavailable")
        return
    names = [n for n in FIG9_MESHES if n in pictures]
    for n in FIG9_MESHES:
        if n not in pictures:
            skip(f"fig9: mesh {n} not among the inputs")
    if not names:
        return
    fig, axes = plt.subplots(len(names), 2, figsize=(11, 5.6 * len(names)), squeeze=False)
    for ax, name in zip(axes, names):
        V, F, d_in, Vc, Fc, d_out = pictures[name]
        r = next(r for r in rows if r["mesh"] == name)
        opts = dict(size=(640, 640), isolines=16, highlight_nld=True, view=view_towards(V, V[0]))
        caps = [
            f"{name} input: {len(V)} vertices, {r['nld_in']} NLD edges (red)\n"
            f"mean rel. error: cotan {fmt(r.get('err_cotan_in'), 3)}, "
            f"intrinsic Delaunay {fmt(r.get('err_idt_in'), 3)} (rl) / {fmt(r.get('err_idt_in_pp3d'), 3)} (pp3d)",
            f"after delmesh construct: {len(Vc)} vertices, {r['nld_out']} NLD edges\n"
            f"mean rel. error: cotan {fmt(r.get('err_cotan_out'), 3)} ({verdict(r)})",
        ]
        for a, (Vp, Fp, d), cap in zip(ax, ((V, F, d_in), (Vc, Fc, d_out)), caps):
            if d is None:
                a.set_axis_off()
                a.set_title(cap + "\n(no heat distance)", fontsize=9)
                continue
            a.imshow(delmesh.render(Vp, Fp, scalar=d, **opts))
            a.set_xticks([]); a.set_yticks([])
            for sp in a.spines.values():
                sp.set_visible(False)
            a.set_xlabel(cap, fontsize=9)
    fig.suptitle("Heat-method distance from vertex 0 (camera facing it), 16 isolines: "
                 "input vs Delaunay construction (Figure 9 analog)", fontsize=11)
    fig.tight_layout()
    fig.savefig(RESULTS / "fig9_heat.png", dpi=100, bbox_inches="tight")
    log("fig9: wrote results/fig9_heat.png")


if __name__ == "__main__":
    main()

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
FIG9_MESH = os.environ.get("DELMESH_PAPER_FIG9_MESH", "rounded_cube.stl")

GENERATED = [
    ("uv-sphere (generated)", "uv-sphere", dict(faces=4000)),
    ("perturbed-uv-sphere (generated)", "perturbed-uv-sphere", dict(faces=4000, seed=1)),
    ("cad-box-with-hole (generated)", "cad-box-with-hole", dict(faces=4000)),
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
        rows.append(row)
        log(f"heat: {name}: cotan in {fmt(row.get('err_cotan_in'))}, iDT in {fmt(row.get('err_idt_in'))}, "
            f"cotan out {fmt(row.get('err_cotan_out'))} (exact geodesics {te.s:.1f} s)")

    write_csv(RESULTS / "heat_error.csv", rows)
    write_table(rows, rl is not None and heatlib is not None)
    figure(pictures, rows)


def verdict(r):
    a, b, c = r.get("err_cotan_in"), r.get("err_idt_in"), r.get("err_cotan_out")
    if a is None or c is None:
        return "-"
    s = "helps" if c < a else ("no change" if c == a else "hurts")
    return s


def write_table(rows, have_idt):
    out = ["# Heat-method geodesic error before and after Delaunay construction", "",
           "Produced by `bash bench/paper/run.sh` (`bench/paper/heat.py`). Source: vertex 0 of the "
           "input; on the construction output, the output vertex nearest to it (`source moved` = "
           "their distance, 0 when construction kept it). Error = mean over vertices with exact "
           "distance > 0 of |d - d_exact| / d_exact, d_exact = `igl.exact_geodesic` on the same "
           "mesh (the output is compared with exact geodesics on the output).", "",
           "- **cotan in**: `delmesh.HeatSolver(V, F)` on the input (t = h^2, boundary = average of "
           "Neumann and Dirichlet);",
           "- **iDT in**: the intrinsic Delaunay Laplacian and mass of the input "
           "(`robust_laplacian.mesh_laplacian`, default mollification 1e-5) in "
           "`bench/paper/heatlib.py`'s numpy/scipy heat method: same t = h^2 (h of the input), same "
           "boundary handling; the gradient and divergence are taken on the input triangles "
           "(robust_laplacian exposes no intrinsic triangulation);",
           "- **cotan in (numpy)**: heatlib with its own cotan L and lumped M: a check that heatlib "
           "reproduces delmesh, so that the iDT column differs only by the Laplacian;",
           "- **cotan out**: `delmesh.HeatSolver` on `delmesh.construct(V, F)` (defaults), t = h^2 with "
           "h of the output.", "",
           "| mesh | V in | NLD in | neg. cotan in | min angle in | cotan in | cotan in (numpy) | iDT in | V out | NLD out | neg. cotan out | min angle out | source moved | cotan out | construction | goal: out <= iDT in |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    met, total, helps = 0, 0, 0
    for r in rows:
        a, c, b = r.get("err_cotan_in"), r.get("err_cotan_out"), r.get("err_idt_in")
        goal = "-"
        if b is not None and c is not None:
            total += 1
            ok = c <= b
            met += ok
            goal = "met" if ok else "NOT met"
        if a is not None and c is not None and c < a:
            helps += 1
        out.append("| " + " | ".join([
            r["mesh"], fmt(r["vertices"]), fmt(r["nld_in"]), fmt(r["neg_cotan_in"]), fmt(r["min_angle_in"], 3),
            fmt(a, 3), fmt(r.get("err_cotan_in_numpy"), 3), fmt(b, 3), fmt(r["vertices_out"]), fmt(r["nld_out"]),
            fmt(r["neg_cotan_out"]), fmt(r["min_angle_out"], 3), fmt(r["source_moved"], 3), fmt(c, 3),
            verdict(r), goal]) + " |")
    notes = [f"- {r['mesh']}: {r[k]}" for r in rows for k in ("note_in", "note_out") if r.get(k)]
    out += [""]
    if notes:
        out += ["Failures:", ""] + notes + [""]
    n_cmp = sum(1 for r in rows if r.get("err_cotan_in") is not None and r.get("err_cotan_out") is not None)
    out += [f"Construction lowers the plain cotan error on {helps} of {n_cmp} meshes."]
    if have_idt:
        out += [f"Goal (on every construction output the plain cotan heat method is at least as "
                f"accurate as the intrinsic Delaunay Laplacian on the input): met on {met} of "
                f"{total} meshes; **{'met' if met == total and total else 'not met'}** overall."]
    else:
        out += ["Goal not evaluated: robust_laplacian or scipy unavailable (see SKIP lines of the run)."]
    (RESULTS / "heat_error.md").write_text("\n".join(out) + "\n")
    log("heat: wrote results/heat_error.md")


def figure(pictures, rows):
    plt = optional("matplotlib.pyplot")
    if plt is None:
        skip("fig9: matplotlib unavailable")
        return
    if FIG9_MESH not in pictures:
        skip(f"fig9: mesh {FIG9_MESH} not among the inputs")
        return
    V, F, d_in, Vc, Fc, d_out = pictures[FIG9_MESH]
    r = next(r for r in rows if r["mesh"] == FIG9_MESH)
    opts = dict(size=(700, 700), isolines=14, wireframe=True, highlight_nld=True, view=(35.0, 25.0))
    img_in = delmesh.render(V, F, scalar=d_in, **opts)
    img_out = delmesh.render(Vc, Fc, scalar=d_out, **opts)
    fig, ax = plt.subplots(1, 2, figsize=(12, 6.6))
    caps = [
        f"input: {len(V)} vertices, {r['nld_in']} NLD edges (red)\n"
        f"mean rel. geodesic error: cotan {fmt(r.get('err_cotan_in'), 3)}, "
        f"intrinsic Delaunay {fmt(r.get('err_idt_in'), 3)}",
        f"delmesh construct: {len(Vc)} vertices, {r['nld_out']} NLD edges\n"
        f"mean rel. geodesic error: cotan {fmt(r.get('err_cotan_out'), 3)}",
    ]
    for a, img, cap in zip(ax, (img_in, img_out), caps):
        a.imshow(img)
        a.set_axis_off()
        a.set_title(cap, fontsize=10, y=-0.1)
    fig.suptitle(f"Heat-method distance from one vertex, isolines, {FIG9_MESH} (Figure 9 analog)")
    fig.tight_layout()
    fig.savefig(RESULTS / "fig9_heat.png", dpi=100)
    log("fig9: wrote results/fig9_heat.png")


if __name__ == "__main__":
    main()

"""Construction, heat method and rendering from Python."""

from __future__ import annotations

import numpy as np
import pytest

import delmesh


def exact_sphere_geodesic(V, source):
    R = np.linalg.norm(V, axis=1).mean()
    cos = np.clip(V @ V[source] / R**2, -1.0, 1.0)
    return R * np.arccos(cos)


def test_construct_makes_a_perturbed_sphere_delaunay():
    V, F = delmesh.generate("perturbed-icosphere", faces=2000, seed=4)
    assert delmesh.metrics(V, F)["nld_edges"] > 0
    V2, F2, info = delmesh.construct(V, F)
    m = delmesh.metrics(V2, F2, ref=(V, F))
    assert m["nld_edges"] == 0 == info["nld_after"]
    assert info["nld_before"] == delmesh.metrics(V, F)["nld_edges"]
    assert m["euler_characteristic"] == 2
    assert m["hausdorff_rel"] <= 1e-3


def test_construct_with_delta_zero_keeps_every_input_vertex():
    V, F = delmesh.generate("perturbed-torus", faces=1500, seed=2)
    V2, F2, info = delmesh.construct(V, F, delta=0.0)
    assert info["collapses"] == 0
    assert delmesh.metrics(V2, F2)["nld_edges"] == 0
    # Original vertices keep their positions (they may be renumbered, so compare as sets).
    kept = {tuple(p) for p in V2}
    assert all(tuple(p) in kept for p in V)


def test_a_mesh_without_area_raises_a_mesh_array_error():
    V = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]], dtype=float)
    F = np.array([[0, 1, 2], [1, 3, 2]])
    with pytest.raises(delmesh.MeshArrayError, match="no area"):
        delmesh.construct(V, F)
    with pytest.raises(delmesh.MeshArrayError, match="no area"):
        delmesh.simplify(V, F, ratio=0.5)


def test_a_pillow_is_refused_not_corrupted():
    # Two faces on one vertex triple: construct and simplify returned a non-manifold mesh.
    V = np.array([[0, 0, 0], [2, 0, 0], [1, 0.3, 0]], dtype=float)
    F = np.array([[0, 1, 2], [0, 2, 1]])
    for run in (lambda: delmesh.construct(V, F), lambda: delmesh.simplify(V, F, ratio=0.5)):
        with pytest.raises(delmesh.NonManifoldError, match="same three vertices"):
            run()


def test_construct_rejects_both_delta_forms():
    V, F = delmesh.generate("icosphere", faces=80)
    with pytest.raises(delmesh.DelmeshError):
        delmesh.construct(V, F, delta=0.1, delta_factor=2.0)


@pytest.mark.parametrize(
    "options, message",
    [
        ({"max_hausdorff": -1}, r"^max_hausdorff: -1.0 is not a finite number >= 0$"),
        ({"max_hausdorff": float("inf")}, r"^max_hausdorff: inf is not"),
        ({"delta": -0.5}, r"^delta: -0.5 is not a finite number >= 0$"),
        ({"delta_factor": -1}, r"^delta_factor: -1.0 is not a finite number >= 0$"),
        ({"delta_factor": float("nan")}, r"^delta_factor: NaN is not"),
    ],
)
def test_bad_construct_options_are_named_by_their_keyword(options, message):
    V, F = delmesh.generate("icosphere", faces=80)
    with pytest.raises(delmesh.DelmeshError, match=message) as info:
        delmesh.construct(V, F, **options)
    assert isinstance(info.value, ValueError)


def test_construct_names_delta_factor_when_the_delta_it_gives_overflows():
    V, F = delmesh.generate("icosphere", faces=80)
    with pytest.raises(delmesh.DelmeshError, match=r"^delta_factor: 1e300 gives delta = inf"):
        delmesh.construct(V * 1e10, F, delta_factor=1e300)


def test_heat_distance_is_close_to_the_exact_sphere_geodesic():
    V, F = delmesh.generate("icosphere", faces=5000)
    solver = delmesh.HeatSolver(V, F)
    d = solver.distance(0)
    exact = exact_sphere_geodesic(V, 0)
    far = exact > 0.1
    rel = np.abs(d[far] - exact[far]) / exact[far]
    assert rel.mean() < 0.03
    # A second query reuses the factorization and agrees with the one-off helper.
    assert np.allclose(solver.distance([7]), delmesh.heat_distance(V, F, 7), atol=1e-12)
    assert d[0] == pytest.approx(0.0, abs=1e-9)


def test_heat_rejects_bad_sources():
    V, F = delmesh.generate("icosphere", faces=80)
    solver = delmesh.HeatSolver(V, F)
    with pytest.raises(delmesh.MeshArrayError, match="source 0"):
        solver.distance([len(V)])
    # Beyond int64: the range check comes before any conversion.
    with pytest.raises(delmesh.MeshArrayError, match=f"^source 1: vertex 9223372036854775809 is outside 0..{len(V)}$"):
        solver.distance(np.array([0, 2**63 + 1], dtype=np.uint64))
    with pytest.raises(delmesh.MeshArrayError, match="source 0: vertex -1"):
        solver.distance(-1)
    with pytest.raises(delmesh.DelmeshError, match="^sources is empty: give at least one vertex index$"):
        solver.distance([])
    with pytest.raises(delmesh.DelmeshError, match=r"^sources must be a vertex index or a 1-D sequence of them, not shape \(2, 2\)$"):
        solver.distance(np.array([[0, 1], [2, 3]]))
    with pytest.raises(delmesh.DelmeshError, match="boundary"):
        delmesh.HeatSolver(V, F, boundary="sideways")


def test_heat_t_coef_out_of_range_is_one_short_line():
    V, F = delmesh.generate("icosphere", faces=80)
    with pytest.raises(delmesh.DelmeshError, match=r"^t_coef must be in \[1e-4, 1e4\], not 1e-300$"):
        delmesh.HeatSolver(V, F, t_coef=1e-300)
    with pytest.raises(delmesh.DelmeshError, match=r"not 1e300$"):
        delmesh.heat_distance(V, F, 0, t_coef=1e300)


def test_render_returns_an_image_with_red_exactly_when_nld(tmp_path):
    V, F = delmesh.generate("perturbed-icosphere", faces=2000)
    red = lambda img: np.count_nonzero((img == [255, 0, 0]).all(axis=2))
    img = delmesh.render(V, F, size=(200, 160), highlight_nld=True)
    assert img.shape == (160, 200, 3) and img.dtype == np.uint8
    assert red(img) > 0
    V2, F2, _ = delmesh.construct(V, F)
    path = tmp_path / "d.png"
    img2 = delmesh.render(V2, F2, path, size=(200, 160), highlight_nld=True)
    assert red(img2) == 0
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(delmesh.MeshFileError):
        delmesh.render(V2, F2, path)
    with pytest.raises(delmesh.MeshArrayError):
        delmesh.render(V, F, scalar=np.zeros(3))


def test_render_writes_only_png_names(tmp_path):
    V, F = delmesh.generate("icosphere", faces=80)
    for name in ["r.jpg", "r.obj", "r", "r.png.txt"]:
        with pytest.raises(delmesh.MeshFileError, match=f"{name}: the picture is PNG: name it .png$"):
            delmesh.render(V, F, tmp_path / name, size=(16, 16))
        assert not (tmp_path / name).exists()
    delmesh.render(V, F, tmp_path / "r.PNG", size=(16, 16))
    assert (tmp_path / "r.PNG").read_bytes()[:4] == b"\x89PNG"


def test_render_scalar_range_is_the_legend_of_comparable_pictures():
    V, F = delmesh.generate("icosphere", faces=1280)
    d = delmesh.heat_distance(V, F, [0])
    own = delmesh.render(V, F, size=(120, 120), scalar=d, isolines=6)
    same = delmesh.render(V, F, size=(120, 120), scalar=d, scalar_range=(d.min(), d.max()), isolines=6)
    assert (own == same).all()
    wide = delmesh.render(V, F, size=(120, 120), scalar=d, scalar_range=(0.0, 3 * d.max()), isolines=6)
    assert not (own == wide).all()
    for bad in [(1.0, 0.0), (0.0, float("nan")), (None, 1.0), 5.0]:
        with pytest.raises(delmesh.DelmeshError, match="scalar_range"):
            delmesh.render(V, F, size=(16, 16), scalar=d, scalar_range=bad)


def test_simplify_reaches_the_target_and_stays_delaunay():
    V, F = delmesh.generate("perturbed-icosphere", faces=2000, seed=5)
    V2, F2, info = delmesh.simplify(V, F, ratio=0.5)
    m = delmesh.metrics(V2, F2)
    assert info["reached"] and m["vertices"] == info["target"] == round(0.5 * len(V))
    assert m["nld_edges"] == 0 and m["euler_characteristic"] == 2
    with pytest.raises(delmesh.DelmeshError):
        delmesh.simplify(V, F)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda V, F: delmesh.simplify(V, F, ratio=True), "^ratio must be a real number, not True$"),
        (lambda V, F: delmesh.simplify(V, F, ratio=0.5, min_angle=np.bool_(True)), "^min_angle must be a real number"),
        (lambda V, F: delmesh.simplify(V, F, ratio=0.5, max_hausdorff=False), "^max_hausdorff must be a real number"),
        (lambda V, F: delmesh.simplify(V, F, ratio=0.5, feature_angle="30"), "^feature_angle must be a real number, not '30'$"),
        (lambda V, F: delmesh.construct(V, F, delta=True), "^delta must be a real number"),
        (lambda V, F: delmesh.construct(V, F, delta_factor=True), "^delta_factor must be a real number"),
        (lambda V, F: delmesh.construct(V, F, max_hausdorff=True), "^max_hausdorff must be a real number"),
        (lambda V, F: delmesh.generate("perturbed-torus", perturb=True), "^perturb must be a real number"),
        (lambda V, F: delmesh.HeatSolver(V, F, t_coef=True), "^t_coef must be a real number"),
        (lambda V, F: delmesh.render(V, F, view=(True, 0.0)), "^view must be a real number"),
    ],
)
def test_bools_are_not_numbers(call, message):
    V, F = delmesh.generate("icosphere", faces=80)
    with pytest.raises(delmesh.DelmeshError, match=message):
        call(V, F)


def test_simplify_flags_must_be_bools():
    V, F = delmesh.generate("icosphere", faces=80)
    for flag in ["fit", "relax", "lock_boundary", "exchange", "quality_retry", "polish"]:
        with pytest.raises(TypeError, match=flag):
            delmesh.simplify(V, F, ratio=0.5, **{flag: "no"})
        with pytest.raises(TypeError, match=flag):
            delmesh.simplify(V, F, ratio=0.5, **{flag: 0})
    _, _, info = delmesh.simplify(V, F, ratio=0.5, fit=np.bool_(False))
    assert info["fit_moved"] == 0
    # Numbers of numpy's kinds are still numbers.
    delmesh.simplify(V, F, ratio=np.float32(0.5), min_angle=np.int64(5))


def test_simplify_fit_and_relax_false_keep_input_positions():
    V, F = delmesh.generate("perturbed-icosphere", faces=2000, seed=5)
    V2, _, info = delmesh.simplify(V, F, ratio=0.3, fit=False, relax=False)
    assert info["fit_moved"] == 0 and info["relax_moved"] == 0
    inputs = {tuple(p) for p in np.asarray(V).tolist()}
    assert all(tuple(p) in inputs for p in np.asarray(V2).tolist())
    V3, F3, info3 = delmesh.simplify(V, F, ratio=0.3)
    assert info3["fit_moved"] > 0 and delmesh.metrics(V3, F3)["nld_edges"] == 0


def test_simplify_exchange_keyword():
    x, y = np.meshgrid(np.linspace(0, 1, 41), np.linspace(0, 1, 41))
    z = 0.05 * np.sin(3 * x) * np.cos(2 * y)
    V = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    at = lambda i, j: j * 41 + i
    F = np.array(
        [t for j in range(40) for i in range(40)
         for t in ([at(i, j), at(i + 1, j), at(i + 1, j + 1)],
                   [at(i, j), at(i + 1, j + 1), at(i, j + 1)])]
    )
    V1, F1, off = delmesh.simplify(V, F, ratio=0.3, exchange=False)
    V2, F2, on = delmesh.simplify(V, F, ratio=0.3)
    assert off["exchanges"] == 0 and on["exchanges"] > 0
    assert len(V2) == len(V1) and delmesh.metrics(V2, F2)["nld_edges"] == 0
    assert on["hausdorff_rel"] < off["hausdorff_rel"]


def test_simplify_polish_keyword():
    # The peak polish (docs/simplification.md, "The peak polish"): on a perturbed torus at 20%
    # it lowers the certified distance; polish=False moves nothing.
    V, F = delmesh.generate("perturbed-torus", faces=4000)
    V1, F1, off = delmesh.simplify(V, F, ratio=0.2, polish=False, quality_retry=False)
    V2, F2, on = delmesh.simplify(V, F, ratio=0.2, quality_retry=False)
    assert off["polish_moved"] == 0 and on["polish_moved"] > 0
    assert len(V2) == len(V1) and delmesh.metrics(V2, F2)["nld_edges"] == 0
    certified = lambda V_, F_: delmesh.metrics(V_, F_, ref=(V, F), certified=True)
    assert certified(V2, F2)["hausdorff_certified_upper_rel"] < 0.95 * certified(V1, F1)[
        "hausdorff_certified_upper_rel"
    ]


def _grid_cube(n):
    """The unit cube, each face an n x n grid of squares split in two, outward."""
    index, V, F = {}, [], []

    def vid(p):
        if p not in index:
            index[p] = len(V)
            V.append([c / n for c in p])
        return index[p]

    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        for side in (0, n):
            for u in range(n):
                for v in range(n):
                    def at(du, dv):
                        p = [0, 0, 0]
                        p[a], p[b], p[c] = side, u + du, v + dv
                        return vid(tuple(p))

                    q = [at(0, 0), at(1, 0), at(1, 1), at(0, 1)]
                    if side == n:
                        F += [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
                    else:
                        F += [[q[0], q[2], q[1]], [q[0], q[3], q[2]]]
    return np.array(V, dtype=float), np.array(F)


def test_simplify_quality_retry_keyword():
    # A gridded cube's creases go down to about 11 degrees under the default floor; the retry
    # with the floor at 15 degrees keeps its output (docs/simplification.md, "The quality retry").
    V, F = _grid_cube(20)
    V1, F1, off = delmesh.simplify(V, F, ratio=0.5, quality_retry=False)
    V2, F2, on = delmesh.simplify(V, F, ratio=0.5)
    assert off["quality_retry_floor_deg"] is None and not off["quality_retry_kept"]
    assert on["quality_retry_floor_deg"] == 15.0 and on["quality_retry_kept"]
    a_off = delmesh.metrics(V1, F1)["min_angle_deg"]
    m = delmesh.metrics(V2, F2)
    assert m["min_angle_deg"] > a_off and m["nld_edges"] == 0 and len(V2) == len(V1)
    assert on["hausdorff_rel"] <= 1.01 * off["hausdorff_rel"] + 1e-12


def test_simplify_angle_lift_reaches_the_floor_on_rounded_cube():
    # The angle lift (docs/simplification.md, "The angle lift"): rounded_cube.stl at 50% keeps
    # a 7.07-degree face without the exchanges, and none below the 10-degree floor with them.
    import pathlib
    import warnings

    path = pathlib.Path(__file__).resolve().parents[4] / "shared" / "meshes" / "rounded_cube.stl"
    if not path.is_file():
        warnings.warn(f"SKIP: {path} absent")
        pytest.skip(f"{path} absent")
    V, F = delmesh.read_mesh(path)
    V1, F1, off = delmesh.simplify(V, F, ratio=0.5, exchange=False)
    V2, F2, on = delmesh.simplify(V, F, ratio=0.5)
    assert off["angle_lifts"] == 0 and on["angle_lifts"] > 0
    m = delmesh.metrics(V2, F2)
    assert m["min_angle_deg"] >= 10.0 > delmesh.metrics(V1, F1)["min_angle_deg"]
    assert m["nld_edges"] == 0 and len(V2) == len(V1)
    assert on["hausdorff_rel"] <= off["hausdorff_rel"]


def test_simplify_min_angle_floor():
    V, F = delmesh.generate("torus", faces=3000)
    V, F, _ = delmesh.construct(V, F)
    a_in = delmesh.metrics(V, F)["min_angle_deg"]
    _, _, free = delmesh.simplify(V, F, ratio=0.2, min_angle=0)
    V2, F2, info = delmesh.simplify(V, F, ratio=0.2, min_angle=20)
    assert info["reached"] and info["insertions"] == 0
    # The floor is soft (a removal below it is deferred, not refused): the report says the
    # floor the removals kept, and the output keeps at least that, or the input's own.
    kept = info["min_angle_floor_deg"]
    assert 0.0 < kept <= 20.0
    a_out = delmesh.metrics(V2, F2)["min_angle_deg"]
    assert a_out >= min(kept, a_in) - 1e-9
    assert a_out > free["min_angle_after_deg"]  # the floor is what kept the angles
    with pytest.raises(delmesh.DelmeshError, match="min_angle"):
        delmesh.simplify(V, F, ratio=0.5, min_angle=45)


@pytest.mark.parametrize(
    "options, message",
    [
        ({"ratio": 1.5}, "^ratio: 1.5 is not in"),
        ({"ratio": 0.5, "feature_angle": -10.0}, "^feature_angle: -10"),
        ({"ratio": 0.5, "max_hausdorff": float("nan")}, "^max_hausdorff: NaN"),
        ({"target_vertices": -1}, "^target_vertices must be >= 0, not -1"),
    ],
)
def test_bad_simplify_options_are_named_by_their_keyword(options, message):
    V, F = delmesh.generate("icosphere", faces=80)
    with pytest.raises(delmesh.DelmeshError, match=message) as info:
        delmesh.simplify(V, F, **options)
    assert isinstance(info.value, ValueError)


def bumpy_grid(n):
    """An open (n+1) x (n+1) height field: one boundary loop of 4 n vertices."""
    x, y = np.meshgrid(np.linspace(0, 1, n + 1), np.linspace(0, 1, n + 1))
    z = 0.05 * np.sin(5 * x) * np.cos(4 * y)
    V = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    i, j = np.meshgrid(np.arange(n), np.arange(n))
    a = (j * (n + 1) + i).ravel()
    b, c, d = a + 1, a + n + 2, a + n + 1
    F = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return V, F


def test_simplify_lock_boundary_false_removes_boundary_vertices():
    V, F = bumpy_grid(12)
    target = 24  # the boundary alone has 48 vertices
    _, _, locked = delmesh.simplify(V, F, target_vertices=target)
    assert not locked["reached"] and locked["stopped_short"]
    V2, F2, info = delmesh.simplify(V, F, target_vertices=target, lock_boundary=False)
    m = delmesh.metrics(V2, F2)
    assert info["reached"] and m["vertices"] == target
    assert m["nld_edges"] == 0 and m["boundary_loops"] == 1 and m["euler_characteristic"] == 1


def test_simplify_relax_raises_the_smallest_angle():
    V, F = delmesh.generate("perturbed-torus", faces=6000)
    V1, F1, plain = delmesh.simplify(V, F, ratio=0.2, fit=False, relax=False)
    V2, F2, info = delmesh.simplify(V, F, ratio=0.2, fit=False)
    assert plain["relax_moved"] == 0 and info["relax_moved"] > 0
    assert len(V2) == len(V1) and delmesh.metrics(V2, F2)["nld_edges"] == 0
    assert info["relax_min_angle_after_deg"] > info["relax_min_angle_before_deg"]
    assert delmesh.metrics(V2, F2)["min_angle_deg"] > delmesh.metrics(V1, F1)["min_angle_deg"]


def test_simplify_under_a_tight_bound_stays_delaunay_on_a_non_delaunay_input():
    # Found by a sweep: 35 031 vertices from 2 522 and 4 105 NLD edges left, before the run on
    # the input made Delaunay first (info["constructed_first"]).
    V, F = delmesh.generate("perturbed-uv-sphere", faces=5000)
    V2, F2, info = delmesh.simplify(V, F, ratio=0.5, max_hausdorff=1e-4)
    assert info["constructed_first"] is True
    assert info["nld_after"] == 0 and delmesh.metrics(V2, F2)["nld_edges"] == 0
    assert len(V2) < 3 * len(V)
    assert not info["above_bound"]
    assert delmesh.metrics(V2, F2, ref=(V, F))["hausdorff_rel"] <= 1.05e-4


def test_simplify_stops_short_on_a_tetrahedron():
    V = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=float)
    F = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])
    V2, F2, info = delmesh.simplify(V, F, target_vertices=2)
    assert not info["reached"] and info["stopped_short"]
    assert len(V2) == 4


def test_heat_sources_must_be_integer_indices():
    V, F = delmesh.generate("icosphere", faces=80)
    for bad in (1.5, [0.0, 2.0], True):
        with pytest.raises(delmesh.DelmeshError, match="integer vertex indices"):
            delmesh.heat_distance(V, F, bad)
    assert delmesh.heat_distance(V, F, np.array([5], dtype=np.int32))[5] == pytest.approx(0.0, abs=1e-12)


def test_metrics_refuses_an_unbounded_sample_count():
    V, F = delmesh.generate("icosphere", faces=80)
    with pytest.raises(delmesh.DelmeshError, match="samples must be at most"):
        delmesh.metrics(V, F, ref=(V, F), samples=10**12)


def test_metrics_certifies_the_hausdorff_distance_on_request():
    V, F = delmesh.generate("perturbed-icosphere", faces=1280, seed=2)
    RV, RF = delmesh.generate("icosphere", faces=1280)
    m = delmesh.metrics(V, F, ref=(RV, RF), certified=True)
    assert m["hausdorff_certified_converged"] is True
    lower, upper = m["hausdorff_certified_lower"], m["hausdorff_certified_upper"]
    assert 0 < lower <= upper <= lower * 1.001 + 1e-15
    assert m["hausdorff"] <= upper * (1 + 1e-12)
    assert m["hausdorff_certified_upper_rel"] == pytest.approx(upper / delmesh.metrics(RV, RF)["bbox_diagonal"])
    assert "hausdorff_certified_upper" not in delmesh.metrics(V, F, ref=(RV, RF))
    with pytest.raises(delmesh.DelmeshError, match="needs ref"):
        delmesh.metrics(V, F, certified=True)
    with pytest.raises(TypeError, match="certified"):
        delmesh.metrics(V, F, ref=(RV, RF), certified="yes")


def test_simplify_reports_progress_through_each_phase():
    V, F = delmesh.generate("perturbed-icosphere", faces=4000, seed=1)
    seen = []
    _, _, info = delmesh.simplify(V, F, ratio=0.3, progress=seen.append)
    phases = [d["phase"] for d in seen]
    assert phases[0] == "removing"
    assert phases[-1] == "measuring"
    # Each later phase is reported when it starts, in order.
    later = [p for p in phases if p != "removing"]
    assert later == ["relaxing", "fitting", "exchanging", "polishing", "measuring"]
    assert seen[-1]["vertices"] == info["vertices_out"] == seen[-1]["target"]
    assert set(seen[0]) == {"phase", "step", "vertices", "target", "nld_edges"}


def test_an_exception_in_progress_stops_the_run_and_propagates():
    V, F = delmesh.generate("perturbed-icosphere", faces=40_000, seed=5)

    class Stop(Exception):
        pass

    calls = []

    def stop(info):
        calls.append(info)
        raise Stop("enough")

    with pytest.raises(Stop, match="enough"):
        delmesh.simplify(V, F, ratio=0.1, progress=stop)
    # Its poles' needle fans take more than the 4096 queue pops between two reports.
    V, F = delmesh.generate("perturbed-uv-sphere", faces=40_000, seed=5)
    with pytest.raises(Stop, match="enough"):
        delmesh.construct(V, F, progress=stop)
    # One call each: the run stopped at the report that raised.
    assert len(calls) == 2
    assert set(calls[1]) == {"pops", "queue_len", "vertices"}
    with pytest.raises(delmesh.DelmeshError, match="progress must be callable"):
        delmesh.simplify(V, F, ratio=0.1, progress=3)


_INTERRUPTED_RUN = """
import os, signal, threading, delmesh
V, F = delmesh.generate("perturbed-icosphere", faces=300_000, seed=1)
seen = []
threading.Timer(0.6, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
try:
    delmesh.simplify(V, F, ratio=0.1, progress=seen.append)
    print("finished", seen[-1]["phase"])
except KeyboardInterrupt:
    last = seen[-1]
    print("interrupted", last["phase"], last["vertices"] > last["target"])
"""


def test_ctrl_c_interrupts_a_long_simplification():
    """Ctrl-C raises KeyboardInterrupt during the removals, not after the whole run (the run
    goes on a thread of its own, the calling thread runs the signal handlers)."""
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-c", _INTERRUPTED_RUN], capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["interrupted", "removing", "True"], out.stdout


_INTERRUPTED_COMPARISON = """
import os, signal, threading, time, delmesh
V, F = delmesh.generate("perturbed-icosphere", faces=2000, seed=1)
threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
start = time.perf_counter()
try:
    # 100 million samples per surface: about a minute of queries.
    delmesh.metrics(V, F, ref=(V, F), samples=100_000_000)
    print("finished")
except KeyboardInterrupt:
    print("interrupted", time.perf_counter() - start < 10)
"""


def test_ctrl_c_interrupts_a_long_comparison():
    """The comparison cannot stop part way: it runs on a thread of its own, and Ctrl-C raises
    KeyboardInterrupt in the calling thread at once (the heat solver's calls do the same)."""
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-c", _INTERRUPTED_COMPARISON], capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["interrupted", "True"], out.stdout

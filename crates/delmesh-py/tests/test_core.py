"""Tests of the Python front end: arrays in and out, files, metrics, and bad input."""

from __future__ import annotations

import math
import pathlib
import warnings

import numpy as np
import pytest

import delmesh

ROOT = pathlib.Path(__file__).resolve().parents[3]
SHARED = ROOT.parent / "shared" / "meshes"


def shared_meshes():
    if not SHARED.is_dir():
        warnings.warn(f"SKIP: {SHARED} absent, shared-mesh tests skipped")
        return []
    return sorted(p for p in SHARED.iterdir() if p.suffix in {".off", ".obj", ".stl", ".ply"})


# The counts published in ../shared/meshes/README.md (measured there independently).
EXPECTED = {
    "3holes.off": (3596, 7200, -4, 245),
    "bumpy.off": (1250, 2496, 2, 0),
    "bunny.off": (3485, 6966, 2, 976),
    "camelhead.off": (11381, 22704, 1, 4881),
    "cheburashka.off": (6669, 13334, 2, 1284),
    "cross.stl": (638, 1316, -20, 144),
    "decimated-knight.off": (502, 1000, 2, 137),
    "elephant.obj": (6034, 12064, 2, 890),
    "fandisk.off": (7229, 14454, 2, 72),
    "fertility.off": (4494, 9000, -6, 1434),
    "halftunnel.off": (831, 1568, -1, 417),
    "rounded_cube.stl": (804, 1604, 2, 117),
}


# Meshes stored as quads, whose triangulation (and so NLD count) is a choice.
QUAD_MESHES = {"halftunnel.off"}


def numpy_volume_area(V, F):
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    volume = np.einsum("ij,ij->i", np.cross(a, b), c).sum() / 6.0
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
    return volume, area


def numpy_nld(V, F):
    """Counts interior edges whose opposite angles sum to more than pi + 1e-9."""
    edges = {}
    for f, tri in enumerate(F):
        for k in range(3):
            i, j, apex = tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]
            edges.setdefault((min(i, j), max(i, j)), []).append(apex)
    count = 0
    for (i, j), apexes in edges.items():
        if len(apexes) != 2:
            continue
        total = 0.0
        for k in apexes:
            u, w = V[i] - V[k], V[j] - V[k]
            total += math.atan2(np.linalg.norm(np.cross(u, w)), np.dot(u, w))
        count += total > math.pi + 1e-9
    return count


@pytest.mark.parametrize("path", shared_meshes(), ids=lambda p: p.name)
def test_shared_mesh_counts_volume_area(path):
    V, F = delmesh.read_mesh(path)
    assert V.dtype == np.float64 and V.shape[1] == 3
    assert F.dtype == np.int64 and F.shape[1] == 3
    m = delmesh.metrics(V, F)
    if path.name in EXPECTED:
        nv, nf, chi, nld = EXPECTED[path.name]
        assert (m["vertices"], m["faces"], m["euler_characteristic"]) == (nv, nf, chi)
        if path.name in QUAD_MESHES:
            # The README split each quad along one diagonal; our ear clipping may pick the other,
            # so only our own independent count below is exact. Ours must not be worse.
            assert m["nld_edges"] <= nld
        else:
            assert m["nld_edges"] == nld
    assert m["nld_edges"] == numpy_nld(V, F)
    volume, area = numpy_volume_area(V, F)
    assert m["area"] == pytest.approx(area, rel=1e-9)
    if m["closed"]:
        assert m["volume"] == pytest.approx(volume, rel=1e-9)
        assert m["r"] == pytest.approx(area / volume, rel=1e-9)
    else:
        assert m["volume"] is None


def test_generate_and_round_trip_every_format(tmp_path):
    V, F = delmesh.generate("cad-box-with-hole", faces=2000)
    m = delmesh.metrics(V, F)
    assert m["closed"] and m["euler_characteristic"] == 0
    for ext in ["obj", "off", "ply", "stl"]:
        out = tmp_path / f"box.{ext}"
        delmesh.write_mesh(out, V, F)
        V2, F2 = delmesh.read_mesh(out)
        assert len(F2) == len(F)
        m2 = delmesh.metrics(V2, F2)
        # Binary STL stores float32 coordinates; the other formats keep every float64 bit.
        rel = 1e-6 if ext == "stl" else 1e-12
        assert m2["volume"] == pytest.approx(m["volume"], rel=rel)
        assert m2["nld_edges"] == m["nld_edges"]


def test_binary_stl_keeps_a_delaunay_mesh_delaunay(tmp_path):
    # The construction of bunny.off is Delaunay in float64; rounded to float32 as binary STL
    # stores it, one edge tipped NLD before write_mesh mended it (docs/construction.md,
    # "Single-precision output").
    path = SHARED / "bunny.off"
    if not path.is_file():
        warnings.warn(f"SKIP: {path} absent")
        pytest.skip(f"{path} absent")
    V, F = delmesh.read_mesh(path)
    V2, F2, info = delmesh.construct(V, F)
    assert info["nld_after"] == 0
    rounded = V2.astype(np.float32).astype(np.float64)
    assert delmesh.metrics(rounded, F2)["nld_edges"] > 0, "the rounding alone tips an edge"
    out = tmp_path / "bunny.stl"
    delmesh.write_mesh(out, V2, F2)
    V3, F3 = delmesh.read_mesh(out)
    assert len(F3) == len(F2) and delmesh.metrics(V3, F3)["nld_edges"] == 0


def test_write_refuses_existing_file_unless_overwrite(tmp_path):
    V, F = delmesh.generate("icosphere", faces=80)
    out = tmp_path / "s.off"
    delmesh.write_mesh(out, V, F)
    with pytest.raises(delmesh.MeshFileError):
        delmesh.write_mesh(out, V, F)
    delmesh.write_mesh(out, V, F, overwrite=True)


def test_write_refuses_a_mesh_without_faces(tmp_path):
    # No reader accepts the empty file such a mesh would make.
    for ext in ["obj", "off", "ply", "stl"]:
        out = tmp_path / f"empty.{ext}"
        with pytest.raises(delmesh.MeshArrayError, match=f"empty.{ext}: F has no faces"):
            delmesh.write_mesh(out, np.zeros((0, 3)), np.zeros((0, 3), np.int64))
        with pytest.raises(delmesh.MeshArrayError, match="F has no faces"):
            delmesh.write_mesh(out, np.eye(3), np.zeros((0, 3), np.int64))
        assert not out.exists()


def test_any_integer_dtype_for_faces():
    V, F = delmesh.generate("icosphere", faces=80)
    expected = delmesh.metrics(V, F)["nld_edges"]
    for dtype in [np.int32, np.uint32, np.int16, np.uint64, np.int64]:
        assert delmesh.metrics(V.astype(np.float32), F.astype(dtype))["faces"] == len(F)
        assert delmesh.metrics(V, F.astype(dtype))["nld_edges"] == expected


def test_reference_comparison_of_a_mesh_with_itself():
    V, F = delmesh.generate("perturbed-icosphere", faces=1280)
    m = delmesh.metrics(V, F, ref=(V, F))
    assert m["delta_r"] == pytest.approx(0.0, abs=1e-12)
    assert m["hausdorff_rel"] < 1e-9
    assert m["mean_distance_rel"] < 1e-9
    assert delmesh.metrics(V * 1.01, F, ref=(V, F))["hausdorff_rel"] > 1e-3


@pytest.mark.parametrize(
    "V, F, message",
    [
        (np.zeros((3, 2)), [[0, 1, 2]], "shape"),
        (np.zeros((3, 3)), [[0, 1]], "shape"),
        (np.zeros((3, 3)), [[0.0, 1.0, 2.0]], "integer dtype"),
        (np.zeros((3, 3)), [[0, 1, 3]], "row 0"),
        (np.zeros((3, 3)), [[0, 1, 2], [0, -1, 2]], "row 1"),
        (np.array([[0, 0, 0], [1, 0, np.nan], [0, 1, 0]]), [[0, 1, 2]], "row 1"),
        (np.array([[0, 0, 0], [1, 0, 0], [0, np.inf, 0]]), [[0, 1, 2]], "row 2"),
        (np.array([["a", "b", "c"]] * 3), [[0, 1, 2]], "real numbers"),
        (np.zeros((3, 3)), np.array([[0, 1, 2**63 + 5]], dtype=np.uint64), "row 0"),
        (np.zeros((3, 3), dtype="m8[s]"), [[0, 1, 2]], "real numbers, not dtype timedelta64"),
        (np.zeros((3, 3)), np.array([[0, 1, 2]], dtype="m8[s]"), "integer dtype, not timedelta64"),
    ],
)
def test_bad_arrays_raise_value_errors_naming_the_row(V, F, message):
    with pytest.raises(delmesh.MeshArrayError, match=message) as info:
        delmesh.metrics(V, F)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("scale", [1e100, 1e-100])
def test_coordinates_beyond_the_computable_range_raise(scale):
    V, F = delmesh.generate("icosphere", faces=320)
    for call in (delmesh.metrics, lambda V, F: delmesh.simplify(V, F, ratio=0.5)):
        with pytest.raises(delmesh.MeshArrayError, match="rescale the mesh"):
            call(V * scale, F)
    delmesh.simplify(V * 1e20, F, ratio=0.5)  # within the range


def test_bad_files_raise_mesh_file_errors(tmp_path):
    empty = tmp_path / "empty.off"
    empty.write_bytes(b"")
    with pytest.raises(delmesh.MeshFileError, match="empty.off"):
        delmesh.read_mesh(empty)
    garbage = tmp_path / "garbage.obj"
    garbage.write_bytes(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    with pytest.raises(delmesh.MeshFileError, match="line 4"):
        delmesh.read_mesh(garbage)
    with pytest.raises(delmesh.MeshFileError, match="extension"):
        delmesh.read_mesh(tmp_path / "mesh.xyz")
    with pytest.raises(delmesh.MeshFileError):
        delmesh.read_mesh(tmp_path / "missing.off")


def test_non_manifold_file_needs_repair(tmp_path):
    # Three triangles on the edge (0, 1).
    path = tmp_path / "fin.off"
    path.write_text("OFF\n5 3 0\n0 0 0\n1 0 0\n0 1 0\n0 -1 0\n0 0 1\n3 0 1 2\n3 1 0 3\n3 0 1 4\n")
    with pytest.raises(delmesh.NonManifoldError, match="non-manifold") as info:
        delmesh.read_mesh(path)
    # The hint names the keyword, not the command line's --repair.
    assert "pass repair=True to drop the extra faces" in str(info.value)
    assert "--repair" not in str(info.value)
    V, F = delmesh.read_mesh(path, repair=True)
    assert len(F) == 2


def test_generate_refuses_a_perturbation_beyond_the_coordinate_range():
    # The noise is a fraction of the edge length, unbounded (as for `generate --perturb`); a
    # mesh that every other function would refuse is refused here, naming perturb.
    with pytest.raises(delmesh.DelmeshError, match="^perturb 1e300 moves vertices beyond") as info:
        delmesh.generate("perturbed-torus", faces=500, perturb=1e300)
    assert isinstance(info.value, ValueError)
    V, F = delmesh.generate("perturbed-torus", faces=500, perturb=1e20)
    assert delmesh.metrics(V, F)["faces"] == len(F)


def test_unknown_generator_kind():
    with pytest.raises(delmesh.DelmeshError, match="unknown mesh kind"):
        delmesh.generate("teapot")


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda V, F: delmesh.generate("icosphere", faces=-1), "faces must be >= 0"),
        (lambda V, F: delmesh.generate("icosphere", seed=2.5), "seed must be a non-negative integer"),
        (lambda V, F: delmesh.metrics(V, F, ref=(V, F), samples=-5), "samples must be >= 0"),
        (lambda V, F: delmesh.construct(V, F, max_insertions=-1), "max_insertions must be >= 0"),
        (lambda V, F: delmesh.render(V, F, size=(10,)), "size must be a pair"),
        (lambda V, F: delmesh.render(V, F, size=(-1, 5)), "size must be >= 0"),
        (lambda V, F: delmesh.render(V, F, isolines=True), "isolines must be a non-negative integer"),
        (lambda V, F: delmesh.simplify(V, F, target_vertices=2.5), "target_vertices must be a non-negative"),
        # Beyond the Rust type (or the library's own limit): the binding would raise a bare
        # OverflowError naming nothing.
        (lambda V, F: delmesh.simplify(V, F, target_vertices=2**63), "^target_vertices must be at most 9223372036854775807, not 9223372036854775808$"),
        (lambda V, F: delmesh.construct(V, F, max_insertions=2**64), "^max_insertions must be at most 4611686018427387903, not"),
        (lambda V, F: delmesh.metrics(V, F, samples=2**64), "^samples must be at most 100000000, not"),
        (lambda V, F: delmesh.metrics(V, F, seed=2**64), "^seed must be at most 18446744073709551615, not"),
        (lambda V, F: delmesh.generate("torus", faces=2**64), "^faces must be at most 20000000, not"),
        (lambda V, F: delmesh.generate("torus", faces=20_000_001), "^faces must be at most 20000000, not"),
        (lambda V, F: delmesh.generate("perturbed-torus", seed=2**64), "^seed must be at most 18446744073709551615, not"),
        (lambda V, F: delmesh.render(V, F, size=(2**32, 1)), "^size must be at most 16384, not 4294967296$"),
        (lambda V, F: delmesh.render(V, F, isolines=2**64), "^isolines must be at most 67108864, not"),
    ],
)
def test_bad_counts_raise_delmesh_errors(call, message):
    V, F = delmesh.generate("icosphere", faces=80)
    with pytest.raises(delmesh.DelmeshError, match=message) as info:
        call(V, F)
    assert isinstance(info.value, ValueError)


def test_the_largest_counts_are_accepted():
    V, F = delmesh.generate("icosphere", faces=80)
    assert delmesh.metrics(V, F, ref=(V, F), seed=2**64 - 1)["hausdorff_rel"] < 1e-9
    assert delmesh.generate("perturbed-icosphere", faces=80, seed=2**64 - 1)[1].shape == (80, 3)
    _, _, info = delmesh.simplify(V, F, target_vertices=2**63 - 1)
    assert not info["reached"]

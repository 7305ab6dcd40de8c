"""delmesh: Delaunay mesh construction and simplification by minimal volume destruction.

Meshes are numpy arrays as in libigl: ``V`` float64 of shape ``(#V, 3)`` and ``F`` int64 of
shape ``(#F, 3)``. Any integer dtype is accepted for ``F`` and any real dtype for ``V``. Bad
arrays raise :class:`MeshArrayError`, bad files :class:`MeshFileError`, faces that cannot form
a manifold mesh :class:`NonManifoldError`; all are subclasses of :class:`DelmeshError`, itself a
``ValueError``.
"""

from __future__ import annotations

import json
import os
from typing import Any, Optional, Tuple

import numpy as np

from . import _delmesh
from ._delmesh import DelmeshError, MeshArrayError, MeshFileError, NonManifoldError

__all__ = [
    "DelmeshError",
    "MeshArrayError",
    "MeshFileError",
    "NonManifoldError",
    "read_mesh",
    "write_mesh",
    "metrics",
    "generate",
]

_INT64_MAX = np.iinfo(np.int64).max


def _as_vertices(V: Any, name: str = "V") -> np.ndarray:
    V = np.asarray(V)
    if V.ndim != 2 or V.shape[1] != 3:
        raise MeshArrayError(f"{name} must have shape (#V, 3), not {V.shape}")
    if not (np.issubdtype(V.dtype, np.floating) or np.issubdtype(V.dtype, np.integer)):
        raise MeshArrayError(f"{name} must be real numbers, not dtype {V.dtype}")
    V = np.ascontiguousarray(V, dtype=np.float64)
    bad = ~np.isfinite(V).all(axis=1)
    if bad.any():
        row = int(np.argmax(bad))
        raise MeshArrayError(f"{name} row {row} {V[row].tolist()} has a non-finite coordinate")
    return V


def _as_faces(F: Any, n_vertices: int, name: str = "F") -> np.ndarray:
    F = np.asarray(F)
    if F.ndim != 2 or F.shape[1] != 3:
        raise MeshArrayError(f"{name} must have shape (#F, 3), not {F.shape}")
    if not np.issubdtype(F.dtype, np.integer):
        raise MeshArrayError(f"{name} must have an integer dtype, not {F.dtype}")
    if F.size:
        # Check the range before casting, so that huge unsigned values cannot wrap around.
        bad = ((F < 0) | (F >= n_vertices)).any(axis=1)
        if bad.any():
            row = int(np.argmax(bad))
            raise MeshArrayError(
                f"{name} row {row} {F[row].tolist()} refers to a vertex outside 0..{n_vertices}"
            )
    return np.ascontiguousarray(F, dtype=np.int64)


def _mesh(V: Any, F: Any, prefix: str = "") -> Tuple[np.ndarray, np.ndarray]:
    V = _as_vertices(V, prefix + "V")
    return V, _as_faces(F, len(V), prefix + "F")


def read_mesh(path: "os.PathLike[str] | str", repair: bool = False) -> Tuple[np.ndarray, np.ndarray]:
    """Reads an OBJ, OFF, PLY or STL file into ``(V, F)``.

    The polygon soup is cleaned first (identical positions welded for STL, degenerate and
    duplicate faces dropped, unreferenced vertices dropped, polygons triangulated, faces
    oriented consistently and outward). With ``repair=True`` a non-manifold input is made
    manifold instead of raising :class:`NonManifoldError`.
    """
    (V, F), _report = _delmesh.read_mesh(os.fspath(path), repair)
    return V, F


def write_mesh(
    path: "os.PathLike[str] | str", V: Any, F: Any, overwrite: bool = False, binary: bool = True
) -> None:
    """Writes ``(V, F)`` atomically; the extension picks the format.

    An existing file is refused unless ``overwrite``; ``binary`` applies to PLY and STL.
    """
    V, F = _mesh(V, F)
    _delmesh.write_mesh(os.fspath(path), V, F, overwrite, binary)


def metrics(
    V: Any,
    F: Any,
    ref: Optional[Tuple[Any, Any]] = None,
    samples: Optional[int] = None,
    seed: Optional[int] = None,
) -> dict:
    """Measures a mesh; with ``ref=(V_ref, F_ref)`` also its distance to a reference.

    Returns the same dictionary as ``delmesh inspect --json`` (keys: docs/metrics.md).
    """
    V, F = _mesh(V, F)
    if ref is None:
        return json.loads(_delmesh.metrics_json(V, F, None, None, samples, seed))
    try:
        RV, RF = ref
    except (TypeError, ValueError):
        raise MeshArrayError("ref must be a (V, F) pair") from None
    RV, RF = _mesh(RV, RF, "ref ")
    return json.loads(_delmesh.metrics_json(V, F, RV, RF, samples, seed))


def generate(
    kind: str, faces: Optional[int] = None, seed: Optional[int] = None, perturb: Optional[float] = None
) -> Tuple[np.ndarray, np.ndarray]:
    """Generates a test mesh: ``icosphere``, ``uv-sphere``, ``torus``, ``perturbed-icosphere``,
    ``perturbed-uv-sphere``, ``perturbed-torus``, ``cad-cylinder`` or ``cad-box-with-hole``."""
    return _delmesh.generate_mesh(kind, faces, seed, perturb)

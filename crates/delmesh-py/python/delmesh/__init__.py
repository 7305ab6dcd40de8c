"""delmesh: Delaunay mesh construction and simplification by minimal volume destruction.

Meshes are numpy arrays as in libigl: ``V`` float64 of shape ``(#V, 3)`` and ``F`` int64 of
shape ``(#F, 3)``. Any integer dtype is accepted for ``F`` and any real dtype for ``V``. Bad
arrays raise :class:`MeshArrayError`, bad files :class:`MeshFileError`, faces that cannot form
a manifold mesh :class:`NonManifoldError`; all are subclasses of :class:`DelmeshError`, itself a
``ValueError``.
"""

from __future__ import annotations

import json
import numbers
import os
from typing import Any, Callable, Optional, Tuple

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
    "construct",
    "simplify",
    "HeatSolver",
    "heat_distance",
    "render",
]

# The largest values the binding's Rust types (i64, u64, usize) hold.
_INT64_MAX = int(np.iinfo(np.int64).max)
_UINT64_MAX = int(np.iinfo(np.uint64).max)
_USIZE_MAX = int(np.iinfo(np.uintp).max)
# The core budgets 2 * max_insertions + 4 * #E edits in a usize, which must not wrap.
_MAX_INSERTIONS = _USIZE_MAX // 4
# More isolines than the largest picture has pixels cannot be told apart (and the legend's
# tick count would overflow an i64 in the core).
_MAX_ISOLINES = int(_delmesh.MAX_PIXELS)


def _as_vertices(V: Any, name: str = "V") -> np.ndarray:
    V = np.asarray(V)
    if V.ndim != 2 or V.shape[1] != 3:
        raise MeshArrayError(f"{name} must have shape (#V, 3), not {V.shape}")
    # By kind: numpy counts timedelta64 as an integer type.
    if V.dtype.kind not in "iuf":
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
    if F.dtype.kind not in "iu":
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
    try:
        (V, F), _report = _delmesh.read_mesh(os.fspath(path), repair)
    except NonManifoldError as err:
        # The library's hint names the command line's flag.
        raise NonManifoldError(str(err).replace("use --repair to", "pass repair=True to")) from None
    return V, F


def write_mesh(
    path: "os.PathLike[str] | str", V: Any, F: Any, overwrite: bool = False, binary: bool = True
) -> None:
    """Writes ``(V, F)`` atomically; the extension picks the format.

    An existing file is refused unless ``overwrite``; ``binary`` applies to PLY and STL.
    Binary STL stores float32: the edges its rounding would make non-locally-Delaunay are
    mended first (a vertex moved by one float32 step, or a flat edge flipped), so a Delaunay
    mesh is written Delaunay. A mesh with no faces is refused: no reader accepts the file.
    """
    V, F = _mesh(V, F)
    if len(F) == 0:
        raise MeshArrayError(f"{os.fsdecode(path)}: F has no faces; a mesh file needs at least one")
    _delmesh.write_mesh(os.fspath(path), V, F, overwrite, binary)


def _count(name: str, value: Any, most: int) -> Optional[int]:
    """``value`` as an ``int`` in ``0..=most`` (``None`` stays ``None``); otherwise a
    :class:`DelmeshError` naming ``name`` (the binding's own conversion would raise an
    ``OverflowError`` or ``TypeError``, which ``except DelmeshError`` does not catch).
    ``most`` is what the Rust type holds, or the library's own limit when lower."""
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise DelmeshError(f"{name} must be a non-negative integer, not {value!r}")
    value = int(value)
    if value < 0:
        raise DelmeshError(f"{name} must be >= 0, not {value}")
    if value > most:
        raise DelmeshError(f"{name} must be at most {most}, not {value}")
    return value


def _real(name: str, value: Any) -> Optional[float]:
    """``value`` as a ``float`` (``None`` stays ``None``); otherwise a :class:`DelmeshError`
    naming ``name``. Bools are refused: the binding would take ``True`` as 1.0."""
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise DelmeshError(f"{name} must be a real number, not {value!r}")
    return float(value)


def _callable(name: str, value: Any) -> Any:
    """``value`` if it is ``None`` or callable; otherwise a :class:`DelmeshError` naming
    ``name`` now, not a ``TypeError`` at the run's first report."""
    if value is not None and not callable(value):
        raise DelmeshError(f"{name} must be callable (it is called with a dict), not {value!r}")
    return value


def _pair(name: str, value: Any) -> Tuple[Any, Any]:
    """``value`` as a pair, or a :class:`DelmeshError` naming ``name``."""
    try:
        a, b = value
    except (TypeError, ValueError):
        raise DelmeshError(f"{name} must be a pair, not {value!r}") from None
    return a, b


def metrics(
    V: Any,
    F: Any,
    ref: Optional[Tuple[Any, Any]] = None,
    samples: Optional[int] = None,
    seed: Optional[int] = None,
    certified: bool = False,
) -> dict:
    """Measures a mesh; with ``ref=(V_ref, F_ref)`` also its distance to a reference.

    Returns the same dictionary as ``delmesh inspect --json`` (keys: docs/metrics.md). With
    ``certified=True`` (and ``ref``) it also has the certified Hausdorff distance
    (``hausdorff_certified_lower``/``_upper`` and their ``_rel``, ``_converged``), as
    ``inspect --certified``: slower than the sampled ``hausdorff``, which it bounds from above.
    """
    V, F = _mesh(V, F)
    samples = _count("samples", samples, int(_delmesh.MAX_SAMPLES))
    seed = _count("seed", seed, _UINT64_MAX)
    if ref is None:
        if certified is True or isinstance(certified, np.bool_) and certified:
            raise DelmeshError("certified=True needs ref=(V_ref, F_ref): there is nothing to certify")
        # Not bool(): the binding takes only bools, and says so.
        return json.loads(_delmesh.metrics_json(V, F, None, None, samples, seed, certified))
    try:
        RV, RF = ref
    except (TypeError, ValueError):
        raise MeshArrayError("ref must be a (V, F) pair") from None
    RV, RF = _mesh(RV, RF, "ref ")
    return json.loads(_delmesh.metrics_json(V, F, RV, RF, samples, seed, certified))


def generate(
    kind: str, faces: Optional[int] = None, seed: Optional[int] = None, perturb: Optional[float] = None
) -> Tuple[np.ndarray, np.ndarray]:
    """Generates a test mesh: ``icosphere``, ``uv-sphere``, ``torus``, ``perturbed-icosphere``,
    ``perturbed-uv-sphere``, ``perturbed-torus``, ``cad-cylinder`` or ``cad-box-with-hole``.

    At most 20 000 000 ``faces``; a ``perturb`` that moves vertices beyond ``|coordinate|
    <= 1e30`` is refused."""
    return _delmesh.generate_mesh(
        kind,
        _count("faces", faces, int(_delmesh.MAX_FACES)),
        _count("seed", seed, _UINT64_MAX),
        _real("perturb", perturb),
    )


def construct(
    V: Any,
    F: Any,
    delta: Optional[float] = None,
    delta_factor: Optional[float] = None,
    max_insertions: Optional[int] = None,
    flip_coplanar: bool = True,
    max_hausdorff: Optional[float] = None,
    progress: Optional[Callable[[dict], Any]] = None,
) -> Tuple[np.ndarray, np.ndarray, dict]:
    """Makes ``(V, F)`` a Delaunay mesh (the paper's Algorithm 1); returns ``(V, F, info)``.

    ``delta`` is the narrow-triangle threshold in mesh units (0: never collapse, so the surface
    is kept exactly; default ``2 * mean edge length * sin 15 deg``); ``delta_factor`` gives it as
    a multiple of ``l_min * sin(theta_min)`` instead. ``info`` is the construction report
    (``nld_before``, ``nld_after``, ``insertions``, ``collapses``, ``hausdorff_rel``, ...);
    ``info["stopped_short"]`` says why, if a bound stopped it before every edge was Delaunay.
    ``progress``, if given, is called about every 0.1 s with a dict (``pops``, ``queue_len``,
    ``vertices``); an exception it raises stops the run and propagates. Ctrl-C raises
    ``KeyboardInterrupt`` within about 0.1 s, and the run stops at its next report.
    """
    V, F = _mesh(V, F)
    (V2, F2), report = _delmesh.construct(
        V,
        F,
        _real("delta", delta),
        _real("delta_factor", delta_factor),
        _count("max_insertions", max_insertions, _MAX_INSERTIONS),
        flip_coplanar,
        _real("max_hausdorff", max_hausdorff),
        _callable("progress", progress),
    )
    return V2, F2, json.loads(report)


class HeatSolver:
    """Heat-method geodesic distance (Crane et al. 2013) on ``(V, F)``: the Cholesky
    factorizations are made once here, and :meth:`distance` answers any number of queries.

    ``t_coef`` is ``m`` in the time step ``t = m h^2`` (``h`` the mean edge length);
    ``boundary`` is ``"average"`` (default), ``"neumann"`` or ``"dirichlet"``.
    """

    def __init__(self, V: Any, F: Any, t_coef: float = 1.0, boundary: str = "average"):
        V, F = _mesh(V, F)
        self._n_vertices = len(V)
        self._solver = _delmesh.HeatSolver(V, F, _real("t_coef", t_coef), boundary)

    def distance(self, sources: Any) -> np.ndarray:
        """Distance from the nearest source vertex (an index or a sequence of them), per vertex;
        ``inf`` on components that hold no source."""
        shape_error = "sources must be a vertex index or a 1-D sequence of them"
        try:
            s = np.asarray(sources)
        except ValueError:  # a ragged sequence
            raise DelmeshError(shape_error) from None
        if s.ndim > 1:
            raise DelmeshError(f"{shape_error}, not shape {s.shape}")
        s = np.atleast_1d(s)
        if s.size == 0:
            raise DelmeshError("sources is empty: give at least one vertex index")
        if s.dtype.kind not in "iu":
            # 1.5 or True would otherwise be taken as vertex 1.
            raise DelmeshError(f"sources must be integer vertex indices, not {s.dtype}")
        # Here, before the binding's int64 conversion could overflow on a huge uint64.
        bad = (s < 0) | (s >= self._n_vertices)
        if bad.any():
            i = int(np.argmax(bad))
            raise MeshArrayError(f"source {i}: vertex {s[i]} is outside 0..{self._n_vertices}")
        return self._solver.distance(s.tolist())


def heat_distance(V: Any, F: Any, sources: Any, t_coef: float = 1.0, boundary: str = "average") -> np.ndarray:
    """One-off :class:`HeatSolver` query."""
    return HeatSolver(V, F, t_coef, boundary).distance(sources)


def render(
    V: Any,
    F: Any,
    path: "Optional[os.PathLike[str] | str]" = None,
    *,
    size: Tuple[int, int] = (800, 800),
    view: Tuple[float, float] = (30.0, 20.0),
    scalar: Any = None,
    scalar_range: Optional[Tuple[float, float]] = None,
    isolines: int = 0,
    wireframe: bool = False,
    highlight_nld: bool = False,
    smooth: bool = False,
    title: Optional[str] = None,
    overwrite: bool = False,
) -> np.ndarray:
    """Draws ``(V, F)`` in software and returns the picture as a ``(height, width, 3)`` uint8
    array; with ``path`` (which must end in ``.png``) also writes it as PNG. ``scalar`` (one
    value per vertex) is drawn with viridis and a legend, ``isolines`` of it in black, NLD
    edges in pure red. ``scalar_range=(lo, hi)`` fixes the values the legend's ends stand for
    (default: the scalar's finite min and max): give pictures to be compared the same one."""
    V, F = _mesh(V, F)
    if path is not None and not os.fsdecode(path).lower().endswith(".png"):
        # As `delmesh render` says: another name would hide what the file holds.
        raise MeshFileError(f"{os.fsdecode(path)}: the picture is PNG: name it .png")
    if scalar is not None:
        scalar = np.ascontiguousarray(scalar, dtype=np.float64).ravel()
        if len(scalar) != len(V):
            raise MeshArrayError(f"scalar has {len(scalar)} values for {len(V)} vertices")
    if scalar_range is not None:
        lo, hi = (_real("scalar_range", x) for x in _pair("scalar_range", scalar_range))
        if lo is None or hi is None or not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
            raise DelmeshError(f"scalar_range must be two finite values lo <= hi, not {scalar_range!r}")
        scalar_range = (lo, hi)
    width, height = (_count("size", x, int(_delmesh.MAX_SIDE)) for x in _pair("size", size))
    azimuth, elevation = (_real("view", x) for x in _pair("view", view))
    rgb, width, height = _delmesh.render_rgb(
        V, F, width, height, azimuth, elevation, scalar, scalar_range,
        _count("isolines", isolines, _MAX_ISOLINES),
        wireframe, highlight_nld, smooth, title,
        None if path is None else os.fspath(path), overwrite,
    )
    return rgb.reshape(height, width, 3)


def simplify(
    V: Any,
    F: Any,
    target_vertices: Optional[int] = None,
    ratio: Optional[float] = None,
    max_hausdorff: Optional[float] = None,
    feature_angle: Optional[float] = None,
    fit: bool = True,
    min_angle: float = 10.0,
    relax: bool = True,
    lock_boundary: bool = True,
    exchange: bool = True,
    quality_retry: bool = True,
    polish: bool = True,
    progress: Optional[Callable[[dict], Any]] = None,
) -> Tuple[np.ndarray, np.ndarray, dict]:
    """Simplifies ``(V, F)`` to ``target_vertices`` (or ``ratio`` of its vertices) keeping it a
    Delaunay mesh (the paper's Algorithm 2); returns ``(V, F, info)``.

    ``max_hausdorff`` bounds how far the surface may move (fraction of the bounding-box
    diagonal; measured at the end, certified to 0.1% once above half the bound, and when above
    it the run starts again from the input with a tighter estimate, ``info["bound_retries"]``
    times, at most 3;
    ``info["above_bound"]`` if it still is; on a non-Delaunay input whose run leaves NLD edges
    or more vertices than the input, the input made Delaunay first is tried too and the better
    kept, ``info["constructed_first"]``); ``feature_angle`` (degrees) locks vertices on
    sharper edges. ``info["reached"]``
    says whether the target was met and ``info["stopped_short"]`` why not; ``info["trace"]`` has
    rows of (step, vertices, nld_edges). ``fit=False`` skips the vertex fitting that moves
    vertices off the input surface (``info["fit_moved"]`` counts the vertices it moved).
    ``relax=False`` skips the tangential relaxation that slides the vertices of triangles
    sharper than 20 degrees along the input surface (``info["relax_moved"]``); with both off
    every output vertex is at an input position. ``min_angle`` (degrees, 0 to 30; 0 turns it
    off) avoids removals that create a triangle sharper than it, unless the star already had
    a sharper one: without ``max_hausdorff`` such a removal is deferred and taken only when
    every other costs far more (``info["min_angle_floor_deg"]`` is the floor the removals
    kept, ``info["floor_breaks"]`` how many went below); with it, such removals are refused. ``lock_boundary=False`` lets boundary vertices be removed too, along the
    boundary (the loops keep their number). ``exchange=False`` skips the vertex exchange that
    inserts vertices where the output is farthest from the input and removes as many
    elsewhere (``info["exchanges"]`` counts them), and the angle lift that does the same at
    the circumcentres of triangles sharper than ``min_angle`` (``info["angle_lifts"]``).
    ``quality_retry=False`` skips the quality retry: without ``max_hausdorff``, an output
    whose smallest angle fell below 0.8 of the input's (and that above ``min_angle``) is
    simplified again with the floor there, and the second output kept when it has larger
    angles, reaches the target and is no farther from the input
    (``info["quality_retry_floor_deg"]``, ``info["quality_retry_kept"]``; ``progress`` then
    sees the phases twice).
    ``polish=False`` skips the peak polish that, after the exchange, moves the vertices around
    the farthest spots along their normals to lower the largest distance
    (``info["polish_moved"]``; not in the paper).
    ``progress``, if given, is called with a dict (``phase``: ``"removing"``, ``"relaxing"``,
    ``"fitting"``, ``"exchanging"``, ``"polishing"``, ``"measuring"``, or ``"constructing"`` when the input is
    made Delaunay first; ``step``, ``vertices``, ``target``, ``nld_edges``) at each new phase
    and about every 0.1 s while one runs; an exception it raises stops the run and propagates.
    Ctrl-C raises ``KeyboardInterrupt`` within about 0.1 s; the run itself, on a thread of its
    own, stops at its next report (the phases after the removals report only when they start,
    and take about a second per million input faces).
    """
    V, F = _mesh(V, F)
    (V2, F2), report = _delmesh.simplify(
        V,
        F,
        _count("target_vertices", target_vertices, _INT64_MAX),
        _real("ratio", ratio),
        _real("max_hausdorff", max_hausdorff),
        _real("feature_angle", feature_angle),
        # Not bool(): "no" would turn the fit on; the binding takes only bools.
        fit,
        _real("min_angle", min_angle),
        relax,
        lock_boundary,
        exchange,
        quality_retry,
        polish,
        _callable("progress", progress),
    )
    return V2, F2, json.loads(report)

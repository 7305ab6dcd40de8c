import os
from typing import Any, Callable, Optional, Tuple

import numpy as np
import numpy.typing as npt

class DelmeshError(ValueError): ...
class MeshArrayError(DelmeshError): ...
class MeshFileError(DelmeshError): ...
class NonManifoldError(DelmeshError): ...

Vertices = npt.NDArray[np.float64]
Faces = npt.NDArray[np.int64]

def read_mesh(path: os.PathLike[str] | str, repair: bool = False) -> Tuple[Vertices, Faces]: ...
def write_mesh(
    path: os.PathLike[str] | str, V: npt.ArrayLike, F: npt.ArrayLike, overwrite: bool = False, binary: bool = True
) -> None: ...
def metrics(
    V: npt.ArrayLike,
    F: npt.ArrayLike,
    ref: Optional[Tuple[npt.ArrayLike, npt.ArrayLike]] = None,
    samples: Optional[int] = None,
    seed: Optional[int] = None,
    certified: bool = False,
) -> dict[str, Any]: ...
def generate(
    kind: str, faces: Optional[int] = None, seed: Optional[int] = None, perturb: Optional[float] = None
) -> Tuple[Vertices, Faces]: ...
def construct(
    V: npt.ArrayLike,
    F: npt.ArrayLike,
    delta: Optional[float] = None,
    delta_factor: Optional[float] = None,
    max_insertions: Optional[int] = None,
    flip_coplanar: bool = True,
    max_hausdorff: Optional[float] = None,
    progress: Optional[Callable[[dict[str, Any]], Any]] = None,
) -> Tuple[Vertices, Faces, dict[str, Any]]: ...

class HeatSolver:
    def __init__(self, V: npt.ArrayLike, F: npt.ArrayLike, t_coef: float = 1.0, boundary: str = "average") -> None: ...
    def distance(self, sources: int | npt.ArrayLike) -> npt.NDArray[np.float64]: ...

def heat_distance(
    V: npt.ArrayLike, F: npt.ArrayLike, sources: int | npt.ArrayLike, t_coef: float = 1.0, boundary: str = "average"
) -> npt.NDArray[np.float64]: ...
def render(
    V: npt.ArrayLike,
    F: npt.ArrayLike,
    path: Optional[os.PathLike[str] | str] = None,
    *,
    size: Tuple[int, int] = (800, 800),
    view: Tuple[float, float] = (30.0, 20.0),
    scalar: Optional[npt.ArrayLike] = None,
    isolines: int = 0,
    wireframe: bool = False,
    highlight_nld: bool = False,
    smooth: bool = False,
    title: Optional[str] = None,
    overwrite: bool = False,
) -> npt.NDArray[np.uint8]: ...
def simplify(
    V: npt.ArrayLike,
    F: npt.ArrayLike,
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
    progress: Optional[Callable[[dict[str, Any]], Any]] = None,
) -> Tuple[Vertices, Faces, dict[str, Any]]: ...

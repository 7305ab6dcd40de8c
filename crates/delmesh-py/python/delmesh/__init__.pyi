import os
from typing import Any, Optional, Tuple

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
) -> dict[str, Any]: ...
def generate(
    kind: str, faces: Optional[int] = None, seed: Optional[int] = None, perturb: Optional[float] = None
) -> Tuple[Vertices, Faces]: ...

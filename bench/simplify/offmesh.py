"""Reading the OFF meshes the Rust drivers write, and timing fast-simplification on them (shared
by large.py, growth.py and cad.py)."""
import time
import numpy as np


def read_off(path):
    """Vertices (n x 3 float) and triangles (m x 3 int) of an OFF file of triangles."""
    toks = open(path).read().split()
    nv, nf = int(toks[1]), int(toks[2])
    v = np.array(toks[4:4 + 3 * nv], float).reshape(nv, 3)
    f = np.array(toks[4 + 3 * nv:4 + 3 * nv + 4 * nf], np.int64).reshape(nf, 4)[:, 1:]
    return v, f


def time_fast_simplification(fs, v, f, faces_out, runs):
    """fast-simplification's `simplify` to about `faces_out` faces: the best time (ms) of
    `runs` calls (the machine is shared) and the faces it reached."""
    best = None
    for _ in range(runs):
        t = time.perf_counter()
        v2, f2 = fs.simplify(v, f, target_reduction=1.0 - faces_out / len(f))
        dt = (time.perf_counter() - t) * 1e3
        best = dt if best is None else min(best, dt)
    return best, len(v2), len(f2)

"""The peer of `delmesh inspect` for the benchmark: trimesh reads the file, numpy computes the
same metrics (counts, Euler characteristic, NLD edges, angles, quality, volume, area, r)."""

import json
import sys

import numpy as np
import trimesh


def inspect(path):
    mesh = trimesh.load(path, process=True, force="mesh")
    V, F = mesh.vertices, mesh.faces
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    cross = np.cross(b - a, c - a)
    dbl_area = np.linalg.norm(cross, axis=1)

    def angle(p, q, r):  # angle at p
        u, w = q - p, r - p
        return np.arctan2(np.linalg.norm(np.cross(u, w), axis=1), np.einsum("ij,ij->i", u, w))

    ang = np.stack([angle(a, b, c), angle(b, c, a), angle(c, a, b)], axis=1)
    # Opposite-angle sums over interior edges: the angle at corner k is opposite edge (k+1, k+2).
    edges = np.concatenate([F[:, [1, 2]], F[:, [2, 0]], F[:, [0, 1]]])
    opp = np.concatenate([ang[:, 0], ang[:, 1], ang[:, 2]])
    key = np.sort(edges, axis=1)
    uniq, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    sums = np.bincount(inverse.ravel(), weights=opp, minlength=len(uniq))
    interior = counts == 2
    nld = int(np.count_nonzero(sums[interior] > np.pi + 1e-9))
    lengths = np.linalg.norm(np.stack([b - c, c - a, a - b], axis=1), axis=2)
    p = lengths.sum(axis=1) / 2
    quality = 2 * np.sqrt(3) * (dbl_area / 2) / (p * lengths.max(axis=1))
    volume = float(np.einsum("ij,ij->i", np.cross(a, b), c).sum() / 6)
    area = float(dbl_area.sum() / 2)
    min_angle = np.degrees(ang.min(axis=1))
    return {
        "vertices": len(V), "faces": len(F), "edges": len(uniq),
        "euler_characteristic": len(V) - len(uniq) + len(F),
        "boundary_edges": int(np.count_nonzero(counts == 1)),
        "nld_edges": nld, "min_angle_deg": float(min_angle.min()),
        "mean_min_angle_deg": float(min_angle.mean()),
        "frac_min_angle_below_5": float(np.mean(min_angle < 5)),
        "min_quality": float(quality.min()), "mean_quality": float(quality.mean()),
        "volume": volume, "area": area, "r": area / volume,
    }


if __name__ == "__main__":
    print(json.dumps(inspect(sys.argv[1])))

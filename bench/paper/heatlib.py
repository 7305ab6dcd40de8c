"""A small numpy/scipy heat method (Crane, Weischedel and Wardetzky 2013) that takes the
Laplacian from outside, so that the intrinsic Delaunay Laplacian of `robust_laplacian` can be
compared with the plain cotan one under the same scheme.

It follows delmesh's own solver (docs/heat.md) step for step:

    1. (M + t L) u = delta_source, t = h^2, h = mean length of the distinct edges of (V, F);
       on a mesh with boundary u = (u_Neumann + u_Dirichlet) / 2 (Dirichlet: u = 0 on the
       boundary vertices), Neumann alone when the source is on the boundary;
    2. X = -grad u / |grad u| per triangle of (V, F) (gradient scaled by its largest component
       first, so that tiny gradients do not underflow);
    3. b_i = sum_f A_f grad(phi_i) . X_f;
    4. (L + eps I) phi = b, eps = 1e-8 mean(diag L), Neumann;
    5. phi -= phi[source].

L is positive semi-definite, M lumped. With `robust_laplacian.mesh_laplacian` the heat step and
the Poisson step use the intrinsic Delaunay L and M; steps 2-3 stay on the input triangles,
because robust_laplacian returns only L and M, not the intrinsic triangulation (so this is the
intrinsic operator in the two linear solves, not a fully intrinsic heat method).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


def edges(F: np.ndarray) -> np.ndarray:
    E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    E.sort(axis=1)
    return np.unique(E, axis=0)


def mean_edge_length(V: np.ndarray, F: np.ndarray) -> float:
    E = edges(F)
    return float(np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1).mean())


def boundary_vertices(F: np.ndarray) -> np.ndarray:
    E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    E.sort(axis=1)
    u, c = np.unique(E, axis=0, return_counts=True)
    return np.unique(u[c == 1].ravel())


def cotan_laplacian(V: np.ndarray, F: np.ndarray):
    """PSD cotan L (L_ij = -(cot a + cot b) / 2) and lumped mass (A_i / 3), as delmesh."""
    n = len(V)
    I, J, W = [], [], []
    for k in range(3):
        i, j, o = F[:, (k + 1) % 3], F[:, (k + 2) % 3], F[:, k]
        u, w = V[i] - V[o], V[j] - V[o]
        cot = (u * w).sum(1) / np.linalg.norm(np.cross(u, w), axis=1)
        I += [i, j]; J += [j, i]; W += [-0.5 * cot, -0.5 * cot]
    I, J, W = np.concatenate(I), np.concatenate(J), np.concatenate(W)
    L = sp.coo_matrix((W, (I, J)), shape=(n, n)).tocsr()
    L = L - sp.diags(np.asarray(L.sum(axis=1)).ravel())
    area = 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)
    m = np.zeros(n)
    for k in range(3):
        np.add.at(m, F[:, k], area / 3)
    return L.tocsc(), sp.diags(m).tocsc()


class HeatMethod:
    """Factors once for a given (L, M); `distance(source)` per query."""

    def __init__(self, V: np.ndarray, F: np.ndarray, L, M, t_coef: float = 1.0):
        self.V, self.F = np.asarray(V, float), np.asarray(F, np.int64)
        n = len(V)
        L, M = sp.csc_matrix(L), sp.csc_matrix(M)
        h = mean_edge_length(self.V, self.F)
        self.t = t_coef * h * h
        A = (M + self.t * L).tocsc()
        self.heat_neumann = spla.factorized(A)
        self.boundary = boundary_vertices(self.F)
        self.heat_dirichlet = None
        if len(self.boundary):
            keep = np.ones(n, bool)
            keep[self.boundary] = False
            D = sp.diags(keep.astype(float))
            # Rows and columns of boundary vertices replaced by identity rows.
            AD = (D @ A @ D + sp.diags((~keep).astype(float))).tocsc()
            self.heat_dirichlet = spla.factorized(AD)
            self.interior = keep
        eps = 1e-8 * float(np.mean(L.diagonal()))
        self.poisson = spla.factorized((L + eps * sp.identity(n)).tocsc())
        # Per-face gradient operator pieces: N x e_i / (2 A_f), e_i opposite vertex i (ccw).
        P = self.V[self.F]
        N = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
        dbl = np.linalg.norm(N, axis=1)
        self.area = 0.5 * dbl
        Nu = N / dbl[:, None]
        self.gradphi = np.stack(
            [np.cross(Nu, P[:, (k + 2) % 3] - P[:, (k + 1) % 3]) / dbl[:, None] for k in range(3)], axis=1
        )  # (#F, 3 corners, 3 coords)

    def distance(self, source: int) -> np.ndarray:
        n = len(self.V)
        delta = np.zeros(n)
        delta[source] = 1.0
        u = self.heat_neumann(delta)
        if self.heat_dirichlet is not None and self.interior[source]:
            u = 0.5 * (u + self.heat_dirichlet(delta * self.interior))
        g = (u[self.F][:, :, None] * self.gradphi).sum(axis=1)
        s = np.abs(g).max(axis=1, keepdims=True)
        s[s == 0] = 1.0
        g = g / s
        norm = np.linalg.norm(g, axis=1, keepdims=True)
        X = np.where(norm > 0, -g / np.where(norm > 0, norm, 1.0), 0.0)
        contrib = self.area[:, None] * (self.gradphi * X[:, None, :]).sum(axis=2)
        b = np.zeros(n)
        for k in range(3):
            np.add.at(b, self.F[:, k], contrib[:, k])
        phi = self.poisson(b)
        return phi - phi[source]


def mean_relative_error(d: np.ndarray, exact: np.ndarray) -> float:
    ok = np.isfinite(exact) & (exact > 0) & np.isfinite(d)
    return float(np.mean(np.abs(d[ok] - exact[ok]) / exact[ok]))

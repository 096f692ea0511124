"""The elastic terms of the cloth, shared by the solver (:mod:`sewnb.sim.cloth`) and the torch
energy (:mod:`sewnb.sim.energy`): rest-shape quantities of the 2D triangles, the cotangent
Laplacian, and the projections of a deformation gradient onto rotations (as-rigid-as-possible)
or onto a band of allowed principal stretches (strain limiting, tension-field cloth).

``F_t = Ds Dm^-1`` is the 3x2 deformation gradient of triangle t; with ``B_t`` from
:func:`rest_terms`, ``F_t = [x0 x1 x2] B_t``.
"""
from __future__ import annotations

import numpy as np
import torch


def rest_terms(rest2d: torch.Tensor, faces: torch.Tensor):
    """Per-triangle ``B`` (T, 3, 2) with ``F = [x0 x1 x2] B``, rest areas (T,), and the
    cotangent weights (T, 3) of the edge opposite each corner."""
    p = rest2d[faces]  # (T,3,2)
    d1, d2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    Dm = torch.stack([d1, d2], -1)  # (T,2,2) columns
    det = Dm[:, 0, 0] * Dm[:, 1, 1] - Dm[:, 0, 1] * Dm[:, 1, 0]
    inv = torch.stack([torch.stack([Dm[:, 1, 1], -Dm[:, 0, 1]], -1),
                       torch.stack([-Dm[:, 1, 0], Dm[:, 0, 0]], -1)], -2) / det[:, None, None]
    S = torch.tensor([[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]], dtype=rest2d.dtype)
    B = S @ inv  # (T,3,2)
    area = 0.5 * det.abs()
    cot = []
    for k in range(3):
        a, b = p[:, (k + 1) % 3] - p[:, k], p[:, (k + 2) % 3] - p[:, k]
        cross = (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]).abs()
        cot.append((a * b).sum(-1) / cross.clamp_min(1e-12))
    return B, area, torch.stack(cot, -1)


def rest_laplacian_norm(gm, inv: np.ndarray | None = None) -> np.ndarray:
    """|(L X)_i| of the flat rest panels at each (simulated) vertex: zero inside a panel, the
    in-plane curvature vector's length at its boundary (hems, necklines, open seams). Vertices
    welded across a seam (``inv`` groups of several garment vertices) count as inside."""
    X = torch.as_tensor(gm.rest2d, dtype=torch.float64)
    F = torch.as_tensor(gm.faces, dtype=torch.long)
    _, _, cot = rest_terms(X, F)
    ell = laplacian_apply(X, F, cot).norm(dim=-1).numpy()
    if inv is None:
        return ell
    n = int(np.max(inv)) + 1 if len(inv) else 0
    out = np.zeros(n)
    np.add.at(out, inv, ell)
    out[np.bincount(inv, minlength=n) > 1] = 0.0
    return out


def vertex_areas(area: torch.Tensor, faces: torch.Tensor, n: int) -> torch.Tensor:
    return torch.zeros(n, dtype=area.dtype).index_add_(0, faces.reshape(-1), (area / 3).repeat_interleave(3))


def laplacian_apply(x: torch.Tensor, faces: torch.Tensor, cot: torch.Tensor) -> torch.Tensor:
    """``(L x)_i = sum_j w_ij (x_i - x_j) / 2`` with cotangent weights (rest mesh)."""
    out = torch.zeros_like(x)
    for k in range(3):
        i, j = faces[:, (k + 1) % 3], faces[:, (k + 2) % 3]
        w = 0.5 * cot[:, k : k + 1]
        d = w * (x[i] - x[j])
        out = out.index_add(0, i, d).index_add(0, j, -d)
    return out


def polar_rotation(F: np.ndarray) -> np.ndarray:
    """Closest rotation-like 3x2 (orthonormal columns) to each F (T, 3, 2)."""
    C = np.einsum("tki,tkj->tij", F, F)
    det = C[:, 0, 0] * C[:, 1, 1] - C[:, 0, 1] ** 2
    sd = np.sqrt(np.maximum(det, 0))
    tr = C[:, 0, 0] + C[:, 1, 1]
    s = np.sqrt(np.maximum(tr + 2 * sd, 1e-30))
    sq = (C + sd[:, None, None] * np.eye(2)) / s[:, None, None]  # sqrt(C)
    dsq = sq[:, 0, 0] * sq[:, 1, 1] - sq[:, 0, 1] ** 2
    ok = dsq > 1e-10
    inv = np.empty_like(sq)
    inv[:, 0, 0], inv[:, 1, 1] = sq[:, 1, 1], sq[:, 0, 0]
    inv[:, 0, 1] = inv[:, 1, 0] = -sq[:, 0, 1]
    inv /= np.where(ok, dsq, 1.0)[:, None, None]
    R = F @ inv
    if not ok.all():
        bad = ~ok
        U, _, Vt = np.linalg.svd(F[bad] + 1e-9 * np.random.default_rng(0).standard_normal(F[bad].shape),
                                 full_matrices=False)
        R[bad] = U @ Vt
    return R


def principal_stretches(C):
    """Singular values (s1 >= s2) of F from ``C = F^T F`` (..., 2, 2), and ``C``'s eigenvector
    angle ``theta`` (v1 = (cos, sin)); works on numpy arrays and torch tensors."""
    lib = torch if isinstance(C, torch.Tensor) else np
    a, b, d = C[..., 0, 0], C[..., 0, 1], C[..., 1, 1]
    half_tr, disc = 0.5 * (a + d), lib.sqrt(0.25 * (a - d) ** 2 + b ** 2 + 1e-18)
    l2 = half_tr - disc
    l2 = l2.clamp_min(0.0) if lib is torch else np.maximum(l2, 0.0)
    return lib.sqrt(half_tr + disc), lib.sqrt(l2), 0.5 * lib.arctan2(2 * b, a - d)


def clamp_stretches(F: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """``U clamp(S, lo, hi) V^T`` for each F (T, 3, 2) = U S V^T, formed as the polar rotation
    ``U V^T`` times ``V diag(clamp(S)) V^T``: no division by S, so a collapsed triangle (S_2 = 0)
    gets stretch ``lo`` across it."""
    R = polar_rotation(F)  # U V^T
    s1, s2, th = principal_stretches(np.einsum("tki,tkj->tij", F, F))
    g1, g2 = np.clip(s1, lo, hi), np.clip(s2, lo, hi)
    c, sn = np.cos(th), np.sin(th)
    M = np.empty(F.shape[:1] + (2, 2))
    M[:, 0, 0] = g1 * c * c + g2 * sn * sn
    M[:, 1, 1] = g1 * sn * sn + g2 * c * c
    M[:, 0, 1] = M[:, 1, 0] = (g1 - g2) * c * sn
    return R @ M


def strain_target(F: np.ndarray, compression: float = 1.0) -> np.ndarray:
    """The projection of each F (T, 3, 2) onto the deformations whose principal stretches lie in
    ``[compression, 1]``: ``U clamp(S, compression, 1) V^T``. At ``compression = 1`` it is the
    polar rotation (:func:`polar_rotation`, as-rigid-as-possible); below 1 a triangle may shrink
    along a direction down to that stretch at no cost while stretching is resisted as before: a
    tension-field cloth, which buckles into folds finer than the mesh rather than pushing back.
    (Tried so that a sleeve's underarm could gather into the armpit; it drapes fewer garments, see
    ``DrapeConfig.compression``.)"""
    return polar_rotation(F) if compression >= 1.0 else clamp_stretches(F, compression, 1.0)

"""Differentiable panel meshes and latent recovery (paper §3.1 Eq. 7 and §4.3).

Eq. 7: a mesh vertex ``v0`` on the zero level of ``d_c(·; z)`` moves with the latent as
``v = v0 - n0 (d_c(v0; z) - d_c(v0; z).detach())``, which has the value of ``v0`` and
``∂v/∂z = -n0 ∂d_c/∂z`` (MeshSDF's surrogate, no custom autograd function):
:func:`differentiable_vertices`. :func:`fit_latent_to_contour` recovers a latent whose zero level
passes through given contour points, and :func:`loop_error` measures a meshed loop against a
reference polyline. The meshes themselves come from :func:`sewnb.implicit.meshing.extract_meshes`.
"""
from __future__ import annotations

import numpy as np

from .fields import polyline_distance
from .meshing import PanelMesh


def _dc_and_normal(field_fn_z, z, v0):
    """Unit normal ``n0 = ∇d_c/|∇d_c|`` at v0 (detached)."""
    g = _dc_grad(field_fn_z, z, v0)
    return g / g.norm(dim=-1, keepdim=True).clamp_min(1e-12)


def _dc_grad(field_fn_z, z, v0):
    """``∇_x d_c`` at v0 with ``z`` held fixed (detached)."""
    import torch

    x = v0.detach().requires_grad_(True)
    with torch.enable_grad():
        dc = field_fn_z(x, z.detach())[..., 0]
        g, = torch.autograd.grad(dc.sum(), x)
    return g.detach()


def differentiable_vertices(field_fn_z, z, v0):
    """Eq. 7: ``v = v0 - n0 (d_c(v0; z) - d_c(v0; z).detach())``, so ``∂v/∂z = -n0 ∂d_c/∂z``.

    ``field_fn_z(x (B,N,2), z (B,D)) -> (B,N,2)``; ``v0`` (B,N,2) mesh vertices (constants).
    Returns v with the value of v0 and the iso-contour gradient w.r.t. z. sewnb divides by
    ``|∇d_c|`` as well (``n0 -> ∇d_c/|∇d_c|^2``): identical to Eq. 7 for a true SDF
    (``|∇d_c| = 1``) and still the exact first-order motion of the zero level for a learned
    field whose gradient norm is not exactly 1.
    """
    import torch

    v0 = torch.as_tensor(v0, dtype=z.dtype).detach()
    g = _dc_grad(field_fn_z, z, v0)
    step = g / (g ** 2).sum(-1, keepdim=True).clamp_min(1e-12)
    dc = field_fn_z(v0, z)[..., 0]
    return v0 - step * (dc - dc.detach()).unsqueeze(-1)


def fit_latent_to_contour(decoder, target_points, z0, steps: int = 200, lam: float = 1e-3, lr: float = 0.02,
                          progress: bool = False):
    """Latent recovery (paper §4.3): ``z* = argmin_z Σ_{x∈C} d_c(x, z)^2 + λ ||z||`` with Adam.

    ``decoder(x (B,N,2), z (B,D)) -> (B,N,2)``; ``target_points`` (B,N,2) normalized contour
    points; returns ``(z*, losses)`` where losses is the per-step objective (mean over points).
    """
    import torch
    from tqdm.auto import trange

    x = torch.as_tensor(target_points, dtype=z0.dtype)
    z = z0.detach().clone().requires_grad_(True)
    opt = torch.optim.Adam([z], lr=lr)
    losses = []
    for _ in trange(steps, desc="fit z", disable=not progress):
        opt.zero_grad()
        dc = decoder(x, z)[..., 0]
        loss = (dc ** 2).mean(1).sum() + lam * z.norm(dim=-1).sum()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    return z.detach(), np.array(losses)


def loop_error(mesh: PanelMesh, polygon: np.ndarray) -> float:
    """Max distance (normalized units) of the meshed loop vertices to a reference closed polyline."""
    return float(polyline_distance(mesh.boundary(), polygon).max()) if len(mesh.loop) else float("inf")

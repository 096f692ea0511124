"""The drape as a torch energy, and gradients through its equilibrium.

The drape's end state is an equilibrium of :class:`EnergyModel` (the solver's terms, with the
collision as a penalty ``k_c max(eps - d, 0)^3`` and lagged friction anchors). :func:`equilibrium`
polishes it with Newton-CG; its backward is implicit differentiation
``dL/dX = -(d^2E/dX dx) H^-1 dL/dx`` (CG on Hessian-vector products), so a loss on the draped
garment has a gradient with respect to the panels' 2D rest shape (refitting needs it).
"""
from __future__ import annotations

import torch

from .cloth import DrapeDiverged, DrapeResult
from .config import DrapeConfig
from .elastic import laplacian_apply, principal_stretches, rest_terms, vertex_areas
from .placement import contact_offsets


class EnergyModel:
    """Torch energy of the drape (the same terms as the solver; collision as a penalty)."""

    def __init__(self, gm, sdf_grid, cfg: DrapeConfig | None = None, anchors=None, anchor_pos=None,
                 attach_y=None, dtype=torch.float64):
        self.cfg = cfg or DrapeConfig()
        self.grid = sdf_grid.closed(self.cfg.body_closing)
        self.dtype = dtype
        self.faces = torch.as_tensor(gm.faces, dtype=torch.long)
        self.seams = torch.as_tensor(gm.seams, dtype=torch.long)
        self.seam_t = torch.as_tensor(gm.seam_t, dtype=dtype)
        self.attach = torch.as_tensor(gm.attach, dtype=torch.bool)
        self.attach_y = None if attach_y is None else torch.as_tensor(attach_y, dtype=dtype)
        self.anchors = None if anchors is None else torch.as_tensor(anchors, dtype=torch.bool)
        self.anchor_pos = None if anchor_pos is None else torch.as_tensor(anchor_pos, dtype=dtype)
        self.n = gm.n_vertices
        self.eps = torch.as_tensor(contact_offsets(gm, self.cfg), dtype=dtype)

    def __call__(self, x: torch.Tensor, rest2d: torch.Tensor) -> torch.Tensor:
        c = self.cfg
        B, area, cot = rest_terms(rest2d, self.faces)
        Fd = torch.einsum("tvk,tvi->tki", x[self.faces], B)
        C = Fd.transpose(1, 2) @ Fd
        if c.compression >= 1.0:  # ||F - R||^2 = tr(C) - 2 tr(sqrt C) + 2, tr(sqrt C) = s
            sd = (C[:, 0, 0] * C[:, 1, 1] - C[:, 0, 1] ** 2).clamp_min(1e-20).sqrt()
            s = (C[:, 0, 0] + C[:, 1, 1] + 2 * sd).sqrt()
            e_s = c.stretch * (area * (C[:, 0, 0] + C[:, 1, 1] - 2 * s + 2)).sum()
        else:  # ||F - strain_target(F)||^2: only stretches above 1 or below `compression` cost
            s1, s2, _ = principal_stretches(C)
            excess = [torch.relu(v - 1.0) ** 2 + torch.relu(c.compression - v) ** 2 for v in (s1, s2)]
            e_s = c.stretch * (area * (excess[0] + excess[1])).sum()
        Av = vertex_areas(area, self.faces, self.n)
        Lx = laplacian_apply(x, self.faces, cot)
        Ln = ((Lx**2).sum(-1) + 1e-18).sqrt()
        ell = ((laplacian_apply(rest2d, self.faces, cot) ** 2).sum(-1) + 1e-18).sqrt()  # |L X|, 0 inside
        e_b = c.bend * ((Ln - ell) ** 2 / Av.clamp_min(1e-9)).sum()  # |Lx - |LX| Lx/|Lx||^2
        i, j, k = self.seams.T
        t = self.seam_t[:, None]
        e_seam = c.seam * ((x[i] - (1 - t) * x[j] - t * x[k]) ** 2).sum()
        mass = c.density * Av
        e_g = c.gravity * (mass * x[:, 1]).sum()
        d = self.grid.query_torch(x)
        e_c = c.collision_penalty * (torch.relu(self.eps - d) ** 3).sum()
        e = e_s + e_b + e_seam + e_g + e_c
        if self.attach_y is not None and self.attach.any():
            e = e + 0.5 * c.attach * ((x[self.attach, 1] - self.attach_y[self.attach]) ** 2).sum()
        if self.anchors is not None and self.anchors.any():
            e = e + 0.5 * c.attach * ((x[self.anchors] - self.anchor_pos[self.anchors]) ** 2).sum()
        return e


def minimize(model: EnergyModel, x0: torch.Tensor, rest2d: torch.Tensor, max_iter: int = 100, tol: float = 1e-7,
             cg_iters: int = 100):
    """Newton-CG with backtracking (Armijo) on the energy from ``x0``; stops when the largest
    force component is below ``tol``. Returns x* (no graph)."""
    x = x0.detach().clone().to(model.dtype)
    X = rest2d.detach().to(model.dtype)
    for _ in range(max_iter):
        xr = x.clone().requires_grad_(True)
        e = model(xr, X)
        (g,) = torch.autograd.grad(e, xr, create_graph=True)
        if not torch.isfinite(g).all():
            raise DrapeDiverged("non-finite forces in the energy minimisation")
        if g.abs().max() < tol:
            break
        hvp = lambda v: torch.autograd.grad(g, xr, v, retain_graph=True)[0]  # noqa: E731
        p = conjugate_gradient(hvp, -g.detach(), iters=cg_iters, tol=1e-8)
        gp = float((p * g.detach()).sum())
        if not gp < 0:
            p, gp = -g.detach(), -float((g * g).sum())
        e0, step = float(e.detach()), 1.0
        with torch.no_grad():
            while step > 1e-10:
                xn = x + step * p
                if float(model(xn, X)) <= e0 + 1e-4 * step * gp:
                    break
                step *= 0.5
        x = xn.detach()
    if not torch.isfinite(x).all():
        raise DrapeDiverged("energy minimisation produced non-finite positions")
    return x


def conjugate_gradient(hvp, b, iters: int = 500, tol: float = 1e-10, reg: float = 0.0):
    """CG for ``(H + reg I) x = b``; truncated at negative curvature (Steihaug)."""
    x = torch.zeros_like(b)
    r = b.clone()
    p = r.clone()
    rr = (r * r).sum()
    b2 = rr.clamp_min(1e-300)
    for _ in range(iters):
        Ap = hvp(p) + reg * p
        pAp = (p * Ap).sum()
        if pAp <= 0:
            return x if x.abs().max() > 0 else b.clone()
        alpha = rr / pAp
        x = x + alpha * p
        r = r - alpha * Ap
        rr_new = (r * r).sum()
        if rr_new / b2 < tol**2:
            break
        p = r + (rr_new / rr) * p
        rr = rr_new
    return x


class _Equilibrium(torch.autograd.Function):
    @staticmethod
    def forward(ctx, rest2d, x_star, model, reg, iters):
        ctx.model, ctx.reg, ctx.iters = model, reg, iters
        ctx.save_for_backward(rest2d.detach(), x_star.detach())
        return x_star.detach().clone()

    @staticmethod
    def backward(ctx, g):
        rest2d, x_star = ctx.saved_tensors
        with torch.enable_grad():
            x = x_star.clone().requires_grad_(True)
            X = rest2d.clone().requires_grad_(True)
            (gx,) = torch.autograd.grad(ctx.model(x, X), x, create_graph=True)
            hvp = lambda v: torch.autograd.grad(gx, x, v, retain_graph=True)[0]  # noqa: E731
            w = conjugate_gradient(hvp, g.to(x.dtype), iters=ctx.iters, reg=ctx.reg)
            (gX,) = torch.autograd.grad(gx, X, w)
        gX = -gX
        if not torch.isfinite(gX).all():
            raise DrapeDiverged("non-finite implicit gradient (singular Hessian at the equilibrium?)")
        return gX.to(rest2d.dtype), None, None, None, None


def equilibrium(model: EnergyModel, rest2d: torch.Tensor, x_init, max_iter: int = 100, tol: float = 1e-7,
                reg: float = 0.0, backward_iters: int = 300, cg_iters: int = 100) -> torch.Tensor:
    """x*(rest2d) = argmin_x E(x; rest2d) from ``x_init``, differentiable in ``rest2d`` by
    implicit differentiation at the equilibrium (``reg`` adds a Tikhonov term to the Hessian;
    ``backward_iters``: CG iterations of the backward solve, ``cg_iters``: of each Newton step)."""
    x_star = minimize(model, torch.as_tensor(x_init, dtype=model.dtype), rest2d, max_iter, tol, cg_iters)
    return _Equilibrium.apply(rest2d, x_star, model, reg, int(backward_iters))


def energy_model_for(result: DrapeResult, gm, sdf_grid, cfg: DrapeConfig | None = None) -> EnergyModel:
    """The energy whose minimiser the drape ``result`` approximates: attachments at their
    starting heights, contact vertices anchored where they came to rest (lagged friction)."""
    return EnergyModel(gm, sdf_grid, cfg, anchors=result.anchors, anchor_pos=result.x, attach_y=gm.x0[:, 1])

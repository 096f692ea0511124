"""Latent recovery of user-given panels (paper §4.3, the first equation of pattern completion).

A user gives a panel as a contour (a closed polyline in cm, e.g. the outline of a GarmentCode
panel) or as a binary mask image (:func:`contour_of_mask`). Its latent is recovered by
optimisation from the mean training latent, batched over panels:

    z* = argmin_z  Σ_{x∈C} d_c(x, z)²  +  Σ_{q∈Q} (d_c(q, z) − s_C(q))²  +  λ_z ||z||

The first and last terms are the paper's: the decoded signed distance vanishes on the contour C.
The middle term is sewnb's choice, written down here because it matters: points on C alone do not
say which side is inside, and a latent fitted to them often grows a second zero level elsewhere
in the square (measured on 53 test panels: IoU 0.61 with the contour term alone after 300 steps,
0.88 with the middle term after 200; `benchmarks/RESULTS.md`, completion). Q are points around C
and spread over the square, and s_C is the exact signed distance *of the given contour*, so the
term adds no information beyond C; it only says where the inside is. When the panel's corner
points are known (a GarmentCode panel has them; a mask does not), ``endpoints`` adds the same kind
of term for the endpoint field d_p (truncated as in training), so the decoded panel keeps its
edge count.

The frame of a given panel (``[cx, cy, scale]``, docs/ARCHITECTURE.md §3) comes from the contour's
bounding box, exactly as for the VAE's own inputs, so the recovered latent describes the shape
only and the frame travels next to it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from ..core.errors import ConfigError, PatternError
from ..implicit import fields


@dataclass(frozen=True)
class RecoverConfig:
    """Settings of :func:`recover_latents` (the defaults are the ones ``evaluate complete`` measures)."""

    steps: int = 150            # Adam steps
    lr: float = 0.05
    lam: float = 1e-3           # λ_z, the weight of ||z||
    n_contour: int = 192        # points of C per panel
    n_query: int = 320          # points of Q per panel: 70 % near C (σ 0.01 and 0.08), 30 % uniform; 0: no Q term
    endpoint_weight: float = 1.0  # weight of the d_p term when endpoints are given
    udf_trunc: float = 0.3      # the endpoint field is compared truncated at this distance (as in training)
    seed: int = 0


@dataclass
class Recovered:
    """Recovered latents of P given panels: ``z`` (P, z_dim), ``frames`` (P, 3) ``[cx, cy, scale]``,
    ``loss`` (steps,) the objective per step (summed over panels)."""

    z: np.ndarray
    frames: np.ndarray
    loss: np.ndarray


def contour_of_panel(panel, spacing_cm: float = 0.5) -> np.ndarray:
    """The closed outline (M, 2) of a :class:`sewnb.pattern.Panel` in cm (its own 2D frame)."""
    return panel.polygon(spacing=spacing_cm)


def contour_of_mask(mask, cm_per_px: float, name: str = "mask") -> np.ndarray:
    """The outline (M, 2) in cm of the largest region of a binary mask image.

    ``mask`` (H, W): truthy inside. Row 0 is the top of the image, so y is flipped (panel frames
    have Y up); pixel (i, j) has its centre at ``((j + 0.5) c, (H − i − 0.5) c)`` for ``c = cm_per_px``.
    The outline is the 0.5 level of the mask (marching squares, contourpy), the longest closed
    line of it. An empty mask, or a region under three pixels across, is a :class:`PatternError`.
    """
    import contourpy

    m = np.asarray(mask)
    if m.ndim == 3:  # an RGB(A) image: any channel above half counts as inside (alpha ignored)
        m = m[..., :3].max(-1)
    if m.ndim != 2:
        raise PatternError(f"a mask is one image (H, W), got shape {np.shape(mask)}", file=name)
    m = (m > (0.5 if m.dtype.kind == "f" else 127)).astype(np.float64) if m.dtype != bool else m.astype(np.float64)
    if float(cm_per_px) <= 0 or not np.isfinite(cm_per_px):
        raise ConfigError(f"cm per pixel must be a positive number, got {cm_per_px}")
    padded = np.pad(m[::-1], 1)  # flip rows (Y up) and close regions that touch the border
    lines = contourpy.contour_generator(z=padded).lines(0.5)
    lines = [ln for ln in lines if len(ln) >= 4]
    if not lines:
        raise PatternError("the mask has no region to take a panel from (it is empty)", file=name)
    best = max(lines, key=lambda ln: abs(_area(ln)))
    if np.ptp(best, axis=0).min() < 3:
        raise PatternError("the mask's largest region is under three pixels across: too small for a panel", file=name)
    pts = (best[:-1] if np.allclose(best[0], best[-1]) else best) - 1.0 + 0.5  # undo the pad; pixel centres
    return pts * float(cm_per_px)


def _area(p: np.ndarray) -> float:
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _frame_of(contour: np.ndarray) -> fields.PanelFrame:
    c = np.asarray(contour, np.float64)
    return fields.frame_from_bbox(*c.min(0), *c.max(0))


def _samples(contours, endpoints, cfg: RecoverConfig):
    """Per panel: C (n_contour, 2), Q (n_query, 2), s_C(Q), and when endpoints are given d_p(Q)."""
    rng = np.random.default_rng([cfg.seed, 4])
    mix = fields.QueryMix(uniform=0.3, near_boundary=0.7, near_endpoint=0.0)
    C, Q, S, U, frames = [], [], [], [], []
    for k, contour in enumerate(contours):
        c = np.asarray(contour, np.float64)
        if c.ndim != 2 or c.shape[1] != 2 or len(c) < 3 or not np.all(np.isfinite(c)):
            raise PatternError(f"given panel {k}: a contour is three or more finite (x, y) points, got shape "
                               f"{np.shape(contour)}", panel=str(k))
        frame = _frame_of(c)
        poly = fields.densify(frame.to_norm(c), 0.01)
        if abs(_area(poly)) < 1e-4:
            raise PatternError(f"given panel {k}: the contour encloses no area", panel=str(k))
        q = fields.sample_queries(poly, poly[:1], cfg.n_query, mix, rng) if cfg.n_query else np.zeros((0, 2))
        C.append(fields.boundary_points(poly, cfg.n_contour, rng))
        Q.append(q)
        S.append(fields.sdf(q, poly) if len(q) else np.zeros(0))
        if endpoints is not None and len(q):
            U.append(fields.udf(q, frame.to_norm(np.asarray(endpoints[k], np.float64)), cfg.udf_trunc))
        frames.append(frame.as_array())
    f32 = lambda a: torch.as_tensor(np.stack(a), dtype=torch.float32)  # noqa: E731
    return f32(C), f32(Q), f32(S), (f32(U) if U else None), np.array(frames)


def recover_latents(vae, contours, z0, endpoints=None, config: RecoverConfig | None = None,
                    progress: bool = False) -> Recovered:
    """Latents whose decoded panels follow the given ``contours`` (list of (M_k, 2) cm polylines).

    ``z0`` (z_dim,) or (P, z_dim): the start, the mean training latent in sewnb's pipeline
    (:func:`sewnb.completion.pipeline.mean_latent`). ``endpoints``: None, or one (K_k, 2) array of
    corner points in cm per contour. See the module docstring for the objective.
    """
    from tqdm.auto import trange

    cfg = config or RecoverConfig()
    contours = list(contours)
    if not contours:
        return Recovered(np.zeros((0, vae.z_dim), np.float32), np.zeros((0, 3)), np.zeros(0))
    if endpoints is not None and len(endpoints) != len(contours):
        raise ConfigError(f"{len(endpoints)} endpoint sets for {len(contours)} contours")
    C, Q, S, U, frames = _samples(contours, endpoints, cfg)
    z0 = torch.as_tensor(np.asarray(z0), dtype=torch.float32)
    z = (z0.expand(len(contours), -1) if z0.dim() == 1 else z0).detach().clone().requires_grad_(True)
    opt = torch.optim.Adam([z], lr=cfg.lr)
    losses = []
    vae.eval()
    for _ in trange(cfg.steps, desc="recover z", disable=not progress, leave=False):
        opt.zero_grad()
        mod = vae.decoder.modulation(z)
        on_c = vae.decoder(C, mod=mod)[..., 0]
        loss = (on_c ** 2).mean(1) + cfg.lam * z.norm(dim=-1)
        if cfg.n_query:  # n_query = 0: the paper's objective alone (benchmarks/compare_recovery.py)
            at_q = vae.decoder(Q, mod=mod)
            loss = loss + (at_q[..., 0] - S).pow(2).mean(1)
            if U is not None:
                loss = loss + cfg.endpoint_weight * (at_q[..., 1].clamp_max(cfg.udf_trunc) - U).pow(2).mean(1)
        loss = loss.sum()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    return Recovered(z.detach().numpy(), frames, np.array(losses))


def recover_panels(vae, panels, z0, config: RecoverConfig | None = None, use_endpoints: bool = True,
                   progress: bool = False) -> Recovered:
    """:func:`recover_latents` of :class:`sewnb.pattern.Panel` objects (their outlines, and their
    corners when ``use_endpoints``)."""
    ends = [p.endpoints() for p in panels] if use_endpoints else None
    return recover_latents(vae, [contour_of_panel(p) for p in panels], z0, ends, config, progress)


__all__ = ["RecoverConfig", "Recovered", "contour_of_panel", "contour_of_mask", "recover_latents", "recover_panels"]

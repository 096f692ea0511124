"""Flow matching with straight paths (rectified flow; Lipman et al. 2023, Liu et al. 2023), piece by piece.

The probability path joins a noise sample ``x0 ~ N(0, I)`` and a data sample ``x1`` by a straight
line, ``x_t = (1 - t) x0 + t x1`` for t in [0, 1] (:func:`interpolate`). Along it the velocity is
constant, ``dx_t/dt = x1 - x0`` (:func:`target_velocity`). A network ``v(x_t, t)`` regresses that
velocity at random t (:func:`flow_loss`); its minimiser is the conditional mean
``E[x1 - x0 | x_t]``, the velocity field whose ODE carries the noise distribution to the data
distribution. Sampling integrates ``dx/dt = v(x, t)`` from t = 0 to 1 (:func:`sample`, Euler or
midpoint). At every step the straight path also gives a guess of where the sample ends,
``x1_hat = x_t + (1 - t) v`` (:func:`clean_estimate`), which the notebook draws.

``model`` is any callable ``model(x_t, t, mask=None, cond=None) -> v`` with ``t`` of shape (B,):
:class:`sewnb.models.dit.DiT` over token sets, :class:`sewnb.flow.toy.ToyVelocity` over 2D points,
or a plain function in a test.
"""
from __future__ import annotations

from collections.abc import Callable

import torch

from ..core.errors import ConfigError

METHODS = ("euler", "midpoint")


def _per_sample(t, like: torch.Tensor) -> torch.Tensor:
    """``t`` (a number, or one value per sample (B,)) shaped (B, 1, ..., 1) to broadcast against ``like``."""
    t = torch.as_tensor(t, dtype=like.dtype, device=like.device)
    if t.dim() == 0:
        return t
    return t.reshape(t.shape[0], *([1] * (like.dim() - 1)))


def interpolate(x0: torch.Tensor, x1: torch.Tensor, t) -> torch.Tensor:
    """The point at time t of the straight path from x0 to x1: ``(1 - t) x0 + t x1``."""
    t = _per_sample(t, x1)
    return (1.0 - t) * x0 + t * x1


def target_velocity(x0: torch.Tensor, x1: torch.Tensor) -> torch.Tensor:
    """The velocity of the straight path, the same at every t: ``x1 - x0``."""
    return x1 - x0


def clean_estimate(x_t: torch.Tensor, v: torch.Tensor, t) -> torch.Tensor:
    """Where the straight line through ``x_t`` with velocity ``v`` is at t = 1: ``x_t + (1 - t) v``."""
    return x_t + (1.0 - _per_sample(t, x_t)) * v


def _loss_weights(weight, mask, like: torch.Tensor) -> torch.Tensor | None:
    """``weight`` times ``mask`` (B, N) as a float tensor broadcastable to ``like``; None if neither is given."""
    w = None if weight is None else torch.as_tensor(weight, dtype=like.dtype, device=like.device)
    if mask is not None:
        m = mask.to(like.dtype)
        m = m.reshape(*m.shape, *([1] * (like.dim() - m.dim())))
        w = m if w is None else w * m
    return w


def flow_loss(model: Callable, x1: torch.Tensor, weight=None, mask=None, cond=None, t=None, x0=None,
              generator: torch.Generator | None = None) -> torch.Tensor:
    """The flow-matching loss ``|| model(x_t, t) - (x1 - x0) ||^2`` averaged over entries.

    ``t`` ~ U(0, 1), one per sample, and ``x0`` ~ N(0, I) are drawn from ``generator`` unless given.
    ``weight`` (broadcastable to x1, e.g. (B, N, 1) per slot or (B, N, D) per channel) and ``mask``
    ((B, N) bool, True = real slot) weight the squared errors: the loss is
    ``sum(w * err^2) / sum(w)``, where the sum of ``w`` counts it broadcast to x1's shape, so a
    per-slot weight counts once per channel. Entries of weight 0 do not take part; without weight
    and mask it is the plain mean.
    """
    B = x1.shape[0]
    if t is None:
        t = torch.rand(B, generator=generator, dtype=x1.dtype, device=x1.device)
    else:
        t = torch.as_tensor(t, dtype=x1.dtype, device=x1.device)
        t = t.expand(B) if t.dim() == 0 else t.reshape(B)
    if x0 is None:
        x0 = torch.randn(x1.shape, generator=generator, dtype=x1.dtype, device=x1.device)
    x_t = interpolate(x0, x1, t)
    v = model(x_t, t, mask=mask, cond=cond)
    err = (v - target_velocity(x0, x1)).pow(2)
    w = _loss_weights(weight, mask, err)
    if w is None:
        return err.mean()
    total = torch.broadcast_to(w, err.shape).sum()
    return (w * err).sum() / total.clamp_min(torch.finfo(err.dtype).tiny)  # all weights 0: the loss is 0


def _start(model, shape, x0, generator) -> torch.Tensor:
    if x0 is not None:
        if tuple(x0.shape) != tuple(shape):
            raise ConfigError(f"x0 has shape {tuple(x0.shape)}, the sample shape is {tuple(shape)}")
        return x0
    param = next(iter(model.parameters()), None) if isinstance(model, torch.nn.Module) else None
    device = param.device if param is not None else None
    dtype = param.dtype if param is not None else torch.float32
    return torch.randn(tuple(shape), generator=generator, device=device, dtype=dtype)


@torch.no_grad()
def sample(model: Callable, shape, steps: int = 50, method: str = "euler", x0: torch.Tensor | None = None,
           generator: torch.Generator | None = None, mask=None, cond=None,
           callback: Callable | None = None) -> torch.Tensor:
    """Integrate ``dx/dt = model(x, t)`` from noise at t = 0 to a sample at t = 1 in ``steps`` equal steps.

    ``x0`` (shape ``shape``) is the starting noise; otherwise it is drawn from N(0, I) with
    ``generator``, on the model's device and dtype. ``method``: ``"euler"`` (one model call per
    step, ``x += dt v(x, t)``) or ``"midpoint"`` (two: ``x += dt v(x + dt/2 v(x, t), t + dt/2)``).
    ``callback(i, t, x_t, v, x1_hat)`` is called at the start of every step i < steps with the
    time t = i / steps, the state, the model's velocity there and the clean estimate
    ``x1_hat = x_t + (1 - t) v``; the tensors are not modified later, so a callback may keep them.
    """
    if method not in METHODS:
        raise ConfigError(f"unknown sampling method {method!r} (use one of {METHODS})")
    if int(steps) < 1:
        raise ConfigError(f"sampling needs at least one step, got {steps}")
    steps = int(steps)
    x = _start(model, shape, x0, generator)
    B, dt = x.shape[0], 1.0 / steps
    for i in range(steps):
        t = i / steps
        tt = torch.full((B,), t, dtype=x.dtype, device=x.device)
        v = model(x, tt, mask=mask, cond=cond)
        if callback is not None:
            callback(i, t, x, v, clean_estimate(x, v, t))
        if method == "euler":
            x = x + dt * v
        else:
            v_mid = model(x + (0.5 * dt) * v, tt + 0.5 * dt, mask=mask, cond=cond)
            x = x + dt * v_mid
    return x


def trajectory(model: Callable, shape, steps: int = 50, method: str = "euler", x0: torch.Tensor | None = None,
               generator: torch.Generator | None = None, mask=None, cond=None) -> list:
    """The states of :func:`sample` as ``[(t, x_t, x1_hat), ...]``: one entry per step (t = i / steps)
    and a last one ``(1.0, x1, x1)`` for the final sample, ``steps + 1`` in all."""
    out = []
    x1 = sample(model, shape, steps=steps, method=method, x0=x0, generator=generator, mask=mask, cond=cond,
                callback=lambda i, t, x_t, v, x1_hat: out.append((t, x_t, x1_hat)))
    out.append((1.0, x1, x1))
    return out


__all__ = ["interpolate", "target_velocity", "clean_estimate", "flow_loss", "sample", "trajectory", "METHODS"]

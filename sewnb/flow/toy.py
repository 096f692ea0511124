"""Flow matching on 2D points: the first part of the flow notebook, before tokens and the DiT.

The pieces are those of :mod:`sewnb.flow.path`. Training pairs every data point x1 with an
independent noise point x0 ~ N(0, I) and teaches a small MLP the velocity ``x1 - x0`` of the
straight line between them at a random point of it: straight-line paths connect each noise sample
with its data sample. Lines of different pairs cross, so the learned field is their average at
each ``(x, t)``, and its ODE paths bend where they do; still, integrating it carries the Gaussian
onto the data (two moons, or eight Gaussians on a circle).
"""
from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from ..core.errors import ConfigError
from .path import flow_loss

KINDS = ("moons", "gaussians")


def toy_data(n: int, kind: str = "moons", seed: int = 0) -> np.ndarray:
    """``n`` points (n, 2) float32 of a 2D toy distribution, spread over about [-2.5, 2.5]^2.

    ``"moons"``: two interleaving half circles (as scikit-learn's ``make_moons``, noise 0.06),
    centred and scaled by 1.5. ``"gaussians"``: eight Gaussians (std 0.15) on a circle of radius 2.
    """
    rng = np.random.default_rng(seed)
    if kind == "moons":
        upper = rng.random(n) < 0.5
        a = rng.uniform(0.0, math.pi, n)
        x = np.where(upper, np.cos(a), 1.0 - np.cos(a))
        y = np.where(upper, np.sin(a), 0.5 - np.sin(a))
        pts = np.stack([x, y], axis=1) + 0.06 * rng.standard_normal((n, 2))
        pts = 1.5 * (pts - np.array([0.5, 0.25]))
    elif kind == "gaussians":
        k = rng.integers(0, 8, n)
        centres = 2.0 * np.stack([np.cos(2 * math.pi * k / 8), np.sin(2 * math.pi * k / 8)], axis=1)
        pts = centres + 0.15 * rng.standard_normal((n, 2))
    else:
        raise ConfigError(f"unknown toy data {kind!r} (use one of {KINDS})")
    return pts.astype(np.float32)


class ToyVelocity(nn.Module):
    """``v(x, t)``: an MLP on ``[x, t, sin(2 pi f_k t), cos(2 pi f_k t)]`` with f_k = 2^k / 2, k < n_freq.

    ``forward(x (..., 2), t, mask=None, cond=None)`` has the signature that
    :func:`sewnb.flow.path.flow_loss` and :func:`sewnb.flow.path.sample` call (mask and cond unused);
    ``t`` is a number or one value per sample (B,).
    """

    def __init__(self, hidden: int = 128, layers: int = 3, n_freq: int = 6, dim: int = 2):
        super().__init__()
        self.register_buffer("freqs", 2 * math.pi * 2.0 ** torch.arange(n_freq, dtype=torch.float32) / 2)
        sizes = [dim + 1 + 2 * n_freq] + [hidden] * layers
        mods = []
        for a, b in zip(sizes[:-1], sizes[1:]):
            mods += [nn.Linear(a, b), nn.SiLU()]
        self.net = nn.Sequential(*mods, nn.Linear(hidden, dim))

    def time_features(self, t: torch.Tensor) -> torch.Tensor:
        args = t.unsqueeze(-1) * self.freqs
        return torch.cat([t.unsqueeze(-1), torch.sin(args), torch.cos(args)], dim=-1)

    def forward(self, x: torch.Tensor, t, mask=None, cond=None) -> torch.Tensor:
        t = torch.as_tensor(t, dtype=x.dtype, device=x.device)
        if t.dim() == 0:
            t = t.expand(x.shape[:-1])
        else:
            t = t.reshape(t.shape[0], *([1] * (x.dim() - 2))).expand(x.shape[:-1])
        return self.net(torch.cat([x, self.time_features(t)], dim=-1))


def train_toy(kind: str = "moons", steps: int = 1500, seed: int = 0, batch: int = 256):
    """Train a :class:`ToyVelocity` by :func:`~sewnb.flow.path.flow_loss` on ``kind``; ``(model, losses)``.

    A pure function of its arguments: the weights are initialised from ``seed`` inside a forked RNG
    (the caller's torch RNG is left as it was); the data pool (20,000 points), the batches, t and x0
    come from generators seeded by ``seed``. Adam, learning rate 5e-3 with a cosine decay. About 5 s
    for 1,500 steps on one CPU thread; the model is returned in eval mode.
    """
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        model = ToyVelocity()
    data = torch.from_numpy(toy_data(20_000, kind, seed=seed))
    gen = torch.Generator().manual_seed(seed)
    opt = torch.optim.Adam(model.parameters(), lr=5e-3)
    sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda s: 0.5 * (1.0 + math.cos(math.pi * s / max(1, steps))))
    losses = []
    model.train()
    for _ in range(steps):
        x1 = data[torch.randint(len(data), (batch,), generator=gen)]
        loss = flow_loss(model, x1, generator=gen)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        sched.step()
        losses.append(float(loss.detach()))
    model.eval()
    return model, losses


__all__ = ["KINDS", "toy_data", "ToyVelocity", "train_toy"]

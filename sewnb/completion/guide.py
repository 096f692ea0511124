"""Guided flow sampling: the flow fills in a garment around given panels (paper §4.3, FlowChef).

The given panels are tokens with some channels known: always the latent ``z*`` (recovered by
:mod:`sewnb.completion.recover`), and the frame and the placement ``(T, q)`` when they are known
(a panel of a GarmentCode spec has them; a drawn mask has only its size). A garment of ``n`` slots
is sampled with the given panels in its first ``m`` slots. The DiT has no positional encoding and
is permutation-equivariant over slots, so which slots hold the given panels does not matter and
the given panels need no order (``tests/test_completion.py`` checks it).

At every Euler step from t to t + dt (Patel et al. 2025, "FlowChef"):

1. one velocity evaluation without gradients, ``v = U(x_t, t)``;
2. the clean estimate ``x̂1 = x_t + (1 − t) v``;
3. ``K`` gradient steps on ``x_t`` for the guidance loss on the given slots,
   ``Σ_i ||w_i ⊙ (x̂1_i − x*_i)||`` (w: the known channels), with v held fixed: then
   ``∂x̂1/∂x_t = I`` and no gradient goes through the network. sewnb minimises the squared norm,
   which has the same minimiser and makes every gradient step a fixed fraction ``η`` of the
   residual (``(1 − η)^K`` of it is left after K steps);
4. the Euler step with the same v, ``x_{t+dt} = x_t + dt v``.

The free slots are never pushed; they follow the given ones through the network's attention at
the next velocity evaluation. At the last step ``x̂1`` is the sample itself, so the given slots
end within ``(1 − η)^K`` of their targets.

How many slots: a garment's panel count is not given by a subset of its panels. Three rules,
compared by ``evaluate complete``:

* ``"learned"`` (the default): the count is drawn from ``p(n | given panels)`` of a small network
  trained on the flow's training garments (:mod:`sewnb.completion.count`), restricted to counts
  above ``m``;
* ``"residual"``: one candidate garment per likely count, all guided at once in one batch, and the
  one whose given slots the flow pulled least away from their targets is kept (the mean
  pre-guidance residual ``||w ⊙ (x̂1 − x*)||`` over the steps): the idea that a count the given
  panels do not fit makes the velocity fight the guidance;
* ``"prior"``: drawn from the training distribution above ``m``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from ..core.errors import ConfigError
from ..flow.generate import finish, slot_mask
from ..flow.path import clean_estimate

COUNT_RULES = ("learned", "residual", "prior")


@dataclass(frozen=True)
class GuideConfig:
    """Settings of :func:`guided_sample`."""

    steps: int = 50             # Euler steps
    guide_steps: int = 3        # K gradient steps on x_t per Euler step
    guide_lr: float = 0.5       # η: the fraction of the residual one gradient step removes
    count: str = "learned"      # how the panel count is chosen (module docstring)
    max_candidates: int = 12    # residual rule: the most probable counts tried at once
    count_checkpoint: str = "count_tutorial"  # learned rule: the count model (sewnb.completion.count)


@dataclass
class Given:
    """Given panels as standardised tokens ``x`` (m, D) and the channels that are known ``w`` (m, D)
    (1 known, 0 free; the ``exist`` channel is never guided)."""

    x: torch.Tensor
    w: torch.Tensor

    def __post_init__(self):
        self.x = torch.as_tensor(self.x, dtype=torch.float32)
        self.w = torch.as_tensor(self.w, dtype=torch.float32)
        if self.x.shape != self.w.shape or self.x.dim() != 2:
            raise ConfigError(f"given tokens {tuple(self.x.shape)} and known channels {tuple(self.w.shape)} "
                              "must both be (m, D)")
        self.w[:, -1] = 0.0

    @property
    def m(self) -> int:
        return int(self.x.shape[0])


def guided_sample(model, given: Given, counts, max_panels: int, config: GuideConfig | None = None,
                  generator: torch.Generator | None = None, x0: torch.Tensor | None = None,
                  guide: bool = True, callback=None) -> tuple[torch.Tensor, torch.Tensor]:
    """Token sets (B, max_panels, D) with the given panels in their first m slots, one per entry of
    ``counts`` (B,) (each count > m), and the mean pre-guidance residual of every sample (B,).

    ``guide=False`` integrates the same noise without guidance (the unguided reference).
    ``callback(i, t, x_t, x1_hat)`` sees every step after the guidance."""
    cfg = config or GuideConfig()
    counts = np.asarray(counts, int)
    m, D = given.m, given.x.shape[1]
    if (counts <= m).any() or (counts > max_panels).any():
        raise ConfigError(f"every panel count must lie in ({m}, {max_panels}], got {counts.tolist()}")
    B = len(counts)
    mask = slot_mask(counts, max_panels)
    x = torch.randn((B, max_panels, D), generator=generator) if x0 is None else x0.clone()
    target, w = given.x[None], given.w[None]
    dt = 1.0 / cfg.steps
    residual = torch.zeros(B)
    with torch.no_grad():
        for i in range(cfg.steps):
            t = i / cfg.steps
            v = model(x, torch.full((B,), t), mask=mask)
            r = w * (clean_estimate(x, v, t)[:, :m] - target)
            residual += r.flatten(1).norm(dim=1) / cfg.steps
            x_next, x = guided_step(x, v, t, dt, given, cfg.guide_steps if guide else 0, cfg.guide_lr)
            if callback is not None:
                callback(i, t, x, clean_estimate(x, v, t))
            x = x_next
    return finish(x, mask), residual


def guided_step(x, v, t: float, dt: float, given: Given, K: int, eta: float):
    """One step of guided sampling from time t: ``K`` gradient steps of size ``eta`` on
    ``½||w ⊙ (x̂1 − x*)||²`` over the first m slots of ``x`` with ``x̂1 = x + (1 − t) v`` and the
    velocity ``v`` held fixed (the gradient with respect to x_t is ``w ⊙ (x̂1 − x*)``, no network
    involved), then the Euler step ``+ dt v``. Returns ``(next state, guided state)``."""
    m = given.m
    target, w = given.x.to(x.dtype)[None], given.w.to(x.dtype)[None]
    x = x.clone()
    for _ in range(int(K)):
        x[:, :m] -= eta * w * (clean_estimate(x, v, t)[:, :m] - target)
    return x + dt * v, x


def candidate_counts(hist: dict, m: int, max_panels: int, rule: str, n: int, rng) -> np.ndarray:
    """Panel counts to sample: the ``n`` most probable training counts above ``m`` (``"residual"``),
    or one count drawn from the training distribution above ``m`` (``"prior"``)."""
    if rule not in COUNT_RULES or rule == "learned":
        raise ConfigError(f"unknown count rule {rule!r} for the training histogram (use residual or prior)")
    ks = np.array([int(k) for k in hist])
    p = np.array([hist[k] for k in hist], float)
    keep = (ks > m) & (ks <= max_panels)
    if not keep.any():
        return np.array([min(m + 1, max_panels)]) if m < max_panels else np.zeros(0, int)
    ks, p = ks[keep], p[keep] / p[keep].sum()
    if rule == "prior":
        return np.array([rng.choice(ks, p=p)])
    return np.sort(ks[np.argsort(-p, kind="stable")[:n]])


__all__ = ["GuideConfig", "Given", "guided_sample", "guided_step", "candidate_counts", "COUNT_RULES"]

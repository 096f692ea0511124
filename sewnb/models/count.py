"""The panel-count model of pattern completion: how many panels a garment has, given some of them.

The flow model draws a garment's panel count from the training distribution before it samples
(sewnb.flow.tokens). Completion needs the count *given* panels: a sleeve belongs to a top of 6
panels or a dress of 14. This network reads the given panels as flow tokens (standardised
``[z, cx, cy, log scale, T, q]``, the ``exist`` channel dropped) together with a 0/1 flag per
channel saying whether that channel is known (a drawn mask has no position or 3D placement),
and returns logits over the counts ``1 … max_panels``.

It is a DeepSets network (Zaheer et al. 2017), so the order of the given panels does not matter:
``φ`` (an MLP) embeds every given panel, the embeddings are pooled by their mean and their maximum,
and ``ρ`` (an MLP) maps the pooled vector and the number of given panels ``m`` (as ``log m``) to
the logits. Built from a plain dict (:func:`build_count_model`) so :mod:`sewnb.learn.checkpoints`
rebuilds it from ``config.json``.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import torch
from torch import nn

from ..core.errors import ConfigError


@dataclass
class CountConfig:
    token_dim: int = 42      # flow token channels without ``exist``
    max_panels: int = 33
    width: int = 128
    depth: int = 2           # hidden layers of φ and of ρ

    @classmethod
    def from_dict(cls, d: dict) -> CountConfig:
        names = {f.name for f in fields(cls)}
        unknown = set(d) - names
        if unknown:
            raise ConfigError(f"unknown count-model settings {sorted(unknown)}")
        return cls(**d)


def _mlp(n_in: int, width: int, depth: int, n_out: int) -> nn.Sequential:
    layers, d = [], n_in
    for _ in range(depth):
        layers += [nn.Linear(d, width), nn.SiLU()]
        d = width
    return nn.Sequential(*layers, nn.Linear(d, n_out))


class CountModel(nn.Module):
    """``forward(x (B, M, D), known (B, M, D), mask (B, M) bool) -> logits (B, max_panels)``;
    logit k is the count k + 1."""

    def __init__(self, cfg: CountConfig):
        super().__init__()
        self.cfg = cfg
        self.phi = _mlp(2 * cfg.token_dim, cfg.width, cfg.depth, cfg.width)
        self.rho = _mlp(2 * cfg.width + 1, cfg.width, cfg.depth, cfg.max_panels)

    def forward(self, x: torch.Tensor, known: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        h = self.phi(torch.cat([x * known, known], dim=-1))            # (B, M, W)
        m = mask.to(h.dtype).unsqueeze(-1)
        n = m.sum(1).clamp_min(1.0)                                      # (B, 1)
        mean = (h * m).sum(1) / n
        peak = h.masked_fill(m == 0, float("-inf")).amax(1)
        return self.rho(torch.cat([mean, peak, n.log()], dim=-1))

    def count_distribution(self, x, known, mask, above: torch.Tensor | None = None) -> torch.Tensor:
        """Probabilities (B, max_panels) of the counts 1 … max_panels, restricted to counts above
        ``above`` (B,) when given (a completion has at least one panel more than it was given)."""
        logits = self(x, known, mask)
        if above is not None:
            k = torch.arange(1, self.cfg.max_panels + 1, device=logits.device)
            logits = logits.masked_fill(k[None] <= above[:, None], float("-inf"))
        return torch.softmax(logits, dim=-1)


def build_count_model(config: dict) -> CountModel:
    """``build`` for :func:`sewnb.learn.checkpoints.load`: the ``model`` section of a training config."""
    return CountModel(CountConfig.from_dict(config.get("model", config)))


__all__ = ["CountConfig", "CountModel", "build_count_model"]

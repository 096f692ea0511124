"""The regression baseline of paper 4.1, in the spirit of Sewformer (Liu et al. 2023): an image in,
one deterministic pattern out.

The same image encoder as the flow model (:mod:`sewnb.models.image_encoder`), then ``max_panels``
learned slot queries decoded by a transformer decoder (self-attention among the slots,
cross-attention to the image's patch and global tokens). Each slot regresses a whole panel token
(``[z, cx, cy, log scale, T, q]`` in the flow's standardised units, :mod:`sewnb.flow.tokens`)
and a logit that the slot holds a panel. Training matches slots to the garment's panels by the
Hungarian assignment on the token distance (DETR-style set prediction; Carion et al. 2020) and
regresses the matched tokens (MSE) and every slot's existence (BCE)
(:func:`sewnb.estimation.train.regressor_loss`). Sewformer orders its slots by panel type; the
matching plays that role without a panel vocabulary.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import nn

from .image_encoder import ImageEncoder, ImageEncoderConfig, check_encoder_output


@dataclass
class RegressorConfig:
    token_dim: int
    max_panels: int
    width: int = 128
    depth: int = 4
    heads: int = 4

    def to_dict(self) -> dict:
        return asdict(self)


class PatternRegressor(nn.Module):
    """``PatternRegressor(cfg, encoder)(images) -> (tokens (B, N, token_dim - 1), exist logits (B, N))``."""

    def __init__(self, cfg: RegressorConfig, encoder: nn.Module):
        super().__init__()
        self.cfg, self.encoder = cfg, encoder
        W = cfg.width
        self.queries = nn.Parameter(torch.randn(1, cfg.max_panels, W) * 0.02)
        self.memory_patch = nn.Linear(encoder.patch_dim, W)
        self.memory_global = nn.Linear(encoder.global_dim, W)
        layer = nn.TransformerDecoderLayer(W, cfg.heads, 4 * W, dropout=0.0, batch_first=True, norm_first=True)
        self.decoder = nn.TransformerDecoder(layer, cfg.depth)
        self.norm = nn.LayerNorm(W)
        self.token_head = nn.Linear(W, cfg.token_dim - 1)
        self.exist_head = nn.Linear(W, 1)

    def forward(self, images: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        patches, glob = self.encoder(images)
        check_encoder_output(patches, glob, self.encoder)
        memory = torch.cat([self.memory_patch(patches), self.memory_global(glob)], dim=1)
        h = self.norm(self.decoder(self.queries.expand(len(images), -1, -1), memory))
        return self.token_head(h), self.exist_head(h).squeeze(-1)


def build_regressor(config: dict) -> PatternRegressor:
    """``build`` for :func:`sewnb.learn.checkpoints.load`."""
    enc = ImageEncoder(ImageEncoderConfig.from_dict(config.get("encoder", {})))
    return PatternRegressor(RegressorConfig(**config["model"]), enc)


__all__ = ["RegressorConfig", "PatternRegressor", "build_regressor"]

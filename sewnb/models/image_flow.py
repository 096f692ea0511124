"""The image-conditioned flow model of paper 4.1: an image encoder, the DiT, and a panel-count head.

``ImageFlow(encoder, dit, max_panels)``:

* ``features(images) -> (patches, glob)``: the encoder's patch tokens and global embedding
  (:mod:`sewnb.models.image_encoder`; any module with that interface);
* ``velocity(x_t, t, mask, feats)``: the DiT's velocity with the patches concatenated to the panel
  slots in self-attention and the global embedding read by cross-attention
  (:class:`sewnb.models.dit.DiT`);
* ``count_logits(feats) -> (B, max_panels + 1)``: how many panels the garment in the image has.
  The unconditional flow takes its panel count from the training distribution; an image fixes
  it, so a small MLP of the global embedding predicts it (a classifier over 0..max_panels), and
  the flow then generates that many panels.

:class:`Conditioned` binds the features of a batch of images to the model, so the samplers of
:mod:`sewnb.flow.path` (which call ``model(x, t, mask=..., cond=...)``) integrate the
conditional velocity unchanged.
"""
from __future__ import annotations

import torch
from torch import nn

from .dit import DiT, DiTConfig
from .image_encoder import ImageEncoder, ImageEncoderConfig, check_encoder_output


class ImageFlow(nn.Module):
    def __init__(self, encoder: nn.Module, dit: DiT, max_panels: int):
        super().__init__()
        self.encoder, self.dit, self.max_panels = encoder, dit, int(max_panels)
        g = encoder.global_dim
        self.count_head = nn.Sequential(nn.LayerNorm(g), nn.Linear(g, 2 * g), nn.GELU(),
                                        nn.Linear(2 * g, self.max_panels + 1))

    def features(self, images: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        patches, glob = self.encoder(images)
        check_encoder_output(patches, glob, self.encoder)
        return patches, glob

    def velocity(self, x: torch.Tensor, t, mask, feats) -> torch.Tensor:
        patches, glob = feats
        return self.dit(x, t, mask=mask, patches=patches, context=glob)

    def count_logits(self, feats) -> torch.Tensor:
        return self.count_head(feats[1].mean(1))


class Conditioned(nn.Module):
    """``model(x, t, mask=None, cond=None)`` of an :class:`ImageFlow` with fixed image features."""

    def __init__(self, flow: ImageFlow, feats):
        super().__init__()
        self.flow, self.feats = flow, feats

    def forward(self, x, t, mask=None, cond=None):
        return self.flow.velocity(x, t, mask, self.feats)


def build_image_flow(config: dict) -> ImageFlow:
    """``build`` for :func:`sewnb.learn.checkpoints.load`: encoder, DiT and count head from a config
    with ``encoder`` (:class:`ImageEncoderConfig`), ``model`` (:class:`DiTConfig`) and
    ``tokens.max_panels``."""
    enc = ImageEncoder(ImageEncoderConfig.from_dict(config.get("encoder", {})))
    dit = DiT(DiTConfig.from_dict({**config["model"], "patch_dim": enc.patch_dim, "context_dim": enc.global_dim}))
    return ImageFlow(enc, dit, config["tokens"]["max_panels"])


__all__ = ["ImageFlow", "Conditioned", "build_image_flow"]

"""Image features for estimation (paper 4.1): pixel-level patch tokens and a global embedding.

The paper reads a garment image with two frozen foundation encoders: DINOv3's patch tokens
(pixel-level detail) and a CLIP-style global embedding (what kind of garment it is). Their
weights cannot be fetched on the machines sewnb targets, so :class:`ImageEncoder` is a small
convolutional encoder trained from scratch, jointly with the flow model. Its interface is the
paper's, and it is the only thing the rest of sewnb relies on::

    encoder(images (B, C, H, W)) -> (patch_tokens (B, P, patch_dim), global_embedding (B, G, global_dim))

with attributes ``patch_dim`` and ``global_dim``. Any ``nn.Module`` with that interface replaces
it (:func:`sewnb.models.image_flow.ImageFlow` takes the encoder as an argument). A user with local
DINOv3 and CLIP weights wraps them, e.g.::

    class FoundationEncoder(nn.Module):
        patch_dim, global_dim = 768, 512
        def __init__(self, dino, clip):               # local checkpoints, loaded by the user
            super().__init__(); self.dino, self.clip = dino.eval(), clip.eval()
        def forward(self, images):                    # images: (B, 12, s, s), the 4-view sheet
            rgb = images[:, :3]                       # the shaded front view
            with torch.no_grad():
                patches = self.dino.forward_features(rgb)["x_norm_patchtokens"]   # (B, P, 768)
                glob = self.clip.encode_image(rgb)[:, None]                       # (B, 1, 512)
            return patches, glob

and passes it to ``ImageFlow``; a frozen encoder's tokens can then be cached once per image.

This encoder: four stride-2 3x3 convolutions (GELU) turn a (12, s, s) input (four rendered views,
:mod:`sewnb.estimation.pairs`) into an (s/16)^2 grid of ``width``-channel features; a learned
position embedding per grid cell and a LayerNorm make them the patch tokens. The global embedding
is an MLP of their mean, split into ``global_tokens`` tokens, so cross-attention has several
keys to choose between (a single key would make its attention weights constant).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, fields

import torch
from torch import nn

from ..core.errors import ConfigError


@dataclass
class ImageEncoderConfig:
    in_channels: int = 12      # four RGB views
    image_size: int = 128      # pixels per view side; a multiple of 16
    width: int = 128           # channels of a patch token
    global_tokens: int = 4     # tokens of the global embedding
    global_dim: int = 128      # channels of a global token

    def __post_init__(self):
        for f in fields(self):
            if int(getattr(self, f.name)) < 1:
                raise ConfigError(f"image encoder {f.name} must be at least 1, got {getattr(self, f.name)!r}")
        if self.image_size % 16:
            raise ConfigError(f"image encoder image_size must be a multiple of 16, got {self.image_size}")

    @classmethod
    def from_dict(cls, d: dict) -> ImageEncoderConfig:
        d = dict(d or {})
        unknown = sorted(set(d) - {f.name for f in fields(cls)})
        if unknown:
            raise ConfigError(f"unknown image encoder config keys {unknown}")
        return cls(**d)

    def to_dict(self) -> dict:
        return asdict(self)


class ImageEncoder(nn.Module):
    """``ImageEncoder(cfg)(images (B, C, s, s)) -> (patches (B, (s/16)^2, width), global (B, G, global_dim))``."""

    def __init__(self, cfg: ImageEncoderConfig | None = None):
        super().__init__()
        cfg = cfg or ImageEncoderConfig()
        self.cfg = cfg
        self.patch_dim, self.global_dim = cfg.width, cfg.global_dim
        chans = [cfg.in_channels, 32, 64, 128, cfg.width]
        layers = []
        for i in range(4):
            layers += [nn.Conv2d(chans[i], chans[i + 1], 3, stride=2, padding=1)]
            if i < 3:
                layers += [nn.GELU()]
        self.stem = nn.Sequential(*layers)
        grid = cfg.image_size // 16
        self.pos = nn.Parameter(torch.zeros(1, grid * grid, cfg.width))
        nn.init.normal_(self.pos, std=0.02)
        self.norm = nn.LayerNorm(cfg.width)
        self.global_mlp = nn.Sequential(nn.Linear(cfg.width, 2 * cfg.width), nn.GELU(),
                                        nn.Linear(2 * cfg.width, cfg.global_tokens * cfg.global_dim))

    def forward(self, images: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        c, s = self.cfg.in_channels, self.cfg.image_size
        if images.dim() != 4 or images.shape[1] != c or images.shape[2] != s or images.shape[3] != s:
            raise ConfigError(f"the image encoder expects (B, {c}, {s}, {s}) images, got {tuple(images.shape)}")
        f = self.stem(images)                                   # (B, W, s/16, s/16)
        patches = self.norm(f.flatten(2).transpose(1, 2) + self.pos)
        glob = self.global_mlp(patches.mean(1)).view(len(images), self.cfg.global_tokens, self.cfg.global_dim)
        return patches, glob


def check_encoder_output(patches, glob, encoder) -> None:
    """The interface's contract: (B, P, patch_dim) patch tokens and (B, G, global_dim) global tokens."""
    if patches.dim() != 3 or patches.shape[-1] != encoder.patch_dim:
        raise ConfigError(f"an image encoder's patch tokens must be (B, P, {encoder.patch_dim}), "
                          f"got {tuple(patches.shape)}")
    if glob.dim() != 3 or glob.shape[-1] != encoder.global_dim or glob.shape[0] != patches.shape[0]:
        raise ConfigError(f"an image encoder's global embedding must be (B, G, {encoder.global_dim}), "
                          f"got {tuple(glob.shape)}")


__all__ = ["ImageEncoderConfig", "ImageEncoder", "check_encoder_output"]

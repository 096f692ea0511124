"""The flow model of Sec. 3.2: a Diffusion Transformer (DiT; Peebles & Xie, 2023) over a set of panel tokens.

A garment is a set of N token slots of ``token_dim`` channels (:mod:`sewnb.flow.tokens`). The DiT
maps a noisy set ``x_t`` (B, N, D), the flow time ``t`` (B,) and an optional global condition
``cond`` (B, cond_dim) to a velocity (B, N, D) (:mod:`sewnb.flow.path`).

* **Tokens in, tokens out.** A linear layer lifts each token to ``width`` channels; ``depth``
  transformer blocks mix the slots by self-attention; a final layer projects back to ``token_dim``.
* **No positional encoding.** The slots of a garment have no order, so the model treats them as a
  set: permuting the N input slots permutes the output the same way (permutation equivariance).
* **The condition** ``c`` is the timestep embedding (sinusoidal features of ``1000 t``, then a
  two-layer MLP), plus a linear embedding of ``cond`` when ``cond_dim > 0`` (e.g. an image
  embedding for estimation, paper 4.1). ``cond=None`` leaves that term out.
* **An image** (paper 4.1): ``patches`` (B, P, patch_dim), an image's pixel-level patch tokens,
  are lifted to ``width`` channels and *concatenated* with the panel tokens, so self-attention
  mixes panels and image patches in every block (the patches are updated too; only the panel
  slots are read out). A learned gate per block, ``tanh(patch_gate)``, starting at 0, blends the
  slots' attention over slots and patches into their attention over slots alone, so a DiT whose
  blocks come from an unconditional model starts as that model and learns how much to look.
  ``context`` (B, G, context_dim), the image's global embedding as G tokens,
  enters every block through a *cross-attention* branch after self-attention (as in PixArt-α;
  Chen et al. 2023): the panel slots query it, its output projection starts at zero. Either
  needs ``patch_dim`` / ``context_dim`` > 0 in the config.
* **adaLN-Zero.** Every block normalises its input by a LayerNorm without affine parameters and
  takes the shift, scale and gate of its attention and MLP branches from ``Linear(SiLU(c))``.
  That linear layer starts at zero, so every gate is zero and every block starts as the identity;
  the final projection starts at zero too, so the untrained model outputs exactly zero.
* **Padding.** ``mask`` (B, N), True for a real slot, removes the padding slots from the
  attention *keys*: a padding slot cannot change any real slot's output. Its own output is set to
  zero (a padding slot does not move during sampling). A garment with no real slot attends over
  all of its slots, so no row of the attention is empty (an empty softmax is NaN).

The model is built from a plain dict (``DiTConfig.to_dict()``) so :mod:`sewnb.learn.checkpoints`
can rebuild it from ``config.json`` (:func:`build_dit`).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import torch
import torch.nn.functional as F
from torch import nn

from ..core.errors import ConfigError


@dataclass
class DiTConfig:
    token_dim: int
    width: int = 256
    depth: int = 6
    heads: int = 4
    mlp_ratio: float = 4.0
    cond_dim: int = 0          # size of a global condition vector; 0: unconditional
    patch_dim: int = 0         # channels of image patch tokens joining self-attention; 0: none
    context_dim: int = 0       # channels of global-embedding tokens read by cross-attention; 0: none

    def __post_init__(self):
        for name in ("token_dim", "width", "depth", "heads"):
            if int(getattr(self, name)) < 1:
                raise ConfigError(f"DiT {name} must be at least 1, got {getattr(self, name)!r}")
        if self.width % self.heads:
            raise ConfigError(f"DiT width {self.width} is not divisible by heads {self.heads}")
        if self.mlp_ratio <= 0:
            raise ConfigError(f"DiT mlp_ratio must be positive, got {self.mlp_ratio!r}")
        for name in ("cond_dim", "patch_dim", "context_dim"):
            if int(getattr(self, name)) < 0:
                raise ConfigError(f"DiT {name} must be >= 0, got {getattr(self, name)!r}")

    @classmethod
    def from_dict(cls, d: dict) -> DiTConfig:
        d = dict(d or {})
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - names)
        if unknown:
            raise ConfigError(f"unknown DiT config keys {unknown}")
        if "token_dim" not in d:
            raise ConfigError("DiT config needs token_dim")
        return cls(**d)

    def to_dict(self) -> dict:
        return asdict(self)


def modulate(x: torch.Tensor, shift: torch.Tensor, scale: torch.Tensor) -> torch.Tensor:
    """``x * (1 + scale) + shift`` with one (shift, scale) per garment: x (B, N, W), shift/scale (B, W)."""
    return x * (1.0 + scale.unsqueeze(1)) + shift.unsqueeze(1)


class TimestepEmbedder(nn.Module):
    """t in [0, 1] -> (B, width): sinusoidal features of ``1000 t`` (as for DiT's integer diffusion
    steps), then ``Linear -> SiLU -> Linear``."""

    def __init__(self, width: int, freq_dim: int = 256, max_period: float = 10_000.0):
        super().__init__()
        self.freq_dim, self.max_period = freq_dim, max_period
        self.mlp = nn.Sequential(nn.Linear(freq_dim, width), nn.SiLU(), nn.Linear(width, width))

    def features(self, t: torch.Tensor) -> torch.Tensor:
        """``[cos(1000 t w_k), sin(1000 t w_k)]`` with ``w_k = max_period^(-k / half)``, k < half."""
        half = self.freq_dim // 2
        k = torch.arange(half, dtype=torch.float32, device=t.device)
        w = torch.exp(-math.log(self.max_period) * k / half)
        args = 1000.0 * t.float().unsqueeze(-1) * w
        return torch.cat([torch.cos(args), torch.sin(args)], dim=-1)

    def forward(self, t: torch.Tensor) -> torch.Tensor:
        return self.mlp(self.features(t).to(self.mlp[0].weight.dtype))


class Attention(nn.Module):
    """Multi-head self-attention over the slots; ``key_mask`` (B, N) bool removes keys (False)."""

    def __init__(self, width: int, heads: int):
        super().__init__()
        self.heads = heads
        self.qkv = nn.Linear(width, 3 * width)
        self.proj = nn.Linear(width, width)

    def forward(self, x: torch.Tensor, key_mask: torch.Tensor | None = None) -> torch.Tensor:
        B, N, W = x.shape
        q, k, v = self.qkv(x).view(B, N, 3, self.heads, W // self.heads).permute(2, 0, 3, 1, 4)  # 3 x (B,H,N,Dh)
        attn_mask = None if key_mask is None else key_mask[:, None, None, :]  # (B,1,1,N): same keys for every query
        out = F.scaled_dot_product_attention(q, k, v, attn_mask=attn_mask)
        return self.proj(out.transpose(1, 2).reshape(B, N, W))


class CrossAttention(nn.Module):
    """Multi-head attention of the slots (queries) over ``context`` tokens (keys and values); the
    output projection starts at zero, so the branch starts switched off."""

    def __init__(self, width: int, context_dim: int, heads: int):
        super().__init__()
        self.heads = heads
        self.q = nn.Linear(width, width)
        self.kv = nn.Linear(context_dim, 2 * width)
        self.proj = nn.Linear(width, width)

    def forward(self, x: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        B, N, W = x.shape
        H = self.heads
        q = self.q(x).view(B, N, H, W // H).transpose(1, 2)
        k, v = self.kv(context).view(B, context.shape[1], 2, H, W // H).permute(2, 0, 3, 1, 4)
        out = F.scaled_dot_product_attention(q, k, v)
        return self.proj(out.transpose(1, 2).reshape(B, N, W))


class DiTBlock(nn.Module):
    """Attention and MLP branches, each ``x + gate * f(modulate(LayerNorm(x), shift, scale))``
    (adaLN-Zero); with ``context_dim`` > 0 a cross-attention branch ``x + cross(LayerNorm(x), context)``
    sits between them."""

    def __init__(self, width: int, heads: int, mlp_ratio: float = 4.0, context_dim: int = 0, patches: bool = False):
        super().__init__()
        # tanh(patch_gate) blends the slots' attention over slots + image patches into their
        # attention over slots alone; 0 at the start, so a block taken from an unconditional model
        # computes exactly what it did (Flamingo's tanh gating; Alayrac et al. 2022)
        self.patch_gate = nn.Parameter(torch.zeros(1)) if patches else None
        self.cross = CrossAttention(width, context_dim, heads) if context_dim > 0 else None
        self.norm_c = nn.LayerNorm(width, eps=1e-6) if context_dim > 0 else None
        hidden = int(width * mlp_ratio)
        self.norm1 = nn.LayerNorm(width, elementwise_affine=False, eps=1e-6)
        self.attn = Attention(width, heads)
        self.norm2 = nn.LayerNorm(width, elementwise_affine=False, eps=1e-6)
        self.mlp = nn.Sequential(nn.Linear(width, hidden), nn.GELU(approximate="tanh"), nn.Linear(hidden, width))
        self.adaLN_modulation = nn.Sequential(nn.SiLU(), nn.Linear(width, 6 * width))

    def forward(self, x: torch.Tensor, c: torch.Tensor, key_mask: torch.Tensor | None = None,
                context: torch.Tensor | None = None, n_slots: int | None = None) -> torch.Tensor:
        shift_a, scale_a, gate_a, shift_m, scale_m, gate_m = self.adaLN_modulation(c).chunk(6, dim=-1)
        h = modulate(self.norm1(x), shift_a, scale_a)
        a = self.attn(h, key_mask)
        if n_slots is not None and n_slots < x.shape[1] and self.patch_gate is not None:
            N = n_slots  # the first N tokens are panel slots, the rest image patches
            alone = self.attn(h[:, :N], None if key_mask is None else key_mask[:, :N])
            slots = alone + torch.tanh(self.patch_gate) * (a[:, :N] - alone)
            a = torch.cat([slots, a[:, N:]], dim=1)
        x = x + gate_a.unsqueeze(1) * a
        if self.cross is not None and context is not None:
            x = x + self.cross(self.norm_c(x), context)
        return x + gate_m.unsqueeze(1) * self.mlp(modulate(self.norm2(x), shift_m, scale_m))


class FinalLayer(nn.Module):
    """``Linear(modulate(LayerNorm(x), shift, scale))`` to ``token_dim`` channels."""

    def __init__(self, width: int, token_dim: int):
        super().__init__()
        self.norm = nn.LayerNorm(width, elementwise_affine=False, eps=1e-6)
        self.linear = nn.Linear(width, token_dim)
        self.adaLN_modulation = nn.Sequential(nn.SiLU(), nn.Linear(width, 2 * width))

    def forward(self, x: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
        shift, scale = self.adaLN_modulation(c).chunk(2, dim=-1)
        return self.linear(modulate(self.norm(x), shift, scale))


class DiT(nn.Module):
    """``DiT(cfg)(x (B,N,D), t (B,), mask=None, cond=None, patches=None, context=None) -> velocity (B,N,D)``."""

    def __init__(self, cfg: DiTConfig):
        super().__init__()
        self.cfg = cfg
        W = cfg.width
        self.x_embedder = nn.Linear(cfg.token_dim, W)
        self.t_embedder = TimestepEmbedder(W)
        self.cond_embedder = nn.Linear(cfg.cond_dim, W) if cfg.cond_dim > 0 else None
        self.patch_embedder = nn.Linear(cfg.patch_dim, W) if cfg.patch_dim > 0 else None
        self.blocks = nn.ModuleList([DiTBlock(W, cfg.heads, cfg.mlp_ratio, cfg.context_dim, cfg.patch_dim > 0)
                                     for _ in range(cfg.depth)])
        self.final_layer = FinalLayer(W, cfg.token_dim)
        self.initialize_weights()

    def initialize_weights(self) -> None:
        """DiT's initialisation: Xavier-uniform linear layers with zero biases, N(0, 0.02) timestep
        MLP, and zero for every adaLN modulation and the final projection (adaLN-Zero)."""
        for m in self.modules():
            if isinstance(m, nn.Linear):
                nn.init.xavier_uniform_(m.weight)
                nn.init.zeros_(m.bias)
        for lin in (self.t_embedder.mlp[0], self.t_embedder.mlp[2]):
            nn.init.normal_(lin.weight, std=0.02)
        for layer in [b.adaLN_modulation[-1] for b in self.blocks] + [self.final_layer.adaLN_modulation[-1],
                                                                      self.final_layer.linear] + \
                [b.cross.proj for b in self.blocks if b.cross is not None]:
            nn.init.zeros_(layer.weight)
            nn.init.zeros_(layer.bias)

    @property
    def n_params(self) -> int:
        return sum(p.numel() for p in self.parameters())

    def forward(self, x: torch.Tensor, t: torch.Tensor, mask: torch.Tensor | None = None,
                cond: torch.Tensor | None = None, patches: torch.Tensor | None = None,
                context: torch.Tensor | None = None) -> torch.Tensor:
        B, N, D = x.shape
        if D != self.cfg.token_dim:
            raise ConfigError(f"DiT expects tokens of {self.cfg.token_dim} channels, got {D}")
        t = torch.as_tensor(t, dtype=x.dtype, device=x.device)
        t = t.expand(B) if t.dim() == 0 else t.reshape(B)
        c = self.t_embedder(t)
        if cond is not None:
            if self.cond_embedder is None:
                raise ConfigError("a condition was given to a DiT built with cond_dim = 0")
            c = c + self.cond_embedder(cond.reshape(B, self.cfg.cond_dim))
        key_mask = None
        if mask is not None:
            mask = mask.to(torch.bool).reshape(B, N)
            key_mask = mask | ~mask.any(dim=1, keepdim=True)  # a garment without real slots attends to all
        if (patches is not None and self.patch_embedder is None) or (context is not None and self.cfg.context_dim == 0):
            raise ConfigError("image patches or a context were given to a DiT built without patch_dim / context_dim")
        h = self.x_embedder(x)
        if patches is not None:  # image patch tokens join the panel slots in self-attention
            h = torch.cat([h, self.patch_embedder(patches)], dim=1)
            if key_mask is not None:
                key_mask = torch.cat([key_mask, key_mask.new_ones(B, patches.shape[1])], dim=1)
        for block in self.blocks:
            h = block(h, c, key_mask, context, N)
        out = self.final_layer(h[:, :N], c)
        if mask is not None:
            out = out.masked_fill(~mask.unsqueeze(-1), 0.0)
        return out


def build_dit(config: dict) -> DiT:
    """``build`` for :func:`sewnb.learn.checkpoints.load`: the ``model`` section of a training config."""
    return DiT(DiTConfig.from_dict(config.get("model", config)))


__all__ = ["DiTConfig", "TimestepEmbedder", "Attention", "CrossAttention", "DiTBlock", "FinalLayer", "DiT", "build_dit",
           "modulate"]

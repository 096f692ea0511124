"""The stitch model of Sec. 3.3: which edges of a placed garment are sewn, and to which.

Input: every edge of one garment as ``N`` points in 3D (world cm, the panels placed around the body),
the arc fraction of each point along its edge, the normal of the edge's panel, the edge's length and
a mask of the real edges (a batch pads garments to the same edge count).

* **Edge feature.** A point transformer (:class:`sewnb.models.point_transformer.PointTransformerEncoder`)
  reads each edge's points relative to the edge's centroid (in units of ``rel_scale`` cm; the arc
  fraction as an extra point feature) and pools them into one vector: the edge's shape. A small
  MLP adds where the edge is and how it lies: its centroid and its two ends (relative to
  ``centre``, in units of ``scale`` cm), its panel's normal, the unit chord from its first to its
  last point and its log length. Positions enter as Fourier features ``[sin 2^k x, cos 2^k x]``,
  ``k < fourier`` (wavelengths from about 3 m down to 10 cm), the two ends as the sum of theirs
  (the same whichever way the edge runs): a dot product of such features is large when two
  positions are close, which is what the pair logit below has to recognise.
* **Context.** ``depth`` pre-norm self-attention blocks mix the edges of the garment (padding edges
  are masked out of the keys), so each descriptor ``f_e`` knows its neighbours: which edges lie
  near it in 3D and which of them are long enough to be its partner.
* **Heads.** ``H_sew(f_e)`` is the logit that edge e is sewn at all. The pair logit is
  ``G_prime(f_i)^T A G_dual(f_j)``: two MLPs and a learnable square matrix (the primal/dual
  disentanglement of Jigsaw, Lu et al. 2023). The primal descriptor says what edge i is, the dual
  what its partner should look like; a symmetric score ``f_i · f_j`` would rate an edge highest
  against edges like itself, while a sleeve cap's partner is an armhole of another shape and a
  waistband's partner sits on another panel with its normal turned. ``A`` starts as the identity.

The logit matrix is not symmetric; :func:`sewnb.stitching.predict.stitch_probabilities` averages
``sigmoid`` of both directions. Built from a plain dict (:func:`build_stitch_model`) so
:mod:`sewnb.learn.checkpoints` rebuilds it from ``config.json``.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, fields

import torch
from torch import nn

from ..core.errors import ConfigError
from .point_transformer import PointTransformerEncoder, mlp


@dataclass
class StitchConfig:
    width: int = 128             # edge descriptor size
    depth: int = 4               # self-attention blocks over the edges of a garment
    heads: int = 4
    point_channels: int = 32     # point transformer width
    point_blocks: int = 1
    k: int = 6                   # neighbours of a point inside its edge
    pair_dim: int = 64           # size of the primal / dual descriptors
    centre: tuple = (0.0, 100.0, 0.0)  # cm; edge centroids are read relative to this
    scale: float = 50.0          # cm per unit of a centroid
    rel_scale: float = 10.0      # cm per unit of a point relative to its edge's centroid
    fourier: int = 6             # octaves of the positions' Fourier features (0: raw coordinates)

    def __post_init__(self):
        for name in ("width", "depth", "heads", "point_channels", "point_blocks", "k", "pair_dim"):
            if not isinstance(getattr(self, name), int) or getattr(self, name) < 1:
                raise ConfigError(f"stitch model {name} must be a positive integer, got {getattr(self, name)!r}")
        if self.width % self.heads:
            raise ConfigError(f"stitch model width {self.width} is not divisible by heads {self.heads}")
        if len(self.centre) != 3 or self.scale <= 0 or self.rel_scale <= 0:
            raise ConfigError("stitch model centre must have 3 numbers and scale, rel_scale be positive")
        self.centre = tuple(float(c) for c in self.centre)

    @classmethod
    def from_dict(cls, d: dict) -> StitchConfig:
        d = dict(d or {})
        unknown = sorted(set(d) - {f.name for f in fields(cls)})
        if unknown:
            raise ConfigError(f"unknown stitch model config keys {unknown}")
        return cls(**d)

    def to_dict(self) -> dict:
        out = asdict(self)
        out["centre"] = list(self.centre)
        return out


class StitchModel(nn.Module):
    """``StitchModel(cfg)(points, frac, normals, lengths, mask) -> (sew (B,E), pair (B,E,E))`` logits.

    ``points`` (B, E, N, 3) world cm, ``frac`` (B, E, N) arc fractions in [0, 1], ``normals``
    (B, E, 3), ``lengths`` (B, E) cm, ``mask`` (B, E) bool (True: a real edge).
    """

    def __init__(self, cfg: StitchConfig):
        super().__init__()
        self.cfg = cfg
        W = cfg.width
        self.point_encoder = PointTransformerEncoder(W, channels=(cfg.point_channels,), k=cfg.k,
                                                     blocks_per_stage=cfg.point_blocks, dim=3, in_features=1)
        pos = 6 * cfg.fourier if cfg.fourier else 3
        self.placement = mlp(2 * pos + 7, W, W)  # centroid, ends, normal, chord, log length
        layer = nn.TransformerEncoderLayer(W, cfg.heads, dim_feedforward=4 * W, dropout=0.0, activation="gelu",
                                           batch_first=True, norm_first=True)
        self.context = nn.TransformerEncoder(layer, cfg.depth, enable_nested_tensor=False)
        self.norm = nn.LayerNorm(W)
        self.h_sew = mlp(W, W, 1)
        self.g_prime = mlp(W, W, cfg.pair_dim)
        self.g_dual = mlp(W, W, cfg.pair_dim)
        self.A = nn.Parameter(torch.eye(cfg.pair_dim))
        self.register_buffer("centre", torch.tensor(cfg.centre, dtype=torch.float32), persistent=False)

    def descriptors(self, points, frac, normals, lengths, mask) -> torch.Tensor:
        """The edge descriptors ``f_e`` (B, E, width)."""
        B, E, N, _ = points.shape
        c = points.mean(2, keepdim=True)
        rel = (points - c) / self.cfg.rel_scale
        shape = points.new_zeros(B, E, self.cfg.width)  # the point transformer reads real edges only
        shape[mask] = self.point_encoder(torch.cat([rel, frac[..., None]], -1)[mask])
        chord = points[:, :, -1] - points[:, :, 0]
        chord = chord / chord.norm(dim=-1, keepdim=True).clamp_min(1e-6)
        ends = self.position(points[:, :, 0]) + self.position(points[:, :, -1])
        where = torch.cat([self.position(c[:, :, 0]), ends, normals, chord,
                           torch.log(lengths.clamp_min(1e-3))[..., None] / 3.0], -1)
        f = self.context(shape + self.placement(where), src_key_padding_mask=~mask)
        return self.norm(f)

    def position(self, x: torch.Tensor) -> torch.Tensor:
        """World positions (..., 3) cm -> their features (Fourier features of ``(x - centre) / scale``)."""
        u = (x - self.centre) / self.cfg.scale
        if not self.cfg.fourier:
            return u
        w = 2.0 ** torch.arange(self.cfg.fourier, dtype=u.dtype, device=u.device)
        a = (u[..., None] * w).flatten(-2)
        return torch.cat([torch.sin(a), torch.cos(a)], -1)

    def pair_logits(self, f: torch.Tensor) -> torch.Tensor:
        """``G_prime(f_i)^T A G_dual(f_j)`` for every ordered pair (B, E, E)."""
        return self.g_prime(f) @ self.A @ self.g_dual(f).transpose(1, 2) / self.cfg.pair_dim ** 0.5

    def forward(self, points, frac, normals, lengths, mask):
        f = self.descriptors(points, frac, normals, lengths, mask)
        return self.h_sew(f).squeeze(-1), self.pair_logits(f)


def build_stitch_model(config: dict) -> StitchModel:
    """The model of a checkpoint's ``config["model"]`` block (or of the block itself)."""
    return StitchModel(StitchConfig.from_dict(config.get("model", config)))

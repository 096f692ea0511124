"""The panel VAE of Sec. 3.1: boundary points -> (mu, log sigma^2) -> z -> f(x, z) = (d_c, d_p).

* Encoder: a point transformer (:mod:`sewnb.models.point_transformer`) over points sampled
  on the panel boundary in the normalized square (positions only, as in the paper; with
  ``enc_udf`` each point also carries its d_p, see below), a linear head to
  ``mu`` and ``logvar``. ``logvar`` starts at ``logvar_offset`` (-8): with log sigma^2 = 0 at
  initialisation the sampled z is pure N(0, 1) noise and Adam needs thousands of steps to
  shrink it, so the decoder first learns to ignore z.
* Decoder: an MLP ``f(x, z)`` (Eq. 1). The query ``x`` enters through Fourier features
  ``[x, sin(2^l pi x), cos(2^l pi x)]_{l<L}`` (sharp corners need high frequencies); the latent
  ``z`` conditions **every** hidden layer by FiLM, ``h <- act(W h * (1 + g_l(z)) + b_l(z))``
  (a decoder that sees z only at its input underfits). The activation is
  ``Softplus(beta=100)`` by default (a smooth ReLU: the eikonal term of Eq. 3-4 needs second
  derivatives; this is the IGR/DeepSDF choice), or ``SiLU``.
  The two outputs are the signed distance to the boundary ``d_c`` and the (truncated)
  unsigned distance to the edge endpoints ``d_p`` (Eq. 2), both in normalized units.

``enc_udf`` (off in the presets; sewnb's option, not the paper's): positions alone cannot
show a vertex where the outline runs straight or smoothly through it (a collinear split, two
tangent-continuous curves), yet d_p must have a zero there. With ``enc_udf`` every boundary point
is ``(x, y, d_p(x, y))``, the truncated distance to the nearest endpoint, so the encoder sees where
every endpoint is. The encoder only ever encodes true panels (training data, completion targets),
so the extra input is always available. It is off because it does not raise the edge-count
accuracy: the decoder, not the encoder, limits the endpoints (``benchmarks/RESULTS.md``, "Panel VAE").

The model is built from a plain dict (``VAEConfig.to_dict()``) so :mod:`sewnb.learn.checkpoints`
can rebuild it from ``config.json``.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import torch
from torch import nn

from ..core.errors import ConfigError
from .point_transformer import PointTransformerEncoder


@dataclass
class VAEConfig:
    z_dim: int = 32
    enc_channels: tuple = (32, 64, 128)
    enc_k: int = 16
    enc_stride: int = 4
    enc_blocks: int = 1
    dec_hidden: int = 128
    dec_layers: int = 4
    n_freq: int = 6
    act: str = "softplus"      # "softplus" (beta=100) or "silu"
    softplus_beta: float = 100.0
    logvar_offset: float = -8.0  # added to the encoder's log sigma^2: start with little sampling noise
    # the encoder also sees d_p (truncated) at each boundary point: (x, y, d_p) instead of (x, y).
    # Not in the paper (positions only), see the module docstring; written to config.json only when on
    enc_udf: bool = False

    OMIT_WHEN_DEFAULT = ("enc_udf",)  # keys added after the shipped checkpoint: its config.json lacks them

    @classmethod
    def from_dict(cls, d: dict | None) -> VAEConfig:
        d = dict(d or {})
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - names)
        if unknown:
            raise ConfigError(f"unknown VAE config keys {unknown}")
        if "enc_channels" in d:
            d["enc_channels"] = tuple(d["enc_channels"])
        cfg = cls(**d)
        if cfg.act not in ("softplus", "silu"):
            raise ConfigError(f"VAE act must be 'softplus' or 'silu', got {cfg.act!r}")
        return cfg

    def to_dict(self) -> dict:
        d = asdict(self)
        d["enc_channels"] = list(self.enc_channels)
        for name in self.OMIT_WHEN_DEFAULT:
            if d[name] == type(self).__dataclass_fields__[name].default:
                del d[name]
        return d


def fourier_features(x: torch.Tensor, n_freq: int, alpha: float | None = None) -> torch.Tensor:
    """``[x, w_l sin(2^l pi x), w_l cos(2^l pi x)]`` for l < n_freq: (..., 2) -> (..., 2 + 4 n_freq).

    ``alpha`` (coarse-to-fine, as in BARF, Lin et al. 2021) opens the octaves one by one:
    ``w_l = (1 - cos(pi clamp(alpha - l, 0, 1))) / 2``; ``None`` (or ``alpha >= n_freq``) is all ones.
    """
    if n_freq <= 0:
        return x
    freqs = math.pi * 2.0 ** torch.arange(n_freq, dtype=x.dtype, device=x.device)
    xf = (x.unsqueeze(-1) * freqs).flatten(-2)  # (..., 2*n_freq), coordinate-major
    sin, cos = torch.sin(xf), torch.cos(xf)
    if alpha is not None and alpha < n_freq:
        t = (alpha - torch.arange(n_freq, dtype=x.dtype, device=x.device)).clamp(0.0, 1.0)
        w = (0.5 * (1.0 - torch.cos(math.pi * t))).repeat(x.shape[-1])
        sin, cos = sin * w, cos * w
    return torch.cat([x, sin, cos], dim=-1)


CHUNK_QUERIES = 1024  # queries per pass of FiLMDecoder.forward_folded (128 hidden floats each: 512 KB)


class FiLMDecoder(nn.Module):
    """``f(x, z)``: Fourier features of x through an MLP whose every hidden layer is FiLM-modulated by z."""

    def __init__(self, cfg: VAEConfig):
        super().__init__()
        H, L = cfg.dec_hidden, cfg.dec_layers
        self.n_freq, self.H, self.L = cfg.n_freq, H, L
        d_in = 2 + 4 * cfg.n_freq
        self.layers = nn.ModuleList([nn.Linear(d_in, H)] + [nn.Linear(H, H) for _ in range(L - 1)])
        self.film = nn.Sequential(nn.Linear(cfg.z_dim, H), nn.SiLU(), nn.Linear(H, 2 * H * L))
        nn.init.normal_(self.film[-1].weight, std=1e-3)
        nn.init.zeros_(self.film[-1].bias)
        self.act = nn.Softplus(beta=cfg.softplus_beta) if cfg.act == "softplus" else nn.SiLU()
        self.out = nn.Linear(H, 2)
        self.freq_alpha: float | None = None  # set by training's coarse-to-fine schedule; None: all octaves

    def modulation(self, z: torch.Tensor) -> torch.Tensor:
        """Per-panel FiLM parameters (B, L, 2, 1, H): computed once, reused for every query."""
        return self.film(z).view(z.shape[0], self.L, 2, 1, self.H)

    def forward(self, x: torch.Tensor, z: torch.Tensor | None = None, mod: torch.Tensor | None = None) -> torch.Tensor:
        """x (B, N, 2), z (B, D) -> (B, N, 2) = [d_c, d_p]."""
        if mod is None:
            mod = self.modulation(z)
        h = fourier_features(x, self.n_freq, self.freq_alpha)
        for i, lin in enumerate(self.layers):
            h = self.act(lin(h) * (1.0 + mod[:, i, 0]) + mod[:, i, 1])
        return self.out(h)

    def folded(self, z: torch.Tensor) -> list:
        """FiLM folded into each layer's weights, per panel: ``(W h + c)(1 + g) + b =
        h (W^T diag(1 + g)) + (c (1 + g) + b)``, as ``[(bias (B, 1, H), weight (B, H_in, H))]``.

        The same function as :meth:`forward` up to float rounding, with one fused ``addmm`` per
        layer instead of a matmul and two passes over every query's hidden vector (inference).
        """
        mod = self.modulation(z)
        out = []
        for i, lin in enumerate(self.layers):
            s = 1.0 + mod[:, i, 0]                                   # (B, 1, H)
            # .contiguous(): a strided copy halves GEMM speed
            out.append((lin.bias * s + mod[:, i, 1], (lin.weight.t().unsqueeze(0) * s).contiguous()))
        return out

    def forward_folded(self, x: torch.Tensor, folded: list, rows: torch.Tensor | None = None) -> torch.Tensor:
        """:meth:`forward` with the weights of :meth:`folded`: x (R, N, 2) -> (R, N, 2), row r with
        panel ``rows[r]``'s weights (default: panel r).

        Queries go through every layer in pieces of about :data:`CHUNK_QUERIES` points of one panel
        (a plain GEMM with that panel's weights, no gathered copies), so a piece's hidden vectors stay
        in the CPU's cache between layers: ~1.6x faster than whole-batch layers, the same values.
        """
        R, N = x.shape[:2]
        if R * N == 0:
            return x.new_zeros(R, N, 2)
        rows = torch.arange(R) if rows is None else rows.to(torch.long)
        per, step = max(1, CHUNK_QUERIES // max(N, 1)), min(N, CHUNK_QUERIES)
        cut = torch.nonzero(rows[1:] != rows[:-1]).ravel() + 1
        bounds = [0] + cut.tolist() + [R]
        by_row = {}  # first row of a piece -> its pieces along the queries, in order
        for a, b in zip(bounds[:-1], bounds[1:]):         # runs of rows of one panel
            p = int(rows[a])
            for r0 in range(a, b, per):
                r1 = min(b, r0 + per)
                for q0 in range(0, N, step):
                    h = fourier_features(x[r0:r1, q0:q0 + step].reshape(-1, 2), self.n_freq,
                                         self.freq_alpha)
                    for bias, weight in folded:
                        h = self.act(torch.addmm(bias[p, 0], h, weight[p]))
                    by_row.setdefault(r0, []).append(self.out(h).view(r1 - r0, -1, 2))
        return torch.cat([torch.cat(v, dim=1) for v in by_row.values()])


class PanelVAE(nn.Module):
    """Boundary points (B, Nb, 2) -> mu, logvar (B, z_dim); decoder f(x, z) -> (B, N, 2)."""

    def __init__(self, cfg: VAEConfig | dict | None = None):
        super().__init__()
        self.cfg = cfg if isinstance(cfg, VAEConfig) else VAEConfig.from_dict(cfg)
        c = self.cfg
        self.encoder = PointTransformerEncoder(2 * c.z_dim, channels=tuple(c.enc_channels), k=c.enc_k,
                                               stride=c.enc_stride, blocks_per_stage=c.enc_blocks, dim=2,
                                               in_features=int(c.enc_udf))
        self.decoder = FiLMDecoder(c)

    @property
    def z_dim(self) -> int:
        return self.cfg.z_dim

    def encode(self, boundary: torch.Tensor):
        """``boundary`` (B, Nb, 2), or (B, Nb, 3) with d_p as the third column (``enc_udf``)."""
        want = 2 + int(self.cfg.enc_udf)
        if boundary.shape[-1] != want:
            raise ConfigError(f"the VAE encoder takes {want} numbers per boundary point (enc_udf="
                              f"{self.cfg.enc_udf}), got {boundary.shape[-1]}")
        h = self.encoder(boundary)
        mu, logvar = h.chunk(2, dim=-1)
        return mu, (logvar + self.cfg.logvar_offset).clamp(-14.0, 6.0)

    @staticmethod
    def reparameterize(mu, logvar):
        return mu + torch.randn_like(mu) * torch.exp(0.5 * logvar)

    def decode(self, x: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        return self.decoder(x, z)

    def forward(self, boundary, x, x_grad=None, sample: bool = True):
        """Encode, sample z (training) or take mu, decode ``x``. ``x_grad`` (B, M, 2), if given,
        is decoded too (second output; the caller sets ``requires_grad`` for eikonal terms),
        so one forward call serves the whole loss (DDP-safe).
        Returns ``(pred (B,N,2), pred_grad or None, mu, logvar)``."""
        mu, logvar = self.encode(boundary)
        z = self.reparameterize(mu, logvar) if sample and self.training else mu
        mod = self.decoder.modulation(z)
        pred_grad = None if x_grad is None else self.decoder(x_grad, mod=mod)
        return self.decoder(x, mod=mod), pred_grad, mu, logvar

    def field_fn(self, z: torch.Tensor):
        """Callable ``x (B, N, 2) -> (B, N, 2)`` for fixed latents ``z`` (B, D): plugs into
        :func:`sewnb.implicit.meshing.extract_meshes`. Differentiable in x (and in z). Uses the folded
        FiLM weights (:meth:`FiLMDecoder.folded`); training uses :meth:`FiLMDecoder.forward`.
        ``fn(x, rows)`` takes rows of queries of panel ``rows[r]`` each (``accepts_rows``)."""
        folded = self.decoder.folded(z)

        def fn(x: torch.Tensor, rows: torch.Tensor | None = None) -> torch.Tensor:
            return self.decoder.forward_folded(x, folded, rows)

        fn.accepts_rows = True
        return fn


def kl_divergence(mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """KL(N(mu, sigma^2) || N(0, I)) summed over latent dims, averaged over the batch."""
    return (-0.5 * (1 + logvar - mu ** 2 - logvar.exp()).sum(-1)).mean()


def build_vae(config: dict) -> PanelVAE:
    """``build`` for :func:`sewnb.learn.checkpoints.load`: the ``model`` section of a training config."""
    return PanelVAE(VAEConfig.from_dict(config.get("model", config)))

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

**Two decoder families** behind one interface (``decoder.modulation(z)`` computes the per-panel part
once, ``decoder(x, mod=...)`` reads the field at queries ``x``; :meth:`PanelVAE.field_fn` wraps both
for the mesher, differentiable in x and z):

* ``decoder="mlp"`` (the paper's): the FiLM MLP above, one network pass per query.
* ``decoder="grid"`` (sewnb's choice for a CPU): an upsampling conv stack with coordinate channels
  turns z into the whole field on a ``grid`` x ``grid`` lattice over [-1, 1]^2 in one pass
  (:class:`GridDecoder`); a query reads it by bicubic interpolation. At 64^2, the *exact* fields read
  this way lose little (IoU 0.994 on real panels), and the network spends its capacity on one
  image per panel instead of thousands of queries. Its endpoint channel is either d_p itself
  (``endpoint="udf"``) or a heatmap ``h = exp(-d_p^2 / 2 sigma^2)`` as a logit (``endpoint="heatmap"``,
  trained by a focal loss as keypoint detectors train theirs), from which d_p is recovered exactly
  where it matters, ``d_p = sigma sqrt(-2 ln h) = sigma sqrt(2 softplus(-logit))``: a heatmap loss
  rewards sharp, countable peaks, an L1 on d_p rounds its minima.

**Two encoders**: the point transformer over boundary points (``encoder="points"``, the paper's), or
a small strided conv net over the panel's exact field grid (d_c, truncated d_p) at ``enc_grid``^2
(``encoder="grid"``); the encoder only ever sees true panels, so the exact grid is always available.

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
    decoder: str = "mlp"          # "mlp" (FiLMDecoder, the paper's) or "grid" (GridDecoder)
    encoder: str = "points"       # "points" (point transformer, the paper's) or "grid" (ConvEncoder)
    grid: int = 64                # GridDecoder: the output lattice (grid x grid nodes over [-1, 1]^2)
    grid_channels: tuple = (256, 128, 64, 32, 16)  # GridDecoder: channels from 4^2 (first) up to grid^2 (last)
    endpoint: str = "udf"         # GridDecoder's second channel: "udf" (d_p) or "heatmap" (logit of h)
    heat_sigma: float = 0.025     # sigma of the heatmap h = exp(-d_p^2 / 2 sigma^2), normalised units
    enc_grid: int = 64            # ConvEncoder: the input lattice of exact (d_c, d_p)
    enc_grid_channels: tuple = (32, 64, 128, 256)  # ConvEncoder: one stride-2 stage each

    # keys added after the shipped MLP checkpoint: its config.json lacks them, so they are written only
    # when they differ from the default
    OMIT_WHEN_DEFAULT = ("enc_udf", "decoder", "encoder", "grid", "grid_channels", "endpoint", "heat_sigma",
                         "enc_grid", "enc_grid_channels")

    @classmethod
    def from_dict(cls, d: dict | None) -> VAEConfig:
        d = dict(d or {})
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - names)
        if unknown:
            raise ConfigError(f"unknown VAE config keys {unknown}")
        for k in ("enc_channels", "grid_channels", "enc_grid_channels"):
            if k in d:
                d[k] = tuple(d[k])
        cfg = cls(**d)
        for key, allowed in (("act", ("softplus", "silu")), ("decoder", ("mlp", "grid")),
                             ("encoder", ("points", "grid")), ("endpoint", ("udf", "heatmap"))):
            if getattr(cfg, key) not in allowed:
                raise ConfigError(f"VAE {key} must be one of {allowed}, got {getattr(cfg, key)!r}")
        if cfg.decoder == "grid" and cfg.grid % 2 ** (len(cfg.grid_channels) - 1):
            raise ConfigError(f"VAE grid {cfg.grid} must be a multiple of 2^{len(cfg.grid_channels) - 1} "
                              f"(one doubling per grid_channels stage after the first)")
        if cfg.encoder == "grid" and cfg.enc_grid % 2 ** len(cfg.enc_grid_channels):
            raise ConfigError(f"VAE enc_grid {cfg.enc_grid} must be a multiple of 2^{len(cfg.enc_grid_channels)}")
        if cfg.endpoint == "heatmap" and cfg.decoder != "grid":
            raise ConfigError("VAE endpoint='heatmap' needs decoder='grid'")
        return cfg

    def to_dict(self) -> dict:
        d = asdict(self)
        for k in ("enc_channels", "grid_channels", "enc_grid_channels"):
            d[k] = list(getattr(self, k))
        for name in self.OMIT_WHEN_DEFAULT:
            default = type(self).__dataclass_fields__[name].default
            if d[name] == (list(default) if isinstance(default, tuple) else default):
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


def heatmap_distance(logit: torch.Tensor, sigma: float) -> torch.Tensor:
    """d_p from a heatmap logit, where ``h = sigmoid(logit) = exp(-d_p^2 / 2 sigma^2)``:
    ``d_p = sigma sqrt(-2 ln h) = sigma sqrt(2 softplus(-logit))`` (the stable form)."""
    return sigma * torch.sqrt(2.0 * nn.functional.softplus(-logit) + 1e-12)


def lattice(n: int, dtype=torch.float32) -> torch.Tensor:
    """The ``n`` node coordinates of a grid over [-1, 1] (both ends included, as
    ``grid_sample(align_corners=True)`` reads them)."""
    return torch.linspace(-1.0, 1.0, n, dtype=dtype)


def coord_channels(batch: int, n: int, dtype=torch.float32) -> torch.Tensor:
    """(batch, 2, n, n): the x (columns) and y (rows) coordinate of every node (CoordConv)."""
    t = lattice(n, dtype)
    yy, xx = torch.meshgrid(t, t, indexing="ij")
    return torch.stack([xx, yy]).expand(batch, 2, n, n)


def read_grid(grids: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
    """Bicubic read of grids (B, C, G, G) (row = y, column = x) at x (B, N, 2) -> (B, N, C).
    Differentiable in the grid values and in x (first order: the mesher's projections and descents)."""
    out = torch.nn.functional.grid_sample(grids, x.unsqueeze(1).to(grids.dtype), mode="bicubic",
                                          padding_mode="border", align_corners=True)
    return out[:, :, 0].transpose(1, 2)


class _UpBlock(nn.Module):
    """x2 upsampling, then two 3x3 convs (coordinate channels in front), each GroupNorm + FiLM by z + SiLU."""

    def __init__(self, c_in: int, c_out: int, z_dim: int):
        super().__init__()
        self.conv1 = nn.Conv2d(c_in + 2, c_out, 3, padding=1)
        self.conv2 = nn.Conv2d(c_out, c_out, 3, padding=1)
        self.norm1, self.norm2 = nn.GroupNorm(min(8, c_out), c_out), nn.GroupNorm(min(8, c_out), c_out)
        self.film = nn.Linear(z_dim, 4 * c_out)
        nn.init.zeros_(self.film.weight)
        nn.init.zeros_(self.film.bias)

    def forward(self, h: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        h = nn.functional.interpolate(h, scale_factor=2, mode="bilinear", align_corners=False)
        g1, b1, g2, b2 = self.film(z)[:, :, None, None].chunk(4, dim=1)
        h = torch.cat([h, coord_channels(len(h), h.shape[-1], h.dtype)], 1)
        h = nn.functional.silu(self.norm1(self.conv1(h)) * (1 + g1) + b1)
        return nn.functional.silu(self.norm2(self.conv2(h)) * (1 + g2) + b2)


class GridDecoder(nn.Module):
    """``z -> (B, 2, G, G)`` field values at the lattice nodes; queries read them bicubically.

    ``z`` is mapped to a 4x4 feature map (``grid_channels[0]`` channels), doubled in size by
    :class:`_UpBlock` stages (z also modulates every stage by FiLM) to ``grid`` x ``grid``, and a 3x3
    head gives channel 0 = d_c and channel 1 = d_p (``endpoint="udf"``) or the heatmap logit
    (``endpoint="heatmap"``). ``modulation(z)`` returns those raw grids (computed once per panel),
    ``forward(x, mod=grids)`` the fields (d_c, d_p) at queries, like :class:`FiLMDecoder`.
    """

    def __init__(self, cfg: VAEConfig):
        super().__init__()
        ch = tuple(cfg.grid_channels)
        self.base, self.c0 = cfg.grid // 2 ** (len(ch) - 1), ch[0]
        self.stem = nn.Linear(cfg.z_dim, ch[0] * self.base ** 2)
        self.blocks = nn.ModuleList([_UpBlock(a, b, cfg.z_dim) for a, b in zip(ch[:-1], ch[1:])])
        self.head = nn.Conv2d(ch[-1] + 2, 2, 3, padding=1)
        self.heatmap, self.sigma = cfg.endpoint == "heatmap", float(cfg.heat_sigma)
        if self.heatmap:  # start with h ~ 0.02 everywhere (keypoint heads start low, as in CenterNet)
            with torch.no_grad():
                self.head.bias[1] = -4.0

    def modulation(self, z: torch.Tensor) -> torch.Tensor:
        """The raw output grids (B, 2, G, G): [d_c, d_p or heatmap logit] at the lattice nodes."""
        h = self.stem(z).view(len(z), self.c0, self.base, self.base)
        for block in self.blocks:
            h = block(h, z)
        return self.head(torch.cat([h, coord_channels(len(h), h.shape[-1], h.dtype)], 1))

    def fields(self, raw: torch.Tensor) -> torch.Tensor:
        """Raw channels (..., 2) -> (d_c, d_p) (..., 2); the heatmap logit becomes d_p by
        :func:`heatmap_distance`."""
        if not self.heatmap:
            return raw
        return torch.stack([raw[..., 0], heatmap_distance(raw[..., 1], self.sigma)], -1)

    def forward(self, x: torch.Tensor, z: torch.Tensor | None = None, mod: torch.Tensor | None = None) -> torch.Tensor:
        """x (B, N, 2), z (B, D) or the grids ``mod`` -> (B, N, 2) = [d_c, d_p]."""
        grids = self.modulation(z) if mod is None else mod
        return self.fields(read_grid(grids, x))


class ConvEncoder(nn.Module):
    """Exact (d_c, d_p) on the enc_grid^2 lattice (B, 2, G, G) -> (B, 2 z_dim): stride-2 conv stages
    (coordinate channels at the input), then a linear head on the flattened map."""

    def __init__(self, cfg: VAEConfig):
        super().__init__()
        layers, c_in = [], 4
        for c in cfg.enc_grid_channels:
            layers += [nn.Conv2d(c_in, c, 3, stride=2, padding=1), nn.GroupNorm(min(8, c), c), nn.SiLU(),
                       nn.Conv2d(c, c, 3, padding=1), nn.GroupNorm(min(8, c), c), nn.SiLU()]
            c_in = c
        self.net = nn.Sequential(*layers)
        side = cfg.enc_grid // 2 ** len(cfg.enc_grid_channels)
        self.head = nn.Linear(c_in * side * side, 2 * cfg.z_dim)

    def forward(self, grid: torch.Tensor) -> torch.Tensor:
        h = torch.cat([grid, coord_channels(len(grid), grid.shape[-1], grid.dtype)], 1)
        return self.head(self.net(h).flatten(1))


class PanelVAE(nn.Module):
    """Encoder input -> mu, logvar (B, z_dim); decoder f(x, z) -> (B, N, 2).

    The encoder input is boundary points (B, Nb, 2 or 3) for ``encoder="points"``, the exact field
    grid (B, 2, G, G) for ``encoder="grid"`` (:func:`sewnb.implicit.train.encoder_input` makes either).
    """

    def __init__(self, cfg: VAEConfig | dict | None = None):
        super().__init__()
        self.cfg = cfg if isinstance(cfg, VAEConfig) else VAEConfig.from_dict(cfg)
        c = self.cfg
        if c.encoder == "grid":
            self.encoder = ConvEncoder(c)
        else:
            self.encoder = PointTransformerEncoder(2 * c.z_dim, channels=tuple(c.enc_channels), k=c.enc_k,
                                                   stride=c.enc_stride, blocks_per_stage=c.enc_blocks, dim=2,
                                                   in_features=int(c.enc_udf))
        self.decoder = GridDecoder(c) if c.decoder == "grid" else FiLMDecoder(c)

    @property
    def z_dim(self) -> int:
        return self.cfg.z_dim

    def encode(self, inputs: torch.Tensor):
        """``inputs``: boundary points (B, Nb, 2), or (B, Nb, 3) with d_p as the third column
        (``enc_udf``); the field grid (B, 2, enc_grid, enc_grid) for ``encoder="grid"``."""
        c = self.cfg
        if c.encoder == "grid":
            if tuple(inputs.shape[1:]) != (2, c.enc_grid, c.enc_grid):
                raise ConfigError(f"the VAE's grid encoder takes (B, 2, {c.enc_grid}, {c.enc_grid}) field grids, "
                                  f"got {tuple(inputs.shape)}")
        elif inputs.shape[-1] != 2 + int(c.enc_udf):
            raise ConfigError(f"the VAE encoder takes {2 + int(c.enc_udf)} numbers per boundary point (enc_udf="
                              f"{c.enc_udf}), got {inputs.shape[-1]}")
        h = self.encoder(inputs)
        mu, logvar = h.chunk(2, dim=-1)
        return mu, (logvar + self.cfg.logvar_offset).clamp(-14.0, 6.0)

    @staticmethod
    def reparameterize(mu, logvar):
        return mu + torch.randn_like(mu) * torch.exp(0.5 * logvar)

    def decode(self, x: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        """(d_c, d_p) (B, N, 2) at queries x (B, N, 2) of latents z (B, D); differentiable in both."""
        return self.decoder(x, mod=self.decoder.modulation(z))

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
        ``fn(x, rows)`` takes rows of queries of panel ``rows[r]`` each (``accepts_rows``). For the grid
        decoder, the grids are computed once here and every call reads them."""
        if self.cfg.decoder == "grid":
            return self._grid_field_fn(z)
        folded = self.decoder.folded(z)

        def fn(x: torch.Tensor, rows: torch.Tensor | None = None) -> torch.Tensor:
            return self.decoder.forward_folded(x, folded, rows)

        fn.accepts_rows = True
        return fn

    def _grid_field_fn(self, z: torch.Tensor):
        grids = self.decoder.modulation(z)

        def fn(x: torch.Tensor, rows: torch.Tensor | None = None) -> torch.Tensor:
            return self.decoder(x, mod=grids if rows is None else grids[rows.to(torch.long)])

        fn.accepts_rows = True
        return fn


def kl_divergence(mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """KL(N(mu, sigma^2) || N(0, I)) summed over latent dims, averaged over the batch."""
    return (-0.5 * (1 + logvar - mu ** 2 - logvar.exp()).sum(-1)).mean()


def build_vae(config: dict) -> PanelVAE:
    """``build`` for :func:`sewnb.learn.checkpoints.load`: the ``model`` section of a training config."""
    return PanelVAE(VAEConfig.from_dict(config.get("model", config)))

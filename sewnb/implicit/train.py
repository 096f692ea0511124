"""Training the panel VAE (Sec. 3.1, Eq. 3-4) with :class:`sewnb.learn.trainer.Trainer`.

``L = L_sdf + L_udf + lambda_KL KL`` with
``L_sdf = mean |d_c - d~_c| + lambda_grad mean (|grad_x d_c| - 1)^2`` and the same for ``d_p``
(the paper writes sums over the queries; sewnb averages, which only rescales the lambdas).
``d~_p`` is *truncated* at ``udf_trunc``: far from every endpoint the decoder need not model
d_p exactly, and its eikonal term is applied only where the truncated target is below the
truncation (elsewhere the truncated field is flat).

Data: :class:`PanelFieldDataset` holds each panel's dense outline (normalized per panel, see
:mod:`sewnb.implicit.fields`) and draws **fresh** boundary points and near-boundary / near-endpoint /
uniform queries every epoch, deterministically from ``(seed, epoch, index)``. The exact SDF of
the queries comes from :class:`Outline`, which keeps each panel's k-d tree
(:class:`sewnb.implicit.fields.Polyline`) for the whole run instead of rebuilding it per call.

A grid-decoder model (``decoder="grid"``, :mod:`sewnb.models.vae`) trains by :func:`grid_vae_loss`
instead, on the exact field grids of :func:`field_grids` plus the same queries.

Presets (:data:`PRESETS`): ``tutorial`` fits the 2-core CPU budget (<= 20 min), ``grid`` is the grid
decoder with heatmap endpoints (about 18 min), ``paper`` has paper-scale sizes for a GPU. A
checkpoint's ``config.json`` is the full preset dict (model, train, loss, sampling):
``checkpoints.load_or_train`` compares it exactly.
"""
from __future__ import annotations

import hashlib
import platform
import time
from pathlib import Path

import numpy as np
import torch

from ..core.errors import ConfigError
from ..models.vae import PanelVAE, VAEConfig, build_vae, kl_divergence, read_grid
from . import fields
from .fields import Outline

# ----------------------------------------------------------------------------- presets
_TUTORIAL = {
    # n_freq 5 (top band 16 pi): 6 octaves make the decoded d_c ripple around zero (comb-shaped outlines)
    # and count fewer edges right; 4 ripple more. Evidence: benchmarks/RESULTS.md, "Panel VAE".
    "model": VAEConfig(z_dim=32, enc_channels=(32, 64, 128), enc_k=16, enc_stride=4, enc_blocks=1,
                       dec_hidden=128, dec_layers=4, n_freq=5, act="softplus").to_dict(),
    # lr 3e-3: lower val loss and higher val IoU after 300 steps than 1e-3 (benchmarks/RESULTS.md)
    "train": dict(steps=1000, batch_size=32, lr=3e-3, weight_decay=0.0, lr_schedule="cosine", warmup=50,
                  grad_clip=1.0, val_every=250, ckpt_every=250, log_every=25, seed=0),
    "loss": dict(lambda_grad=0.1, lambda_kl=1e-5, udf_trunc=0.3, n_eik=256),
    # pool 8: epochs reuse the query sets of epoch e mod 8 (see PanelFieldDataset). n_boundary 256: 128 is
    # faster per step but learns less per step. per_edge 0 (uniform boundary points, as in the paper): a
    # per-edge share gives better endpoints but fewer exact edge counts (benchmarks/RESULTS.md, "Panel VAE").
    "sampling": dict(n_boundary=256, n_query=1024, uniform=0.2, near_boundary=0.55, near_endpoint=0.25,
                     sigma_boundary=[0.01, 0.08], sigma_endpoint=0.03, max_segment=0.01, pool=8),
}
# keys a preset may leave out (the shipped checkpoint's config predates them), per section, with the
# value used then; compare_vae_configs.py may override them. loss.freq_anneal: the fraction of the
# steps over which the decoder's Fourier octaves open one by one (coarse to fine; 0: all from the start)
OPTIONAL = {"sampling": {"per_edge": 0.0},
            "loss": {"freq_anneal": 0.0, "near_weight": 4.0, "near_width": 0.05, "endpoint_weight": 1.0},
            "model": {k: VAEConfig.__dataclass_fields__[k].default for k in VAEConfig.OMIT_WHEN_DEFAULT}}
_PAPER = {  # the paper gives no sizes; these follow DeepSDF/ISP-scale decoders and a full PT encoder
    "model": VAEConfig(z_dim=64, enc_channels=(64, 128, 256, 512), enc_k=16, enc_stride=4, enc_blocks=2,
                       dec_hidden=512, dec_layers=8, n_freq=8, act="softplus").to_dict(),
    "train": dict(steps=200_000, batch_size=64, lr=5e-4, weight_decay=0.0, lr_schedule="cosine", warmup=2000,
                  grad_clip=1.0, val_every=5000, ckpt_every=5000, log_every=100, seed=0),
    "loss": dict(lambda_grad=0.1, lambda_kl=1e-5, udf_trunc=0.3, n_eik=2048),
    "sampling": dict(n_boundary=2048, n_query=8192, uniform=0.2, near_boundary=0.55, near_endpoint=0.25,
                     sigma_boundary=[0.005, 0.05], sigma_endpoint=0.02, max_segment=0.005),
}
# The grid decoder (models/vae.py): z -> the whole field on a 64^2 lattice in one conv pass, read
# bicubically; a heatmap endpoint channel trained by a focal loss; a conv encoder over the exact field
# grid. A step (32 panels) costs about half an MLP step (0.6-0.75 against 1.2-1.6 CPU s), and every node is
# supervised. Evidence: benchmarks/RESULTS.md, "Panel VAE designs".
_GRID = {
    "model": VAEConfig(z_dim=32, decoder="grid", encoder="grid", grid=64, grid_channels=(256, 128, 64, 32, 16),
                       endpoint="heatmap", heat_sigma=0.025, enc_grid=64,
                       enc_grid_channels=(16, 32, 64, 128)).to_dict(),
    # 1,500 steps: about 18 min on one thread at 0.6-0.75 CPU s per step (the 20-minute budget of a preset)
    "train": dict(steps=1500, batch_size=32, lr=2e-3, weight_decay=0.0, lr_schedule="cosine", warmup=50,
                  grad_clip=1.0, val_every=250, ckpt_every=250, log_every=25, seed=0),
    "loss": dict(lambda_grad=0.0, lambda_kl=1e-5, udf_trunc=0.3, n_eik=0, near_weight=4.0, near_width=0.05,
                 endpoint_weight=1.0),
    "sampling": dict(n_boundary=256, n_query=1024, uniform=0.2, near_boundary=0.55, near_endpoint=0.25,
                     sigma_boundary=[0.01, 0.08], sigma_endpoint=0.03, max_segment=0.01, pool=8),
}
PRESETS = {"tutorial": _TUTORIAL, "paper": _PAPER, "grid": _GRID}

# The shipped ``vae_tutorial`` checkpoint is a longer run of the tutorial preset, sized to about an hour
# on 2 CPU cores: ``python -m sewnb generate --n 600 --seed 1 --out DIR`` then
# ``python -m sewnb train vae --preset tutorial --steps 4000 --data DIR --out vae_tutorial``.
# Its config is ``preset_config("tutorial", steps=SHIPPED_STEPS)``; its metrics.json has the wall time.
SHIPPED_STEPS = 4000
# The shipped ``vae_grid`` checkpoint (the grid preset): ``python -m sewnb train vae --preset grid --steps 2400
# --data DIR --out vae_grid`` on the same 600 garments, about 25 CPU minutes on one thread.
SHIPPED_GRID_STEPS = 2400


def preset_config(name: str = "tutorial", steps: int | None = None) -> dict:
    """A deep copy of preset ``name`` (``steps`` overrides the training length)."""
    from ..learn.presets import preset_config as pick

    return pick(PRESETS, name, steps, "VAE")


def query_mix(sampling: dict) -> fields.QueryMix:
    return fields.QueryMix(uniform=sampling["uniform"], near_boundary=sampling["near_boundary"],
                           near_endpoint=sampling["near_endpoint"],
                           sigma_boundary=tuple(sampling["sigma_boundary"]), sigma_endpoint=sampling["sigma_endpoint"])


# ----------------------------------------------------------------------------- fast exact SDF
def outline_sdf(points, loop, max_segment: float = 0.01) -> np.ndarray:
    """Exact SDF of ``points`` to the closed polyline ``loop`` via :class:`Outline` (one-off use)."""
    return Outline(loop, max_segment).sdf(points)


def encoder_input(loop, ends, n: int, rng, per_edge: float = 0.0, udf_trunc: float | None = None) -> np.ndarray:
    """The encoder's input for one panel: n boundary points (n, 2) of the normalised outline ``loop``
    (:func:`sewnb.implicit.fields.boundary_points`), with the truncated d_p as a third column when
    ``udf_trunc`` is given (models whose ``enc_udf`` is on)."""
    pts = fields.boundary_points(loop, n, rng, ends, per_edge)
    if udf_trunc is not None:
        pts = np.column_stack([pts, fields.udf(pts, ends, udf_trunc)])
    return pts


def field_grids(outlines, endpoints, n: int, truncate: float | None, progress: bool = False) -> np.ndarray:
    """Exact (d_c, d_p) grids (P, 2, n, n) of every panel (:func:`sewnb.implicit.fields.field_grid`),
    cached on disk under ``SEWNB_CACHE/vae_grids/`` by a hash of the outlines, endpoints, n and truncation
    (the grid models' targets cost ~50 ms per panel at 64^2, so a training run computes them once)."""
    from tqdm.auto import tqdm

    from ..core.config import cache_dir
    from ..core.fileio import atomic_open

    h = hashlib.sha256(f"{n} {truncate}".encode())
    for o, e in zip(outlines, endpoints):
        h.update(np.ascontiguousarray(o.loop, np.float64).tobytes())
        h.update(np.ascontiguousarray(e, np.float64).tobytes())
    path = cache_dir() / "vae_grids" / f"{h.hexdigest()[:24]}.npy"
    if path.is_file():
        try:
            out = np.load(path)
            if out.shape == (len(outlines), 2, n, n):
                return out
        except (OSError, ValueError):
            pass  # a broken cache file is recomputed and replaced
    bar = tqdm(list(zip(outlines, endpoints)), desc=f"field grids {n}^2", disable=not progress, leave=False)
    out = np.stack([fields.field_grid(o, e, n, truncate) for o, e in bar]) if len(outlines) else \
        np.zeros((0, 2, n, n), np.float32)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_open(path, "wb") as f:
        np.save(f, out)
    return out


def encoder_grid(loop, ends, n: int, truncate: float | None) -> np.ndarray:
    """The grid encoder's input for one panel: its exact (d_c, truncated d_p) on the n^2 lattice."""
    return fields.field_grid(Outline(loop, max_segment=None), ends, n, truncate)


# ----------------------------------------------------------------------------- dataset
class PanelFieldDataset(torch.utils.data.Dataset):
    """Panels -> fresh (boundary, query, d_c, d_p) samples each epoch (normalized per panel).

    ``items`` are ``(pattern name, panel name, Panel)`` (as :func:`sewnb.implicit.fields.iter_panels`
    yields). ``fixed=True`` always uses epoch 0 (validation). Each item is a dict of float32
    tensors ``boundary (Nb,2)``, ``query (Nq,2)``, ``sdf (Nq,)``, ``udf (Nq,)`` (truncated),
    plus ``index``.

    ``encoder_udf`` (the model's ``enc_udf``): ``boundary`` is (Nb, 3), each point with its
    truncated d_p. ``encoder_grid`` (n, for ``encoder="grid"``): ``boundary`` is instead the encoder's
    input grid (2, n, n) of exact (d_c, truncated d_p). ``target_grid`` (n, for ``decoder="grid"``):
    each item also has ``grid`` (2, n, n), the exact (d_c, truncated d_p) at the lattice nodes.
    Grids are computed once per run (:func:`field_grids`, cached on disk).

    ``sampling["pool"]`` (optional, P > 0): epoch ``e`` reuses the samples of epoch ``e mod P``,
    kept in memory after their first use. The exact SDF of the queries (k-d tree + sign test)
    is ~25 % of a CPU training step; with a pool only the first P epochs pay it. Every panel
    still sees P distinct query sets (P x n_query points), and the run stays a pure function of
    the seed (so resume is exact).
    """

    def __init__(self, items, sampling: dict, udf_trunc: float | None = None, seed: int = 0,
                 fixed: bool = False, progress: bool = False, encoder_udf: bool = False,
                 encoder_grid: int | None = None, target_grid: int | None = None):
        from tqdm.auto import tqdm

        self.sampling, self.udf_trunc, self.seed, self.fixed = dict(sampling), udf_trunc, seed, fixed
        self.encoder_udf = bool(encoder_udf)
        self.mix = query_mix(sampling)
        self.epoch = 0
        self.pool = int(self.sampling.get("pool", 0) or 0)
        self.per_edge = self.sampling.get("per_edge", OPTIONAL["sampling"]["per_edge"])
        self._cache: dict = {}
        self.names, self.frames, self.outlines, self.endpoints, self.panels = [], [], [], [], []
        for pat, name, panel in tqdm(list(items), desc="outlines", disable=not progress, leave=False):
            frame, poly, ends = fields.panel_outline(panel)
            self.names.append((pat, name))
            self.frames.append(frame)
            self.outlines.append(Outline(poly, sampling.get("max_segment", 0.01)))
            self.endpoints.append(np.asarray(ends, float))
            self.panels.append(panel)
        self.enc_grids = None if encoder_grid is None else \
            field_grids(self.outlines, self.endpoints, int(encoder_grid), udf_trunc, progress)
        if target_grid is None:
            self.target_grids = None
        elif target_grid == encoder_grid:
            self.target_grids = self.enc_grids
        else:
            self.target_grids = field_grids(self.outlines, self.endpoints, int(target_grid), udf_trunc, progress)

    @classmethod
    def from_config(cls, items, config: dict, seed: int = 0, fixed: bool = False, progress: bool = False):
        """The dataset a training config (preset dict) describes: its sampling, truncation, encoder input."""
        m = VAEConfig.from_dict(config["model"])
        return cls(items, config["sampling"], config["loss"]["udf_trunc"], seed=seed, fixed=fixed, progress=progress,
                   encoder_udf=m.enc_udf, encoder_grid=m.enc_grid if m.encoder == "grid" else None,
                   target_grid=m.grid if m.decoder == "grid" else None)

    def __len__(self) -> int:
        return len(self.outlines)

    def encoder_points(self, i: int, n: int, rng) -> np.ndarray:
        """The encoder's input for panel ``i``: its field grid (``encoder_grid``), else boundary points
        (:func:`encoder_input`)."""
        if self.enc_grids is not None:
            return self.enc_grids[i]
        return encoder_input(self.outlines[i].loop, self.endpoints[i], n, rng, self.per_edge,
                             self.udf_trunc if self.encoder_udf else None)

    def set_epoch(self, epoch: int) -> None:
        self.epoch = int(epoch)

    def samples(self, i: int, epoch: int | None = None) -> dict:
        epoch = 0 if self.fixed else (self.epoch if epoch is None else epoch)
        if self.fixed or self.pool > 0:
            key = (i, epoch % self.pool if self.pool > 0 else epoch)
            if key not in self._cache:
                self._cache[key] = self._draw(i, key[1])
            return self._cache[key]
        return self._draw(i, epoch)

    def _draw(self, i: int, epoch: int) -> dict:
        rng = np.random.default_rng([self.seed, epoch, i])
        o, ends, s = self.outlines[i], self.endpoints[i], self.sampling
        boundary = self.encoder_points(i, s["n_boundary"], rng)
        # float32 (what the model sees) from the start, so the targets are exact for the stored queries
        q = fields.sample_queries(o.loop, ends, s["n_query"], self.mix, rng).astype(np.float32)
        qd = q.astype(np.float64)
        out = dict(boundary=boundary.astype(np.float32), query=q, sdf=o.sdf(qd).astype(np.float32),
                   udf=fields.udf(qd, ends, self.udf_trunc).astype(np.float32))
        if self.target_grids is not None:
            out["grid"] = self.target_grids[i]
        return out

    def __getitem__(self, i: int) -> dict:
        out = {k: torch.as_tensor(v, dtype=torch.float32) for k, v in self.samples(int(i)).items()}
        out["index"] = torch.tensor(int(i))
        return out

    def boundary_batch(self, idx, n: int | None = None, epoch: int = 0) -> torch.Tensor:
        """Encoder inputs (B, Nb, 2 or 3) of panels ``idx`` (deterministic: epoch 0 unless given)."""
        n = n or self.sampling["n_boundary"]
        pts = [self.encoder_points(int(i), n, np.random.default_rng([self.seed, epoch, int(i)])) for i in idx]
        return torch.as_tensor(np.stack(pts), dtype=torch.float32)


# ----------------------------------------------------------------------------- loss
def _eikonal(y: torch.Tensor, x: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
    g = torch.autograd.grad(y.sum(), x, create_graph=True)[0]
    r = (g.norm(dim=-1) - 1.0) ** 2
    if mask is None:
        return r.mean()
    return (r * mask).sum() / mask.sum().clamp_min(1.0)


def quality_focal(logit: torch.Tensor, target: torch.Tensor, beta: float = 2.0) -> torch.Tensor:
    """Quality focal loss (Li et al. 2020, GFL) summed: ``BCE(logit, y) |y - sigmoid(logit)|^beta``.

    The focal factor of keypoint detectors (CenterNet) for continuous targets: the many easy
    pixels far from any endpoint (y ~ 0, predicted ~ 0) weigh nearly nothing, so the loss is spent
    on the peaks and their flanks."""
    p = torch.sigmoid(logit)
    bce = torch.nn.functional.binary_cross_entropy_with_logits(logit, target, reduction="none")
    return (bce * (target - p).abs().pow(beta)).sum()


def grid_vae_loss(model, batch: dict, loss_cfg: dict):
    """Loss of a grid-decoder VAE. Returns (loss, logs).

    * d_c: L1 at the lattice nodes against the exact grid, weighted ``1 + near_weight`` within
      ``near_width`` of the outline, plus L1 at the sampled queries read bicubically (so the
      interpolated field is right between nodes, too);
    * endpoints, ``endpoint="udf"``: L1 on the truncated d_p at the nodes and the queries (Eq. 4);
      ``endpoint="heatmap"``: :func:`quality_focal` on ``h = exp(-d_p^2 / 2 sigma^2)`` at the nodes
      and the queries, each normalised by its sum of targets (about the number of endpoints);
    * ``lambda_kl`` KL. No eikonal term: the targets are exact at every node.
    """
    dec = model.decoder
    mu, logvar = model.encode(batch["boundary"])
    z = model.reparameterize(mu, logvar) if model.training else mu
    raw = dec.modulation(z)                                     # (B, 2, G, G)
    at_q = read_grid(raw, batch["query"])                       # (B, N, 2) raw channels
    g_dc, g_dp = batch["grid"][:, 0], batch["grid"][:, 1]
    opt = {**OPTIONAL["loss"], **loss_cfg}
    w = 1.0 + opt["near_weight"] * (g_dc.abs() < opt["near_width"]).float()
    l_sdf = (w * (raw[:, 0] - g_dc).abs()).sum() / w.sum() + (at_q[..., 0] - batch["sdf"]).abs().mean()
    if dec.heatmap:
        s2 = 2.0 * dec.sigma ** 2
        hg, hq = torch.exp(-g_dp ** 2 / s2), torch.exp(-batch["udf"] ** 2 / s2)
        l_end = (quality_focal(raw[:, 1], hg) / hg.sum().clamp_min(1.0)
                 + quality_focal(at_q[..., 1], hq) / hq.sum().clamp_min(1.0))
    else:
        l_end = (raw[:, 1] - g_dp).abs().mean() + (at_q[..., 1] - batch["udf"]).abs().mean()  # both truncated
    kl = kl_divergence(mu, logvar)
    loss = l_sdf + opt["endpoint_weight"] * l_end + loss_cfg["lambda_kl"] * kl
    return loss, {"sdf_l1": float(l_sdf.detach()), "endpoint": float(l_end.detach()), "kl": float(kl.detach())}


def vae_loss(model, batch: dict, loss_cfg: dict):
    """Eq. 3-4: L1 on d_c and (truncated) d_p, eikonal terms on both, KL. Returns (loss, logs).
    A grid-decoder model is trained by :func:`grid_vae_loss`."""
    if model.cfg.decoder == "grid":
        return grid_vae_loss(model, batch, loss_cfg)
    n_eik = int(loss_cfg.get("n_eik", 0))
    use_eik = loss_cfg["lambda_grad"] > 0 and n_eik > 0 and torch.is_grad_enabled()
    xe = batch["query"][:, :n_eik].detach().requires_grad_(True) if use_eik else None
    pred, ye, mu, logvar = model(batch["boundary"], batch["query"], xe)
    l_sdf = (pred[..., 0] - batch["sdf"]).abs().mean()
    l_udf = (pred[..., 1] - batch["udf"]).abs().mean()
    kl = kl_divergence(mu, logvar)
    loss = l_sdf + l_udf + loss_cfg["lambda_kl"] * kl
    logs = {"sdf_l1": float(l_sdf.detach()), "udf_l1": float(l_udf.detach()), "kl": float(kl.detach())}
    if use_eik:
        trunc = loss_cfg.get("udf_trunc")
        mask = (batch["udf"][:, :n_eik] < trunc - 1e-6).float() if trunc else None
        e_sdf, e_udf = _eikonal(ye[..., 0], xe), _eikonal(ye[..., 1], xe, mask)
        loss = loss + loss_cfg["lambda_grad"] * (e_sdf + e_udf)
        logs.update(eik_sdf=float(e_sdf.detach()), eik_udf=float(e_udf.detach()))
    return loss, logs


# ----------------------------------------------------------------------------- data sources
def split_files(data_dir, split: str = "train") -> list[Path]:
    """Spec files of ``split`` (train, val/validation, test, or all) in a GCD-layout folder.

    The split comes from the folder's split file (sewnb's ``sewnb_split.json`` or GCD's official
    one, read by :class:`sewnb.learn.data.GCDDataset`). Without one, a deterministic 80/10/10 split by a
    hash of the garment id is used.
    """
    from ..learn.data import GCDDataset
    from ..pattern.folders import find_split_file

    d = Path(data_dir)
    if not d.is_dir():
        raise ConfigError(f"data folder {d} does not exist", file=d)
    split = {"val": "validation", "training": "train"}.get(split, split)
    if split not in ("train", "validation", "test", "all"):
        raise ConfigError(f"unknown split {split!r} (train, val, test or all)")
    if split == "all" or find_split_file(d) is not None:
        return sorted(GCDDataset(d, None if split == "all" else split).paths.values())
    bucket = {"train": range(0, 8), "validation": range(8, 9), "test": range(9, 10)}[split]
    return [f for sid, f in sorted(GCDDataset(d).paths.items())
            if int(hashlib.sha256(sid.encode()).hexdigest(), 16) % 10 in bucket]


def load_items(files, progress: bool = False) -> list:
    """``(pattern, panel name, Panel)`` of every panel of the spec files. Each spec is read as
    ``validate`` checks it: a broken one is a :class:`~sewnb.core.errors.PatternError` naming its
    file, panel and edge (training data is never silently short of a garment)."""
    from tqdm.auto import tqdm

    from ..pattern.gcio import load_valid_pattern

    bar = tqdm(list(files), desc="patterns", disable=not progress, leave=False)
    return list(fields.iter_panels(load_valid_pattern(f) if isinstance(f, (str, Path)) else f for f in bar))


# ----------------------------------------------------------------------------- training
def train_vae(config: dict, train_items, val_items=None, run_dir=None, progress: bool = True,
              model: PanelVAE | None = None):
    """Train a VAE with ``config`` (a preset dict) on panel items; returns ``(model, metrics)``."""
    from ..learn.trainer import TrainConfig, Trainer

    tcfg = TrainConfig(**config["train"])
    model = model if model is not None else build_vae(config)
    train_set = PanelFieldDataset.from_config(train_items, config, seed=tcfg.seed, progress=progress)
    val_set = PanelFieldDataset.from_config(val_items, config, seed=tcfg.seed + 1, fixed=True) if val_items else None
    loss_cfg = config["loss"]
    anneal_steps = float(loss_cfg.get("freq_anneal", OPTIONAL["loss"]["freq_anneal"])) * tcfg.steps
    decoder = model.decoder

    def loss_fn(m, batch):
        if anneal_steps > 0:  # reads the trainer's step, so a resumed run continues the schedule
            decoder.freq_alpha = decoder.n_freq * min(1.0, trainer.step / anneal_steps)
        return vae_loss(m, batch, loss_cfg)

    trainer = Trainer(model, loss_fn, train_set, tcfg, val_set=val_set, run_dir=run_dir, progress=progress)
    t0 = time.time()
    hist = trainer.fit()
    decoder.freq_alpha = None
    last_logs = hist["logs"][-1] if hist["logs"] else {}
    metrics = {
        "train_wall_s": round(hist["wall_s"], 1), "steps": tcfg.steps,
        "final_loss": hist["loss"][-1] if hist["loss"] else None,
        **{f"final_{k}": v for k, v in last_logs.items()},
        "val": hist["val"], "n_train_panels": len(train_set), "n_val_panels": len(val_set) if val_set else 0,
        "machine": f"{platform.node()} {platform.machine()} {platform.processor() or ''}".strip(),
        "torch_threads": torch.get_num_threads(), "elapsed_s": round(time.time() - t0, 1),
        "n_params": sum(p.numel() for p in model.parameters()),
    }
    model.eval()
    return model, metrics


def describe(config: dict) -> dict:
    """Flat summary of a config for printing."""
    m, t = config["model"], config["train"]
    return {"preset": config.get("preset"), "z_dim": m["z_dim"], "dec": f"{m['dec_layers']}x{m['dec_hidden']}",
            "enc": "-".join(map(str, m["enc_channels"])), "steps": t["steps"], "batch": t["batch_size"],
            "n_query": config["sampling"]["n_query"]}


__all__ = ["PRESETS", "preset_config", "PanelFieldDataset", "Outline", "outline_sdf", "vae_loss",
           "train_vae", "split_files", "load_items"]

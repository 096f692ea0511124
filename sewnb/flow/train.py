"""Training the latent flow model: presets, the set loss, and the checkpoint it writes.

The data are the padded token sets of :mod:`sewnb.flow.tokens`, built from a token cache
(:mod:`sewnb.flow.data`). The path is the conditional optimal-transport path of flow matching,
``x_t = (1 − t) x0 + t x1`` with ``x0 ~ N(0, I)``, and the network regresses its velocity
``x1 − x0`` (paper §3.2): the mean squared error over the real panels' tokens (:func:`set_loss`).
Attention is masked to the real slots, so padding never reaches a real panel's velocity.

How many panels a sample has is drawn from the panel-count distribution of the training garments
(stored with the checkpoint); the model then generates that many panels, which must fit together
as one garment. Generating the count too, through the ``exist`` channel of every slot with
unmasked attention, drifts off the training paths and makes about three times too many panels
(benchmarks/RESULTS.md, "Latent flow").

Presets: ``tutorial`` fits the 2-core CPU budget (about 15 minutes); ``paper`` is sized for a
GPU. The shipped ``flow_tutorial`` checkpoint comes from

    python -m sewnb generate --n 3500 --seed 11 --out .cache/flow_garments
    python -m sewnb encode --data .cache/flow_garments --out .cache/flow_tokens
    python -m sewnb train flow --preset tutorial --tokens .cache/flow_tokens --out flow_tutorial
"""
from __future__ import annotations

import copy
import platform
import time

import numpy as np
import torch

from ..core.errors import ConfigError
from ..models.dit import build_dit
from .path import interpolate, target_velocity
from .tokens import TokenLayout, TokenStats, pack

_TUTORIAL = {
    "model": dict(width=128, depth=6, heads=4, mlp_ratio=4.0),
    "train": dict(steps=4000, batch_size=64, lr=3e-4, weight_decay=0.0, lr_schedule="cosine", warmup=200,
                  grad_clip=1.0, val_every=500, ckpt_every=500, log_every=25, seed=0, ema_decay=0.999),
    "loss": dict(),
    "sampling": dict(steps=32, method="midpoint", threshold=0.0),
}
_PAPER = {
    "model": dict(width=512, depth=12, heads=8, mlp_ratio=4.0),
    "train": dict(steps=200_000, batch_size=256, lr=1e-4, weight_decay=0.0, lr_schedule="cosine", warmup=5000,
                  grad_clip=1.0, val_every=5000, ckpt_every=5000, log_every=100, seed=0, ema_decay=0.9999),
    "loss": dict(),
    "sampling": dict(steps=100, method="midpoint", threshold=0.0),
}
PRESETS = {"tutorial": _TUTORIAL, "paper": _PAPER}


def preset_config(name: str = "tutorial", steps: int | None = None) -> dict:
    """A deep copy of preset ``name`` (``steps`` overrides the training length)."""
    from ..learn.presets import preset_config as pick

    return pick(PRESETS, name, steps, "flow")


class TokenSetDataset(torch.utils.data.Dataset):
    """Padded, standardised token sets of garments: items ``{"x1": (N, D), "mask": (N,)}``."""

    def __init__(self, garments: list[np.ndarray], stats: TokenStats, max_panels: int):
        x, mask = pack(garments, stats, max_panels)
        self.x, self.mask = torch.as_tensor(x), torch.as_tensor(mask)

    def __len__(self) -> int:
        return len(self.x)

    def __getitem__(self, i: int) -> dict:
        return {"x1": self.x[i], "mask": self.mask[i]}


def set_loss(model, x1: torch.Tensor, real: torch.Tensor, t=None, x0=None, generator=None):
    """The flow loss of a batch of token sets: the velocity's mean squared error over the real
    slots, the model seeing only those (attention mask); returns ``(loss, logs)``.

    ``x1`` (B, N, D) standardised tokens, ``real`` (B, N) bool. ``t``/``x0`` may be given (tests).
    """
    B = x1.shape[0]
    t = torch.rand(B, generator=generator) if t is None else t
    x0 = torch.randn(x1.shape, generator=generator) if x0 is None else x0
    err = (model(interpolate(x0, x1, t), t, mask=real) - target_velocity(x0, x1)) ** 2
    w = real.to(err.dtype)[..., None]
    loss = (err * w).sum() / (w.sum() * err.shape[-1]).clamp_min(1.0)
    return loss, {"real": loss.detach()}


def panel_count_histogram(garments) -> dict:
    """``{panel count: number of garments}`` (JSON keys are strings)."""
    counts = np.bincount([len(g) for g in garments])
    return {str(k): int(v) for k, v in enumerate(counts) if v}


def fit_stats(cache, split: str = "train") -> TokenStats:
    return TokenStats.fit(np.concatenate(cache.select(split)))


def train_flow(config: dict, cache, run_dir=None, progress: bool = True):
    """Train a DiT on the train split of a token cache; returns ``(model, ema_model, config, metrics)``.

    ``config`` gains the ``tokens`` block the checkpoint needs to decode samples (layout, the
    standardisation, the slot count, the VAE it belongs to)."""
    from ..learn.trainer import TrainConfig, Trainer

    config = copy.deepcopy(config)
    train = cache.select("train")
    if not train:
        raise ConfigError("the token cache has no training garments")
    stats = fit_stats(cache)
    max_panels = cache.max_panels
    layout = TokenLayout(z_dim=train[0].shape[1] - 11)
    config["model"]["token_dim"] = layout.dim
    config["tokens"] = {"z_dim": layout.z_dim, "max_panels": max_panels, "stats": stats.to_dict(),
                        "panel_counts": panel_count_histogram(train),
                        "vae": cache.manifest["vae"], "vae_sha256": cache.manifest["vae_sha256"]}
    train_set = TokenSetDataset(train, stats, max_panels)
    val = cache.select("validation")
    val_set = TokenSetDataset(val, stats, max_panels) if val else None
    tcfg = TrainConfig(**config["train"])
    model = build_dit(config["model"])

    def loss_fn(m, batch):
        return set_loss(m, batch["x1"], batch["mask"])

    def val_fn(m):
        if val_set is None:
            return {}
        g = torch.Generator().manual_seed(1234)  # the same t and x0 at every validation
        was = m.training
        m.eval()
        with torch.no_grad():
            loss, logs = set_loss(m, val_set.x, val_set.mask, generator=g)
        m.train(was)
        return {"val_loss": float(loss), **{f"val_{k}": float(v) for k, v in logs.items()}}

    trainer = Trainer(model, loss_fn, train_set, tcfg, run_dir=run_dir, val_fn=val_fn, progress=progress)
    t0 = time.time()
    hist = trainer.fit()
    ema = build_dit(config["model"])
    ema.load_state_dict(trainer.ema_state_dict())
    metrics = {
        "train_wall_s": round(hist["wall_s"], 1), "steps": tcfg.steps,
        "final_loss": hist["loss"][-1] if hist["loss"] else None, "val": hist["val"],
        "n_train_garments": len(train_set), "n_val_garments": len(val_set) if val_set else 0,
        "machine": f"{platform.node()} {platform.machine()} {platform.processor() or ''}".strip(),
        "torch_threads": torch.get_num_threads(), "elapsed_s": round(time.time() - t0, 1),
        "n_params": sum(p.numel() for p in model.parameters()),
    }
    model.eval()
    ema.eval()
    return model, ema, config, metrics

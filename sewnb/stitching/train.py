"""Training the stitch model: presets, the loss of paper §3.3, and the checkpoint it writes.

The loss is binary cross-entropy on both heads,

    L = Σ_i BCE(H_sew(f_i), l_sew_i) / E  +  w_pair · Σ_{i≠j} BCE(σ(G_prime(f_i)^T A G_dual(f_j)), l_pair_ij) / E

over the E real edges of each garment (padding edges and the diagonal are left out). Dividing the
pair sum by E rather than by the E(E − 1) pairs gives every edge's row of pairs the weight of its
sew term. The classes are unbalanced: about 77 % of the edges of generated garments are sewn,
while only about 1.5 % of the ordered pairs are stitched (each sewn edge has one partner among some
60 edges); ``pos_weight`` (1 in the presets) can weight the positive pairs up.

Data (:mod:`sewnb.stitching.data`): the train split's true edges, plus the round-trip edges of the
garments ``python -m sewnb reconstruct`` has decoded, with random point samples and placement
jitter. The shipped ``stitch_tutorial`` checkpoint comes from

    python -m sewnb generate --n 3500 --seed 11 --out .cache/flow_garments
    python -m sewnb reconstruct --data .cache/flow_garments --out .cache/stitch_roundtrip --split train \\
        --limit 1000 --resolution 96
    python -m sewnb train stitch --preset tutorial --data .cache/flow_garments --roundtrip .cache/stitch_roundtrip

(resolution 96 is the grid :mod:`sewnb.flow.decode` meshes samples on).
"""
from __future__ import annotations

import copy
import platform
import time

import numpy as np
import torch
import torch.nn.functional as F

from ..core.errors import ConfigError
from ..models.stitch import build_stitch_model

_TUTORIAL = {
    # the point transformer dominates the cost: 64 channels, 2 blocks, k 8 take 1.7 s per step of 16
    # garments on one thread; 32 channels, 1 block, k 6 take 0.4 s
    "model": dict(width=128, depth=4, heads=4, point_channels=32, point_blocks=1, k=6, pair_dim=64),
    "data": dict(n_points=16, jitter_cm=1.5, scale_jitter=0.1, yaw_deg=8.0, shift_cm=5.0),
    "loss": dict(pair_weight=1.0, pos_weight=1.0),
    "train": dict(steps=2500, batch_size=16, lr=1e-3, weight_decay=0.01, lr_schedule="cosine", warmup=100,
                  grad_clip=1.0, val_every=500, ckpt_every=250, log_every=25, seed=0),
    "predict": dict(sew_threshold=0.5, pair_threshold=0.5, length_tol=0.35),
}
_PAPER = {
    "model": dict(width=256, depth=6, heads=8, point_channels=128, point_blocks=2, k=16, pair_dim=128),
    "data": dict(n_points=32, jitter_cm=1.5, scale_jitter=0.1, yaw_deg=8.0, shift_cm=5.0),
    "loss": dict(pair_weight=1.0, pos_weight=1.0),
    "train": dict(steps=100_000, batch_size=64, lr=2e-4, weight_decay=0.01, lr_schedule="cosine", warmup=2000,
                  grad_clip=1.0, val_every=5000, ckpt_every=5000, log_every=100, seed=0),
    "predict": dict(sew_threshold=0.5, pair_threshold=0.5, length_tol=0.35),
}
PRESETS = {"tutorial": _TUTORIAL, "paper": _PAPER}


def preset_config(name: str = "tutorial", steps: int | None = None) -> dict:
    """A deep copy of preset ``name`` (``steps`` overrides the training length)."""
    from ..learn.presets import preset_config as pick

    return pick(PRESETS, name, steps, "stitch")


def stitch_loss(model, batch: dict, pair_weight: float = 1.0, pos_weight: float = 1.0):
    """The loss of the module docstring on a padded batch (:func:`sewnb.stitching.data.collate_edges`);
    returns ``(loss, logs)``."""
    mask = batch["mask"]
    sew, pair = model(batch["points"], batch["frac"], batch["normals"], batch["lengths"], mask)
    m = mask.float()
    n_edges = m.sum().clamp_min(1.0)
    l_sew = (F.binary_cross_entropy_with_logits(sew, batch["sew"], reduction="none") * m).sum() / n_edges
    E = mask.shape[1]
    pm = (mask[:, :, None] & mask[:, None, :] & ~torch.eye(E, dtype=torch.bool)).float()
    pw = torch.tensor(float(pos_weight))
    l_pair = (F.binary_cross_entropy_with_logits(pair, batch["pair"], reduction="none", pos_weight=pw) * pm).sum()
    l_pair = l_pair / n_edges
    return l_sew + pair_weight * l_pair, {"sew": l_sew.detach(), "pair": l_pair.detach()}


@torch.no_grad()
def partner_accuracy(model, batch: dict) -> dict:
    """On the sewn edges of a batch: the share whose most likely partner (by the averaged pair
    probability) is a true partner; and the sew head's accuracy on all real edges."""
    mask = batch["mask"]
    sew, pair = model(batch["points"], batch["frac"], batch["normals"], batch["lengths"], mask)
    p = 0.5 * (torch.sigmoid(pair) + torch.sigmoid(pair).transpose(1, 2))
    E = mask.shape[1]
    p = p.masked_fill(~(mask[:, None, :] & ~torch.eye(E, dtype=torch.bool)), -1.0)
    best = p.argmax(-1)
    hit = batch["pair"].gather(2, best[..., None]).squeeze(-1)
    sewn = (batch["sew"] > 0) & mask
    return {"partner_acc": float(hit[sewn].mean()) if sewn.any() else float("nan"),
            "sew_acc": float(((sew > 0).float() == batch["sew"])[mask].float().mean())}


def class_balance(garments) -> dict:
    """The share of sewn edges and of stitched ordered pairs in a list of EdgeGarment items."""
    edges = sum(len(g) for g in garments)
    pairs = sum(len(g) * (len(g) - 1) for g in garments)
    return {"sewn_edge_share": sum(float(g.sew.sum()) for g in garments) / max(edges, 1),
            "stitched_pair_share": sum(len(g.pairs) for g in garments) / max(pairs, 1)}


def train_stitch(config: dict, train_garments, val_garments, run_dir=None, progress: bool = True):
    """Train a stitch model; returns ``(model, config, metrics)``."""
    from ..learn.trainer import TrainConfig, Trainer
    from ..models.stitch import StitchConfig
    from .data import EdgeDataset, collate_edges

    config = copy.deepcopy(config)
    config["model"] = StitchConfig.from_dict(config["model"]).to_dict()  # every setting, defaults included
    if not train_garments:
        raise ConfigError("no training garments for the stitch model")
    d = config["data"]
    train_set = EdgeDataset(train_garments, d["n_points"], d["jitter_cm"], seed=config["train"]["seed"],
                            scale_jitter=d.get("scale_jitter", 0.0), yaw_deg=d.get("yaw_deg", 0.0),
                            shift_cm=d.get("shift_cm", 0.0))
    val_batch = (collate_edges([EdgeDataset(val_garments, d["n_points"], augment=False)[i]
                                for i in range(len(val_garments))]) if val_garments else None)
    tcfg = TrainConfig(**config["train"])
    model = build_stitch_model(config["model"])
    lw = config["loss"]

    def loss_fn(m, batch):
        return stitch_loss(m, batch, lw["pair_weight"], lw["pos_weight"])

    def val_fn(m):
        if val_batch is None:
            return {}
        was = m.training
        m.eval()
        with torch.no_grad():
            loss, logs = stitch_loss(m, val_batch, lw["pair_weight"], lw["pos_weight"])
            acc = partner_accuracy(m, val_batch)
        m.train(was)
        return {"val_loss": float(loss), **{f"val_{k}": float(v) for k, v in logs.items()},
                **{f"val_{k}": v for k, v in acc.items()}}

    trainer = Trainer(model, loss_fn, train_set, tcfg, run_dir=run_dir, collate_fn=collate_edges, val_fn=val_fn,
                      progress=progress)
    t0 = time.time()
    hist = trainer.fit()
    metrics = {
        "train_wall_s": round(hist["wall_s"], 1), "steps": tcfg.steps,
        "final_loss": hist["loss"][-1] if hist["loss"] else None, "val": hist["val"],
        "loss_curve": {"step": hist["step"], "loss": hist["loss"]},
        "n_train_garments": len(train_garments), "n_val_garments": len(val_garments),
        "class_balance": class_balance(train_garments),
        "machine": f"{platform.node()} {platform.machine()} {platform.processor() or ''}".strip(),
        "torch_threads": torch.get_num_threads(), "elapsed_s": round(time.time() - t0, 1),
        "n_params": sum(p.numel() for p in model.parameters()),
        "edges_per_garment": float(np.mean([len(g) for g in train_garments])),
    }
    model.eval()
    return model, config, metrics

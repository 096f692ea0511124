"""Training the image-conditioned flow and the regression baseline on a pair folder.

**The flow** (:class:`sewnb.models.image_flow.ImageFlow`) is trained with the conditional
flow-matching loss of paper 4.1: the set loss of the unconditional model
(:func:`sewnb.flow.train.set_loss`) with the image's features in every velocity evaluation, plus
``count_weight`` times the cross-entropy of the panel-count head. Its DiT starts from the
unconditional flow checkpoint's weights (``init``): the panel-token distribution is already
learnt from thousands of garments, and the few hundred draped images only have to teach how an
image narrows it down. The new parts (patch embedding, cross-attention, encoder, count head)
start from scratch; the cross-attention output starts at zero, so step 0 is the unconditional
model plus the patch tokens in attention. The encoder is trained jointly (no frozen features).

**The baseline** (:class:`sewnb.models.regressor.PatternRegressor`) sees the same images with the
same encoder, data, steps and batch: Hungarian-matched token MSE plus existence BCE
(:func:`regressor_loss`).

The shipped checkpoints come from::

    python -m sewnb pairs --data .cache/flow_garments --out .cache/est --split test --workers 2 --limit 24
    python -m sewnb pairs --data .cache/flow_garments --out .cache/est_train --split train --workers 2 \
        --resolution 3 --max-frames 300 --keep-unsettled --limit 300
    python -m sewnb train estimate --pairs .cache/est --pairs .cache/est_train --out estimate_tutorial
    python -m sewnb train regressor --pairs .cache/est --pairs .cache/est_train --out regressor_tutorial

Training pairs are draped more cheaply than test pairs (3 cm triangles, 300 frames, kept when the
only failure is that the cloth still moves at the frame budget): each image costs a drape, and on a
laptop CPU the frame budget decides how many pairs a tutorial can afford. Test pairs pass every
draping check at 2 cm.
"""
from __future__ import annotations

import copy
import platform
import time

import numpy as np
import torch
import torch.nn.functional as F

from ..core.errors import ConfigError
from ..flow.train import set_loss
from ..models.image_flow import build_image_flow
from ..models.regressor import build_regressor
from .data import EstimationSet, concat, estimation_set, images_of, shifted

_TRAIN = dict(steps=400, batch_size=16, lr=2e-4, weight_decay=0.0, lr_schedule="cosine", warmup=50,
              grad_clip=1.0, val_every=100, ckpt_every=50, log_every=25, seed=0, ema_decay=0.99)
_TUTORIAL = {
    "encoder": dict(in_channels=12, image_size=128, width=128, global_tokens=4, global_dim=128),
    "init": "flow_tutorial",
    "train": _TRAIN,
    "loss": dict(count_weight=0.1, shift=6),
    "sampling": dict(steps=32, method="midpoint", threshold=0.0),
}
_PAPER = {**copy.deepcopy(_TUTORIAL), "train": {**_TRAIN, "steps": 100_000, "batch_size": 128, "lr": 1e-4,
                                                "warmup": 2000, "val_every": 5000, "ckpt_every": 5000,
                                                "ema_decay": 0.9999}}
# tutorial: 400 steps of 16 pairs, 3 minutes on one core (6 beside other jobs); the hundred or so
# pairs a laptop drapes in a tutorial's time are each seen many times, so the images are shifted at
# random (loss.shift) against memorising them
PRESETS = {"tutorial": _TUTORIAL, "paper": _PAPER}
_REG_TUTORIAL = {"encoder": _TUTORIAL["encoder"], "model": dict(width=128, depth=4, heads=4),
                 "init": "flow_tutorial", "train": _TRAIN, "loss": dict(exist_weight=1.0, shift=6)}
REGRESSOR_PRESETS = {"tutorial": _REG_TUTORIAL,
                     "paper": {**copy.deepcopy(_REG_TUTORIAL), "train": PRESETS["paper"]["train"]}}


def preset_config(name: str = "tutorial", steps: int | None = None, regressor: bool = False) -> dict:
    from ..learn.presets import preset_config as pick

    return pick(REGRESSOR_PRESETS if regressor else PRESETS, name, steps, "regressor" if regressor else "estimate")


def _images(model, batch, shift: int, generator):
    """The batch's encoder input, shifted at random while the model trains (:func:`.data.shifted`)."""
    images = images_of(batch["sheet"])
    return shifted(images, shift, generator) if model.training else images


def flow_loss(model, batch, count_weight: float = 0.1, generator=None, shift: int = 0) -> tuple[torch.Tensor, dict]:
    """Conditional flow matching on a batch of pairs plus the panel-count cross-entropy."""
    feats = model.features(_images(model, batch, shift, generator))
    counts = batch["mask"].sum(1)
    n = max(1, int(counts.max()))  # padding slots are masked out and the DiT has no slot order: drop them
    loss, logs = set_loss(lambda x, t, mask=None: model.velocity(x, t, mask, feats), batch["x1"][:, :n],
                          batch["mask"][:, :n], generator=generator)
    ce = F.cross_entropy(model.count_logits(feats), counts.long())
    return loss + count_weight * ce, {"flow": loss.detach(), "count_ce": ce.detach()}


def match_slots(pred: torch.Tensor, target: torch.Tensor, real: torch.Tensor) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per garment, the Hungarian assignment of predicted slots to the real panels (squared token distance)."""
    from scipy.optimize import linear_sum_assignment

    out = []
    for b in range(len(pred)):
        t = target[b][real[b]]
        cost = torch.cdist(pred[b].detach(), t).pow(2).numpy()
        out.append(linear_sum_assignment(cost) if len(t) else (np.zeros(0, int), np.zeros(0, int)))
    return out


def regressor_loss(model, batch, exist_weight: float = 1.0, generator=None, shift: int = 0
                   ) -> tuple[torch.Tensor, dict]:
    """Matched token MSE + existence BCE (module docstring)."""
    tokens, logits = model(_images(model, batch, shift, generator))
    target, real = batch["x1"][..., :-1], batch["mask"]
    pairs = match_slots(tokens, target, real)
    exist = torch.zeros_like(logits)
    errs = []
    for b, (r, c) in enumerate(pairs):
        exist[b, torch.as_tensor(r, dtype=torch.long)] = 1.0
        errs.append(((tokens[b, r] - target[b][real[b]][c]) ** 2).mean(1))
    mse = torch.cat(errs).mean()
    bce = F.binary_cross_entropy_with_logits(logits, exist)
    return mse + exist_weight * bce, {"tokens": mse.detach(), "exist": bce.detach()}


def _init_dit(dit, src, name: str) -> dict:
    """Load the unconditional flow ``src``'s (checkpoint ``name``) weights into ``dit``; its image parts stay new."""
    missing, unexpected = dit.load_state_dict(src.state_dict(), strict=False)
    new = {"patch_embedder", "cross", "norm_c", "patch_gate"}
    if unexpected or any(not any(part in k.split(".") for part in new) for k in missing):
        raise ConfigError(f"the flow checkpoint {name!r} does not fit the estimation DiT "
                          f"(missing {missing[:3]}, unexpected {unexpected[:3]})")
    return {"init": name, "new_tensors": len(missing)}


def _fit(model, loss_fn, train: EstimationSet, val: EstimationSet, config: dict, run_dir, progress, build):
    from ..learn.trainer import TrainConfig, Trainer

    tcfg = TrainConfig(**config["train"])
    if len(train) < tcfg.batch_size:
        raise ConfigError(f"{len(train)} training pairs, fewer than one batch ({tcfg.batch_size}); "
                          "build more with python -m sewnb pairs")

    def val_fn(m):
        if not len(val):
            return {}
        g = torch.Generator().manual_seed(1234)
        was = m.training
        m.eval()
        with torch.no_grad():
            batch = {"sheet": val.sheets, "x1": val.x1, "mask": val.mask}
            loss, logs = loss_fn(m, batch, generator=g)
        m.train(was)
        return {"val_loss": float(loss), **{f"val_{k}": float(v) for k, v in logs.items()}}

    trainer = Trainer(model, loss_fn, train, tcfg, run_dir=run_dir, val_fn=val_fn, progress=progress)
    hist = trainer.fit()
    ema = build(config)
    ema.load_state_dict(trainer.ema_state_dict())
    ema.eval()
    return ema, {"train_wall_s": round(hist["wall_s"], 1), "steps": tcfg.steps,
                 "final_loss": hist["loss"][-1] if hist["loss"] else None, "val": hist["val"],
                 "n_train_pairs": len(train), "n_val_pairs": len(val), "dropped_too_many_panels": train.dropped,
                 "machine": f"{platform.node()} {platform.machine()}".strip(), "torch_threads": torch.get_num_threads(),
                 "n_params": sum(p.numel() for p in model.parameters())}


def _sets(pairs_dirs, bundle, progress):
    """The train and validation pairs of one pair folder or several (concatenated)."""
    dirs = [pairs_dirs] if isinstance(pairs_dirs, (str, bytes)) or hasattr(pairs_dirs, "is_dir") else list(pairs_dirs)
    train = concat([estimation_set(d, "train", bundle, progress=progress) for d in dirs])
    val = concat([estimation_set(d, "validation", bundle, progress=progress) for d in dirs])
    return train, val


def _token_block(bundle) -> dict:
    return copy.deepcopy(bundle.info.config["tokens"])


def train_estimator(config: dict, pairs_dirs, run_dir=None, progress: bool = True):
    """Train the image-conditioned flow; returns ``(ema model, config, metrics)``."""
    from ..flow.generate import load_flow

    config = copy.deepcopy(config)
    bundle = load_flow(config["init"], stitch="heuristic")
    config["model"] = {**bundle.info.config["model"]}
    config["tokens"] = _token_block(bundle)
    train, val = _sets(pairs_dirs, bundle, progress)
    model = build_image_flow(config)
    init = _init_dit(model.dit, bundle.model, config["init"])
    w, shift = float(config["loss"].get("count_weight", 0.1)), int(config["loss"].get("shift", 0))
    t0 = time.time()
    loss_fn = lambda m, b, generator=None: flow_loss(m, b, w, generator, shift)  # noqa: E731
    ema, metrics = _fit(model, loss_fn, train, val, config, run_dir, progress, build_image_flow)
    metrics.update(init, elapsed_s=round(time.time() - t0, 1))
    return ema, config, metrics


def train_regressor(config: dict, pairs_dirs, run_dir=None, progress: bool = True):
    """Train the regression baseline on the same pairs; returns ``(ema model, config, metrics)``."""
    from ..flow.generate import load_flow

    config = copy.deepcopy(config)
    bundle = load_flow(config["init"], stitch="heuristic")
    config["tokens"] = _token_block(bundle)
    config["model"] = {**config["model"], "token_dim": bundle.layout.dim, "max_panels": bundle.max_panels}
    train, val = _sets(pairs_dirs, bundle, progress)
    w, shift = float(config["loss"].get("exist_weight", 1.0)), int(config["loss"].get("shift", 0))
    t0 = time.time()
    loss_fn = lambda m, b, generator=None: regressor_loss(m, b, w, generator, shift)  # noqa: E731
    ema, metrics = _fit(build_regressor(config), loss_fn, train, val, config, run_dir, progress, build_regressor)
    metrics.update(elapsed_s=round(time.time() - t0, 1))
    return ema, config, metrics

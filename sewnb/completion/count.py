"""The panel count of a completion, learned: ``p(n | given panels)`` (:mod:`sewnb.models.count`).

Training data are the flow's own training garments (the train split of its GCD-layout folder),
as flow tokens standardised with the flow checkpoint's statistics. The model reads the given
panels' frames (position and size in the panel plane) and 3D placements, not their shape latents
z: those channels are marked unknown, so the training tokens come straight from the specs in
seconds instead of from the VAE encoder (about 0.04 s per panel here); whether z would help is
not measured. Every draw of a garment of P panels
keeps a random subset of m ∈ {1, …, P − 1} of its panels (a garment of one panel is skipped) and
asks for P. With probability ``drawn_share`` only the latent and the size of the kept panels are
marked known (a drawn mask), otherwise every channel. The loss is the cross-entropy of the count.
At completion the count is drawn from the predicted distribution restricted to counts above m
(:func:`count_distribution`), so several completions of the same panels can differ in size as
the garments they could belong to do.

The shipped ``count_tutorial`` checkpoint comes from

    python -m sewnb train count --data .cache/flow_garments --flow flow_tutorial --out count_tutorial
"""
from __future__ import annotations

import copy
import functools
import platform
import time

import numpy as np
import torch

from ..core.errors import CheckpointError, ConfigError
from ..models.count import build_count_model

_TUTORIAL = {
    "model": dict(width=128, depth=2),
    "train": dict(steps=3000, batch_size=128, lr=1e-3, weight_decay=1e-4, lr_schedule="cosine", warmup=100,
                  grad_clip=1.0, val_every=500, ckpt_every=1000, log_every=50, seed=0),
    "data": dict(drawn_share=0.2),
}
PRESETS = {"tutorial": _TUTORIAL, "paper": _TUTORIAL}


def preset_config(name: str = "tutorial", steps: int | None = None) -> dict:
    """A deep copy of preset ``name`` (``steps`` overrides the training length); the model is small
    enough that the paper-scale data needs no larger preset."""
    from ..learn.presets import preset_config as pick

    return pick(PRESETS, name, steps, "count")


def known_channels(layout, drawn: bool) -> np.ndarray:
    """The channels (D − 1,) the count model reads of a given panel: frame, T and q, or only the log
    scale for a drawn one; never z (module docstring)."""
    k = np.ones(layout.dim - 1)
    k[layout.slice("z")] = 0.0
    if drawn:
        k[:] = 0.0
        k[layout.slice("frame").start + 2] = 1.0
    return k


def garment_tokens(patterns, layout) -> list[np.ndarray]:
    """Raw flow tokens (P, D) of patterns with z = 0 (the count model does not read it)."""
    from ..flow.tokens import panel_placement, raw_tokens
    from ..implicit.fields import normalize_panel

    out = []
    for p in patterns:
        panels = [p.panels[n] for n in p.panel_order]
        frames = np.array([normalize_panel(pn).as_array() for pn in panels])
        T, q = (np.array(a) for a in zip(*(panel_placement(pn) for pn in panels)))
        out.append(raw_tokens(np.zeros((len(panels), layout.z_dim)), frames, T, q))
    return out


class SubsetDataset(torch.utils.data.Dataset):
    """Random subsets of standardised training garments: ``x``, ``known`` (max_panels, D − 1),
    ``mask`` (max_panels,) and ``target`` (the count − 1)."""

    def __init__(self, garments, stats, layout, max_panels: int, drawn_share: float, seed: int = 0):
        self.garments = [((g - stats.mean) / stats.std)[:, :-1].astype(np.float32) for g in garments if len(g) >= 2]
        if not self.garments:
            raise ConfigError("no garment with two or more panels to learn panel counts from")
        self.layout, self.max_panels, self.drawn_share, self.seed = layout, int(max_panels), float(drawn_share), seed
        self.draws = np.zeros(len(self.garments), np.int64)

    def __len__(self) -> int:
        return len(self.garments)

    def item(self, i: int, rng) -> dict:
        g = self.garments[i]
        P = len(g)
        m = int(rng.integers(1, P))
        keep = rng.choice(P, size=m, replace=False)
        x = np.zeros((self.max_panels, g.shape[1]), np.float32)
        known = np.zeros_like(x)
        x[:m] = g[keep]
        known[:m] = known_channels(self.layout, bool(rng.random() < self.drawn_share))
        mask = np.arange(self.max_panels) < m
        return {"x": torch.from_numpy(x), "known": torch.from_numpy(known), "mask": torch.from_numpy(mask),
                "target": torch.tensor(min(P, self.max_panels) - 1)}

    def state_dict(self) -> dict:
        """How often each garment was drawn: with it, a resumed training draws the same subsets."""
        return {"draws": torch.from_numpy(self.draws.copy())}

    def load_state_dict(self, state: dict) -> None:
        self.draws[:] = np.asarray(state["draws"])

    def __getitem__(self, i: int) -> dict:
        rng = np.random.default_rng([self.seed, int(i), int(self.draws[i])])
        self.draws[i] += 1
        return self.item(i, rng)

    def fixed(self, seed: int = 1234) -> dict:
        """One draw of every garment, the same at every call (validation)."""
        rng = np.random.default_rng(seed)
        items = [self.item(i, rng) for i in range(len(self))]
        return {k: torch.stack([it[k] for it in items]) for k in items[0]}


def count_loss(model, batch) -> tuple[torch.Tensor, dict]:
    logits = model(batch["x"], batch["known"], batch["mask"])
    loss = torch.nn.functional.cross_entropy(logits, batch["target"])
    acc = (logits.argmax(-1) == batch["target"]).float().mean()
    return loss, {"acc": float(acc)}


def train_count(config: dict, data_dir, flow_bundle, flow_name: str, run_dir=None, progress: bool = True):
    """Train the count model on the train split of ``data_dir``; returns ``(model, config, metrics)``."""
    from ..learn.data import GCDDataset
    from ..learn.trainer import TrainConfig, Trainer

    config = copy.deepcopy(config)
    st, layout, N = flow_bundle.stats, flow_bundle.layout, flow_bundle.max_panels
    config["model"].update(token_dim=layout.dim - 1, max_panels=N)
    config["flow"] = {"name": flow_name, "sha256": flow_bundle.info.sha256.get("model.pt")}
    d = config["data"]

    def split(name):
        ds = GCDDataset(data_dir, split=name)
        return garment_tokens([ds.load(i) for i in ds.ids], layout)

    train = SubsetDataset(split("train"), st, layout, N, d["drawn_share"], seed=config["train"]["seed"])
    val_g = split("validation")
    val = SubsetDataset(val_g, st, layout, N, d["drawn_share"]).fixed() if val_g else None
    model = build_count_model(config["model"])

    def val_fn(m):
        if val is None:
            return {}
        was = m.training
        m.eval()
        with torch.no_grad():
            loss, logs = count_loss(m, val)
        m.train(was)
        return {"val_loss": float(loss), "val_acc": logs["acc"]}

    t0 = time.time()
    trainer = Trainer(model, count_loss, train, TrainConfig(**config["train"]), run_dir=run_dir, val_fn=val_fn,
                      progress=progress)
    hist = trainer.fit()
    model.eval()
    metrics = {"train_wall_s": round(hist["wall_s"], 1), "steps": config["train"]["steps"], "val": hist["val"],
               "final_loss": hist["loss"][-1] if hist["loss"] else None, "n_train_garments": len(train),
               "n_val_garments": len(val_g), "elapsed_s": round(time.time() - t0, 1),
               "machine": f"{platform.node()} {platform.machine()}", "torch_threads": torch.get_num_threads(),
               "n_params": sum(p.numel() for p in model.parameters())}
    return model, config, metrics


@functools.lru_cache(maxsize=4)
def load_count(name: str = "count_tutorial"):
    """``(model, info)`` of a stored count checkpoint."""
    from ..learn import checkpoints

    return checkpoints.load(name, build_count_model)


def count_distribution(model, info, bundle, given, m: int) -> np.ndarray:
    """Probabilities of the counts 1 … max_panels for the given tokens (a :class:`Given`), zero at
    and below ``m``. The count model must belong to the bundle's flow (same token statistics)."""
    flow = info.config.get("flow", {})
    if flow.get("sha256") != bundle.info.sha256.get("model.pt"):
        raise CheckpointError(f"count checkpoint {info.path.name!r} was trained for flow {flow.get('name')!r} with "
                              "other weights than the flow in use; retrain it (python -m sewnb train count)",
                              file=info.path / "config.json")
    x = given.x[None, :, :-1]
    known = given.w[None, :, :-1] * torch.as_tensor(known_channels(bundle.layout, False), dtype=given.w.dtype)
    mask = torch.ones(1, given.m, dtype=torch.bool)
    with torch.no_grad():
        p = model.count_distribution(x, known, mask, above=torch.tensor([int(m)]))
    p = p[0].numpy().astype(np.float64)
    return p / p.sum()


__all__ = ["PRESETS", "preset_config", "known_channels", "garment_tokens", "SubsetDataset", "count_loss",
           "train_count", "load_count", "count_distribution"]

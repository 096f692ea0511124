"""One trainer for every sewnb model (VAE, flow, stitch, image encoder).

- step-based, with a global batch drawn from a seeded permutation per epoch, so a run is a pure
  function of (seed, config) — whether it runs in one process or under
  ``torchrun --nproc_per_node=K`` (gloo, DistributedDataParallel: each rank takes its slice of
  the same global batch; DDP averages the gradients, which equals the single-process gradient
  of the global mean loss);
- tqdm progress, periodic validation, learning-rate warm-up + cosine schedule, gradient clipping;
- a checkpoint ``run_dir/last.pt`` (model, optimiser, RNG states, history, and the EMA weights
  when on) written atomically every ``ckpt_every`` steps; ``fit()`` resumes from it, so a killed
  run ends where an uninterrupted one ends. It holds only tensors and plain Python values, so it
  is read with ``torch.load(..., weights_only=True)``. ``SEWNB_CKPT_EVERY=N`` writes it every N
  steps instead (the results do not change). A training set whose draws carry state of their own
  keeps it there too, through ``state_dict()`` / ``load_state_dict()`` if it has them;
- an optional exponential moving average (EMA) of the weights (``ema_decay > 0``): a shadow copy
  of every parameter and buffer, ``ema = d * ema + (1 - d) * param`` after every optimiser step
  (floating-point entries; integer buffers are copied), started from the weights ``fit()`` begins
  with. The live weights train exactly as without it; :meth:`Trainer.ema_state_dict` returns
  the average, and validation reads it when ``validate_ema`` is set.
"""
from __future__ import annotations

import io
import math
import os
import pickle
import random
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
import torch
import torch.distributed as dist
from tqdm.auto import tqdm

from ..core.errors import CheckpointError, ConfigError
from ..core.fileio import atomic_write_bytes


@dataclass
class TrainConfig:
    steps: int = 1000
    batch_size: int = 32          # global batch (split across ranks under DDP)
    lr: float = 1e-3
    weight_decay: float = 0.0
    lr_schedule: str = "cosine"   # "cosine" | "constant"
    warmup: int = 0
    grad_clip: float | None = None
    val_every: int = 0            # 0: no periodic validation (still validated at the end if possible)
    ckpt_every: int = 0           # 0: checkpoint only at the end
    log_every: int = 10
    seed: int = 0
    ema_decay: float = 0.0        # 0: no EMA; else the decay d of the weights' moving average (e.g. 0.999)
    validate_ema: bool = False    # validate with the EMA weights instead of the live ones (needs ema_decay > 0)

    def to_dict(self) -> dict:
        return asdict(self)

    def lr_at(self, step: int) -> float:
        if self.warmup and step < self.warmup:
            return self.lr * (step + 1) / self.warmup
        if self.lr_schedule == "constant":
            return self.lr
        if self.lr_schedule == "cosine":
            span = max(1, self.steps - self.warmup)
            prog = min(1.0, (step - self.warmup) / span)
            return self.lr * 0.5 * (1.0 + math.cos(math.pi * prog))
        raise ConfigError(f"unknown lr_schedule {self.lr_schedule!r} (use 'cosine' or 'constant')")


def dist_info() -> tuple[int, int]:
    """(rank, world_size); initialises the gloo process group when launched by torchrun."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world > 1 and not dist.is_initialized():
        dist.init_process_group("gloo")
    if dist.is_initialized():
        return dist.get_rank(), dist.get_world_size()
    return 0, 1


def default_collate(items):
    return torch.utils.data.default_collate(items)


def _plain(x):
    """``x`` with numpy values and torch tensors turned into Python numbers (lists for arrays of more than
    one element), through dicts, lists and tuples: what a ``weights_only`` checkpoint can hold."""
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_plain(v) for v in x]
    if isinstance(x, tuple):
        return tuple(_plain(v) for v in x)
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, torch.Tensor):
        x = x.detach().cpu().numpy()
    if isinstance(x, np.ndarray):
        return x.item() if x.size == 1 else x.tolist()
    return x


def _numpy_rng_state() -> tuple:
    """numpy's global RNG state with its key array as a torch tensor (a ``weights_only`` type)."""
    name, keys, pos, has_gauss, cached = np.random.get_state()
    return name, torch.from_numpy(keys.astype(np.int64)), int(pos), int(has_gauss), float(cached)


def _set_numpy_rng_state(state) -> None:
    name, keys, pos, has_gauss, cached = state
    np.random.set_state((name, keys.numpy().astype(np.uint32), pos, has_gauss, cached))


class Trainer:
    """``Trainer(model, loss_fn, train_set, cfg, ...).fit()``.

    ``loss_fn(model, batch) -> (loss, logs)``; ``val_fn(model) -> dict`` (rank 0 only).
    ``callbacks``: functions ``cb(trainer, step)`` called after every optimiser step (and after
    the EMA update of that step).
    """

    def __init__(self, model: torch.nn.Module, loss_fn: Callable, train_set, cfg: TrainConfig,
                 val_set=None, run_dir=None, collate_fn=None, val_fn: Callable | None = None,
                 callbacks=(), progress: bool = True):
        every = os.environ.get("SEWNB_CKPT_EVERY", "").strip()
        if every:
            if not every.isdigit() or int(every) < 1:
                raise ConfigError(f"SEWNB_CKPT_EVERY must be a whole number of steps >= 1, got {every!r}")
            cfg = replace(cfg, ckpt_every=int(every))
        self.cfg = cfg
        self.rank, self.world = dist_info()
        if cfg.batch_size % self.world:
            raise ConfigError(f"batch_size {cfg.batch_size} is not divisible by world size {self.world}")
        if len(train_set) < cfg.batch_size:
            raise ConfigError(f"training set has {len(train_set)} items, fewer than one batch ({cfg.batch_size})")
        if not 0.0 <= cfg.ema_decay < 1.0:
            raise ConfigError(f"ema_decay must be in [0, 1), got {cfg.ema_decay!r}")
        if cfg.validate_ema and not cfg.ema_decay:
            raise ConfigError("validate_ema needs an EMA (ema_decay > 0)")
        self.module = model
        self.model = torch.nn.parallel.DistributedDataParallel(model) if self.world > 1 else model
        self.loss_fn, self.train_set, self.val_set = loss_fn, train_set, val_set
        self.collate = collate_fn or default_collate
        self.val_fn = val_fn
        self.callbacks = list(callbacks)
        self.run_dir = Path(run_dir) if run_dir else None
        self.progress = progress and self.rank == 0
        self.opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
        self.step = 0
        self.history = {"step": [], "loss": [], "logs": [], "val": [], "wall_s": 0.0}
        self.ema: dict[str, torch.Tensor] | None = None  # the shadow weights (ema_decay > 0), made by fit()

    # -- EMA ----------------------------------------------------------------------------------
    def _start_ema(self) -> None:
        self.ema = {k: v.detach().clone() for k, v in self.module.state_dict().items()}

    @torch.no_grad()
    def _update_ema(self) -> None:
        d = self.cfg.ema_decay
        for k, v in self.module.state_dict().items():
            e = self.ema[k]
            if e.is_floating_point():
                e.mul_(d).add_(v, alpha=1.0 - d)
            else:
                e.copy_(v)

    def ema_state_dict(self) -> dict:
        """The EMA weights as a ``state_dict`` of the model (copies); the model's own ``state_dict()``
        when the EMA is off or ``fit()`` has not started it yet."""
        if self.ema is None:
            return self.module.state_dict()
        return {k: v.clone() for k, v in self.ema.items()}

    # -- batches -------------------------------------------------------------------------------
    @property
    def steps_per_epoch(self) -> int:
        return len(self.train_set) // self.cfg.batch_size

    def batch_indices(self, step: int) -> np.ndarray:
        """This rank's slice of the global batch for ``step`` (pure function of seed and step)."""
        epoch, k = divmod(step, self.steps_per_epoch)
        perm = np.random.default_rng([self.cfg.seed, epoch]).permutation(len(self.train_set))
        b = self.cfg.batch_size
        glob = perm[k * b:(k + 1) * b]
        per = b // self.world
        return glob[self.rank * per:(self.rank + 1) * per]

    def _batch(self, step: int):
        epoch = step // self.steps_per_epoch
        if hasattr(self.train_set, "set_epoch"):
            self.train_set.set_epoch(epoch)
        return self.collate([self.train_set[int(i)] for i in self.batch_indices(step)])

    # -- checkpoint / resume ------------------------------------------------------------------
    @property
    def ckpt_path(self) -> Path | None:
        return self.run_dir / "last.pt" if self.run_dir else None

    def save_state(self) -> None:
        if self.rank != 0 or self.ckpt_path is None:
            return
        state = {
            "step": self.step, "model": self.module.state_dict(), "opt": self.opt.state_dict(),
            "cfg": self.cfg.to_dict(), "history": self.history,
            "rng": {"torch": torch.get_rng_state(), "numpy": _numpy_rng_state(),
                    "python": random.getstate()},
        }
        if self.ema is not None:
            state["ema"] = self.ema
        if hasattr(self.train_set, "state_dict"):
            state["data"] = self.train_set.state_dict()
        buf = io.BytesIO()
        torch.save(state, buf)
        atomic_write_bytes(self.ckpt_path, buf.getvalue())

    def load_state(self) -> bool:
        if self.ckpt_path is None or not self.ckpt_path.is_file():
            return False
        try:
            state = torch.load(self.ckpt_path, map_location="cpu", weights_only=True)
        except pickle.UnpicklingError as e:
            raise CheckpointError(f"resume state holds objects other than tensors and plain values ({e}); "
                                  "delete it or use another run_dir", file=self.ckpt_path) from e
        saved = {**TrainConfig().to_dict(), **state["cfg"]}  # keys added since it was written: their defaults
        now = self.cfg.to_dict()
        saved["ckpt_every"] = now["ckpt_every"]  # how often the state is written does not change the run
        if saved != now:
            diff = [f"{k}: {saved.get(k)!r} vs {v!r}" for k, v in now.items() if saved.get(k) != v]
            raise CheckpointError("resume state was written with another training config: " + "; ".join(diff)
                                  + " (delete it or use another run_dir)", file=self.ckpt_path)
        self.module.load_state_dict(state["model"])
        self.opt.load_state_dict(state["opt"])
        if self.cfg.ema_decay:
            live = self.module.state_dict()
            self.ema = {k: v.to(live[k].device) for k, v in state["ema"].items()}
        if "data" in state and hasattr(self.train_set, "load_state_dict"):
            self.train_set.load_state_dict(state["data"])
        self.history = state["history"]
        self.step = int(state["step"])
        torch.set_rng_state(state["rng"]["torch"])
        _set_numpy_rng_state(state["rng"]["numpy"])
        random.setstate(state["rng"]["python"])
        return True

    # -- loop ---------------------------------------------------------------------------------
    def _mean_over_ranks(self, x: float) -> float:
        if self.world == 1:
            return x
        t = torch.tensor([x], dtype=torch.float64)
        dist.all_reduce(t)
        return float(t.item()) / self.world

    def validate(self) -> dict:
        """``val_loss`` over ``val_set`` and ``val_fn``'s metrics, with the live weights, or with the EMA
        weights when ``validate_ema`` is set (the live ones are put back afterwards)."""
        if self.cfg.validate_ema and self.ema is not None:
            live = {k: v.detach().clone() for k, v in self.module.state_dict().items()}
            self.module.load_state_dict(self.ema)
            try:
                return self._validate()
            finally:
                self.module.load_state_dict(live)
        return self._validate()

    def _validate(self) -> dict:
        self.module.eval()
        metrics = {}
        if self.val_set is not None and len(self.val_set):
            b = self.cfg.batch_size
            tot, n = 0.0, 0
            for i in range(0, len(self.val_set), b):
                items = [self.val_set[j] for j in range(i, min(i + b, len(self.val_set)))]
                loss, _ = self.loss_fn(self.module, self.collate(items))
                tot += float(loss.detach()) * len(items)
                n += len(items)
            metrics["val_loss"] = tot / n
        if self.val_fn is not None:
            metrics.update(_plain(self.val_fn(self.module)))
        self.module.train()
        return metrics

    def fit(self) -> dict:
        cfg = self.cfg
        resumed = self.load_state()
        if resumed and self.rank == 0:
            print(f"resuming at step {self.step} of {cfg.steps} from {self.ckpt_path}", file=sys.stderr)
        if not resumed:  # per-rank stream for in-loss randomness (e.g. the VAE's reparameterisation)
            torch.manual_seed(cfg.seed * 1000 + self.rank)
        if cfg.ema_decay and self.ema is None:
            self._start_ema()
        self.model.train()
        t0 = time.perf_counter() - self.history["wall_s"]
        bar = tqdm(total=cfg.steps, initial=self.step, disable=not self.progress, desc="train",
                   dynamic_ncols=True, leave=False)
        while self.step < cfg.steps:
            for g in self.opt.param_groups:
                g["lr"] = cfg.lr_at(self.step)
            loss, logs = self.loss_fn(self.model, self._batch(self.step))
            if not torch.isfinite(loss):
                raise ConfigError(f"non-finite loss {float(loss.detach())} at step {self.step} "
                                  "(lower the learning rate?)")
            self.opt.zero_grad(set_to_none=True)
            loss.backward()
            if cfg.grad_clip:
                torch.nn.utils.clip_grad_norm_(self.module.parameters(), cfg.grad_clip)
            self.opt.step()
            if self.ema is not None:
                self._update_ema()
            self.step += 1
            if self.step % max(1, cfg.log_every) == 0 or self.step == cfg.steps:
                self.history["step"].append(self.step)
                self.history["loss"].append(self._mean_over_ranks(float(loss.detach())))
                self.history["logs"].append({k: float(v) for k, v in logs.items()})
                bar.set_postfix(loss=f"{self.history['loss'][-1]:.4g}")
            if cfg.val_every and self.step % cfg.val_every == 0 and self.rank == 0:
                self.history["val"].append({"step": self.step, **self.validate()})
            self.history["wall_s"] = time.perf_counter() - t0
            if cfg.ckpt_every and self.step % cfg.ckpt_every == 0:
                self.save_state()
            bar.update(1)
            for cb in self.callbacks:
                cb(self, self.step)
        bar.close()
        if self.rank == 0 and (not self.history["val"] or self.history["val"][-1]["step"] != self.step) \
                and (self.val_set is not None or self.val_fn is not None):
            self.history["val"].append({"step": self.step, **self.validate()})
        self.history["wall_s"] = time.perf_counter() - t0
        self.save_state()
        return self.history

"""Named training presets (``tutorial`` for the CPU, ``paper`` for a GPU) of every sewnb model."""
from __future__ import annotations

import copy

from ..core.errors import ConfigError


def preset_config(presets: dict, name: str, steps: int | None = None, what: str = "model") -> dict:
    """A deep copy of ``presets[name]`` with ``"preset": name``; ``steps`` overrides the training
    length (and caps the validation and checkpoint intervals at it). ``what`` names the model in
    the error for an unknown preset."""
    if name not in presets:
        raise ConfigError(f"unknown {what} preset {name!r}; choose one of {sorted(presets)}")
    cfg = copy.deepcopy(presets[name])
    cfg["preset"] = name
    if steps is not None:
        cfg["train"]["steps"] = int(steps)
        for k in ("val_every", "ckpt_every"):
            cfg["train"][k] = min(cfg["train"][k], max(1, int(steps)))
    return cfg

"""The checkpoint store every sewnb model uses.

A checkpoint is a folder ``data_samples/checkpoints/<name>/`` holding

- ``model.pt``        a plain ``state_dict`` (loaded with ``torch.load(..., weights_only=True)``),
- ``config.json``     the config that builds the model (and the command that trained it),
- ``metrics.json``    the metrics it reached (wall time, machine, ...),
- ``MANIFEST.sha256`` ``sha256sum``-style hashes of the three files above.

Nobody edits these by hand: they come from ``python -m sewnb train ...``.
"""
from __future__ import annotations

import hashlib
import io
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import torch

from ..core.config import checkpoint_dir
from ..core.errors import CheckpointError, SewnbError
from ..core.fileio import atomic_write_bytes, atomic_write_json, atomic_write_text

FILES = ("model.pt", "config.json", "metrics.json")
MANIFEST = "MANIFEST.sha256"


@dataclass
class CheckpointInfo:
    name: str
    path: Path
    config: dict
    metrics: dict
    sha256: dict = field(default_factory=dict)
    trained: bool = False  # True when load_or_train had to train


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _root(root) -> Path:
    return Path(root) if root is not None else checkpoint_dir()


def exists(name: str, root=None) -> bool:
    d = _root(root) / name
    return all((d / f).is_file() for f in FILES + (MANIFEST,))


def save(name: str, model: torch.nn.Module, config: dict, metrics: dict, root=None) -> Path:
    """Write the checkpoint atomically file by file; the manifest is written last."""
    d = _root(root) / name
    buf = io.BytesIO()
    state = {k: v.detach().cpu().contiguous() for k, v in model.state_dict().items()}
    torch.save(state, buf)
    atomic_write_bytes(d / "model.pt", buf.getvalue())
    atomic_write_json(d / "config.json", config)
    atomic_write_json(d / "metrics.json", metrics)
    lines = [f"{_sha256(d / f)}  {f}" for f in FILES]
    atomic_write_text(d / MANIFEST, "\n".join(lines) + "\n")
    return d


def read_info(name: str, root=None) -> CheckpointInfo:
    """Read config/metrics and verify every hash in the manifest."""
    d = _root(root) / name
    if not exists(name, root):
        missing = [f for f in FILES + (MANIFEST,) if not (d / f).is_file()]
        raise CheckpointError(f"checkpoint {name!r} is incomplete or missing ({', '.join(missing)})", file=d)
    hashes = {}
    try:
        text = (d / MANIFEST).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise CheckpointError(f"cannot read the manifest: {e}", file=d / MANIFEST) from e
    for k, line in enumerate(text.splitlines(), 1):
        if line.strip():
            parts = line.split(maxsplit=1)
            if len(parts) != 2 or len(parts[0]) != 64:
                raise CheckpointError(f"manifest line {k} is not '<sha256>  <file>': {line[:80]!r}", file=d / MANIFEST)
            digest, fname = parts
            hashes[fname.strip()] = digest
    for f in FILES:
        if f not in hashes:
            raise CheckpointError(f"manifest has no hash for {f}", file=d / MANIFEST)
        actual = _sha256(d / f)
        if actual != hashes[f]:
            raise CheckpointError(
                f"sha256 mismatch (manifest {hashes[f][:12]}…, file {actual[:12]}…): the file was changed "
                "after training; retrain with the documented command", file=d / f)
    try:
        config = json.loads((d / "config.json").read_text())
        metrics = json.loads((d / "metrics.json").read_text())
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as e:
        raise CheckpointError(f"malformed JSON: {e}", file=d) from e
    for what, obj in (("config.json", config), ("metrics.json", metrics)):
        if not isinstance(obj, dict):
            raise CheckpointError(f"{what} holds a {type(obj).__name__}, not an object", file=d / what)
    return CheckpointInfo(name=name, path=d, config=config, metrics=metrics, sha256=hashes)


def config_diff(a: dict, b: dict, prefix: str = "") -> list[str]:
    """Human-readable differences between two (nested) configs."""
    out = []
    for k in sorted(set(a) | set(b)):
        key = f"{prefix}{k}"
        if k not in a or k not in b:
            out.append(f"{key}: {'missing' if k not in a else a[k]!r} vs {'missing' if k not in b else b[k]!r}")
        elif isinstance(a[k], dict) and isinstance(b[k], dict):
            out += config_diff(a[k], b[k], key + ".")
        elif a[k] != b[k]:
            out.append(f"{key}: {a[k]!r} vs {b[k]!r}")
    return out


def load(name: str, build: Callable[[dict], torch.nn.Module], root=None, expect_config: dict | None = None,
         map_location="cpu"):
    """Build the model from the stored config and load its weights.

    ``expect_config`` (optional) must agree with the stored config on every key it has.
    Raises :class:`CheckpointError` on hash, config or shape mismatch.
    """
    info = read_info(name, root)
    if expect_config is not None:
        diff = config_diff({k: info.config.get(k) for k in expect_config}, expect_config)
        if diff:
            raise CheckpointError("config mismatch: " + "; ".join(diff), file=info.path / "config.json")
    try:
        model = build(info.config)
    except CheckpointError:
        raise
    except (SewnbError, TypeError, ValueError, KeyError, AttributeError) as e:
        raise CheckpointError(f"the config does not build a model: {type(e).__name__}: {e}",
                              file=info.path / "config.json") from e
    try:
        state = torch.load(info.path / "model.pt", map_location=map_location, weights_only=True)
    except Exception as e:  # noqa: BLE001 -- torch raises RuntimeError, UnpicklingError, EOFError, ...
        raise CheckpointError(f"cannot load the weights: {type(e).__name__}: {str(e)[:200]}",
                              file=info.path / "model.pt") from e
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise CheckpointError("the weights file does not hold a state_dict of tensors", file=info.path / "model.pt")
    own = model.state_dict()
    problems = [f"missing {k}" for k in own if k not in state]
    problems += [f"unexpected {k}" for k in state if k not in own]
    problems += [f"{k}: checkpoint {tuple(state[k].shape)} vs model {tuple(own[k].shape)}"
                 for k in own if k in state and state[k].shape != own[k].shape]
    if problems:
        raise CheckpointError("weights do not match the model built from config: " + "; ".join(problems[:8])
                              + (f" (+{len(problems) - 8} more)" if len(problems) > 8 else ""),
                              file=info.path / "model.pt")
    model.load_state_dict(state)
    model.eval()
    return model, info


def load_or_train(name: str, build: Callable[[dict], torch.nn.Module], train: Callable[[torch.nn.Module], dict],
                  config: dict, root=None, retrain: bool = False):
    """Load ``name`` if it exists with this exact ``config``; otherwise build, train, save.

    ``train(model) -> metrics`` trains in place. A stored checkpoint whose config differs is an
    error (never silently overwritten); pass ``retrain=True`` to replace it.
    """
    if exists(name, root) and not retrain:
        model, info = load(name, build, root, expect_config=config)
        return model, info
    model = build(config)
    metrics = train(model)
    save(name, model, config, metrics, root)
    info = read_info(name, root)
    info.trained = True
    model.eval()
    return model, info

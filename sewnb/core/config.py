"""Run set-up: seeds, threads, run mode (quick/full) and the paths sewnb resolves for notebooks.

``sewnb.setup(seed)`` is the first call of every notebook and command.
"""
from __future__ import annotations

import os
import platform
import random
from dataclasses import dataclass
from pathlib import Path

import numpy as np

VERSION = "0.1.0"  # sewnb.__version__; pyproject.toml holds the same (tests/test_packaging.py)
PACKAGE_DIR = Path(__file__).resolve().parents[1]
REPO_DIR = PACKAGE_DIR.parent
MODES = ("quick", "full")


def run_mode() -> str:
    """``SEWNB_MODE`` if set (quick|full); otherwise quick when ``CI`` is set, else full."""
    mode = os.environ.get("SEWNB_MODE", "").strip().lower()
    if not mode:
        mode = "quick" if os.environ.get("CI") else "full"
    if mode not in MODES:
        from .errors import ConfigError

        raise ConfigError(f"SEWNB_MODE must be one of {MODES}, got {mode!r}")
    return mode


def is_quick() -> bool:
    return run_mode() == "quick"


def by_mode(quick, full):
    """Pick a size by run mode: ``steps = by_mode(quick=20, full=20_000)``."""
    return quick if is_quick() else full


def data_dir() -> Path:
    """``data_samples/`` (override with ``SEWNB_DATA``)."""
    return Path(os.environ.get("SEWNB_DATA", REPO_DIR / "data_samples")).resolve()


def checkpoint_dir() -> Path:
    return data_dir() / "checkpoints"


def patterns_dir() -> Path:
    return data_dir() / "patterns"


def cache_dir() -> Path:
    """Regenerable intermediate files (override with ``SEWNB_CACHE``)."""
    p = Path(os.environ.get("SEWNB_CACHE", REPO_DIR / ".cache")).resolve()
    p.mkdir(parents=True, exist_ok=True)
    return p


def shared_data_dir() -> Path | None:
    """The real GarmentCode data in ``../shared/data`` (``SEWNB_SHARED_DATA``), or None if absent."""
    env = os.environ.get("SEWNB_SHARED_DATA")
    candidates = [Path(env)] if env else [REPO_DIR.parent / "shared" / "data"]
    for c in candidates:
        if c.is_dir():
            return c.resolve()
    return None


def threads() -> int:
    n = os.environ.get("SEWNB_THREADS")
    return max(1, int(n)) if n else max(1, os.cpu_count() or 1)


@dataclass
class Environment:
    seed: int
    mode: str
    threads: int
    versions: dict

    def report(self) -> str:
        v = ", ".join(f"{k} {val}" for k, val in self.versions.items())
        return f"sewnb setup: seed={self.seed} mode={self.mode} threads={self.threads} | {v}"

    def _repr_pretty_(self, p, cycle):  # IPython display
        p.text(self.report())


def flush_denormal_on() -> bool:
    """Whether this thread flushes denormals to zero now (``torch`` has no getter: 1e-310, a float64
    denormal, reads back as 0 only while flush-to-zero is on). Code that must turn it off restores this."""
    import torch

    return torch.tensor([1e-310], dtype=torch.float64).mul(1.0).item() == 0.0


def seed_everything(seed: int) -> None:
    import torch

    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def setup(seed: int = 0, verbose: bool = True) -> Environment:
    """Seed python/numpy/torch, set torch threads from ``SEWNB_THREADS``, flush denormals.

    Returns an :class:`Environment` whose ``report()`` is printed when ``verbose``.
    """
    import torch

    seed_everything(seed)
    n = threads()
    torch.set_num_threads(n)
    # Softplus(beta=100) MLPs produce denormals; this CPU is ~10x slower on them.
    torch.set_flush_denormal(True)
    versions = {
        "sewnb": VERSION,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "torch": torch.__version__,
    }
    env = Environment(seed=seed, mode=run_mode(), threads=n, versions=versions)
    if verbose:
        print(env.report())
    return env

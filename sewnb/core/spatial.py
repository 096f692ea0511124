"""KD-trees that are safe next to ``torch.set_flush_denormal(True)``.

scipy 1.17's ``cKDTree`` *build* (balanced, median splits) segfaults on some inputs when the
CPU flushes denormals to zero (FTZ/DAZ, which :func:`sewnb.setup` turns on for Softplus(β=100)
speed): e.g. 160 points resampled on the outline of a square. Queries on a built tree are fine.
:func:`kdtree` builds with denormals kept, then restores the setting it found (whoever set it:
:func:`sewnb.setup` or the user): a process left with denormals on trains a Softplus network about
2x slower.
"""
from __future__ import annotations

import numpy as np
import torch
from scipy.spatial import cKDTree

from . import config


def kdtree(points, **kwargs) -> cKDTree:
    """``cKDTree(points, **kwargs)`` built with flush-to-zero off (see the module docstring)."""
    points = np.asarray(points, dtype=np.float64)
    was_on = config.flush_denormal_on()
    torch.set_flush_denormal(False)
    try:
        return cKDTree(points, **kwargs)
    finally:
        torch.set_flush_denormal(was_on)

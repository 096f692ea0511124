"""Notebook 00 (the tour): a garment in numbers, and where a panel sits in 3D."""
from __future__ import annotations

import numpy as np

from .base import Exercise, Mistake, close_to, count, parts, register


def _sample_pattern():
    from ..core import config
    from ..pattern import load_pattern
    from ..pattern.folders import find_specs

    return load_pattern(find_specs(config.patterns_dir())[0])


def _counts_given():
    return {"pattern": _sample_pattern()}


def _counts(pattern):
    return (pattern.n_panels, sum(p.n_edges for p in pattern.panels.values()), len(pattern.stitches))


register(Exercise(
    "00.1", "Count the panels, the edges (of all panels) and the stitches of a shipped pattern.",
    _counts_given, _counts,
    parts(("panels", count("the number of panels")), ("edges", count("the number of edges")),
          ("stitches", count("the number of stitches"))),
    mistakes=(
        Mistake("Count the edges of every panel, not of one: pattern.panels maps names to panels.",
                lambda pattern: (pattern.n_panels, pattern.panels[pattern.panel_order[0]].n_edges,
                                 len(pattern.stitches))),
        Mistake("A stitch joins two edges but is one stitch: count stitches, not sewn edges.",
                lambda pattern: (*_counts(pattern)[:2], 2 * len(pattern.stitches))),
    ),
    note="Every later notebook turns these pieces into something a network can learn.",
))


def _placement_given():
    pattern = _sample_pattern()
    panel = next(p for p in pattern.panels.values() if np.abs(p.rotation).max() > 1)
    return {"rotation": panel.rotation.copy(), "R": panel.rotation_matrix(), "T": panel.translation.copy(),
            "p": panel.vertices[1].copy()}


def _placement(rotation, R, T, p):
    from ..pattern import Panel

    return Panel("p", p[None], [], translation=T, rotation=rotation).to_world(p[None])[0]


register(Exercise(
    "00.2", "Place a panel point p = (x, y) in the world: R [x, y, 0]ᵀ + T.",
    _placement_given, _placement, close_to("the world point", rtol=1e-9, atol=1e-9),
    mistakes=(
        Mistake("The rotation is applied as R times the column vector; you used its transpose.",
                lambda rotation, R, T, p: R.T @ np.array([p[0], p[1], 0.0]) + T),
        Mistake("Rotating is half of the placement: add the translation T.",
                lambda rotation, R, T, p: R @ np.array([p[0], p[1], 0.0])),
        Mistake("The panel's plane is z = 0 in its own frame: the point is [x, y, 0], not [x, 0, y].",
                lambda rotation, R, T, p: R @ np.array([p[0], 0.0, p[1]]) + T),
    ),
    note="Panel.to_world does this for every point of a panel.",
))

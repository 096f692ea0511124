"""Notebook 02 (implicit fields): a signed distance by hand, the per-panel normalisation."""
from __future__ import annotations

import numpy as np

from .base import Exercise, Mistake, close_to, register


def _square_given():
    points = np.array([[0.1, 0.2], [0.9, 0.0], [0.8, -0.9], [0.45, -0.4], [0.0, 0.0], [-0.2, 1.1]])
    return {"points": points, "h": 0.5}


def _square(points, h):
    from ..implicit import fields as F

    corners = np.array([[-h, -h], [h, -h], [h, h], [-h, h]])
    return F.sdf(points, corners)


def _chebyshev(points, h):
    return np.abs(points).max(1) - h


register(Exercise(
    "02.1", "The signed distance d_c of six points to the square [−h, h]², by hand (negative inside).",
    _square_given, _square, close_to("d_c", rtol=1e-9, atol=1e-9),
    mistakes=(
        Mistake("d_c is negative inside the panel and positive outside.", lambda points, h: -_square(points, h)),
        Mistake("d_c is signed: points inside the square need a negative distance.",
                lambda points, h: np.abs(_square(points, h))),
        Mistake("Outside a corner the nearest boundary point is the corner itself: the distance there is "
                "Euclidean, not max(|x|, |y|) − h.", _chebyshev),
    ),
    note="F.sdf does the same for any closed polyline.",
))


def _panel_given():
    vertices = np.array([[0.0, 0.0], [40.0, 0.0], [46.0, 30.0], [20.0, 44.0], [-4.0, 30.0]])
    return {"vertices": vertices, "fill": 0.9}


def _panel(vertices):
    from ..pattern import Edge, Panel

    n = len(vertices)
    return Panel("exercise", vertices, [Edge(i, (i + 1) % n) for i in range(n)])


def _normalised(vertices, fill):
    from ..implicit import fields as F

    return F.normalize_panel(_panel(vertices)).to_norm(vertices)


def _mean_centre(vertices, fill):
    lo, hi = vertices.min(0), vertices.max(0)
    return (vertices - vertices.mean(0)) / ((hi - lo).max() / (2 * fill))


def _per_axis(vertices, fill):
    lo, hi = vertices.min(0), vertices.max(0)
    return (vertices - (lo + hi) / 2) / ((hi - lo) / (2 * fill))


register(Exercise(
    "02.2", "Normalise a panel's vertices (cm): bbox centre to the origin, longest bbox side to 2·fill = 1.8.",
    _panel_given, _normalised, close_to("the normalised vertices", rtol=1e-9, atol=1e-12),
    mistakes=(
        Mistake("The centre is the bounding box's centre, not the mean of the vertices.", _mean_centre),
        Mistake("One scale for both axes (isotropic): the panel's shape must not change.", _per_axis),
        Mistake("The longest side maps to 2·fill = 1.8, not to 1 or 2.",
                lambda vertices, fill: _normalised(vertices, fill) / (2 * fill)),
        Mistake("The longest side maps to 2·fill = 1.8, not to 1 or 2.",
                lambda vertices, fill: _normalised(vertices, fill) / fill),
    ),
    note="The scale (cm per unit) is what travels next to the latent: frame = [cx, cy, scale].",
))

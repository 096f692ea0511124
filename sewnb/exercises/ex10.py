"""Notebook 10 (refitting): the triangle quality of a panel mesh, a point carried along a limb."""
from __future__ import annotations

import numpy as np

from .base import Exercise, Mistake, close_to, register


def _quality_given():
    rng = np.random.default_rng(10)
    v = rng.uniform(0, 10, (12, 2))
    f = np.array([[0, 1, 2], [3, 5, 4], [6, 7, 8], [9, 11, 10], [0, 4, 8], [1, 5, 9]])
    return {"vertices": v, "faces": f}


def _quality(vertices, faces):
    from ..sim.panel_mesh import triangle_quality

    return triangle_quality(np.asarray(vertices, float), np.asarray(faces))


def _areas(vertices, faces, signed=False):
    p = np.asarray(vertices, float)[np.asarray(faces)]
    d1, d2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    a = 0.5 * (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    return a if signed else np.abs(a), p


def _quality_signed(vertices, faces):
    a, p = _areas(vertices, faces, signed=True)
    l2 = sum(((p[:, k] - p[:, (k + 1) % 3]) ** 2).sum(1) for k in range(3))
    return 4 * np.sqrt(3) * a / l2


def _quality_lengths(vertices, faces):
    a, p = _areas(vertices, faces)
    ln = sum(np.linalg.norm(p[:, k] - p[:, (k + 1) % 3], axis=1) for k in range(3))
    return 4 * np.sqrt(3) * a / ln ** 2


register(Exercise(
    "10.1", "Triangle quality q = 4√3·A / (l1² + l2² + l3²) of every face of a 2D mesh: an array (faces,).",
    _quality_given, _quality, close_to("q", rtol=1e-9),
    mistakes=(
        Mistake("The area of a triangle is positive whatever the order of its corners.", _quality_signed),
        Mistake("The denominator is the sum of the squared side lengths, not the squared perimeter.",
                _quality_lengths),
    ),
    note="An equilateral triangle scores 1, a right isosceles one √3/2 ≈ 0.87, a sliver near 0.",
))


def _cone_given():
    return {"p": np.array([3.0, 45.0, 1.0]),
            "a": np.array([0.0, 60.0, 0.0]), "b": np.array([0.0, 20.0, 0.0]), "r1": 6.0, "r2": 4.0,
            "A": np.array([0.0, 66.0, 0.0]), "B": np.array([4.0, 22.0, 0.0]), "R1": 7.5, "R2": 4.4}


def _cone(p, a, b, r1, r2, A, B, R1, R2):
    import torch

    from ..refit.targets import _map_cone

    t = lambda x: torch.as_tensor(np.asarray(x, float), dtype=torch.float64)  # noqa: E731
    out = _map_cone(t(p)[None], ("cone", t(a), t(b), t(r1), t(r2)), ("cone", t(A), t(B), t(R1), t(R2)))
    return out[0].numpy()


def _cone_no_rotation(p, a, b, r1, r2, A, B, R1, R2):
    ab = b - a
    u = (p - a) @ ab / (ab @ ab)
    w = p - a - u * ab
    ratio = (R1 + u * (R2 - R1)) / (r1 + u * (r2 - r1))
    return A + u * (B - A) + w * ratio


def _cone_end_ratio(p, a, b, r1, r2, A, B, R1, R2):
    out = _cone(p, a, b, r1, r2, A, B, R1, R2)
    ab = b - a
    u = (p - a) @ ab / (ab @ ab)
    base = A + u * (B - A)
    ratio_u = (R1 + u * (R2 - R1)) / (r1 + u * (r2 - r1))
    return base + (out - base) / ratio_u * (R1 / r1)


register(Exercise(
    "10.2", "Carry the point p on the round cone (a, b, r1, r2) of the source body to the cone (A, B, R1, R2) "
            "of the target body: the same axial fraction, the radial offset turned with the axis and scaled "
            "by the radius there; a point (3,).",
    _cone_given, _cone, close_to("the carried point", rtol=1e-6),
    mistakes=(
        Mistake("The radial offset turns with the axis: rotate it by the rotation that takes b − a to B − A.",
                _cone_no_rotation),
        Mistake("The radius changes along the cone: scale by the ratio of the radii at the point's axial "
                "fraction, not at the start.", _cone_end_ratio),
    ),
    note="Every primitive of the parametric body has such a map, so any two bodies correspond point by point.",
))

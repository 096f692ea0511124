"""Notebook 04 (meshing): how Eq. 7 moves a circle's vertices, and the projection step."""
from __future__ import annotations

import numpy as np

from .base import Exercise, Mistake, close_to, register


def _circle_given():
    ang = np.deg2rad(10.0 + 45.0 * np.arange(8))
    r = 0.5
    return {"v0": r * np.stack([np.cos(ang), np.sin(ang)], 1), "r": r, "z": 0.0}


def _circle_field(r):
    import torch

    def field(x, z):            # d_c(x; z) = |x − (z, 0)| − r: a circle whose centre's x is the latent
        c = torch.stack([z[:, 0], torch.zeros_like(z[:, 0])], -1)[:, None]
        d = (x - c).norm(dim=-1) - r
        return torch.stack([d, torch.zeros_like(d)], -1)

    return field


def _velocity(v0, r, z):
    import torch

    from ..implicit import differentiable as DV

    field = _circle_field(r)
    v0_t = torch.tensor(v0[None], dtype=torch.float64)
    z_t = torch.tensor([[z]], dtype=torch.float64)
    _, dv = torch.autograd.functional.jvp(lambda zz: DV.differentiable_vertices(field, zz, v0_t), z_t,
                                          torch.ones_like(z_t))
    return dv[0].numpy()


def _normals(v0, z):
    n = v0 - np.array([z, 0.0])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


register(Exercise(
    "04.1", "Eq. 7 for a circle d_c(x; z) = |x − (z, 0)| − r: the velocity ∂v/∂z of each vertex on it.",
    _circle_given, _velocity, close_to("∂v/∂z", rtol=1e-9, atol=1e-9),
    mistakes=(
        Mistake("Eq. 7 moves a vertex only along its normal n0: the sliding along the circle is invisible "
                "to d_c, so the vertices are not simply dragged with the centre.",
                lambda v0, r, z: np.tile([1.0, 0.0], (len(v0), 1))),
        Mistake("Check the sign: ∂v/∂z = −n0 ∂d_c/∂z, and ∂d_c/∂z is itself negative on the right half.",
                lambda v0, r, z: -_velocity(v0, r, z)),
        Mistake("That is the motion for a growing radius (∂d_c/∂r = −1); here z moves the centre.",
                lambda v0, r, z: _normals(v0, z)),
    ),
    note="Vertices at the top and bottom barely move: only the normal part of a motion reaches the contour.",
))


def _project_given():
    pts = np.array([[0.52, 0.03], [-0.1, 0.47], [0.3, -0.45], [-0.38, -0.38], [0.05, 0.56], [-0.6, 0.1]])
    return {"points": pts, "r": 0.5}


def _field_and_grad(points, r):
    n = np.linalg.norm(points, axis=1)
    return 2.0 * (n - r), 2.0 * points / n[:, None]     # d(x) = 2 (|x| − r): not a true SDF, |∇d| = 2


def _projected(points, r):
    from ..implicit.meshing import _newton_step

    d, g = _field_and_grad(points, r)
    return _newton_step(points, d, g)


register(Exercise(
    "04.2", "One projection step v ← v − d ∇d / |∇d|² onto the zero level of d(x) = 2 (|x| − r).",
    _project_given, _projected, close_to("the projected vertices", rtol=1e-9, atol=1e-12),
    mistakes=(
        Mistake("Divide by |∇d|²: without it the step is too long whenever |∇d| ≠ 1.",
                lambda points, r: points - _field_and_grad(points, r)[0][:, None] * _field_and_grad(points, r)[1]),
        Mistake("Dividing by |∇d| only gives a unit normal but a step d in units of d, not of x: divide by "
                "|∇d|².",
                lambda points, r: points - _field_and_grad(points, r)[0][:, None] * _field_and_grad(points, r)[1]
                / np.linalg.norm(_field_and_grad(points, r)[1], axis=1, keepdims=True)),
        Mistake("Step against the gradient where d > 0 (towards the zero level), not along it.",
                lambda points, r: 2 * points - _projected(points, r)),
    ),
    note="For this field one step lands exactly on the circle: its level sets are circles too.",
))

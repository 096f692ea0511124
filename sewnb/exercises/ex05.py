"""Notebook 05 (latent flow): the OT path and its target, the clean estimate, one Euler step."""
from __future__ import annotations

from .base import Exercise, Mistake, close_to, parts, register


def _path_given():
    import torch

    g = torch.Generator().manual_seed(7)
    return {"x0": torch.randn(5, 3, generator=g, dtype=torch.float64),
            "x1": torch.randn(5, 3, generator=g, dtype=torch.float64), "t": 0.35}


def _path(x0, x1, t):
    from ..flow import path

    return path.interpolate(x0, x1, t), path.target_velocity(x0, x1)


register(Exercise(
    "05.1", "The point x_t on the straight path from noise x0 to data x1, and the velocity target there.",
    _path_given, _path, parts(("x_t", close_to("x_t", rtol=1e-9)), ("v_target", close_to("v_target", rtol=1e-9))),
    mistakes=(
        Mistake("x_t starts at the noise x0 when t = 0 and reaches the data x1 at t = 1.",
                lambda x0, x1, t: (t * x0 + (1 - t) * x1, x1 - x0)),
        Mistake("The velocity points from the noise to the data.",
                lambda x0, x1, t: ((1 - t) * x0 + t * x1, x0 - x1)),
    ),
    note="The target is the same at every t: the path is a straight line at constant speed.",
))


def _clean_given():
    import torch

    g = torch.Generator().manual_seed(8)
    return {"x_t": torch.randn(5, 3, generator=g, dtype=torch.float64),
            "u": torch.randn(5, 3, generator=g, dtype=torch.float64), "t": 0.6}


def _clean(x_t, u, t):
    from ..flow import path

    return path.clean_estimate(x_t, u, t)


register(Exercise(
    "05.2", "The clean estimate x̂1 from a state x_t at time t and the model's velocity u there.",
    _clean_given, _clean, close_to("x̂1", rtol=1e-9),
    mistakes=(
        Mistake("The time left until t = 1 is 1 − t, not t.", lambda x_t, u, t: x_t + t * u),
        Mistake("Move only for the time that is left (1 − t), not for a whole unit of time.",
                lambda x_t, u, t: x_t + u),
        Mistake("Move forward in time, along u.", lambda x_t, u, t: x_t - (1 - t) * u),
    ),
    note="Guided sampling (notebook 09) compares exactly this estimate with the known panels.",
))


def velocity(x, t, mask=None, cond=None):
    """The velocity field of exercise 05.3: u(x, t) = −0.8 x + t b with b = (1, −2)."""
    import torch

    t = torch.as_tensor(t, dtype=x.dtype)
    t = t.reshape(-1, *([1] * (x.dim() - 1))) if t.dim() else t
    return -0.8 * x + t * torch.tensor([1.0, -2.0], dtype=x.dtype)


def _euler_given():
    import torch

    g = torch.Generator().manual_seed(9)
    return {"x0": torch.randn(4, 2, generator=g, dtype=torch.float64), "steps": 4, "velocity": velocity}


def _euler(x0, steps, velocity):
    from ..flow import path

    states = {}
    path.sample(velocity, x0.shape, steps=steps, method="euler", x0=x0,
                callback=lambda i, t, x, v, x1_hat: states.setdefault(i, x))
    return states[1]


register(Exercise(
    "05.3", "The first Euler step of sampling with `steps` equal steps from t = 0: x ← x + Δt u(x, t).",
    _euler_given, _euler, close_to("x after one step", rtol=1e-9),
    mistakes=(
        Mistake("Δt is 1 / steps, not the whole interval.", lambda x0, steps, velocity: x0 + velocity(x0, 0.0)),
        Mistake("The Euler step uses the velocity at the start of the step (t = 0), not at its end.",
                lambda x0, steps, velocity: x0 + velocity(x0, 1 / steps) / steps),
        Mistake("Step along the velocity, not against it.", lambda x0, steps, velocity: x0 - velocity(x0, 0.0) / steps),
    ),
    note="path.sample repeats this `steps` times; the midpoint rule spends two model calls per step.",
))

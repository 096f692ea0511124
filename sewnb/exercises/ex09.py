"""Notebook 09 (pattern completion): one guided Euler step, the token of a drawn panel."""
from __future__ import annotations

from .base import Exercise, Mistake, close_to, parts, register


def _step_given():
    import torch

    g = torch.Generator().manual_seed(11)
    return {"x_t": torch.randn(1, 5, 4, generator=g, dtype=torch.float64),
            "v": torch.randn(1, 5, 4, generator=g, dtype=torch.float64),
            "target": torch.randn(2, 4, generator=g, dtype=torch.float64),
            "w": torch.tensor([[1.0, 1.0, 0.0, 0.0], [1.0, 0.0, 1.0, 0.0]], dtype=torch.float64),
            "t": 0.25, "K": 3, "eta": 0.5, "dt": 0.25}


def _step(x_t, v, target, w, t, K, eta, dt):
    from ..completion.guide import Given, guided_step

    return guided_step(x_t, v, t, dt, Given(target, w), K, eta)[0]


def _step_no_time(x_t, v, target, w, t, K, eta, dt):
    x = x_t.clone()
    for _ in range(K):
        x[:, :len(target)] -= eta * w * (x[:, :len(target)] + v[:, :len(target)] - target)
    return x + dt * v


def _step_all_channels(x_t, v, target, w, t, K, eta, dt):
    x = x_t.clone()
    for _ in range(K):
        x[:, :len(target)] -= eta * (x[:, :len(target)] + (1 - t) * v[:, :len(target)] - target)
    return x + dt * v


def _step_new_velocity(x_t, v, target, w, t, K, eta, dt):
    x = x_t.clone()
    for _ in range(K):
        x[:, :len(target)] -= eta * w * (x[:, :len(target)] + (1 - t) * v[:, :len(target)] - target)
    return x_t + dt * v


register(Exercise(
    "09.1", "One guided Euler step: x̂1 from x_t and v, K gradient steps of size η on ½‖w ⊙ (x̂1 − x*)‖² "
            "over the first m slots (v fixed), then x ← x + Δt v.",
    _step_given, _step, close_to("x after the step", rtol=1e-9),
    mistakes=(
        Mistake("The clean estimate x̂1 = x_t + (1 − t) v moves for the time that is left, not a whole unit.",
                _step_no_time),
        Mistake("Only the known channels (w = 1) are pulled towards the target.", _step_all_channels),
        Mistake("The Euler step starts from the guided state, not from the state before guidance.",
                _step_new_velocity),
    ),
    note="With v held fixed, ∂x̂1/∂x_t is the identity: the guidance needs no gradient through the network.",
))


def _token_given():
    import numpy as np

    return {"z": np.array([0.3, -1.2]), "scale": 25.0,
            "mean": np.array([0.1, -0.5, 4.0, 60.0, 3.0, 0, 0, 0, 1, 0, 0, 0, 0]),
            "std": np.array([0.5, 0.8, 20.0, 30.0, 0.4, 30, 40, 20, 0.3, 0.5, 0.5, 0.5, 1])}


def _token(z, scale, mean, std):
    from types import SimpleNamespace

    import numpy as np

    from ..completion.pipeline import given_tokens
    from ..flow.tokens import TokenLayout, TokenStats

    bundle = SimpleNamespace(layout=TokenLayout(len(z)), stats=TokenStats(np.asarray(mean, float),
                                                                          np.asarray(std, float)))
    g = given_tokens(bundle, np.asarray(z)[None], np.array([[0.0, 0.0, scale]]), None, centre_known=False)
    return g.x[0].double().numpy(), g.w[0].double().numpy()


def _token_no_log(z, scale, mean, std):
    x, w = _token(z, scale, mean, std)
    x = x.copy()
    x[4] = (scale - mean[4]) / std[4]
    return x, w


def _token_centre_known(z, scale, mean, std):
    x, w = _token(z, scale, mean, std)
    w = w.copy()
    w[2:4] = 1.0
    return x, w


register(Exercise(
    "09.2", "The standardised token of a drawn panel (z_dim = 2) and its known channels: "
            "(token (13,), known (13,)).",
    _token_given, _token, parts(("token", close_to("the token", rtol=1e-6)), ("known", close_to("known", rtol=0))),
    mistakes=(
        Mistake("The frame stores the logarithm of the scale (any sample then decodes to a positive size).",
                _token_no_log),
        Mistake("A drawn panel has a size but no position: only z and the log scale are known.",
                _token_centre_known),
    ),
    note="Unknown channels sit at the training mean (0 in standardised units) and are never guided.",
))

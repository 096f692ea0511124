"""Batched evaluation of panel fields at ragged per-panel point sets (paper §3.1 "Inference").

The meshing (:mod:`sewnb.implicit.meshing`) and the endpoint detection
(:mod:`sewnb.implicit.endpoints`) query many panels at once, each at its own number of points.
:func:`_pack` lays those point sets out as one query batch, :func:`_eval` runs one forward pass
and :func:`_eval_with_grad` one forward and one backward pass over it.

A field is called as ``field_fn(x (B,N,2)) -> (B,N,2)`` (channels ``d_c``, ``d_p``); a field that
sets ``accepts_rows`` is called as ``field_fn(x (R,C,2), rows (R,))`` with short rows of one panel
each (``rows[r]`` its panel), which wastes less on padding.
"""
from __future__ import annotations

import numpy as np

PACK_ROWS = 256  # points per row when a field takes ``rows`` (see :func:`_pack`)


def _pack(field_fn, x_list):
    """Ragged per-panel point sets -> one query batch ``X (R, C, 2)``, the panel of each row
    (``None`` for a plain field) and the flat offset of each panel's points in ``X``.

    A field with ``accepts_rows`` (``field_fn(X, rows)``, row r belongs to panel ``rows[r]``) gets
    rows of :data:`PACK_ROWS` points of one panel each, so padding is at most one row's tail per
    panel; any other field gets one zero-padded row per panel (the longest set sets the width,
    about 40 % padding for the fine grid bands of a mixed batch).
    """
    n = np.array([len(x) for x in x_list], dtype=int)
    if getattr(field_fn, "accepts_rows", False):
        C = PACK_ROWS
        k = np.maximum(1, -(-n // C))
        rows = np.repeat(np.arange(len(n)), k)
    else:
        C, k, rows = max(1, int(n.max(initial=1))), np.ones(len(n), int), None
    starts = np.r_[0, np.cumsum(k)[:-1]] * C
    X = np.zeros((int(k.sum()), C, 2))
    flat = X.reshape(-1, 2)
    for s0, x in zip(starts, x_list):
        flat[s0: s0 + len(x)] = x
    return X, rows, starts


def _call(field_fn, xt, rows):
    import torch

    return field_fn(xt) if rows is None else field_fn(xt, torch.as_tensor(rows, dtype=torch.long))


def _eval_with_grad(field_fn, x_list, dtype, channel_list):
    """One batched forward and one backward pass at ragged point sets; per panel the values (n,2)
    and the gradient (n,2) of output channel ``channel_list[i][k]`` (0: d_c, 1: d_p) at point k.

    A field is pointwise (point k's output depends on point k's input only), so the gradient of
    ``sum_k out[k, c_k]`` is every point's own gradient of its chosen channel: the projection needs
    only grad d_c and the endpoint descent only grad d_p, so one backward pass serves both.
    """
    import torch

    X, rows, starts = _pack(field_fn, x_list)
    with torch.enable_grad():
        xt = torch.tensor(X, dtype=dtype, requires_grad=True)
        out = _call(field_fn, xt, rows)
        ch = torch.zeros(X.shape[0] * X.shape[1], dtype=torch.long)
        for s0, c in zip(starts, channel_list):
            ch[s0: s0 + len(c)] = torch.as_tensor(c, dtype=torch.long)
        g, = torch.autograd.grad(out.reshape(-1, 2).gather(-1, ch.unsqueeze(-1)).sum(), xt)
    out, g = (t.detach().double().numpy().reshape(-1, 2) for t in (out, g))
    return [(out[s0: s0 + len(x)], g[s0: s0 + len(x)]) for s0, x in zip(starts, x_list)]


def _eval(field_fn, x_list, dtype):
    """One batched forward pass (no grad) at ragged point sets -> per panel values (n,2)."""
    import torch

    X, rows, starts = _pack(field_fn, x_list)
    with torch.no_grad():
        out = _call(field_fn, torch.tensor(X, dtype=dtype), rows).double().numpy().reshape(-1, 2)
    return [out[s0: s0 + len(x)] for s0, x in zip(starts, x_list)]

"""Notebook 06 (stitches): precision, recall and F1 of predicted stitches; the pair probability."""
from __future__ import annotations

import numpy as np

from .base import Exercise, Mistake, close_to, parts, register


def _scores_given():
    from ..pattern import Stitch

    truth = [Stitch(("a", 0), ("b", 2)), Stitch(("a", 1), ("c", 3)), Stitch(("b", 1), ("c", 0))]
    pred = [Stitch(("b", 2), ("a", 0)), Stitch(("a", 1), ("c", 2)), Stitch(("b", 1), ("c", 0)),
            Stitch(("a", 3), ("b", 0))]
    return {"truth": truth, "pred": pred}


def _scores(truth, pred):
    from ..stitching import stitch_scores

    s = stitch_scores(pred, truth)
    return s["precision"], s["recall"], s["f1"]


def _ordered(truth, pred):
    t = {(st.a, st.b) for st in truth}
    hit = sum((st.a, st.b) in t for st in pred)
    p, r = hit / len(pred), hit / len(truth)
    return p, r, (2 * p * r / (p + r) if p + r else 0.0)


register(Exercise(
    "06.1", "Precision, recall and F1 of the predicted stitches (a stitch is an unordered pair of edges).",
    _scores_given, _scores, parts(("precision", close_to("precision")), ("recall", close_to("recall")),
                                  ("f1", close_to("F1"))),
    mistakes=(
        Mistake("A stitch sews the same two edges whichever side is written first: compare unordered pairs "
                "(frozenset).", _ordered),
        Mistake("Precision divides by the predicted stitches, recall by the true ones: yours are swapped.",
                lambda truth, pred: (_scores(truth, pred)[1], _scores(truth, pred)[0], _scores(truth, pred)[2])),
        Mistake("F1 is the harmonic mean 2PR / (P + R), not the arithmetic mean.",
                lambda truth, pred: (*_scores(truth, pred)[:2], sum(_scores(truth, pred)[:2]) / 2)),
    ),
    note="evaluate stitch averages these per garment.",
))


def _pair_given():
    g = np.random.default_rng(6)
    return {"logits": np.round(4 * g.standard_normal((5, 5)), 2)}


def _sigmoid(x):
    return 1 / (1 + np.exp(-x))


def _pair(logits):
    """sewnb's stitch_probabilities on a five-edge panel, with a stand-in model that returns these logits."""
    import torch

    from ..pattern import Edge, Panel, Pattern
    from ..stitching.predict import stitch_probabilities

    class Fixed(torch.nn.Module):
        def forward(self, *inputs):
            return torch.zeros(1, len(logits)), torch.as_tensor(logits)[None]

    n = len(logits)
    ang = 2 * np.pi * np.arange(n) / n
    panel = Panel("p", 20 * np.stack([np.cos(ang), np.sin(ang)], 1), [Edge(i, (i + 1) % n) for i in range(n)])
    return stitch_probabilities(Fixed(), Pattern("exercise", {"p": panel}, []), 4)[2]


def _keep_diag(logits):
    s = _sigmoid(logits)
    return 0.5 * (s + s.T)


register(Exercise(
    "06.2", "The symmetric pair probability P_ij = ½ (σ(ℓ_ij) + σ(ℓ_ji)) from the logits, with P_ii = 0.",
    _pair_given, _pair, close_to("P", rtol=1e-6, atol=1e-9),
    mistakes=(
        Mistake("Average the two probabilities, not the two logits: σ of the mean is not the mean of σ.",
                lambda logits: (lambda p: p - np.diag(np.diag(p)))(_sigmoid(0.5 * (logits + logits.T)))),
        Mistake("ℓ_ij ≠ ℓ_ji: average σ(ℓ_ij) with σ(ℓ_ji) so that P is symmetric.",
                lambda logits: (lambda p: p - np.diag(np.diag(p)))(_sigmoid(logits))),
        Mistake("An edge is never its own partner: set the diagonal to 0.", _keep_diag),
    ),
    note="The matching then works on the log-odds log P / (1 − P).",
))

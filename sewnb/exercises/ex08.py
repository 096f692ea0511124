"""Notebook 08 (image estimation): the garment's Panel IoU with unmatched panels, the rotation distance."""
from __future__ import annotations

from .base import Exercise, Mistake, close_to, register


def _iou_given():
    import numpy as np

    return {"matched_iou": np.array([0.91, 0.84, 0.77, 0.95, 0.62]), "n_pred": 7, "n_true": 5}


def _iou(matched_iou, n_pred, n_true):
    import numpy as np

    return float(np.sum(matched_iou) / max(n_pred, n_true))


register(Exercise(
    "08.1", "A garment's Panel IoU: the matched pairs' IoUs summed, over max(#predicted, #true) panels.",
    _iou_given, _iou, close_to("the garment's Panel IoU", rtol=1e-9),
    mistakes=(
        Mistake("The mean over matched pairs ignores every extra or missing panel: each is matched to nothing.",
                lambda matched_iou, n_pred, n_true: float(sum(matched_iou) / len(matched_iou))),
        Mistake("A pair holds one panel of each garment: divide by the larger count, not by both garments' panels.",
                lambda matched_iou, n_pred, n_true: float(sum(matched_iou) / (n_pred + n_true))),
    ),
    note="Without the max, a method could add panels at no cost: the wrong panel count is scored, not dropped.",
))


def _rot_given():
    import numpy as np

    rng = np.random.default_rng(8)
    q = rng.normal(size=(6, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    p = q + 0.05 * rng.normal(size=(6, 4))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    p[[1, 4]] *= -1  # the same rotations written with the other sign
    return {"q_pred": p, "q_true": q}


def _rot(q_pred, q_true):
    import numpy as np

    d = np.minimum(np.linalg.norm(q_pred - q_true, axis=1), np.linalg.norm(q_pred + q_true, axis=1))
    return float(d.mean())


def _rot_plain(q_pred, q_true):
    import numpy as np

    return float(np.linalg.norm(q_pred - q_true, axis=1).mean())


def _rot_all_at_once(q_pred, q_true):
    import numpy as np

    return float(min(np.linalg.norm(q_pred - q_true), np.linalg.norm(q_pred + q_true)))


register(Exercise(
    "08.2", "Rot L2: the mean over matched panels of min(|q − q'|, |q + q'|), for unit quaternions (P, 4).",
    _rot_given, _rot, close_to("Rot L2", rtol=1e-9),
    mistakes=(
        Mistake("q and −q are the same rotation: take the smaller of the two distances.", _rot_plain),
        Mistake("The distance is per panel, then the mean, not the norm of all the differences at once.",
                _rot_all_at_once),
    ),
    note="A quaternion and its negative rotate alike, so a plain distance would punish a right answer.",
))

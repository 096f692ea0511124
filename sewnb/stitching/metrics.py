"""Stitch precision, recall and F1 against ground-truth stitches (docs/ARCHITECTURE.md §6).

A stitch is an unordered pair of edges ``{(panel, edge), (panel, edge)}``: a predicted pair counts
as correct when it equals a true pair in either order. Predicted edges are first mapped to
ground-truth edges: by the identity when the prediction was made on the true edges (the
geometric baseline on a real pattern), or by ``edge_map`` ``{pred (panel, edge): true (panel,
edge)}`` for decoded edges (panels matched, then edges matched within them); a predicted edge
missing from ``edge_map`` maps to nothing, so its pairs are wrong.

Per garment: ``precision`` is the share of predicted stitches whose mapped pair is a true pair, and
``recall`` the share of true pairs that at least one predicted stitch maps onto. On the true edges
the two counts are the same; on decoded edges several predicted stitches can map onto one true pair
(an edge the decoder split in two, sewn part by part to its partner) and each of them is right, so
each counts for precision while the true pair counts once for recall. An empty denominator
gives 1 (nothing predicted means nothing wrongly predicted; no true stitches means none missed),
and ``f1 = 2 P R / (P + R)`` (0 when both are 0). :func:`mean_stitch_scores` averages these over
garments, the denominator being the number of garments. Orientation (``right_wrong``) does not
enter P/R/F1; ``orientation`` is the share of correct pairs whose ``right_wrong`` also agrees
(swapping the two sides of a stitch does not change which points meet, so it keeps its
orientation).
"""
from __future__ import annotations

import numpy as np

SCORE_KEYS = ("precision", "recall", "f1", "orientation")


def _stitches(x) -> list:
    return list(getattr(x, "stitches", x))


def _side(side) -> tuple:
    return (str(side[0]), int(side[1]))


def stitch_pairs(stitches, edge_map: dict | None = None) -> dict:
    """``{frozenset({edge, edge}): right_wrong}`` of a pattern or a list of stitches, edges mapped
    through ``edge_map`` when given (pairs with an unmapped edge, or whose two sides map to one
    edge, are left out)."""
    out = {}
    for st in _stitches(stitches):
        a, b = _side(st.a), _side(st.b)
        if edge_map is not None:
            a, b = edge_map.get(a), edge_map.get(b)
            if a is None or b is None:
                continue
            a, b = _side(a), _side(b)
        if a != b:
            out.setdefault(frozenset((a, b)), bool(st.right_wrong))
    return out


def stitch_scores(pred, true, edge_map: dict | None = None) -> dict:
    """Scores of one garment: ``pred`` and ``true`` are patterns or lists of
    :class:`~sewnb.pattern.Stitch`. Returns ``precision``, ``recall``, ``f1``, ``orientation`` and
    the counts ``n_pred``, ``n_true``, ``n_correct`` (true pairs hit) and ``n_pred_correct``
    (predicted stitches that map onto a true pair)."""
    n_pred = len(_stitches(pred))
    mapped = stitch_pairs(pred, edge_map)
    truth = stitch_pairs(true)
    correct = set(mapped) & set(truth)
    n_true, n_ok = len(truth), len(correct)
    n_right = sum(k in truth for k in _mapped_list(pred, edge_map))
    precision = n_right / n_pred if n_pred else 1.0
    recall = n_ok / n_true if n_true else 1.0
    f1 = 2 * precision * recall / (precision + recall) if precision + recall > 0 else 0.0
    orient = sum(mapped[k] == truth[k] for k in correct) / n_ok if n_ok else float("nan")
    return {"precision": precision, "recall": recall, "f1": f1, "orientation": orient,
            "n_pred": n_pred, "n_true": n_true, "n_correct": n_ok, "n_pred_correct": n_right}


def _mapped_list(stitches, edge_map: dict | None) -> list:
    """The mapped pair of every predicted stitch (None where a side is unmapped), in order."""
    out = []
    for st in _stitches(stitches):
        a, b = _side(st.a), _side(st.b)
        if edge_map is not None:
            a, b = edge_map.get(a), edge_map.get(b)
        out.append(frozenset((_side(a), _side(b))) if a is not None and b is not None else None)
    return out


def mean_stitch_scores(scores: list[dict]) -> dict:
    """Per-garment :func:`stitch_scores` averaged over garments (``orientation`` over the garments
    that have a correct pair); ``garments`` is the denominator."""
    out = {"garments": len(scores)}
    for k in SCORE_KEYS:
        vals = np.array([s[k] for s in scores], dtype=float)
        vals = vals[~np.isnan(vals)]
        out[k] = float(vals.mean()) if len(vals) else float("nan")
    return out

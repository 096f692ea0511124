"""From the stitch model's probabilities to GarmentCode stitches (paper §3.3, inference).

For a placed pattern (true or decoded panels), :func:`stitch_probabilities` runs the model on its
edges (``n_points`` evenly spaced points each) and returns the sew probability of every edge and
the pair probability ``P_ij = (σ(l_ij) + σ(l_ji)) / 2`` (the primal/dual logit is not symmetric;
a stitch is). :func:`stitches_from_probabilities` then:

1. keeps the **sewn** edges, ``sew ≥ sew_threshold``, and the **candidate** pairs among them,
   ``P_ij ≥ pair_threshold``;
2. finds **one-to-many** matches: an edge i (longest first) whose candidates j each rate i as their
   most likely partner, two or more of them, with summed length within ``length_tol`` of i's (a
   waistband over two skirt panels, a decoded edge that lost a corner against the two edges it
   spans). Each such match is flattened: i is cut at the partners' length fractions and each part
   sewn to one partner (:func:`sewnb.stitching.flatten.flatten_match`, GarmentCode's idea);
3. pairs the remaining candidates **one to one** by a maximum-weight matching with weights
   ``log(P / (1 − P))`` (the most probable consistent set of stitches; an edge is in one stitch);
4. orients each stitch from 3D proximity: ``right_wrong`` when the two edges' points lie nearer
   start-to-start than start-to-end.

The result is a copy of the pattern with the predicted stitches (and the split edges), which
:func:`sewnb.pattern.validate.validate_pattern` accepts: no edge is in two stitches. The geometric
baseline (:mod:`sewnb.stitching.heuristic`) uses the same matching and flattening.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import torch

from ..pattern.model import Stitch
from .edges import EdgeSet, edge_set


@dataclass(frozen=True)
class PredictConfig:
    """Settings of :func:`stitches_from_probabilities` (module docstring)."""

    n_points: int = 16
    sew_threshold: float = 0.5
    pair_threshold: float = 0.5
    length_tol: float = 0.35
    flatten: bool = True


def edge_tensors(es: EdgeSet) -> dict:
    """A batch of one garment for :class:`sewnb.models.stitch.StitchModel`."""
    E, n = len(es), es.n
    return {"points": torch.as_tensor(es.points, dtype=torch.float32)[None],
            "frac": torch.linspace(0.0, 1.0, n).expand(1, E, n).contiguous(),
            "normals": torch.as_tensor(es.normals, dtype=torch.float32)[None],
            "lengths": torch.as_tensor(es.lengths, dtype=torch.float32)[None],
            "mask": torch.ones(1, E, dtype=torch.bool)}


@torch.no_grad()
def stitch_probabilities(model, pattern, n_points: int = 16) -> tuple[EdgeSet, np.ndarray, np.ndarray]:
    """``(edges, sew (E,), pair (E, E))``: the model's sew and symmetric pair probabilities."""
    es = edge_set(pattern, n_points)
    if len(es) == 0:
        return es, np.zeros(0), np.zeros((0, 0))
    b = edge_tensors(es)
    model.eval()
    sew, pair = model(b["points"], b["frac"], b["normals"], b["lengths"], b["mask"])
    p = torch.sigmoid(pair[0])
    p = 0.5 * (p + p.T)
    p.fill_diagonal_(0.0)
    return es, torch.sigmoid(sew[0]).numpy().astype(np.float64), p.numpy().astype(np.float64)


def candidates(sew, pair, cfg: PredictConfig) -> tuple[np.ndarray, np.ndarray]:
    """Step 1: the sewn edges ``(E,)`` and the candidate pairs among them ``(E, E)`` (both orders)."""
    sewn = sew >= cfg.sew_threshold
    return sewn, (pair >= cfg.pair_threshold) & sewn[:, None] & sewn[None, :]


def one_to_many(es: EdgeSet, sew, pair, cfg: PredictConfig) -> list[tuple[int, list[int]]]:
    """Rows ``(i, [j, ...])`` of the one-to-many matches of step 2 (module docstring)."""
    sewn, cand = candidates(sew, pair, cfg)
    best = pair.argmax(1) if len(pair) else np.zeros(0, int)
    used: set[int] = set()
    out = []
    for i in np.argsort(-es.lengths, kind="stable"):
        if not sewn[i] or i in used:
            continue
        js = [int(j) for j in np.nonzero(cand[i])[0] if best[j] == i and j not in used]
        if len(js) < 2 or int(best[i]) not in js:
            continue
        ratio = es.lengths[js].sum() / max(es.lengths[i], 1e-9)
        if 1.0 / (1.0 + cfg.length_tol) <= ratio <= 1.0 + cfg.length_tol:
            out.append((int(i), js))
            used.update([int(i), *js])
    return out


def match_pairs(sew, pair, cfg: PredictConfig, exclude=()) -> list[tuple[int, int]]:
    """Step 3: a maximum-weight one-to-one matching of the candidate pairs not touching ``exclude``
    (the baseline's matching, :func:`sewnb.stitching.heuristic.optimal_assign`, with the log-odds
    as weights: its cost is their negative and its threshold 0)."""
    from .heuristic import PairCandidates, optimal_assign

    _, cand = candidates(sew, pair, cfg)
    keep = np.ones(len(sew), bool)
    keep[list(exclude)] = False
    ii, jj = np.nonzero(np.triu(cand, 1) & keep[:, None] & keep[None, :])
    p = np.minimum(pair[ii, jj], 1.0 - 1e-6)
    rows = optimal_assign(PairCandidates(ii, jj, np.zeros(len(ii), bool), -np.log(p / (1.0 - p))), 0.0)
    return [(int(ii[r]), int(jj[r])) for r in rows]


def right_wrong(es: EdgeSet, i: int, j: int) -> bool:
    """Step 4: whether edges i and j meet start to start (GarmentCode's ``right_wrong``)."""
    a, b = es.points[i], es.points[j]
    same = np.linalg.norm(a - b, axis=1).mean()
    opposite = np.linalg.norm(a - b[::-1], axis=1).mean()
    return bool(same < opposite)


def _shifted(key, cut, n_new):
    """``key`` after edge ``cut`` of its panel became ``n_new + 1`` edges."""
    return (key[0], key[1] + n_new) if key[0] == cut[0] and key[1] > cut[1] else key


def stitches_from_probabilities(pattern, es: EdgeSet, sew, pair, config: PredictConfig | None = None, **overrides):
    """A copy of ``pattern`` with the stitches of steps 1-4; ``es`` must be ``edge_set(pattern)``."""
    from .flatten import flatten_match

    cfg = replace(config or PredictConfig(), **overrides)
    groups = one_to_many(es, sew, pair, cfg) if cfg.flatten else []
    used = {r for i, js in groups for r in (i, *js)}
    out = pattern.copy()
    out.stitches = [Stitch(es.keys[i], es.keys[j], right_wrong(es, i, j)) for i, j in match_pairs(sew, pair, cfg, used)]
    pending = [(es.keys[i], [es.keys[j] for j in js]) for i, js in groups]
    while pending:
        key, partners = pending.pop(0)
        before = out.panels[key[0]].n_edges
        out, _ = flatten_match(out, key, partners)
        grown = out.panels[key[0]].n_edges - before
        pending = [(_shifted(k, key, grown), [_shifted(q, key, grown) for q in qs]) for k, qs in pending]
    return out


def predict(pattern, model, config: PredictConfig | None = None, **overrides):
    """A copy of ``pattern`` whose stitches the stitch model predicts (its own are ignored)."""
    cfg = replace(config or PredictConfig(), **overrides)
    es, sew, pair = stitch_probabilities(model, pattern, cfg.n_points)
    return stitches_from_probabilities(pattern, es, sew, pair, cfg)


def load_stitch(name: str = "stitch_tutorial"):
    """``(model, PredictConfig, info)`` of a stored stitch checkpoint."""
    from ..learn import checkpoints
    from ..models.stitch import build_stitch_model

    model, info = checkpoints.load(name, build_stitch_model)
    p = info.config.get("predict", {})
    cfg = PredictConfig(n_points=info.config.get("data", {}).get("n_points", 16),
                        **{k: v for k, v in p.items() if k in PredictConfig.__dataclass_fields__})
    return model, cfg, info


def stitcher(name: str = "stitch_tutorial"):
    """A function ``pattern -> pattern with predicted stitches``: ``"heuristic"`` for the geometric
    baseline (with flattening), else the stitch checkpoint ``name``."""
    if name == "heuristic":
        from .heuristic import predict_stitches

        return lambda pattern: predict_stitches(pattern, flatten=True)
    model, cfg, _ = load_stitch(name)
    return lambda pattern: predict(pattern, model, cfg)

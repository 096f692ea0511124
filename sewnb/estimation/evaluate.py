"""Scoring estimated patterns against the true ones (paper 4.1's table).

Per test image, every method gives one pattern: **ours** (the image-conditioned flow, the count
head's most likely count, one sample), the **baseline** regressor, and the **ceiling**: the true
garment's own tokens decoded by the same VAE, mesher and stitch model (what a perfect latent
estimate would score; the gap between ours and the ceiling is the estimation error, the gap
between the ceiling and 1 is the representation's).

Predicted and true panels are matched by the Hungarian assignment on the garment distance's
panel cost (raster IoU, translation, rotation; :func:`sewnb.flow.metrics.panel_cost_matrix`). Then,
per garment:

* **Panel IoU**: exact polygon IoU (shapely, cm, each panel in its own frame) summed over matched
  pairs and divided by ``max(#predicted, #true)``: an extra or a missing panel counts as IoU 0, so
  a garment with the wrong panel count is scored, not left out.
* **Trans L2** (cm) and **Rot L2** (sign-invariant quaternion distance ``min(|q−q'|, |q+q'|)``):
  means over the matched pairs.
* **#Panel**: the panel count is right. **#Edge**: the share of matched panels with the right
  edge count (pooled over the garments' matched panels).
* **Stitch P / R / F1**: matched predicted panels take their true panel's name, their edges are
  mapped onto the true panel's edges (:func:`sewnb.stitching.edges.map_edges`), and a stitch
  counts when it sews the same two true edges (:func:`sewnb.stitching.metrics.stitch_scores`);
  stitches on unmatched panels are wrong.

Means are over garments; a method's garment with no decodable panel scores IoU 0, #Panel wrong,
stitch scores 0, and is counted in ``failed``.
"""
from __future__ import annotations

import numpy as np

from ..flow.metrics import garment_features, panel_cost_matrix
from ..flow.tokens import panel_placement
from ..pattern import Pattern, Stitch
from ..pattern import metrics as M


def match_panels(pred, true) -> tuple[np.ndarray, np.ndarray]:
    """Hungarian matching of ``pred``'s and ``true``'s panels (indices into ``panel_order``)."""
    from scipy.optimize import linear_sum_assignment

    if pred is None or not pred.n_panels or not true.n_panels:
        return np.zeros(0, int), np.zeros(0, int)
    cost = panel_cost_matrix(garment_features([pred]), garment_features([true]))
    return linear_sum_assignment(cost)


def renamed(pred, true, rows, cols):
    """``pred`` with each matched panel named after its true panel (others ``extra_k``), stitches
    following their panels."""
    po, to = pred.panel_order, true.panel_order
    names = {po[r]: to[c] for r, c in zip(rows, cols)}
    k = 0
    for n in po:
        if n not in names:
            names[n] = f"extra_{k}"
            k += 1
    panels = {names[n]: pred.panels[n] for n in po}
    stitches = [Stitch((names[s.a[0]], s.a[1]), (names[s.b[0]], s.b[1]), s.right_wrong) for s in pred.stitches]
    return Pattern(pred.name, panels, stitches)


def rotation_distance(qa, qb) -> float:
    qa, qb = np.asarray(qa, float), np.asarray(qb, float)
    return float(min(np.linalg.norm(qa - qb), np.linalg.norm(qa + qb)))


def score_garment(pred, true) -> dict:
    """One garment's scores (module docstring)."""
    from ..stitching.edges import map_edges
    from ..stitching.metrics import stitch_scores

    n_true = true.n_panels
    if pred is None or not pred.n_panels:
        return {"iou": 0.0, "trans_cm": float("nan"), "rot": float("nan"), "panel_ok": False, "edge_ok": 0,
                "edge_n": 0, "precision": 0.0, "recall": 0.0, "f1": 0.0, "n_pred": 0, "n_true": n_true, "failed": True}
    rows, cols = match_panels(pred, true)
    po, to = pred.panel_order, true.panel_order
    ious, trans, rots, edge_ok = [], [], [], 0
    for r, c in zip(rows, cols):
        a, b = pred.panels[po[r]], true.panels[to[c]]
        ious.append(M.polygon_iou(a.polygon(spacing=0.5), b.polygon(spacing=0.5)))
        (ta, qa), (tb, qb) = panel_placement(a), panel_placement(b)
        trans.append(float(np.linalg.norm(np.asarray(ta) - np.asarray(tb))))
        rots.append(rotation_distance(qa, qb))
        edge_ok += int(a.n_edges == b.n_edges)
    named = renamed(pred, true, rows, cols)
    st = stitch_scores(named, true, map_edges(true, named))
    return {"iou": float(np.sum(ious) / max(pred.n_panels, n_true)), "trans_cm": float(np.mean(trans)),
            "rot": float(np.mean(rots)), "panel_ok": pred.n_panels == n_true, "edge_ok": edge_ok,
            "edge_n": len(rows), "precision": st["precision"], "recall": st["recall"], "f1": st["f1"],
            "n_pred": pred.n_panels, "n_true": n_true, "failed": False}


def summarize(rows: list[dict]) -> dict:
    """Means over garments (``edge_acc`` pooled over matched panels)."""
    if not rows:
        return {"garments": 0}
    mean = lambda k: float(np.nanmean([r[k] for r in rows])) if any(np.isfinite(r[k]) for r in rows) \
        else float("nan")  # noqa: E731
    n_edge = sum(r["edge_n"] for r in rows)
    return {"garments": len(rows), "panel_iou": mean("iou"), "trans_l2_cm": mean("trans_cm"), "rot_l2": mean("rot"),
            "panel_acc": float(np.mean([r["panel_ok"] for r in rows])),
            "edge_acc": sum(r["edge_ok"] for r in rows) / n_edge if n_edge else float("nan"),
            "stitch_p": mean("precision"), "stitch_r": mean("recall"), "stitch_f1": mean("f1"),
            "failed": int(sum(r["failed"] for r in rows))}


def estimate_all(methods: dict, sheets, truth_tokens, names, bundle, seed: int = 0, batch: int = 8,
                 progress: bool = True) -> dict:
    """``{method: [decoded dicts]}``: every method on every sheet (``ceiling``: the true tokens)."""
    from tqdm.auto import tqdm

    from ..flow.decode import decode_tokens
    from .estimate import estimate_tokens

    out = {}
    for m, est in methods.items():
        res = []
        for i in tqdm(range(0, len(sheets), batch), desc=m, disable=not progress):
            nm = [f"{n}_{m}" for n in names[i:i + batch]]
            if est is None:  # the ceiling
                x = np.asarray(truth_tokens[i:i + batch])
            else:
                x = estimate_tokens(est, sheets[i:i + batch], 1, seed + i).numpy()
            res += decode_tokens(x, bundle.vae, bundle.stats, bundle.layout, 0.0, stitch=bundle.stitcher, names=nm)
        out[m] = res
    return out


def evaluate_estimate(est, regressor, pairs_dir, split: str = "test", limit: int | None = None, seed: int = 0,
                      write=None, progress: bool = True) -> dict:
    """Ours, the baseline and the ceiling on the pairs of ``split`` (one table; module docstring)."""
    from ..pattern import load_pattern, save_pattern
    from .data import estimation_set

    data = estimation_set(pairs_dir, split, est.bundle, limit, progress)
    truth = [load_pattern(s) for s in data.specs]
    methods = {"ours": est, "baseline": regressor, "ceiling": None}
    methods = {k: v for k, v in methods.items() if not (k == "baseline" and v is None)}
    decoded = estimate_all(methods, data.sheets.numpy(), data.x1.numpy(), data.names, est.bundle, seed,
                           progress=progress)
    table, per = [], {}
    for m, res in decoded.items():
        rows = [{"garment": n, **score_garment(d["pattern"], t)} for n, d, t in zip(data.names, res, truth)]
        if write is not None:
            from pathlib import Path

            for d in res:
                if d["pattern"] is not None:
                    p = d["pattern"]
                    save_pattern(p, Path(write) / m / p.name / f"{p.name}_specification.json")
        table.append({"method": m, **summarize(rows)})
        per[m] = rows
    return {"rows": table, "per_garment": per, "dropped_too_many_panels": data.dropped, "garments": len(data)}


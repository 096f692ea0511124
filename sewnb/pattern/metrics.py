"""Panel-level metrics (docs/ARCHITECTURE.md §6), all in cm in the panel's own 2D frame.

* :func:`polygon_iou` -- area IoU of two closed outlines (shapely; invalid rings repaired).
* :func:`boundary_chamfer` -- symmetric boundary Chamfer distance
  ``0.5 * (mean_a min_b |a - b| + mean_b min_a |b - a|)`` of the two outlines resampled uniformly
  in arc length.
* :func:`endpoint_error` -- mean distance between Hungarian-matched predicted and true edge
  endpoints (``min(K_pred, K_true)`` pairs; a count mismatch is what edge-count accuracy measures).
* :func:`edge_count_accuracy` -- fraction of panels whose predicted edge count is right.
* :func:`hungarian` / :func:`match_panels` -- minimum-cost assignment (scipy), e.g. cost ``1 - IoU``
  between predicted and ground-truth panels of a garment.
* :func:`panel_family` -- the family of a GarmentCode panel name (torso, sleeve, cuff, ...).
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..core.spatial import kdtree


def _polygon(points):
    from shapely.geometry import Polygon
    from shapely.validation import make_valid

    poly = Polygon(np.asarray(points, dtype=float))
    if not poly.is_valid:
        poly = make_valid(poly)
    return poly


def polygon_iou(a, b) -> float:
    """IoU of the regions enclosed by closed outlines ``a`` (n,2) and ``b`` (m,2) (no repeated last point)."""
    if len(a) < 3 or len(b) < 3:
        return 0.0
    pa, pb = _polygon(a), _polygon(b)
    union = pa.union(pb).area
    return float(pa.intersection(pb).area / union) if union > 0 else 0.0


def _closed_segment_lengths(p: np.ndarray) -> np.ndarray:
    """Lengths of the segments of a closed polyline ``(n, 2)``, the last one back to the start."""
    return np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)


def resample_closed(points, spacing: float | None = None, n: int | None = None) -> np.ndarray:
    """A closed polyline (n,2) resampled uniformly in arc length (``n`` points or ~``spacing`` apart)."""
    p = np.asarray(points, dtype=float)
    q = np.vstack([p, p[:1]])
    s = np.concatenate([[0.0], np.cumsum(_closed_segment_lengths(p))])
    total = s[-1]
    if total <= 0:
        return p[:1].copy()
    if n is None:
        n = max(8, int(np.ceil(total / (spacing or 0.5))))
    t = np.linspace(0.0, total, n, endpoint=False)
    return np.stack([np.interp(t, s, q[:, 0]), np.interp(t, s, q[:, 1])], axis=1)


def boundary_chamfer(a, b, spacing: float = 0.25) -> float:
    """Symmetric Chamfer distance (cm) between two closed outlines, resampled every ``spacing`` cm."""
    ra, rb = resample_closed(a, spacing), resample_closed(b, spacing)
    da = kdtree(rb).query(ra)[0]
    db = kdtree(ra).query(rb)[0]
    return float(0.5 * (da.mean() + db.mean()))


def outline_length(points) -> float:
    """Length (cm) of a closed outline ``(n, 2)`` (last point joined to the first)."""
    p = np.asarray(points, float)
    return float(_closed_segment_lengths(p).sum()) if len(p) > 1 else 0.0


def length_ratio(pred, true) -> float:
    """Decoded outline length over the true one. A rippled or comb-shaped zero level (thin fingers
    of d_c < 0) barely moves IoU and Chamfer but makes this well above 1."""
    return outline_length(pred) / outline_length(true)


def hungarian(cost) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns of the minimum-cost assignment of a (n, m) cost matrix (min(n, m) pairs)."""
    cost = np.asarray(cost, dtype=float)
    if cost.size == 0:
        return np.zeros(0, int), np.zeros(0, int)
    return linear_sum_assignment(cost)


def endpoint_error(pred, true) -> float:
    """Mean distance between Hungarian-matched endpoints ``pred`` (k,2) and ``true`` (K,2); nan if either is empty."""
    pred, true = np.asarray(pred, float).reshape(-1, 2), np.asarray(true, float).reshape(-1, 2)
    if len(pred) == 0 or len(true) == 0:
        return float("nan")
    d = np.linalg.norm(pred[:, None] - true[None], axis=-1)
    r, c = hungarian(d)
    return float(d[r, c].mean())


def edge_count_accuracy(pred_counts, true_counts) -> float:
    pred_counts, true_counts = np.asarray(pred_counts), np.asarray(true_counts)
    return float((pred_counts == true_counts).mean()) if len(true_counts) else float("nan")


def match_panels(pred_outlines, true_outlines):
    """Hungarian matching of predicted to true outlines with cost ``1 - IoU``.

    Returns ``(pairs, iou)``: the matched (pred index, true index) pairs and the (n, m) IoU matrix.
    """
    iou = np.array([[polygon_iou(p, t) for t in true_outlines] for p in pred_outlines]).reshape(
        len(pred_outlines), len(true_outlines))
    r, c = hungarian(1.0 - iou)
    return list(zip(r.tolist(), c.tolist())), iou


FAMILIES = (  # first match wins: a sleeve cuff is a cuff, a skirt insert an insert
    ("cuff", "cuff"), ("collar", "collar"), ("hood", "hood"), ("ins_", "insert"), ("torso", "torso"),
    ("sleeve", "sleeve"), ("wb_", "wb"), ("waistband", "wb"), ("pant", "pant"), ("skirt", "skirt"),
)


def panel_family(name: str) -> str:
    """Panel family from a GarmentCode panel name: ``left_ftorso`` -> torso, ``sl_left_cuff_f`` -> cuff,
    ``skirt_panel_3`` -> skirt, ``pant_f_l`` -> pant, ``wb_back`` -> wb, else ``other``."""
    low = name.lower()
    for key, fam in FAMILIES:
        if key in low:
            return fam
    return "other"

"""Evaluation of a generated set of garments against a reference set (paper §3.2).

A generative model is judged by comparing the *set* of garments it samples, S, with a set of real
(reference) garments, R, under a distance between two garments. This module provides:

* a **garment distance** (:func:`garment_distance`, :func:`distance_matrix`): Hungarian matching
  of the two garments' panels on shape (raster IoU of the outlines, :func:`panel_masks`,
  :func:`panel_iou_matrix`) and placement, unmatched panels at the maximum cost;
* the **set metrics** of Achlioptas et al. 2018 and Yang et al. 2019 (PointFlow) on that distance:
  coverage (:func:`coverage`), minimum matching distance (:func:`mmd`), 1-nearest-neighbour
  accuracy (:func:`one_nna`), all three at once (:func:`generation_metrics`), and
  :func:`novelty` against the training set;
* **distributions** of labels (:func:`total_variation`), e.g. of panel counts or garment families,
  with the family of an unnamed, generated garment taken from its nearest reference garment
  (:func:`family_by_nearest`);
* **validity** of one generated pattern (:func:`pattern_validity`).

Panel shapes are compared in cm in each panel's own 2D frame, as the panel metrics of
docs/ARCHITECTURE.md §6 are, but on a raster: every outline becomes a boolean mask at one fixed
physical scale, so that the IoU of all panel pairs of two sets is two matrix products.
"""
from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial.distance import cdist

from ..pattern.validate import validate_pattern

# Raster of the panel outlines: a square window of MASK_EXTENT_CM centred on each panel's bounding
# box. 240 cm holds the largest generated panel (a full circle skirt, about 233 cm wide); 128 pixels
# make 1.875 cm per pixel, fine enough for the raster IoU to follow shapely's exact polygon IoU
# (tests/test_flow_metrics.py checks the difference).
MASK_EXTENT_CM = 240.0
MASK_SIZE = 128
OUTLINE_SPACING_CM = 0.5  # the outline is sampled about every 0.5 cm before rasterising

# Constants of the garment distance (see garment_distance).
W_TRANSLATION = 0.5
TRANSLATION_SCALE_CM = 50.0
W_ROTATION = 0.0
ROTATION_SCALE = float(np.sqrt(2.0))  # the largest sign-invariant quaternion distance
UNMATCHED_COST = 1.0

# The body-sized box a generated panel must sit in (world cm, y up, feet at y = 0): (low, high) per axis.
BODY_BOX = ((-100.0, 100.0), (-10.0, 200.0), (-100.0, 100.0))

_RASTER_CHUNK = 256  # panels rasterised at once (bounds the scanline buffer)
_IOU_BLOCK = 1024  # rows and columns of one block of the IoU matrix product


# ---------------------------------------------------------------------------------------- panels
def _cm_per_px(size: int, cm_per_px: float | None) -> float:
    return MASK_EXTENT_CM / size if cm_per_px is None else float(cm_per_px)


def _outlines(patterns, spacing: float):
    """Every panel's outline centred on its bounding-box centre, and the centre itself (cm).

    Curved edges are sampled about every ``spacing`` cm; straight edges stay one segment."""
    outlines, centres, index = [], [], []
    for i, pattern in enumerate(patterns):
        for name, panel in pattern.panels.items():
            poly = panel.polygon(spacing=spacing, split_lines=False) if panel.edges else np.zeros((0, 2))
            poly = poly[np.all(np.isfinite(poly), axis=1)]
            centre = 0.5 * (poly.min(0) + poly.max(0)) if len(poly) else np.zeros(2)
            outlines.append(poly - centre)
            centres.append(centre)
            index.append((i, name))
    return outlines, np.array(centres, dtype=float).reshape(-1, 2), index


def _rasterise(outlines, size: int, cm_per_px: float) -> np.ndarray:
    """Even-odd scanline fill of centred outlines → ``(P, size*size)`` booleans.

    Pixel ``(i, j)`` has its centre at ``((j + 0.5 - size/2) c, (i + 0.5 - size/2) c)`` for
    ``c = cm_per_px``. Every outline segment that crosses the centre line of row ``i`` (half-open
    in y, so a vertex on the line counts once) toggles the pixels of that row right of the
    crossing; the running parity along the row is the point-in-polygon test of every pixel
    centre at once. Parts of an outline outside the window are cut off.
    """
    out = np.zeros((len(outlines), size * size), dtype=bool)
    for start in range(0, len(outlines), _RASTER_CHUNK):
        chunk = outlines[start:start + _RASTER_CHUNK]
        counts = np.array([len(p) if len(p) >= 3 else 0 for p in chunk])
        if counts.sum() == 0:
            continue
        pts = np.concatenate([p for p, n in zip(chunk, counts) if n]) / cm_per_px + (size / 2 - 0.5)
        nxt = np.concatenate([np.roll(p, -1, axis=0) for p, n in zip(chunk, counts) if n]) / cm_per_px \
            + (size / 2 - 0.5)
        owner = np.repeat(np.arange(len(chunk)), counts)
        y_lo, y_hi = np.minimum(pts[:, 1], nxt[:, 1]), np.maximum(pts[:, 1], nxt[:, 1])
        row_lo = np.clip(np.ceil(y_lo), 0, size).astype(np.int64)
        row_hi = np.clip(np.ceil(y_hi), 0, size).astype(np.int64)  # rows row_lo .. row_hi - 1
        n_rows = row_hi - row_lo
        seg = np.repeat(np.arange(len(pts)), n_rows)
        rows = row_lo[seg] + (np.arange(len(seg)) - np.repeat(np.cumsum(n_rows) - n_rows, n_rows))
        p, q = pts[seg], nxt[seg]
        x = p[:, 0] + (rows - p[:, 1]) * (q[:, 0] - p[:, 0]) / (q[:, 1] - p[:, 1])
        col = np.clip(np.floor(x).astype(np.int64) + 1, 0, size)  # first pixel right of the crossing
        flat = (owner[seg] * size + rows) * (size + 1) + col
        toggles = np.bincount(flat, minlength=len(chunk) * size * (size + 1)) & 1
        parity = np.bitwise_xor.accumulate(toggles.reshape(len(chunk), size, size + 1)[:, :, :size].astype(np.uint8),
                                           axis=2)
        out[start:start + len(chunk)] = parity.reshape(len(chunk), -1).astype(bool)
    return out


def panel_masks(patterns, size: int = MASK_SIZE, cm_per_px: float | None = None,
                spacing: float = OUTLINE_SPACING_CM) -> tuple[np.ndarray, list[tuple[int, str]]]:
    """Every panel of every pattern as a boolean mask of its outline, at one physical scale.

    Each panel's closed outline (``panel.polygon(spacing)``, cm, in the panel's own frame) is
    shifted so that its bounding-box centre sits at the centre of a ``size`` × ``size`` window and
    filled at ``cm_per_px`` cm per pixel, the same for all panels (by default
    ``MASK_EXTENT_CM / size``: a 240-cm window, 1.875 cm per pixel at 128 pixels). A pixel is set
    when its centre lies inside the outline (even-odd rule); an outline larger than the window is
    cut off at its edges.

    Returns ``(masks, index)``: masks ``(P, size*size)`` bool, row-major with row 0 at the bottom,
    and ``index[k] = (pattern position, panel name)`` for row ``k``, panels in ``panel_order``.
    """
    outlines, _, index = _outlines(patterns, spacing)
    return _rasterise(outlines, size, _cm_per_px(size, cm_per_px)), index


def _windows(masks: np.ndarray, size: int, step: int) -> np.ndarray:
    """The side (pixels, a multiple of ``step``) of the smallest centred square holding each mask."""
    grid = masks.reshape(len(masks), size, size)
    dist = np.abs(np.arange(size) - (size - 1) / 2) + 0.5  # a pixel's outer edge from the centre
    reach = np.maximum(np.where(grid.any(axis=2), dist, 0.0).max(axis=1, initial=0.0),
                       np.where(grid.any(axis=1), dist, 0.0).max(axis=1, initial=0.0))
    return np.clip(np.ceil(2 * reach / step), 1, size // step).astype(np.int64) * step


def _crop(masks: np.ndarray, size: int, window: int) -> np.ndarray:
    lo = (size - window) // 2
    return masks.reshape(len(masks), size, size)[:, lo:lo + window, lo:lo + window].reshape(len(masks), -1)


def panel_iou_matrix(masks_a: np.ndarray, masks_b: np.ndarray | None = None) -> np.ndarray:
    """IoU of every pair of masks ``(P_a, P_b)`` (float32), by matrix products.

    With the masks as 0/1 float32 rows, the intersection is ``A @ B.T`` and the union
    ``|A| + |B| − A @ B.T`` (pixel counts; exact in float32 up to 2**24 pixels). Two empty masks
    have IoU 0; ``masks_b=None`` compares ``masks_a`` with itself.

    The masks of :func:`panel_masks` share their centre, so the intersection of two of them lies
    in the smaller one's centred window: the masks are grouped by the side of the centred square
    that holds them (a multiple of ``size / 8``), and each pair of groups multiplies only the
    pixels of the smaller square. The result is the full product, at a fraction of its cost
    (most panels are much smaller than the window).
    """
    masks_a = np.asarray(masks_a, dtype=bool)
    masks_b = masks_a if masks_b is None else np.asarray(masks_b, dtype=bool)
    size = int(round(np.sqrt(masks_a.shape[1])))
    if size * size != masks_a.shape[1] or masks_b.shape[1] != masks_a.shape[1]:
        raise ValueError(f"masks must be square and alike, got {masks_a.shape[1]} and {masks_b.shape[1]} pixels")
    area_a = masks_a.sum(1, dtype=np.float32)
    area_b = masks_b.sum(1, dtype=np.float32)
    iou = np.zeros((len(masks_a), len(masks_b)), dtype=np.float32)
    if not len(masks_a) or not len(masks_b):
        return iou
    step = max(1, size // 8) if size % 8 == 0 else size
    win_a, win_b = _windows(masks_a, size, step), _windows(masks_b, size, step)
    for wa in np.unique(win_a):
        ia = np.flatnonzero(win_a == wa)
        for wb in np.unique(win_b):
            ib = np.flatnonzero(win_b == wb)
            w = min(wa, wb)
            a = _crop(masks_a[ia], size, w).astype(np.float32)
            for j in range(0, len(ib), _IOU_BLOCK):
                jb = ib[j:j + _IOU_BLOCK]
                inter = a @ _crop(masks_b[jb], size, w).astype(np.float32).T
                union = area_a[ia, None] + area_b[None, jb] - inter
                iou[np.ix_(ia, jb)] = np.divide(inter, union, out=np.zeros_like(inter), where=union > 0)
    return iou


# -------------------------------------------------------------------------------------- garments
@dataclass
class GarmentFeatures:
    """What the garment distance needs of a set of garments, computed once per set.

    ``masks`` (P, size*size) and ``index`` as :func:`panel_masks` returns them; ``offsets``
    (n + 1,): the panels of garment ``i`` are rows ``offsets[i]:offsets[i + 1]``; ``centres``
    (P, 3): the world position (cm) of each panel's bounding-box centre, ``R · [cx, cy, 0] + T``;
    ``quats`` (P, 4): each panel's rotation as a unit quaternion ``(w, x, y, z)``.
    """

    masks: np.ndarray
    index: list
    offsets: np.ndarray
    centres: np.ndarray
    quats: np.ndarray
    size: int
    cm_per_px: float

    def __len__(self) -> int:
        return len(self.offsets) - 1

    @property
    def n_panels(self) -> np.ndarray:
        """Panel count of every garment ``(n,)``."""
        return np.diff(self.offsets)


def garment_features(patterns, size: int = MASK_SIZE, cm_per_px: float | None = None,
                     spacing: float = OUTLINE_SPACING_CM) -> GarmentFeatures:
    """Masks, placements and panel ranges of a list of patterns (see :class:`GarmentFeatures`)."""
    patterns = list(patterns)
    outlines, centres2d, index = _outlines(patterns, spacing)
    c = _cm_per_px(size, cm_per_px)
    panels = [patterns[i].panels[name] for i, name in index]
    centres = np.array([p.to_world(cc)[0] for p, cc in zip(panels, centres2d)]).reshape(-1, 3)
    quats = _quaternions(np.array([p.rotation_matrix() for p in panels]).reshape(-1, 3, 3))
    offsets = np.concatenate([[0], np.cumsum([p.n_panels for p in patterns])]).astype(np.int64)
    return GarmentFeatures(_rasterise(outlines, size, c), index, offsets, centres, quats, size, c)


def _quaternions(matrices: np.ndarray) -> np.ndarray:
    """Unit quaternions ``(w, x, y, z)`` with ``w >= 0`` of rotation matrices ``(P, 3, 3)`` → ``(P, 4)``
    (:func:`sewnb.pattern.geometry.matrix_to_quaternion`, batched)."""
    from scipy.spatial.transform import Rotation

    if not len(matrices):
        return np.zeros((0, 4))
    q = Rotation.from_matrix(matrices).as_quat()[:, [3, 0, 1, 2]]
    return np.where(q[:, :1] < 0, -q, q)


def _features(x, size: int, cm_per_px: float | None) -> GarmentFeatures:
    if isinstance(x, GarmentFeatures):
        c = _cm_per_px(size, cm_per_px)
        if x.size != size or not np.isclose(x.cm_per_px, c):
            raise ValueError(f"features were rasterised at {x.size} px, {x.cm_per_px:g} cm/px, "
                             f"not {size} px, {c:g} cm/px")
        return x
    return garment_features(x, size, cm_per_px)


def panel_cost_matrix(fa: GarmentFeatures, fb: GarmentFeatures, w_t: float = W_TRANSLATION,
                      t_scale_cm: float = TRANSLATION_SCALE_CM, w_r: float = W_ROTATION,
                      r_scale: float = ROTATION_SCALE) -> np.ndarray:
    """The matching cost of every panel of ``fa`` with every panel of ``fb`` ``(P_a, P_b)``, in [0, 1]
    (the per-pair cost of :func:`garment_distance`)."""
    cost = 1.0 - panel_iou_matrix(fa.masks, fb.masks).astype(np.float64)
    if w_t:
        cost += w_t * np.minimum(1.0, cdist(fa.centres, fb.centres) / t_scale_cm)
    if w_r:
        dot = np.abs(fa.quats @ fb.quats.T)  # min(|q - q'|, |q + q'|) = sqrt(2 - 2 |q·q'|) for unit q
        cost += w_r * np.minimum(1.0, np.sqrt(np.clip(2.0 - 2.0 * dot, 0.0, None)) / r_scale)
    return cost / (1.0 + w_t + w_r)


def _pair_distance(cost: np.ndarray, unmatched_cost: float) -> float:
    n_a, n_b = cost.shape
    n = max(n_a, n_b)
    if n == 0:
        return 0.0
    if n_a == 0 or n_b == 0:
        return unmatched_cost
    r, c = linear_sum_assignment(cost)
    return float((cost[r, c].sum() + unmatched_cost * abs(n_a - n_b)) / n)


def distance_matrix(set_a, set_b=None, *, w_t: float = W_TRANSLATION, t_scale_cm: float = TRANSLATION_SCALE_CM,
                    w_r: float = W_ROTATION, r_scale: float = ROTATION_SCALE,
                    unmatched_cost: float = UNMATCHED_COST, size: int = MASK_SIZE,
                    cm_per_px: float | None = None) -> np.ndarray:
    """:func:`garment_distance` of every garment of ``set_a`` with every garment of ``set_b`` ``(n_a, n_b)``.

    A set is a list of :class:`~sewnb.pattern.Pattern` or its :class:`GarmentFeatures` (computed
    once with :func:`garment_features` when a set takes part in several matrices). The masks of
    each set are rasterised once; the cost of all panel pairs of the two sets is one IoU matrix
    product plus the placement terms; each garment pair then solves one small assignment
    (scipy's ``linear_sum_assignment``) on its block of that matrix. ``set_b=None`` compares
    ``set_a`` with itself and solves only the upper triangle (the distance is symmetric).
    """
    fa = _features(set_a, size, cm_per_px)
    fb = fa if set_b is None else _features(set_b, size, cm_per_px)
    cost = panel_cost_matrix(fa, fb, w_t, t_scale_cm, w_r, r_scale)
    oa, ob = fa.offsets, fb.offsets
    out = np.zeros((len(fa), len(fb)))
    for i in range(len(fa)):
        rows = cost[oa[i]:oa[i + 1]]
        for j in range(i if set_b is None else 0, len(fb)):
            out[i, j] = _pair_distance(rows[:, ob[j]:ob[j + 1]], unmatched_cost)
    if set_b is None:
        out = np.triu(out) + np.triu(out, 1).T
    return out


def garment_distance(a, b, *, w_t: float = W_TRANSLATION, t_scale_cm: float = TRANSLATION_SCALE_CM,
                     w_r: float = W_ROTATION, r_scale: float = ROTATION_SCALE,
                     unmatched_cost: float = UNMATCHED_COST, size: int = MASK_SIZE,
                     cm_per_px: float | None = None) -> float:
    """Distance in [0, 1] between two garments (patterns), 0 for identical ones.

    The panels of ``a`` (``n_a``) and ``b`` (``n_b``) are matched by Hungarian assignment on the
    per-pair cost

        c(p, q) = [(1 − IoU(p, q)) + w_t · min(1, ‖X_p − X_q‖ / t_scale_cm)
                   + w_r · min(1, d_q(p, q) / r_scale)] / (1 + w_t + w_r),

    where IoU is the raster IoU of the two outlines in their own frames, each centred on its
    bounding box (:func:`panel_masks`, ``size`` pixels at ``cm_per_px``); ``X`` the world position
    of the panel's bounding-box centre, ``R · [cx, cy, 0] + T`` (equal to ``T`` when the panel's
    origin is its centre; unlike ``T`` alone it does not depend on where a panel puts its local
    origin); ``d_q`` the sign-invariant quaternion distance ``min(|q − q'|, |q + q'|)``
    (docs/ARCHITECTURE.md §3, at most √2). The division keeps every pair cost in [0, 1], so that
    an unmatched panel (``|n_a − n_b|`` of them) costs ``unmatched_cost`` = 1, the maximum. Then

        D(a, b) = [Σ_matched c + unmatched_cost · |n_a − n_b|] / max(n_a, n_b).

    Defaults: ``w_t`` = 0.5, ``t_scale_cm`` = 50 cm (a panel 50 cm or more away costs the full
    ``w_t``), ``w_r`` = 0 (rotation off; ``r_scale`` = √2), ``unmatched_cost`` = 1, 128 pixels of
    1.875 cm. Symmetric; two garments without panels are at distance 0.
    """
    return float(distance_matrix([a], [b], w_t=w_t, t_scale_cm=t_scale_cm, w_r=w_r, r_scale=r_scale,
                                 unmatched_cost=unmatched_cost, size=size, cm_per_px=cm_per_px)[0, 0])


# ----------------------------------------------------------------------------------- set metrics
def coverage(d_sr: np.ndarray) -> float:
    """COV: the share of reference garments that are the nearest reference of at least one sample.

    ``d_sr`` (|S|, |R|) holds the distances from samples to reference garments. Every sample
    picks its nearest reference garment (the first one on a tie); COV = |{picked}| / |R|. 1 when
    the samples spread over the whole reference set; it does not see sample quality (a sample far
    from everything still picks one).
    """
    d_sr = np.asarray(d_sr, dtype=float)
    if d_sr.shape[1] == 0:
        return float("nan")
    if d_sr.shape[0] == 0:
        return 0.0
    return len(np.unique(np.argmin(d_sr, axis=1))) / d_sr.shape[1]


def mmd(d_sr: np.ndarray) -> float:
    """MMD (minimum matching distance): the mean over reference garments of the distance to the
    nearest sample, ``mean_r min_s D(s, r)``. Low when every reference garment has a close
    sample; it does not see samples that are far from everything."""
    d_sr = np.asarray(d_sr, dtype=float)
    if d_sr.size == 0:
        return float("nan")
    return float(d_sr.min(axis=0).mean())


def one_nna(d_ss: np.ndarray, d_rr: np.ndarray, d_sr: np.ndarray) -> float:
    """1-NNA: the leave-one-out accuracy of a 1-nearest-neighbour classifier on S ∪ R.

    Every garment of S ∪ R (labels "sample" and "reference") is classified by its nearest
    *other* garment of S ∪ R; 1-NNA is the share classified right. ``d_ss`` (|S|, |S|),
    ``d_rr`` (|R|, |R|) and ``d_sr`` (|S|, |R|) are the distance matrices; the diagonals of the
    first two (a garment and itself) are left out. A tie between the nearest garment of the same
    and of the other label counts one half (the expectation of a random tie break).

    Reading it: about 50 % when S and R are independent draws from one distribution (neither
    label can be told from its neighbours); near 100 % when the two sets are apart. Below 50 %
    means the samples sit closer to reference garments than to each other: if S is a copy of R
    (distinct garments), every garment's nearest other garment is its copy, with the other
    label, so 1-NNA = 0 %: copying the reference set is the memorisation 1-NNA exposes, not its
    ideal.
    """
    d_ss, d_rr, d_sr = (np.asarray(d, dtype=float) for d in (d_ss, d_rr, d_sr))
    n_s, n_r = d_sr.shape
    if n_s + n_r == 0:
        return float("nan")

    def same_min(d):
        d = d.copy()
        np.fill_diagonal(d, np.inf)
        return d.min(axis=1) if len(d) else np.zeros(0)

    same = np.concatenate([same_min(d_ss), same_min(d_rr)])
    other = np.concatenate([d_sr.min(axis=1) if n_r else np.full(n_s, np.inf),
                            d_sr.min(axis=0) if n_s else np.full(n_r, np.inf)])
    right = np.where(same < other, 1.0, np.where(same == other, 0.5, 0.0))
    return float(right.mean())


def generation_metrics(samples, reference, **distance_kwargs) -> dict:
    """COV, MMD and 1-NNA of a sample set against a reference set (lists of patterns).

    ``distance_kwargs`` go to :func:`distance_matrix`. Returns ``{"cov", "mmd", "one_nna",
    "n_samples", "n_reference"}`` (COV and 1-NNA as fractions, MMD in garment-distance units).
    """
    size = distance_kwargs.pop("size", MASK_SIZE)
    cm_per_px = distance_kwargs.pop("cm_per_px", None)
    fs = _features(samples, size, cm_per_px)
    fr = _features(reference, size, cm_per_px)
    kw = dict(distance_kwargs, size=size, cm_per_px=fs.cm_per_px)
    d_sr = distance_matrix(fs, fr, **kw)
    d_ss = distance_matrix(fs, **kw)
    d_rr = distance_matrix(fr, **kw)
    return {"cov": coverage(d_sr), "mmd": mmd(d_sr), "one_nna": one_nna(d_ss, d_rr, d_sr),
            "n_samples": len(fs), "n_reference": len(fr)}


def novelty(samples, train, threshold: float, **distance_kwargs) -> tuple[float, np.ndarray]:
    """The share of samples farther than ``threshold`` from every training garment.

    Returns ``(share, distances)`` with ``distances[s] = min_t D(s, t)`` ``(|S|,)`` (for a
    histogram next to the threshold). A sample within ``threshold`` of a training garment counts
    as a near copy of it.
    """
    d = distance_matrix(samples, train, **distance_kwargs)
    nearest = d.min(axis=1) if d.shape[1] else np.full(d.shape[0], np.inf)
    share = float((nearest > threshold).mean()) if len(nearest) else float("nan")
    return share, nearest


# ------------------------------------------------------------------------------- distributions
def _distribution(x) -> dict:
    counts = dict(x) if isinstance(x, Mapping) else Counter(x)
    total = float(sum(counts.values()))
    if total <= 0:
        raise ValueError("an empty distribution has no total variation")
    return {k: v / total for k, v in counts.items()}


def total_variation(counts_a, counts_b) -> float:
    """Total-variation distance ``½ Σ_k |p_a(k) − p_b(k)|`` of two label distributions, in [0, 1].

    Each argument is a list of labels (``[3, 5, 5, …]`` panel counts, ``["dress", "top", …]``
    families) or a mapping label → count; ``p`` is the normalised count, 0 for a label the other
    side alone has (the sum runs over the union of labels). 0 for equal distributions, 1 for
    disjoint supports.
    """
    pa, pb = _distribution(counts_a), _distribution(counts_b)
    return 0.5 * float(sum(abs(pa.get(k, 0.0) - pb.get(k, 0.0)) for k in set(pa) | set(pb)))


def family_by_nearest(samples, labelled_reference, families: Sequence, **distance_kwargs) -> list:
    """The garment family of every sample: the family of its nearest reference garment.

    ``families[r]`` is the family (e.g. ``design["meta"]["family"]``) of ``labelled_reference[r]``.
    Decoded samples carry no GarmentCode panel names (a token is a shape and a placement), so the
    name rules of :func:`sewnb.garments.stats.garment_type` cannot label them; the nearest
    reference garment under :func:`garment_distance` (panel shapes, placements and count) can.
    A sample between families takes the family of whichever side is closer, so the result is a
    1-nearest-neighbour classification, as good as the reference set is dense.
    """
    families = list(families)
    if len(families) != len(labelled_reference):
        raise ValueError(f"{len(families)} families for {len(labelled_reference)} reference garments")
    d = distance_matrix(samples, labelled_reference, **distance_kwargs)
    return [families[j] for j in np.argmin(d, axis=1)] if d.shape[1] else [None] * d.shape[0]


# ------------------------------------------------------------------------------------- validity
def pattern_validity(pattern, body_box=BODY_BOX, min_panels: int = 2, min_edges: int = 3) -> tuple[bool, list[str]]:
    """Whether a (generated) pattern is a plausible garment, and every reason it is not.

    Checked: every panel is one closed, non-self-intersecting loop of non-zero area with at least
    ``min_edges`` edges (:func:`sewnb.pattern.validate.validate_pattern`: the loop structure, then
    :func:`~sewnb.pattern.validate.panel_geometry_problems` of every sound panel, and stitches
    naming missing panels or edges, when the pattern has stitches); the pattern has at least
    ``min_panels`` panels; every panel sits in ``body_box`` = ``((x_lo, x_hi), (y_lo, y_hi),
    (z_lo, z_hi))`` (world cm; by default |x| ≤ 100, −10 ≤ y ≤ 200, |z| ≤ 100), judged by the world
    position of its outline's bounding-box centre (its translation when the outline is broken).
    Returns ``(ok, reasons)``, one ``"<panel>: <kind>: <message>"`` string per problem.
    """
    reasons = []
    if pattern.n_panels < min_panels:
        reasons.append(f"too_few_panels: {pattern.n_panels} panel(s), at least {min_panels} needed")
    problems = validate_pattern(pattern)
    reasons += [f"{p.panel}: {p.kind}: {p.message}" if p.panel else f"{p.kind}: {p.message}" for p in problems]
    broken = {p.panel for p in problems}
    box = np.asarray(body_box, dtype=float).reshape(3, 2)
    for name, panel in pattern.panels.items():
        if panel.n_edges < min_edges:
            reasons.append(f"{name}: too_few_edges: {panel.n_edges} edge(s), at least {min_edges} needed")
        where = panel.translation
        if name not in broken:  # a sound outline: judge its centre
            poly = panel.polygon(spacing=OUTLINE_SPACING_CM)
            where = panel.to_world(0.5 * (poly.min(0) + poly.max(0)))[0]
        if not np.all(np.isfinite(where)) or np.any(where < box[:, 0]) or np.any(where > box[:, 1]):
            reasons.append(f"{name}: outside_body_box: placed at ({where[0]:.1f}, {where[1]:.1f}, "
                           f"{where[2]:.1f}) cm, outside the box {box.tolist()}")
    return not reasons, reasons


__all__ = ["MASK_EXTENT_CM", "MASK_SIZE", "BODY_BOX", "GarmentFeatures", "panel_masks", "panel_iou_matrix",
           "garment_features", "panel_cost_matrix", "garment_distance", "distance_matrix", "coverage", "mmd",
           "one_nna", "generation_metrics", "novelty", "total_variation", "family_by_nearest",
           "pattern_validity"]

"""Training data of the stitch model: the edges of a garment in 3D with their sew and pair labels.

One :class:`EdgeGarment` per garment: every edge sampled densely (``DENSE`` points, both ends
included) in world cm, its panel's normal and index, its length, and the labels: ``sew[e]`` (edge
e is in a stitch) and ``pairs`` (every stitched pair, both orders).

Two sources of edges, so the model meets at inference what it saw in training (paper §3.3):

* **true edges**: the edges of the GarmentCode pattern itself, labelled by its stitches;
* **round-trip edges**: the same garment's panels encoded by the VAE, decoded, meshed and split
  into edges at the detected endpoints (``python -m sewnb reconstruct``), in the original
  placement. Each decoded edge is located on the original panel: which original edge each of its
  points lies on, and where along it (:func:`sewnb.stitching.edges.nearest_original`). Two decoded
  edges are sewn when they lie on the two sides of an original stitch (each with at least ``COVER``
  of its points) and their stretches of the seam meet: the interval one covers, carried across the
  seam by the stitch's orientation, overlaps the other's by at least ``MEET`` of the shorter. An
  edge the decoder split in two then gives two edges sewn to the two halves of the partner (or to
  one unsplit partner), a lost corner one edge sewn to two partners: the one-to-many cases that
  flattening resolves at inference.

:class:`EdgeDataset` draws, per item and epoch, ``n_points`` sorted random arc samples of every edge
(the first and last point always kept: an edge's ends are where it meets its partner), moves
every panel by a random offset of ``jitter_cm`` (Gaussian, per axis: generated placements are not
exact), and moves the whole garment: scaled by ``1 + scale_jitter · u`` about the body's centre,
turned by ``yaw_deg · u`` about the vertical axis and shifted by ``shift_cm`` (Gaussian, per axis;
u uniform in [−1, 1]). A seam is where two edges meet, wherever the garment sits: real garments are
made for bodies of other sizes and sit higher or lower than the generated ones (GarmentCodeData's
edge centroids lie 14 cm lower on average). :func:`collate_edges` pads garments to the longest in
the batch with a mask.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from .edges import edge_set, nearest_original

DENSE = 33     # points per edge stored for training (arc fractions k / 32)
COVER = 0.3    # a decoded edge can carry a stitch of an original edge holding this share of its points
MEET = 0.3     # ... if its stretch of the seam overlaps the partner's by this share of the shorter


@dataclass
class EdgeGarment:
    """The edges of one garment (E rows) and their labels."""

    name: str
    points: np.ndarray   # (E, DENSE, 3) world cm, arc fractions linspace(0, 1, DENSE)
    normals: np.ndarray  # (E, 3)
    lengths: np.ndarray  # (E,)
    panel: np.ndarray    # (E,) panel position
    sew: np.ndarray      # (E,) 0/1
    pairs: np.ndarray    # (K, 2) stitched rows, both orders
    keys: list           # (panel name, edge index) of each row

    def __len__(self) -> int:
        return len(self.keys)


def _stretches(truth, pattern, cover: float) -> dict:
    """``{original edge: [(decoded edge, lo, hi), ...]}``: the decoded edges holding at least
    ``cover`` of their points on each original edge, and the arc interval of the original they span."""
    out: dict = {}
    for name, p in pattern.panels.items():
        if name not in truth.panels or p.n_edges == 0 or truth.panels[name].n_edges == 0:
            continue
        owner, frac = nearest_original(truth.panels[name], p)
        for a in range(p.n_edges):
            for b in np.unique(owner[a]):
                on = owner[a] == b
                if on.mean() >= cover:
                    out.setdefault((name, int(b)), []).append(((name, a), frac[a, on].min(), frac[a, on].max()))
    return out


def _meet(lo_a, hi_a, lo_b, hi_b, right_wrong: bool, meet: float) -> bool:
    """Whether two stretches of the two sides of one seam face each other (module docstring)."""
    if not right_wrong:  # default orientation: fraction f of side a meets 1 - f of side b
        lo_b, hi_b = 1.0 - hi_b, 1.0 - lo_b
    inter = min(hi_a, hi_b) - max(lo_a, lo_b)
    return inter >= meet * max(min(hi_a - lo_a, hi_b - lo_b), 1e-3)


def stitched_pairs(pattern, truth=None, cover: float = COVER, meet: float = MEET) -> set:
    """Stitched edge pairs ``{((panel, e), (panel, e)), ...}`` (both orders) of ``pattern``'s edges.

    ``truth`` None: the pattern's own stitches. Otherwise ``pattern`` holds decoded panels of
    ``truth`` (same panel names), labelled through the original stitches (module docstring)."""
    if truth is None:
        return {p for st in pattern.stitches for p in ((st.a, st.b), (st.b, st.a))}
    on = _stretches(truth, pattern, cover)
    out = set()
    for st in truth.stitches:
        for a, lo_a, hi_a in on.get(tuple(st.a), []):
            for b, lo_b, hi_b in on.get(tuple(st.b), []):
                if a != b and _meet(lo_a, hi_a, lo_b, hi_b, st.right_wrong, meet):
                    out |= {(a, b), (b, a)}
    return out


def edge_garment(pattern, truth=None, dense: int = DENSE) -> EdgeGarment:
    """The :class:`EdgeGarment` of ``pattern``, labelled by its own stitches (``truth`` None) or by
    ``truth``'s through the decoded edges' overlap (:func:`stitched_pairs`)."""
    es = edge_set(pattern, dense)
    row = es.index()
    pairs = np.array(sorted((row[a], row[b]) for a, b in stitched_pairs(pattern, truth) if a in row and b in row),
                     dtype=np.int64).reshape(-1, 2)
    sew = np.zeros(len(es), np.float32)
    sew[pairs[:, 0]] = 1.0
    return EdgeGarment(pattern.name, es.points.astype(np.float32), es.normals.astype(np.float32),
                       es.lengths.astype(np.float32), es.panel, sew, pairs, es.keys)


def sample_fractions(n: int, dense: int, rng=None) -> np.ndarray:
    """Indices ``(n,)`` into ``dense`` arc samples: both ends, and ``n - 2`` sorted random interior
    ones (``rng`` None: evenly spaced)."""
    if rng is None:
        return np.round(np.linspace(0, dense - 1, n)).astype(np.int64)
    inner = np.sort(rng.choice(np.arange(1, dense - 1), size=n - 2, replace=False))
    return np.concatenate([[0], inner, [dense - 1]])


BODY_CENTRE = np.array([0.0, 100.0, 0.0], np.float32)  # cm; the garment scales about this point


def garment_motion(rng, scale_jitter: float, yaw_deg: float, shift_cm: float):
    """A random ``(rotation (3, 3), scale, shift (3,))`` of a whole garment (module docstring)."""
    a = np.radians(yaw_deg) * rng.uniform(-1, 1)
    R = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]], np.float32)
    return R, np.float32(1.0 + scale_jitter * rng.uniform(-1, 1)), rng.normal(0, shift_cm, 3).astype(np.float32)


def model_inputs(g: EdgeGarment, n_points: int, rng=None, jitter_cm: float = 0.0, scale_jitter: float = 0.0,
                 yaw_deg: float = 0.0, shift_cm: float = 0.0) -> dict:
    """Tensors of one garment for :class:`sewnb.models.stitch.StitchModel` (no batch axis); with
    ``rng``, random point samples and the placement jitter of the module docstring."""
    dense = g.points.shape[1]
    idx = sample_fractions(n_points, dense, rng)
    pts, normals, scale = g.points[:, idx], g.normals, 1.0
    if rng is not None:
        if jitter_cm:
            shift = rng.normal(0.0, jitter_cm, size=(int(g.panel.max()) + 1, 3)).astype(np.float32)
            pts = pts + shift[g.panel][:, None]
        R, scale, t = garment_motion(rng, scale_jitter, yaw_deg, shift_cm)
        pts = (pts - BODY_CENTRE) @ R.T * scale + BODY_CENTRE + t
        normals = normals @ R.T
    E = len(g)
    pair = np.zeros((E, E), np.float32)
    pair[g.pairs[:, 0], g.pairs[:, 1]] = 1.0
    frac = torch.as_tensor(idx / (dense - 1), dtype=torch.float32).expand(E, -1)
    return {"points": torch.as_tensor(pts), "frac": frac,
            "normals": torch.as_tensor(normals), "lengths": torch.as_tensor(g.lengths * scale),
            "sew": torch.as_tensor(g.sew), "pair": torch.as_tensor(pair)}


def collate_edges(items: list[dict]) -> dict:
    """Pad garments to the largest edge count of the batch; adds ``mask`` (B, E)."""
    E = max(len(it["lengths"]) for it in items)
    B = len(items)
    n = items[0]["points"].shape[1]
    out = {"points": torch.zeros(B, E, n, 3), "frac": torch.zeros(B, E, n), "normals": torch.zeros(B, E, 3),
           "lengths": torch.ones(B, E), "sew": torch.zeros(B, E), "pair": torch.zeros(B, E, E),
           "mask": torch.zeros(B, E, dtype=torch.bool)}
    for b, it in enumerate(items):
        e = len(it["lengths"])
        for k in ("points", "frac", "normals", "lengths", "sew"):
            out[k][b, :e] = it[k]
        out["pair"][b, :e, :e] = it["pair"]
        out["mask"][b, :e] = True
    return out


class EdgeDataset(torch.utils.data.Dataset):
    """:class:`EdgeGarment` items with fresh random point samples and placement jitter per epoch
    (a pure function of ``seed``, the epoch and the item)."""

    def __init__(self, garments: list[EdgeGarment], n_points: int = 16, jitter_cm: float = 0.0, seed: int = 0,
                 augment: bool = True, scale_jitter: float = 0.0, yaw_deg: float = 0.0, shift_cm: float = 0.0):
        self.garments, self.n_points, self.jitter_cm = garments, n_points, jitter_cm
        self.motion = dict(scale_jitter=scale_jitter, yaw_deg=yaw_deg, shift_cm=shift_cm)
        self.seed, self.augment, self.epoch = seed, augment, 0

    def set_epoch(self, epoch: int) -> None:
        self.epoch = int(epoch)

    def __len__(self) -> int:
        return len(self.garments)

    def __getitem__(self, i: int) -> dict:
        rng = np.random.default_rng([self.seed, self.epoch, i]) if self.augment else None
        return model_inputs(self.garments[i], self.n_points, rng, self.jitter_cm, **self.motion)


def load_edge_garments(data_dir, split: str, roundtrip_dir=None, limit: int | None = None,
                       progress: bool = True) -> list[EdgeGarment]:
    """The garments of one split of a GCD-layout folder as :class:`EdgeGarment` items: true edges,
    and, when ``roundtrip_dir`` (a ``reconstruct`` output of the same folder) is given, the
    round-trip edges of every garment it holds too. ``data_dir`` may be a list of folders."""
    if isinstance(data_dir, (list, tuple)):
        return [g for d in data_dir for g in load_edge_garments(d, split, roundtrip_dir, limit, progress)]
    from tqdm.auto import tqdm

    from ..learn.data import GCDDataset
    from ..pattern import load_pattern
    from ..pattern.folders import specs_by_id

    ds = GCDDataset(data_dir, split=split)
    ids = ds.ids[:limit]
    decoded = specs_by_id(roundtrip_dir) if roundtrip_dir is not None else {}
    out = []
    for sid in tqdm(ids, desc=f"edges ({split})", unit="garment", disable=not progress):
        truth = ds.load(sid)
        out.append(edge_garment(truth))
        if sid in decoded:
            dec = load_pattern(decoded[sid])
            dec.name = f"{sid}@roundtrip"
            out.append(edge_garment(dec, truth))
    return out

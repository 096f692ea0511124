"""The geometric stitch baseline (paper §3.3): sew the edges that meet in the placed pattern.

:func:`predict_stitches` scores every allowed pair of edges of an :class:`~.edges.EdgeSet`, in both
orientations, keeps the pairs whose cost is at most a threshold and assigns them one to one. It
is the baseline a learned stitch model is compared with, and the stitching that sampling uses
until one exists.

**Why plain 3D proximity is not enough.** GarmentCode places the panels flat *around* the body
before the drape: front torso panels at z ≈ +30, back ones at z ≈ −25, sleeve halves 30 cm apart,
skirt halves 45 cm apart. The mean 3D distance of a true stitched pair is under 10 cm for only
37 % of the pairs of 100 generated garments (35 % of GarmentCodeData's 10,568), and 30–60 cm for
34 % (39 %): every front–back seam. For 55 % of the stitched edges (49 %) some non-partner edge is
nearer than the partner. Matching on 3D distance alone reaches F1 0.48 (0.45).
``benchmarks/bench_stitch_heuristic.py --histogram --ablation`` prints these histograms and scores.

**The cost of a pair** (edges ``a``, ``b``, the points of ``b`` reversed for GarmentCode's default
orientation, where the end of ``a`` meets the start of ``b``, or in travel order for
``right_wrong``; the better orientation is kept):

* *in-plane distance*: the mean distance of corresponding points once the gap between **layers**
  is taken out. Two panels whose planes are parallel (normals within ``parallel_deg``) are layers,
  and the component of the offset along their common normal is the gap; it is removed from the
  distance and charged separately at the weight ``w_gap`` (so a front–back side seam 55 cm apart
  costs ``0.15 · 55 ≈ 8``, and a same-layer partner 5 cm away still wins over the opposite layer).
  Panels that are not parallel (the gores of a circle skirt, a hood against a bodice) are compared
  by their full 3D distance. This is the placement-invariant cue: it does not care how far apart
  GarmentCode put the front and the back. It is not enough alone (F1 0.67 / 0.70): the openings
  of the two layers (hems, waists, necklines, armholes, sleeve caps, cuffs) coincide in the plane
  just as exactly as the side seams do, so for 43 % (38 %) of the stitched edges a non-partner is
  still nearer;
* *end gap* (``w_end``): the larger in-plane distance of the two pairs of matched endpoints, which
  rejects mirrored halves that meet at one end only (the two halves of a neckline or a hem);
* *length* (``w_length``): ``|log(L_a / L_b)|``, small but not zero for gathers;
* *body* (``w_body``): the closing segments between matched points of two layers must not pass
  through the body: sewing a front hem to a back hem, or a front neckline to a back one, would
  close an opening a leg or the neck goes through. The penetration depth (cm) of each segment is
  measured on the body's signed distance and weighted by the point's arc distance from the
  nearest end of the edge (0 at an end, 1 beyond ``body_ramp_cm``), since real side and
  underarm seams touch the body at their armpit or crotch end. The term is the largest weighted
  depth.

**Which pairs are allowed.** Edges of different panels always; edges of one panel only when they
are consecutive in its loop and meet at an angle under ``max_dart_deg`` at their shared vertex:
a dart. GarmentCode sews edges of one panel only for darts: all 1,624 same-panel stitches of
the 357 GarmentCodeData samples join consecutive edges, at 7.8°–16° (the generator's at up to 26°).

**Assignment.** The pairs form a general graph (any edge may be on either side of a stitch), which
a bipartite Hungarian assignment does not model. ``matching="optimal"`` (the default) takes the
maximum-weight matching of the pairs with cost at most ``threshold``, weight ``threshold − cost``
(``networkx``'s blossom algorithm; networkx comes with torch); ``matching="greedy"`` sews the
cheapest remaining pair whose edges are both still free, until the cost exceeds ``threshold``.
The optimal matching scores higher on every set measured (F1 0.796 against 0.787 on the 357
GarmentCodeData samples, 0.805 against 0.800 on ``generate --seed 7``, 0.851 against 0.846 on
``--seed 11``) in the same time (the body term dominates). Either way no edge ends up in two
stitches.

**Sew or not.** A pair is sewn when its cost is at most ``threshold`` = 20 (cm-like units: two
coincident edges of one layer cost 0, a plain front–back side seam about 11). The weights and
the threshold were chosen by a small random search (on the mean of the two F1s) over 100
generated garments (``sample_garment(default_rng([7, i]))``, the garments of ``generate --seed 7``)
and every third GarmentCodeData sample (119 of 357); neighbouring settings score within 0.02, and
threshold 15 / 25 trade recall for precision. Held out: F1 0.85 on ``generate --seed 11`` (100
garments) and 0.79 on the other 238 GarmentCodeData samples (0.81 on the 119 tuned on).

**Known failure modes**, what a learned model should fix: gathered seams between far-apart tiers
(a tier sewn to a skirt at half its length), armhole seams whose sleeve is placed 10–15 cm off
the bodice's armhole, the gores of a circle skirt (a gore's second neighbour can lie nearer than
its first), and openings the body barely reaches (a wide hem around the ankles) are missed or
sewn wrongly.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..pattern.model import Stitch
from .edges import EdgeSet, edge_set


@dataclass(frozen=True)
class HeuristicConfig:
    """Settings of :func:`predict_stitches` (costs in cm; see the module docstring).

    ``n_points`` samples per edge; ``layers`` / ``parallel_deg``: take the gap between parallel
    panels out of the distance, charged at ``w_gap`` per cm; ``w_end`` the end-gap weight;
    ``w_length`` the weight of ``|log L_a / L_b|``; ``w_body`` the weight of the body
    penetration (cm), measured for pairs whose gap exceeds ``body_min_gap_cm`` on
    ``segment_samples`` points per closing segment, ramped in over ``body_ramp_cm`` from each
    end; ``threshold`` the largest cost that is sewn; ``max_dart_deg`` the widest dart;
    ``use_body`` switches the body term off; ``matching`` is ``"optimal"`` or ``"greedy"``.
    """

    n_points: int = 16
    layers: bool = True
    parallel_deg: float = 10.0
    w_gap: float = 0.15
    w_end: float = 0.5
    w_length: float = 20.0
    w_body: float = 4.0
    body_ramp_cm: float = 4.0
    body_min_gap_cm: float = 3.0
    segment_samples: int = 16
    threshold: float = 20.0
    max_dart_deg: float = 40.0
    use_body: bool = True
    matching: str = "optimal"


DEFAULT = HeuristicConfig()


@dataclass
class PairCandidates:
    """Scored edge pairs of an :class:`EdgeSet`, cheapest first: rows ``i``, ``j`` (``i < j``),
    ``right_wrong``, total ``cost`` and each term of it (``terms[name]``, before weighting)."""

    i: np.ndarray
    j: np.ndarray
    right_wrong: np.ndarray
    cost: np.ndarray
    terms: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.i)


def allowed_pairs(es: EdgeSet, max_dart_deg: float = DEFAULT.max_dart_deg) -> np.ndarray:
    """``(E, E)`` bool, upper triangle: edges of different panels, or consecutive edges of one
    panel meeting at under ``max_dart_deg`` (a dart)."""
    E = len(es)
    upper = np.triu(np.ones((E, E), bool), 1)
    ok = upper & (es.panel[:, None] != es.panel[None, :])
    ii, jj = np.nonzero(upper & es.adjacent())
    if len(ii):
        P = es.points
        ends_i = np.stack([P[ii, 0], P[ii, -1]], 1)  # (k, 2, 3)
        ends_j = np.stack([P[jj, 0], P[jj, -1]], 1)
        d = np.linalg.norm(ends_i[:, :, None] - ends_j[:, None, :], axis=-1).reshape(len(ii), 4)
        m = d.argmin(1)
        si, sj = m // 2, m % 2  # which end of each edge is the shared vertex
        r = np.arange(len(ii))
        u = ends_i[r, 1 - si] - ends_i[r, si]
        v = ends_j[r, 1 - sj] - ends_j[r, sj]
        cos = np.einsum("kd,kd->k", u, v) / np.maximum(np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1), 1e-12)
        dart = np.degrees(np.arccos(np.clip(cos, -1, 1))) < max_dart_deg
        ok[ii[dart], jj[dart]] = True
    return ok


def geometric_terms(es: EdgeSet, cfg: HeuristicConfig = DEFAULT) -> dict:
    """The pair terms that need no body, ``(E, E, 2)`` each (last axis: default orientation,
    ``right_wrong``): ``inplane``, ``end``, ``gap`` (cm) and ``length`` (``|log L_a / L_b|``)."""
    P, N = es.points, es.normals
    parallel = (np.abs(N @ N.T) > np.cos(np.radians(cfg.parallel_deg))) & cfg.layers  # (E, E)
    out = {k: np.empty((len(es), len(es), 2)) for k in ("inplane", "end", "gap")}
    for o, B in enumerate((P[:, ::-1], P)):
        D = P[:, None] - B[None]  # (E, E, n, 3)
        g = np.einsum("ijkd,id->ijk", D, N) * parallel[..., None]
        inplane = np.sqrt(np.maximum(np.einsum("ijkd,ijkd->ijk", D, D) - g * g, 0.0))
        out["inplane"][..., o] = inplane.mean(-1)
        out["end"][..., o] = np.maximum(inplane[..., 0], inplane[..., -1])
        out["gap"][..., o] = np.abs(g).mean(-1)
    L = np.maximum(es.lengths, 1e-9)
    out["length"] = np.repeat(np.abs(np.log(L[:, None] / L[None, :]))[..., None], 2, axis=-1)
    return out


def body_term(es: EdgeSet, i, j, right_wrong, body, cfg: HeuristicConfig = DEFAULT) -> np.ndarray:
    """Largest end-weighted penetration depth (cm) into ``body`` (anything with ``sdf_numpy``) of
    the straight segments joining the matched points of each pair ``(i[k], j[k])`` in orientation
    ``right_wrong[k]``, sampled at ``cfg.segment_samples`` interior points each."""
    i, j = np.asarray(i, int), np.asarray(j, int)
    if len(i) == 0:
        return np.zeros(0)
    P = es.points
    n = es.n
    A = P[i]
    B = np.where(np.asarray(right_wrong, bool)[:, None, None], P[j], P[j][:, ::-1])
    T = np.linspace(0.0, 1.0, cfg.segment_samples + 2)[1:-1]
    out = np.empty(len(i))
    k = np.arange(n)
    arc = np.minimum(k, n - 1 - k) / (n - 1)  # arc fraction from the nearer end
    for c in range(0, len(i), 256):
        a, b = A[c:c + 256], B[c:c + 256]
        seg = a[:, None] + T[None, :, None, None] * (b - a)[:, None]  # (m, t, n, 3)
        sd = np.asarray(body.sdf_numpy(seg.reshape(-1, 3)), float).reshape(len(a), len(T), n).min(1)
        w = np.clip(arc[None] * es.lengths[i[c:c + 256], None] / max(cfg.body_ramp_cm, 1e-9), 0.0, 1.0)
        out[c:c + 256] = (np.maximum(-sd, 0.0) * w).max(1)
    return out


def score_pairs(es: EdgeSet, cfg: HeuristicConfig = DEFAULT, body=None) -> PairCandidates:
    """Every allowed pair with its better orientation and cost, cheapest first, keeping those at
    most ``cfg.threshold``. ``body`` is used when ``cfg.use_body`` (None skips the body term)."""
    t = geometric_terms(es, cfg)
    cost = t["inplane"] + cfg.w_end * t["end"] + cfg.w_gap * t["gap"] + cfg.w_length * t["length"]
    ok = allowed_pairs(es, cfg.max_dart_deg)
    cost = np.where(ok[..., None], cost, np.inf)
    ii, jj, oo = np.nonzero(cost <= cfg.threshold)  # the body term only adds: prune first
    terms = {k: v[ii, jj, oo] for k, v in t.items()}
    c = cost[ii, jj, oo]
    pen = np.zeros(len(ii))
    if cfg.use_body and body is not None:
        need = terms["gap"] > cfg.body_min_gap_cm
        pen[need] = body_term(es, ii[need], jj[need], oo[need].astype(bool), body, cfg)
        c = c + cfg.w_body * pen
    terms["body"] = pen
    # both orientations of a pair survive the pruning; keep the cheaper one
    order = np.lexsort((c, jj, ii))
    first = np.ones(len(order), bool)
    first[1:] = (ii[order][1:] != ii[order][:-1]) | (jj[order][1:] != jj[order][:-1])
    keep = order[first]
    keep = keep[c[keep] <= cfg.threshold]
    keep = keep[np.argsort(c[keep], kind="stable")]
    return PairCandidates(ii[keep], jj[keep], oo[keep].astype(bool), c[keep], {k: v[keep] for k, v in terms.items()})


def optimal_assign(cands: PairCandidates, threshold: float) -> np.ndarray:
    """Rows of ``cands`` forming a maximum-weight matching (weight ``threshold - cost``)."""
    import networkx as nx

    g = nx.Graph()
    for r, (a, b, c) in enumerate(zip(cands.i.tolist(), cands.j.tolist(), cands.cost.tolist())):
        g.add_edge(a, b, weight=threshold - c + 1e-6, row=r)
    rows = sorted(g[a][b]["row"] for a, b in nx.max_weight_matching(g))
    return np.array(rows, dtype=np.int64)


def greedy_assign(cands: PairCandidates) -> np.ndarray:
    """Rows of ``cands`` (already sorted by cost) chosen greedily so no edge is used twice."""
    used: set[int] = set()
    out = []
    for r, (a, b) in enumerate(zip(cands.i.tolist(), cands.j.tolist())):
        if a in used or b in used:
            continue
        used.update((a, b))
        out.append(r)
    return np.array(out, dtype=np.int64)


def default_body(pattern):
    """The body a pattern is sewn around: GarmentCode's ``mean_all`` (legs apart for pants, as
    :func:`sewnb.sim.body.drape_body` drapes them)."""
    from ..sim.body import drape_body

    return drape_body(list(pattern.panels))


def predict_stitches(pattern, config: HeuristicConfig | None = None, body=None, *, flatten: bool = False,
                     **overrides):
    """A copy of ``pattern`` whose stitches are predicted from the placed panels alone.

    ``config`` (or keyword ``overrides`` of :class:`HeuristicConfig`) sets the costs and the
    threshold; ``body`` (anything with ``sdf_numpy``, or a measurements dict / YAML path for
    :func:`sewnb.sim.body.load_body`) defaults to :func:`default_body`. With ``flatten``, each edge
    left free afterwards is also tried against several free edges of other panels that run along
    it end to end (:func:`sewnb.stitching.flatten.find_many_to_one`), and is split into one-to-one
    stitches with them; edge indices then change, so evaluate such a result with an edge map. The input's stitches are
    ignored and its panels are not modified. Call :func:`sewnb.setup` first: the body's
    smooth-union SDF produces denormals, about ten times slower unless they are flushed (§3).
    """
    cfg = replace(config or DEFAULT, **overrides)
    if cfg.use_body and body is None:
        body = default_body(pattern)
    elif cfg.use_body and not hasattr(body, "sdf_numpy"):
        from ..sim.body import load_body

        body = load_body(body)
    es = edge_set(pattern, cfg.n_points)
    cands = score_pairs(es, cfg, body if cfg.use_body else None)
    if cfg.matching == "optimal":
        rows = optimal_assign(cands, cfg.threshold)
    elif cfg.matching == "greedy":
        rows = greedy_assign(cands)
    else:
        from ..core.errors import ConfigError

        raise ConfigError(f"unknown matching {cfg.matching!r} (expected 'greedy' or 'optimal')")
    out = pattern.copy()
    out.stitches = [Stitch(es.keys[cands.i[r]], es.keys[cands.j[r]], bool(cands.right_wrong[r])) for r in rows]
    if flatten:
        from .flatten import find_many_to_one, flatten_match

        for _ in range(sum(p.n_edges for p in pattern.panels.values())):  # each match sews 3+ free edges
            found = find_many_to_one(out, n=cfg.n_points, threshold=cfg.threshold, w_gap=cfg.w_gap,
                                     parallel_deg=cfg.parallel_deg)
            if not found:
                break
            out, _ = flatten_match(out, *found[0])
    return out

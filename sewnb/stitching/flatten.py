"""Many-to-one matches made one-to-one by subdividing edges (GarmentCode's idea).

A GarmentCode stitch joins exactly one edge with one edge (docs/ARCHITECTURE.md §4). When one
edge meets two or more edges of other panels end to end (a waistband's lower edge over the tops
of two skirt panels), GarmentCode splits that edge at the length fractions of its partners and
sews each part to one partner. :func:`flatten_match` does this to a :class:`~sewnb.pattern.Pattern`;
:func:`find_many_to_one` finds such matches among the edges no stitch names (the geometric
baseline uses it with ``predict_stitches(..., flatten=True)``).

Splitting keeps the curve: a point at arc fraction ``f`` becomes a new vertex on the edge, and
every part is the exact piece of the original curve between two split points (a line stays a
line; a Bézier is cut by de Casteljau's construction at the curve parameter of that arc
fraction, so the parts keep the kind and their control points are re-expressed relatively; a
circular arc is cut at the angle of the fraction, its parts keep the radius and sweep and get
their own large-arc flag). No polyline approximation is involved.
"""
from __future__ import annotations

import numpy as np

from ..core.errors import PatternError
from ..pattern import geometry as G
from ..pattern.model import Edge, Stitch

_T_TABLE = np.linspace(0.0, 1.0, 1025)  # curve parameters of the arc-length table of a Bézier


def _bezier_t_at(edge: Edge, s, e, fractions: np.ndarray) -> np.ndarray:
    """Curve parameters of a Bézier edge at arc-length fractions (a dense arc-length table)."""
    pts = G.curve_points(edge.kind, edge.params_array(), s, e, _T_TABLE)
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    return np.interp(fractions * cum[-1], cum, _T_TABLE)


def _de_casteljau(ctrl: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """The control points of the two halves of a Bézier cut at parameter ``t``."""
    left, right, cur = [ctrl[0]], [ctrl[-1]], ctrl
    while len(cur) > 1:
        cur = (1 - t) * cur[:-1] + t * cur[1:]
        left.append(cur[0])
        right.append(cur[-1])
    return np.array(left), np.array(right[::-1])


def split_curve(edge: Edge, s, e, fractions) -> tuple[list[np.ndarray], list[tuple]]:
    """Cut one edge (endpoints ``s``, ``e``) at increasing arc-length fractions in (0, 1).

    Returns ``(new vertices, params of each part)``: ``len(fractions)`` points and
    ``len(fractions) + 1`` parameter tuples in GarmentCode's relative convention, in travel order.
    """
    f = np.asarray(fractions, dtype=float).ravel()
    if f.size == 0:
        return [], [edge.params]
    if np.any(f <= 0) or np.any(f >= 1) or np.any(np.diff(f) <= 0):
        raise PatternError(f"split fractions must increase strictly inside (0, 1), got {f.tolist()}")
    s, e = np.asarray(s, dtype=float), np.asarray(e, dtype=float)
    if edge.kind == "line":
        return [s + x * (e - s) for x in f], [()] * (len(f) + 1)
    if edge.kind == "circle":
        c, r, th1, dth = (np.asarray(v) for v in G.arc_center(edge.params_array(), s, e))
        cuts = np.concatenate([[0.0], f, [1.0]])
        verts = [c + r * np.array([np.cos(th1 + x * dth), np.sin(th1 + x * dth)]) for x in f]
        right = bool(edge.params[2])
        params = [(float(r), bool(abs((b - a) * dth) > np.pi), right) for a, b in zip(cuts[:-1], cuts[1:])]
        return verts, params
    ctrl = G.bezier_controls(edge.kind, edge.params_array(), s, e)
    ts = _bezier_t_at(edge, s, e, f)
    verts, params, rest, t0 = [], [], ctrl, 0.0
    for t in ts:
        left, rest = _de_casteljau(rest, (t - t0) / (1.0 - t0))  # cut what is left at its own parameter
        t0 = t
        verts.append(rest[0])
        params.append(tuple(map(tuple, G.abs_to_rel(left[1:-1], left[0], left[-1]))))
    params.append(tuple(map(tuple, G.abs_to_rel(rest[1:-1], rest[0], rest[-1]))))
    return verts, params


def split_edge(pattern, key, fractions):
    """A copy of ``pattern`` with edge ``key = (panel, index)`` cut at arc-length ``fractions``.

    The edge becomes ``len(fractions) + 1`` consecutive edges ``index, index + 1, ...`` of the
    same kind and label (new vertices are appended to the panel's vertex list); later edges of the
    panel move up by ``len(fractions)`` and the stitches that name them are renumbered. A stitch
    that names the cut edge itself is removed (its partner no longer matches one edge). Returns
    ``(pattern, [keys of the parts in travel order])``.
    """
    name, i = key[0], int(key[1])
    out = pattern.copy()
    if name not in out.panels or not 0 <= i < out.panels[name].n_edges:
        raise PatternError(f"no edge {i} to split", panel=name, edge=i)
    panel = out.panels[name]
    edge = panel.edges[i]
    verts, params = split_curve(edge, *panel.edge_ends(i), fractions)
    k = len(verts)
    if k == 0:
        return out, [(name, i)]
    first = len(panel.vertices)
    panel.vertices = np.vstack([panel.vertices, np.array(verts)])
    ids = [edge.start] + list(range(first, first + k)) + [edge.end]
    parts = [Edge(a, b, edge.kind, p, edge.label) for a, b, p in zip(ids[:-1], ids[1:], params)]
    panel.edges[i:i + 1] = parts

    def renum(side):
        return (side[0], side[1] + k) if side[0] == name and side[1] > i else side

    out.stitches = [Stitch(renum(st.a), renum(st.b), st.right_wrong) for st in out.stitches
                    if (name, i) not in st.sides]
    return out, [(name, i + j) for j in range(k + 1)]


def _chord(pattern, key) -> tuple[np.ndarray, np.ndarray]:
    p = pattern.panels[key[0]]
    ends = p.to_world(np.stack(p.edge_ends(key[1])))
    return ends[0], ends[1]


def _midpoint(pattern, key) -> np.ndarray:
    p = pattern.panels[key[0]]
    return p.to_world(p.edge_at_fractions(key[1], [0.5]))[0]


def flatten_match(pattern, key, partners, right_wrong=None):
    """Sew edge ``key`` to several ``partners`` one to one by cutting it at their length fractions.

    ``partners`` are ``(panel, edge)`` keys that together run along ``key`` end to end, in any
    order: they are ordered by where their 3D midpoints project onto the chord of ``key`` (from
    its start), and ``key`` is cut at the cumulative fractions of their arc lengths, so a part is
    as long, relative to the whole edge, as its partner is relative to the partners' sum. Part
    ``j`` is then sewn to partner ``j``; ``right_wrong`` is, per pair, whether the two edges run the
    same way in 3D (their world chords have a positive dot product; GarmentCode's default pairing
    joins edges that run opposite ways, §4) unless given (one bool for all pairs). Stitches that
    named ``key`` or a partner before are replaced. Returns ``(pattern, new stitches)``.
    """
    partners = [(str(n), int(e)) for n, e in partners]
    if not partners:
        raise PatternError("a many-to-one match needs at least one partner", panel=key[0], edge=key[1])
    s, e = _chord(pattern, key)
    d = e - s
    order = sorted(partners, key=lambda q: float((_midpoint(pattern, q) - s) @ d))
    lengths = np.array([pattern.panels[n].edge_length(i) for n, i in order])
    cum = np.cumsum(lengths)[:-1] / lengths.sum()
    out, parts = split_edge(pattern, key, cum)
    # the partners' own indices may have moved when they sit on the cut panel
    shift = len(parts) - 1
    order = [(n, i + shift) if n == key[0] and i > key[1] else (n, i) for n, i in order]
    taken = set(order)
    out.stitches = [st for st in out.stitches if not (set(st.sides) & taken)]
    new = []
    for part, q in zip(parts, order):
        if right_wrong is None:
            ps, pe = _chord(out, part)
            qs, qe = _chord(out, q)
            rw = bool((pe - ps) @ (qe - qs) > 0)
        else:
            rw = bool(right_wrong)
        new.append(Stitch(part, q, rw))
    out.stitches += new
    return out, new


def _layer_distance(p, q, n_p, n_q, parallel_deg):
    """Distances ``(len(p), len(q))`` between world points of two panels, with the offset along
    their common normal removed when the panels are parallel (layers), and that offset ``(.., ..)``."""
    d = p[:, None] - q[None]
    full = np.linalg.norm(d, axis=-1)
    if abs(float(n_p @ n_q)) > np.cos(np.radians(parallel_deg)):
        g = np.abs(d @ n_p)
        return np.sqrt(np.maximum(full ** 2 - g ** 2, 0.0)), g
    return full, np.zeros_like(full)


def find_many_to_one(pattern, n: int = 16, threshold: float = 20.0, w_gap: float = 0.15,
                     parallel_deg: float = 10.0, max_partners: int = 4, length_tol: float = 0.1) -> list:
    """Free edges that several free edges of other panels run along end to end.

    For every edge that no stitch names (longest first), the free edges of other panels that lie
    along it are its candidates: the mean distance from their points to the edge (with the layer
    gap taken out as in :mod:`sewnb.stitching.heuristic` and charged at ``w_gap``) is at most
    ``threshold / 2``. The candidates, nearest first, are taken while their summed length stays
    within ``1 + length_tol`` of the edge's; a match needs at least two of them, a summed length
    within ``length_tol`` of the edge's, and the edge's own points must lie along their union
    (mean distance, plus the gap charge, at most ``threshold / 2``). Matches use no edge twice.
    Returns ``[(edge key, [partner keys]), ...]``, best (cheapest) first.
    """
    sewn = {side for st in pattern.stitches for side in st.sides}
    f = np.linspace(0.0, 1.0, max(int(n), 2))
    free = []
    for name, p in pattern.panels.items():
        normal = p.rotation_matrix()[:, 2]
        lengths = p.edge_lengths()
        for i in range(p.n_edges):
            if (name, i) not in sewn:
                free.append(((name, i), p.to_world(p.edge_at_fractions(i, f)), float(lengths[i]), normal))
    free.sort(key=lambda x: -x[2])
    used: set = set()
    found = []
    for key, pts, length, normal in free:
        if key in used:
            continue
        near = []
        for k2, q, l2, n2 in free:
            if k2[0] == key[0] or k2 in used or l2 >= length:
                continue
            dist, gap = _layer_distance(q, pts, n2, normal, parallel_deg)
            j = dist.argmin(1)
            cost = float(dist[np.arange(len(q)), j].mean() + w_gap * gap[np.arange(len(q)), j].mean())
            if cost <= threshold / 2:
                near.append((cost, k2, q, l2, n2))
        near.sort(key=lambda x: x[0])
        chosen, total = [], 0.0
        for c in near:
            if total + c[3] <= length * (1 + length_tol) and len(chosen) < max_partners:
                chosen.append(c)
                total += c[3]
        if len(chosen) < 2 or abs(total / length - 1) > length_tol:
            continue
        back = []
        for _, _, q, _, n2 in chosen:
            dist, gap = _layer_distance(pts, q, normal, n2, parallel_deg)
            back.append(dist + w_gap * gap)
        back_cost = float(np.concatenate(back, axis=1).min(1).mean())
        if back_cost > threshold / 2:
            continue
        cost = back_cost + float(np.mean([c[0] for c in chosen]))
        found.append((cost, key, [c[1] for c in chosen]))
        used.add(key)
        used.update(c[1] for c in chosen)
    found.sort(key=lambda x: x[0])
    return [(key, partners) for _, key, partners in found]

"""Panel construction for the generator: a :class:`Piece` drawn edge by edge, mirrored copies
and a :class:`Garment` that collects pieces and named stitches into a :class:`Pattern`.

Relative curvature (docs/ARCHITECTURE.md §4) is invariant under rotation, translation and uniform scale,
so an edge copied onto another panel with the same chord length has exactly the same curve
and length — that is how sleeve caps, collars and hoods match the necklines and armholes they
are sewn to. A mirror (x → −x) flips ``v`` (and a circle's ``right``); reversing the travel
direction is :meth:`Edge.reversed`.
"""
from __future__ import annotations

import numpy as np

from ..core.errors import PatternError
from ..pattern import Edge, Panel, Pattern, Stitch
from ..pattern import geometry as G


def mirror_params(kind: str, params: tuple) -> tuple:
    """Curvature params of an edge reflected in x (same travel direction)."""
    if kind in ("quadratic", "cubic"):
        return tuple((u, -v) for u, v in params)
    if kind == "circle":
        r, large, right = params
        return (r, large, not right)
    return params


def reverse_params(kind: str, params: tuple) -> tuple:
    """Curvature params of the same curve travelled backwards."""
    return Edge(0, 1, kind, params).reversed().params


def arc(center, radius: float, a0: float, a1: float):
    """Circle arc from angle ``a0`` to ``a1`` (radians) → ``(start, end, params)``.

    Counter-clockwise travel around the centre (``a1 > a0``) is GarmentCode's ``right = 1``.
    """
    c = np.asarray(center, dtype=float)
    s = c + radius * np.array([np.cos(a0), np.sin(a0)])
    e = c + radius * np.array([np.cos(a1), np.sin(a1)])
    return s, e, (float(radius), bool(abs(a1 - a0) > np.pi), bool(a1 > a0))


def split_curve(s, e, kind: str, params: tuple, t: float) -> tuple:
    """Split an edge at curve parameter ``t`` → ``(m, params_first, params_second)``; the two
    parts trace exactly the original curve (de Casteljau for Béziers, the angle for arcs)."""
    s, e = np.asarray(s, dtype=float), np.asarray(e, dtype=float)
    if kind == "line":
        return s + t * (e - s), (), ()
    if kind == "circle":
        _, _, _, dth = G.arc_center(np.array([params[0], float(params[1]), float(params[2])]), s, e)
        m = G.curve_points(kind, np.array([params[0], float(params[1]), float(params[2])]), s, e, [t])[0]
        r, right = float(params[0]), bool(params[2])
        return m, (r, bool(abs(dth) * t > np.pi), right), (r, bool(abs(dth) * (1 - t) > np.pi), right)
    ctrl = G.bezier_controls(kind, np.asarray(params, dtype=float), s, e)
    left, right = [ctrl[0]], [ctrl[-1]]
    pts = ctrl
    while len(pts) > 1:
        pts = (1 - t) * pts[:-1] + t * pts[1:]
        left.append(pts[0])
        right.append(pts[-1])
    m = pts[0]
    first = G.abs_to_rel(np.array(left[1:-1]), s, m)
    second = G.abs_to_rel(np.array(right[::-1][1:-1]), m, e)
    return m, tuple(map(tuple, first)), tuple(map(tuple, second))


def rigid_map(a0, a1, b0, b1):
    """The rotation + translation taking ``a0 → b0`` and the direction of ``a1 − a0`` onto
    ``b1 − b0`` (both chords the same length), as a function of points."""
    a0, a1, b0, b1 = (np.asarray(v, dtype=float) for v in (a0, a1, b0, b1))
    da, db = a1 - a0, b1 - b0
    ang = np.arctan2(db[1], db[0]) - np.arctan2(da[1], da[0])
    rot = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
    return lambda p: b0 + rot @ (np.asarray(p, dtype=float) - a0)


class Piece:
    """A panel under construction: a start point, then :meth:`to` for each edge, then :meth:`close`.

    Edges carry a ``key`` (the generator's name for them, e.g. ``"side"``) used by stitches; the
    GarmentCode ``label`` is written to JSON.
    """

    def __init__(self, name: str, start, label: str | None = "body", translation=(0, 0, 0), rotation=(0, 0, 0)):
        self.name = name
        self.label = label
        self.points = [np.asarray(start, dtype=float)]
        self.edges: list[dict] = []
        self.translation = np.asarray(translation, dtype=float)
        self.rotation = np.asarray(rotation, dtype=float)
        self.closed = False

    def to(self, point, kind: str = "line", params: tuple = (), key: str | None = None, label: str | None = None):
        self.points.append(np.asarray(point, dtype=float))
        self.edges.append({"kind": kind, "params": tuple(params), "key": key, "label": label})
        return self

    def close(self, kind: str = "line", params: tuple = (), key: str | None = None, label: str | None = None):
        self.edges.append({"kind": kind, "params": tuple(params), "key": key, "label": label})
        self.closed = True
        return self

    @property
    def last(self) -> np.ndarray:
        return self.points[-1]

    def keys(self) -> list:
        return [e["key"] for e in self.edges]

    def index(self, key: str) -> int:
        ks = self.keys()
        if key not in ks:
            raise PatternError(f"generator bug: no edge keyed {key!r} (has {ks})", panel=self.name)
        return ks.index(key)

    def chord(self, key: str) -> float:
        i = self.index(key)
        return float(np.linalg.norm(self.points[(i + 1) % len(self.points)] - self.points[i]))

    def edge(self, key: str) -> tuple:
        """``(start, end, kind, params)`` of the keyed edge in this piece's frame."""
        i = self.index(key)
        e = self.edges[i]
        return self.points[i], self.points[(i + 1) % len(self.points)], e["kind"], e["params"]

    def reversed(self) -> Piece:
        """The same outline travelled the other way (CCW ↔ CW), keys kept."""
        n = len(self.points)
        out = Piece(self.name, self.points[0], self.label, self.translation, self.rotation)
        out.points = [self.points[(-j) % n] for j in range(n)]
        for j in range(n):
            e = self.edges[(-j - 1) % n]
            out.edges.append({**e, "params": reverse_params(e["kind"], e["params"])})
        out.closed = True
        return out

    def mirrored(self, name: str) -> Piece:
        """Mirror image in the world's YZ plane (left ↔ right), loop reversed so the outward
        normal stays outward; placement mirrored (T.x → −T.x, Ry, Rz negated)."""
        m = Piece(name, self.points[0] * [-1, 1], self.label,
                  self.translation * [-1, 1, 1], self.rotation * [1, -1, -1])
        m.points = [p * [-1, 1] for p in self.points]
        m.edges = [{**e, "params": mirror_params(e["kind"], e["params"]), "label": mirror_label(e["label"])}
                   for e in self.edges]
        m.closed = True
        return m.reversed()

    def to_panel(self) -> Panel:
        """A :class:`Panel` with vertex 0 at the local origin (translation adjusted)."""
        if not self.closed:
            raise PatternError("generator bug: piece not closed", panel=self.name)
        n = len(self.points)
        v = np.array(self.points)
        v0 = v[0].copy()
        v = v - v0
        edges = [Edge(i, (i + 1) % n, e["kind"], e["params"], e["label"]) for i, e in enumerate(self.edges)]
        panel = Panel(self.name, v, edges, self.translation, self.rotation, self.label)
        panel.translation = self.translation + panel.rotation_matrix()[:, :2] @ v0
        return panel


class Garment:
    """Pieces plus stitches by edge key; :meth:`to_pattern` resolves keys to edge indices."""

    def __init__(self, name: str):
        self.name = name
        self.pieces: dict[str, Piece] = {}
        self.stitches: list[tuple] = []  # ((piece, key), (piece, key), ratio, right_wrong)

    def add(self, *pieces: Piece) -> Garment:
        for p in pieces:
            if p.name in self.pieces:
                raise PatternError("generator bug: duplicate panel", panel=p.name)
            self.pieces[p.name] = p
        return self

    def sew(self, a: str, ka: str, b: str, kb: str, ratio: float = 1.0, right_wrong: bool = False):
        """Sew edge ``ka`` of ``a`` to ``kb`` of ``b``; ``ratio`` = intended length(a)/length(b)."""
        self.stitches.append(((a, ka), (b, kb), float(ratio), bool(right_wrong)))
        return self

    def sew_mirrored(self, a: str, ka: str, b: str, kb: str, ratio: float = 1.0):
        """Sew on the left (``left_``/``_l`` names) and on the mirrored right side."""
        self.sew(a, ka, b, kb, ratio)
        self.sew(right_name(a), ka, right_name(b), kb, ratio)

    def merge(self, other: Garment) -> Garment:
        self.add(*other.pieces.values())
        self.stitches += other.stitches
        return self

    def to_pattern(self, meta: dict | None = None) -> Pattern:
        panels = {name: p.to_panel() for name, p in self.pieces.items()}
        stitches, ratios = [], []
        for (a, ka), (b, kb), ratio, rw in self.stitches:
            stitches.append(Stitch((a, self.pieces[a].index(ka)), (b, self.pieces[b].index(kb)), rw))
            ratios.append(ratio)
        meta = dict(meta or {})
        meta.setdefault("extra", {}).setdefault("sewnb", {})["stitch_ratios"] = ratios
        return Pattern(self.name, panels, stitches, meta)


def right_name(name: str) -> str:
    """GarmentCode's right-side name of a left-side panel (``left_x``→``right_x``, ``_l``→``_r``)."""
    for a, b in (("left_", "right_"), ("_left_", "_right_"), ("_l_", "_r_")):
        if a in name:
            return name.replace(a, b, 1)
    if name.endswith("_l"):
        return name[:-2] + "_r"
    raise PatternError(f"generator bug: {name!r} has no left/right in its name", panel=name)


def mirror_label(label):
    """``left_armhole`` ↔ ``right_armhole`` (other labels unchanged)."""
    if label and label.startswith("left_"):
        return "right_" + label[5:]
    if label and label.startswith("right_"):
        return "left_" + label[6:]
    return label


def add_mirrored(g: Garment, *pieces: Piece) -> list[Piece]:
    """Add left pieces and their mirrored right twins."""
    out = []
    for p in pieces:
        r = p.mirrored(right_name(p.name))
        g.add(p, r)
        out += [p, r]
    return out

"""The sewing-pattern data model: :class:`Edge`, :class:`Panel`, :class:`Stitch`, :class:`Pattern`.

GarmentCode semantics (docs/ARCHITECTURE.md §3–4): cm; a panel is a closed directed loop of edges in its
own 2D frame (X right, Y up), placed in the world by ``R · [x, y, 0] + T`` with
``R = Rz·Ry·Rx`` from Euler degrees. The loop direction encodes the outward normal (front
panels CCW, back panels CW). A stitch pairs two edges; by default the end of side 0 meets the
start of side 1, ``right_wrong`` joins start with start.
"""
from __future__ import annotations

import copy as _copy
from dataclasses import dataclass, field

import numpy as np

from . import geometry as G
from .geometry import MAX_POINTS_PER_EDGE
from .validate import raise_first, validate_pattern


@dataclass
class Edge:
    """One edge of a panel loop: vertex indices, curve kind and *relative* curvature params."""

    start: int
    end: int
    kind: str = "line"
    params: tuple = ()
    label: str | None = None

    def reversed(self) -> Edge:
        """The same curve travelled from ``end`` to ``start`` (params re-expressed)."""
        if self.kind in ("quadratic", "cubic"):
            params = tuple((1.0 - u, -v) for u, v in reversed(self.params))
        elif self.kind == "circle":
            r, large, right = self.params
            params = (r, large, not right)
        else:
            params = self.params
        return Edge(self.end, self.start, self.kind, params, self.label)

    def params_array(self) -> np.ndarray:
        """Params as the array :mod:`geometry` takes: ``(k, 2)`` Béziers, ``(3,)`` circle."""
        if self.kind == "circle":
            r, large, right = self.params
            return np.array([r, float(bool(large)), float(bool(right))])
        if self.kind == "line":
            return np.zeros((0, 2))
        return np.asarray(self.params, dtype=float).reshape(-1, 2)


class Panel:
    """A 2D panel: vertices ``(n, 2)`` cm, a loop of :class:`Edge`, and its 3D placement."""

    def __init__(self, name: str, vertices, edges: list[Edge], translation=None, rotation=None,
                 label: str | None = None):
        self.name = name
        self.vertices = np.asarray(vertices, dtype=float).reshape(-1, 2)
        self.edges = list(edges)
        self.translation = np.zeros(3) if translation is None else np.asarray(translation, dtype=float).reshape(3)
        self.rotation = np.zeros(3) if rotation is None else np.asarray(rotation, dtype=float).reshape(3)
        self.label = label

    def __repr__(self) -> str:
        return f"Panel({self.name!r}, {self.n_edges} edges, label={self.label!r})"

    # ---------------------------------------------------------------- topology
    @property
    def n_edges(self) -> int:
        return len(self.edges)

    @property
    def edge_loop(self) -> list[tuple[int, int]]:
        return [(e.start, e.end) for e in self.edges]

    def endpoints(self) -> np.ndarray:
        """Edge start vertices in loop order ``(k, 2)`` (the panel's corners)."""
        return self.vertices[[e.start for e in self.edges]]

    def turning_angles(self) -> np.ndarray:
        """Turning angle (degrees, 0-180) of the outline at each edge's start vertex, in loop order:
        the angle between the previous edge's tangent at its end and this edge's at its start.
        Near 0, the outline runs straight or smoothly through the vertex (a collinear split, a
        tangent-continuous curve), so boundary *positions* alone do not show it. A zero-length
        tangent gives ``nan``."""
        if not self.edges:
            return np.zeros(0)
        t = np.array([0.0, 1e-4, 1.0 - 1e-4, 1.0])
        p = np.stack([self.edge_points(i, t) for i in range(self.n_edges)])  # (n, 4, 2)
        t_in, t_out = np.roll(p[:, 3] - p[:, 2], 1, axis=0), p[:, 1] - p[:, 0]  # previous edge's end, this start
        norm = np.linalg.norm(t_in, axis=1) * np.linalg.norm(t_out, axis=1)
        cos = np.einsum("ij,ij->i", t_in, t_out) / np.where(norm > 0, norm, np.nan)
        return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))

    def edge_ends(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        e = self.edges[i]
        return self.vertices[e.start], self.vertices[e.end]

    # ---------------------------------------------------------------- geometry
    def edge_groups(self) -> list[tuple]:
        """Edges batched by kind: ``[(kind, edge ids (k,), params, starts (k, 2), ends (k, 2))]``."""
        out = []
        for kind in G.KINDS:
            ids = [i for i, e in enumerate(self.edges) if e.kind == kind]
            if not ids:
                continue
            params = np.stack([self.edges[i].params_array() for i in ids])
            out.append((kind, np.array(ids), params, self.vertices[[self.edges[i].start for i in ids]],
                        self.vertices[[self.edges[i].end for i in ids]]))
        return out

    def edge_points(self, i: int, t) -> np.ndarray:
        """Points at curve parameter ``t`` in [0, 1] of edge ``i`` → ``(len(t), 2)``."""
        s, e = self.edge_ends(i)
        return G.curve_points(self.edges[i].kind, self.edges[i].params_array(), s, e, t)

    def edge_length(self, i: int) -> float:
        """Arc length of edge ``i`` in cm."""
        s, e = self.edge_ends(i)
        return float(G.curve_length(self.edges[i].kind, self.edges[i].params_array(), s, e))

    def edge_lengths(self) -> np.ndarray:
        """Arc lengths of all edges ``(n_edges,)`` (batched by kind)."""
        out = np.zeros(self.n_edges)
        for kind, ids, params, s, e in self.edge_groups():
            out[ids] = G.curve_length(kind, params, s, e)
        return out

    def points_at(self, edge_index, fractions) -> np.ndarray:
        """Points at arc-length ``fractions`` (N,) along edges ``edge_index`` (N,) → ``(N, 2)``."""
        edge_index = np.asarray(edge_index, dtype=np.int64).ravel()
        fractions = np.broadcast_to(np.asarray(fractions, dtype=float).ravel(), edge_index.shape)
        out = np.empty((len(edge_index), 2))
        for kind, ids, params, s, e in self.edge_groups():
            local = np.full(self.n_edges, -1)
            local[ids] = np.arange(len(ids))
            m = local[edge_index] >= 0
            if m.any():
                out[m] = G.arclength_points(kind, params, s, e, local[edge_index[m]], fractions[m])
        return out

    def edge_at_fractions(self, i: int, fractions) -> np.ndarray:
        """Points at arc-length fractions in [0, 1] of edge ``i``."""
        f = np.asarray(fractions, dtype=float).ravel()
        return self.points_at(np.full(len(f), i), f)

    def _per_edge_counts(self, n=None, spacing=None, split_lines=True) -> np.ndarray:
        if n is not None:
            counts = np.full(self.n_edges, max(int(n), 2))
        else:
            spacing = 1.0 if spacing is None else spacing
            per_cm = np.nan_to_num(self.edge_lengths() / spacing, nan=0.0, posinf=0.0)
            counts = np.clip(np.ceil(per_cm).astype(np.int64) + 1, 2, MAX_POINTS_PER_EDGE)
        if not split_lines:
            counts[[e.kind == "line" for e in self.edges]] = 2
        return counts

    def edge_sample(self, i: int, n: int | None = None, spacing: float | None = None) -> np.ndarray:
        """``n`` points uniform in arc length (or one per ``spacing`` cm), both endpoints included."""
        if n is None:
            per_cm = np.nan_to_num(self.edge_length(i) / (1.0 if spacing is None else spacing), nan=0.0, posinf=0.0)
            n = min(int(np.ceil(per_cm)) + 1, MAX_POINTS_PER_EDGE)
        return self.edge_at_fractions(i, np.linspace(0.0, 1.0, max(int(n), 2)))

    def polygon(self, spacing: float = 1.0, n_per_edge: int | None = None, *, split_lines: bool = True) -> np.ndarray:
        """Closed boundary loop ``(m, 2)`` in loop order, last point not repeated.

        Each edge contributes ``n_per_edge - 1`` points, or about one per ``spacing`` cm;
        ``split_lines=False`` keeps straight edges as single segments (curves only are sampled).
        """
        if not self.edges:
            return np.zeros((0, 2))
        counts = self._per_edge_counts(n_per_edge, spacing, split_lines) - 1  # drop each edge's end point
        idx = np.repeat(np.arange(self.n_edges), counts)
        first = np.repeat(np.cumsum(counts) - counts, counts)
        frac = (np.arange(len(idx)) - first) / counts[idx]
        return self.points_at(idx, frac)

    def boundary_sample(self, n: int, rng=None) -> tuple[np.ndarray, np.ndarray]:
        """``n`` points uniform in arc length over the whole loop, in loop order.

        With ``rng`` (a ``numpy.random.Generator`` or seed) the arc positions are random,
        otherwise evenly spaced from the first vertex. Returns ``(points (n, 2), edge_index (n,))``.
        """
        lengths = self.edge_lengths()
        cum = np.concatenate([[0.0], np.cumsum(lengths)])
        total = cum[-1]
        if rng is None:
            pos = np.arange(n) * (total / n)
        else:
            pos = np.sort(np.random.default_rng(rng).uniform(0.0, total, n))
        idx = np.clip(np.searchsorted(cum, pos, side="right") - 1, 0, self.n_edges - 1)
        frac = (pos - cum[idx]) / np.where(lengths[idx] > 0, lengths[idx], 1.0)
        return self.points_at(idx, frac), idx

    def signed_area(self) -> float:
        """Signed enclosed area (Green's theorem on the exact curves); > 0 for a CCW loop."""
        return 0.5 * float(sum(np.sum(G.curve_area_term(kind, params, s, e))
                               for kind, _, params, s, e in self.edge_groups()))

    def area(self) -> float:
        return abs(self.signed_area())

    @property
    def is_ccw(self) -> bool:
        return self.signed_area() > 0

    def bbox(self) -> tuple[float, float, float, float]:
        p = self.polygon(spacing=0.5, split_lines=False)
        return (float(p[:, 0].min()), float(p[:, 1].min()), float(p[:, 0].max()), float(p[:, 1].max()))

    def self_intersects(self, spacing: float = 0.5) -> bool:
        """True if the boundary crosses or touches itself (shapely ``LinearRing.is_simple``)."""
        from shapely.geometry import LinearRing

        p = self.polygon(spacing=spacing, split_lines=False)
        if len(p) < 3:
            return True
        return not LinearRing(p).is_simple

    def crossing_edges(self, spacing: float = 0.5) -> list[int]:
        """Edges whose curve meets another edge away from their shared corners (or meets itself),
        most meetings first; empty for an outline that does not cross itself (shapely, each edge
        sampled every ``spacing`` cm)."""
        from shapely.geometry import LineString, Point

        n = self.n_edges
        lines = [LineString(self.edge_sample(i, spacing=spacing)) for i in range(n)]
        hits = np.zeros(n, int)
        for i in range(n):
            if not lines[i].is_simple:
                hits[i] += 1
            for j in range(i + 1, n):
                meet = lines[i].intersection(lines[j])
                if meet.is_empty:
                    continue
                shared = [self.vertices[self.edges[i].end]] if j == i + 1 else []
                if i == 0 and j == n - 1:
                    shared.append(self.vertices[self.edges[0].start])
                rest = meet
                for c in shared:
                    rest = rest.difference(Point(c).buffer(1e-6))
                if not rest.is_empty:
                    hits[i] += 1
                    hits[j] += 1
        return [int(i) for i in np.argsort(-hits, kind="stable") if hits[i] > 0]

    # ---------------------------------------------------------------- placement
    def rotation_matrix(self) -> np.ndarray:
        """``R = Rz · Ry · Rx`` from the Euler degrees (GarmentCode's reader/simulator)."""
        return G.euler_xyz_matrix(self.rotation)

    def quaternion(self) -> np.ndarray:
        """Unit quaternion ``(w, x, y, z)`` of the rotation, ``w >= 0``."""
        return G.matrix_to_quaternion(self.rotation_matrix())

    def to_world(self, points2d) -> np.ndarray:
        """``R · [x, y, 0] + T`` for points ``(m, 2)`` → ``(m, 3)``."""
        p = np.asarray(points2d, dtype=float).reshape(-1, 2)
        return p @ self.rotation_matrix()[:, :2].T + self.translation

    def copy(self) -> Panel:
        return Panel(self.name, self.vertices.copy(), [_copy.copy(e) for e in self.edges],
                     self.translation.copy(), self.rotation.copy(), self.label)


@dataclass
class Stitch:
    """Two sewn edges ``(panel name, edge index)``; ``right_wrong`` joins start with start."""

    a: tuple
    b: tuple
    right_wrong: bool = False

    def __post_init__(self):
        self.a = (str(self.a[0]), int(self.a[1]))
        self.b = (str(self.b[0]), int(self.b[1]))
        self.right_wrong = bool(self.right_wrong)

    @property
    def sides(self) -> tuple[tuple, tuple]:
        return self.a, self.b


@dataclass
class Pattern:
    """Panels (insertion order = ``panel_order``), stitches and the metadata read with them."""

    name: str
    panels: dict = field(default_factory=dict)
    stitches: list = field(default_factory=list)
    meta: dict = field(default_factory=dict)

    def __repr__(self) -> str:
        return f"Pattern({self.name!r}, {self.n_panels} panels, {len(self.stitches)} stitches)"

    @property
    def panel_order(self) -> list[str]:
        return list(self.panels)

    @property
    def n_panels(self) -> int:
        return len(self.panels)

    def copy(self) -> Pattern:
        return Pattern(self.name, {k: p.copy() for k, p in self.panels.items()},
                       [Stitch(s.a, s.b, s.right_wrong) for s in self.stitches], _copy.deepcopy(self.meta))

    def stitch_points(self, n: int = 5) -> np.ndarray:
        """World points sewn together: ``(n_stitches, n, 2, 3)`` at arc fractions of each side.

        Side 0 is taken at fractions ``f``; side 1 at ``1 - f`` (default) or ``f`` (right_wrong).
        """
        f = np.linspace(0.0, 1.0, n)
        out = np.empty((len(self.stitches), n, 2, 3))
        for k, st in enumerate(self.stitches):
            for side, (name, ei) in enumerate(st.sides):
                frac = f if side == 0 or st.right_wrong else 1.0 - f
                panel = self.panels[name]
                out[k, :, side] = panel.to_world(panel.edge_at_fractions(ei, frac))
        return out

    def validate(self, file=None) -> list:
        """All geometric/topological/stitch problems (see :mod:`sewnb.pattern.validate`)."""
        return validate_pattern(self, file=file)

    def check(self, file=None) -> Pattern:
        """Raise :class:`~sewnb.core.errors.PatternError` on the first problem; return self if valid."""
        raise_first(self.validate(file=file))
        return self

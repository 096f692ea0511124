"""The edges of a placed pattern as 3D polylines: what stitch prediction compares.

:func:`edge_set` walks ``pattern.panel_order`` and, for every edge ``(panel, index)``, samples
``n`` points uniformly by arc length (both ends included, in the edge's own direction) and maps
them to world coordinates with the panel's placement ``R · [x, y, 0] + T``
(:meth:`sewnb.pattern.Panel.to_world`, docs/ARCHITECTURE.md §3). Point ``k`` of an edge sits at
arc fraction ``k / (n - 1)``, so two edges sewn with GarmentCode's default orientation (the end
of side 0 meets the start of side 1, §4) meet point for point as ``points[a]`` against
``points[b][::-1]``, and with ``right_wrong`` as ``points[a]`` against ``points[b]``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class EdgeSet:
    """Every edge of a pattern, sampled in 3D (cm).

    ``keys[k]`` is the ``(panel name, edge index)`` of row ``k``; ``points`` ``(E, n, 3)`` its
    world points at arc fractions ``linspace(0, 1, n)``; ``lengths`` ``(E,)`` its arc length;
    ``panel`` ``(E,)`` the position of its panel in ``panel_order``; ``edge`` ``(E,)`` its index
    in the panel loop; ``n_edges`` ``(E,)`` the number of edges of its panel; ``normals``
    ``(E, 3)`` the world normal ``R · [0, 0, 1]`` of its panel's plane.
    """

    keys: list
    points: np.ndarray
    lengths: np.ndarray
    panel: np.ndarray
    edge: np.ndarray
    n_edges: np.ndarray
    normals: np.ndarray

    def __len__(self) -> int:
        return len(self.keys)

    @property
    def n(self) -> int:
        """Points per edge."""
        return self.points.shape[1]

    def index(self) -> dict:
        """``{(panel name, edge index): row}``."""
        return {k: i for i, k in enumerate(self.keys)}

    def adjacent(self) -> np.ndarray:
        """``(E, E)`` bool: the two rows are consecutive edges of the same panel loop (they share
        a vertex; a dart's two sides are such a pair)."""
        same = self.panel[:, None] == self.panel[None, :]
        d = (self.edge[:, None] - self.edge[None, :]) % np.maximum(self.n_edges[:, None], 1)
        return same & ((d == 1) | (d == self.n_edges[:, None] - 1)) & (self.n_edges[:, None] > 2)


def edge_set(pattern, n: int = 16) -> EdgeSet:
    """The :class:`EdgeSet` of ``pattern``: ``n`` (at least 2) arc-length-uniform world points per
    edge, panels in ``panel_order``, edges in loop order."""
    n = max(int(n), 2)
    f = np.linspace(0.0, 1.0, n)
    keys, pts, lengths, panel, edge, n_edges, normals = [], [], [], [], [], [], []
    for pi, name in enumerate(pattern.panel_order):
        p = pattern.panels[name]
        k = p.n_edges
        if k == 0:
            continue
        local = p.points_at(np.repeat(np.arange(k), n), np.tile(f, k))  # (k n, 2)
        pts.append(p.to_world(local).reshape(k, n, 3))
        lengths.append(p.edge_lengths())
        keys += [(name, i) for i in range(k)]
        panel += [pi] * k
        edge += list(range(k))
        n_edges += [k] * k
        normals += [p.rotation_matrix()[:, 2]] * k
    if not keys:
        z = np.zeros(0, dtype=np.int64)
        return EdgeSet([], np.zeros((0, n, 3)), np.zeros(0), z, z, z, np.zeros((0, 3)))
    return EdgeSet(keys, np.concatenate(pts), np.concatenate(lengths), np.array(panel), np.array(edge),
                   np.array(n_edges), np.array(normals))


def nearest_original(original, decoded, n: int = 16, dense: int = 64) -> tuple[np.ndarray, np.ndarray]:
    """Where each decoded edge lies on the original panel: ``(owner, frac)``, both
    ``(decoded.n_edges, n)``, the original edge nearest to each of ``n`` interior points of a
    decoded edge (arc fractions ``(k + ½) / n``, so shared corners do not vote) and the arc fraction
    along that original edge of its nearest of ``dense`` samples.

    Both panels are in the same local cm coordinates (a decoded panel is mapped back by its
    original's frame)."""
    f = (np.arange(n) + 0.5) / n
    q = decoded.points_at(np.repeat(np.arange(decoded.n_edges), n), np.tile(f, decoded.n_edges))
    g = np.linspace(0.0, 1.0, dense)
    ref = original.points_at(np.repeat(np.arange(original.n_edges), dense), np.tile(g, original.n_edges))
    k = np.linalg.norm(q[:, None] - ref[None], axis=-1).argmin(1)
    return (k // dense).reshape(decoded.n_edges, n), g[k % dense].reshape(decoded.n_edges, n)


def edge_overlap(original, decoded, n: int = 16) -> np.ndarray:
    """``(decoded.n_edges, original.n_edges)``: the share of each decoded edge lying on each
    original edge of the same panel (:func:`nearest_original`; a row sums to 1).

    Two decoded edges that cover one original edge both point to it (an over-split edge); a
    decoded edge that spans two original edges splits its share between them (a lost corner).
    """
    if decoded.n_edges == 0 or original.n_edges == 0:
        return np.zeros((decoded.n_edges, original.n_edges))
    owner, _ = nearest_original(original, decoded, n)
    return np.stack([np.bincount(o, minlength=original.n_edges) / n for o in owner])


def map_edges(original, decoded, min_share: float = 0.0) -> dict:
    """``{(panel, decoded edge): (panel, original edge)}`` for the panels the two patterns share
    (by name): each decoded edge maps to the original edge most of it lies on
    (:func:`edge_overlap`), if that share is above ``min_share``. This is the edge map of the
    stitch metrics (:func:`sewnb.stitching.metrics.stitch_scores`) for decoded or split edges."""
    out = {}
    for name, p in decoded.panels.items():
        if name not in original.panels:
            continue
        share = edge_overlap(original.panels[name], p)
        for a in range(p.n_edges):
            j = int(share[a].argmax()) if share.shape[1] else -1
            if j >= 0 and share[a, j] > min_share:
                out[(name, a)] = (name, j)
    return out

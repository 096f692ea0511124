"""A deterministic canonical form of a pattern, for learning code.

Rule, per panel (in its own 2D frame):

1. Orientation. ``orientation="keep"`` (default) keeps the loop direction, because in
   GarmentCode it encodes the outward normal (front panels CCW, back panels CW).
   ``orientation="ccw"`` reverses CW loops (every edge's params re-expressed for the reversed
   travel, see :meth:`Edge.reversed`) and records it in ``meta["canonical"]``; such a panel's
   loop no longer says which side faces out.
2. Start vertex. The loop starts at its lowest corner (smallest y, then smallest x, compared
   after rounding to 1e-6 cm); vertices are renumbered so that ``edges[i] = [i, (i+1) % n]``.
3. Stitches. Edge indices are remapped; ``right_wrong`` toggles once per reversed side (a
   reversed edge swaps which ends meet); the two sides of a stitch are ordered by (panel
   order, edge index) and stitches are sorted the same way (both pairings are symmetric, so
   this changes nothing that is sewn).

Geometry is unchanged: every panel's boundary and 3D placement, and the set of sewn 3D point
pairs (``Pattern.stitch_points``), are the same before and after.
"""
from __future__ import annotations

import copy

import numpy as np

from .model import Edge, Panel, Pattern, Stitch

ROUND_CM = 6


def start_index(corners: np.ndarray) -> int:
    """Index of the lowest corner (min y, then min x, after rounding to 1e-6 cm)."""
    r = np.round(corners, ROUND_CM)
    return int(np.lexsort((r[:, 0], r[:, 1]))[0])


def canonical_panel(panel: Panel, orientation: str = "keep") -> tuple[Panel, list[int], bool]:
    """``(new panel, edge_map old→new, reversed)`` following the module's rule."""
    if orientation not in ("keep", "ccw"):
        raise ValueError(f"orientation must be 'keep' or 'ccw', got {orientation!r}")
    n = panel.n_edges
    edges = list(panel.edges)
    order = list(range(n))  # order[new_pos] = old edge index
    rev = orientation == "ccw" and not panel.is_ccw
    if rev:
        edges = [e.reversed() for e in reversed(edges)]
        order = order[::-1]
    corners = panel.vertices[[e.start for e in edges]]
    k = start_index(corners)
    edges = edges[k:] + edges[:k]
    order = order[k:] + order[:k]
    verts = panel.vertices[[e.start for e in edges]]
    new_edges = [Edge(i, (i + 1) % n, e.kind, e.params, e.label) for i, e in enumerate(edges)]
    edge_map = [0] * n
    for new, old in enumerate(order):
        edge_map[old] = new
    out = Panel(panel.name, verts, new_edges, panel.translation.copy(), panel.rotation.copy(), panel.label)
    return out, edge_map, rev


def canonicalize(pattern: Pattern, orientation: str = "keep") -> Pattern:
    """Canonical copy of ``pattern`` (see the module docstring for the rule)."""
    panels, maps, record = {}, {}, {}
    for name, p in pattern.panels.items():
        panels[name], maps[name], rev = canonical_panel(p, orientation)
        # edge_map[old edge index] = new edge index
        record[name] = {"reversed": bool(rev), "edge_map": maps[name]}
    rank = {name: i for i, name in enumerate(pattern.panels)}

    def remap(side):
        name, e = side
        return (name, maps[name][e]) if name in maps and 0 <= e < len(maps[name]) else (name, e)

    def key(side):
        return (rank.get(side[0], len(rank)), side[0], side[1])

    stitches = []
    for st in pattern.stitches:
        a, b = remap(st.a), remap(st.b)
        flips = sum(record.get(side[0], {}).get("reversed", False) for side in st.sides)
        if key(b) < key(a):
            a, b = b, a
        stitches.append(Stitch(a, b, st.right_wrong ^ bool(flips % 2)))
    stitches.sort(key=lambda s: (key(s.a), key(s.b)))
    meta = copy.deepcopy(pattern.meta)
    meta["canonical"] = {"orientation": orientation, "panels": record}
    return Pattern(pattern.name, panels, stitches, meta)

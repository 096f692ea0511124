"""Welding stitched vertex pairs of a garment mesh into one simulated vertex.

GarmentCodeData welds every stitched pair before it simulates; sewnb's drape welds the pairs
that are already close at the start, and all of them once the seams have closed
(``DrapeConfig.weld_all``), so a closed seam cannot reopen.
"""
from __future__ import annotations

from collections import defaultdict

import numpy as np

from ..core.unionfind import UnionFind


def weld_groups(gm, x: np.ndarray, dist: float, inv: np.ndarray | None = None) -> np.ndarray:
    """(V,) compact group index of every garment vertex: stitched vertex pairs (seam rows with
    t in {0, 1}) closer than ``dist`` at positions ``x`` are merged, on top of the groups
    ``inv``. Pairs whose merge would collapse a triangle (two corners in one group) are skipped."""
    V = gm.n_vertices
    if inv is None:
        sets = UnionFind(V)
    else:  # start from the groups ``inv``, each represented by its smallest vertex
        first = np.full(int(np.max(inv)) + 1, V)
        np.minimum.at(first, inv, np.arange(V))
        sets = UnionFind(parent=first[inv])
    faces_of = defaultdict(set)  # faces touching each group, to forbid collapses
    for fi, f in enumerate(gm.faces):
        for a in f:
            faces_of[sets.find(a)].add(fi)
    for (i, j, k), t in zip(gm.seams, gm.seam_t):
        if min(t, 1 - t) > 1e-6:
            continue
        o = j if t < 0.5 else k
        if np.linalg.norm(x[i] - x[o]) >= dist:
            continue
        ra, rb = sets.find(i), sets.find(o)
        if ra == rb or faces_of[ra] & faces_of[rb]:
            continue  # already one vertex, or they share a triangle
        lo = sets.union(ra, rb)
        hi = rb if lo == ra else ra
        faces_of[lo] = faces_of[lo] | faces_of.pop(hi, set())
    return sets.labels()

"""Disjoint sets (union-find) over the integers ``0 .. n-1``.

Used wherever sewnb merges things that touch: seam-welded vertices of a garment mesh, stitched
edges that must share a segment count, vertex groups of the drape's welds. The root of a set
is always its smallest member, so results do not depend on the order of the unions.
"""
from __future__ import annotations

import numpy as np


class UnionFind:
    """``UnionFind(n)``: n singletons; ``UnionFind(parent=p)``: start from a parent array whose
    roots satisfy ``p[r] == r`` (e.g. groups found earlier)."""

    def __init__(self, n: int | None = None, parent=None):
        if parent is None:
            parent = np.arange(int(n))
        self.parent = np.array(parent, dtype=np.int64)

    def __len__(self) -> int:
        return len(self.parent)

    def find(self, a: int) -> int:
        """The root of ``a``'s set (path halving)."""
        parent = self.parent
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return int(a)

    def union(self, a: int, b: int) -> int:
        """Merge the sets of ``a`` and ``b``; returns the root of the merged set (the smaller)."""
        ra, rb = self.find(a), self.find(b)
        lo, hi = min(ra, rb), max(ra, rb)
        self.parent[hi] = lo
        return lo

    def roots(self) -> np.ndarray:
        """(n,) the root of every element."""
        return np.array([self.find(a) for a in range(len(self.parent))], dtype=np.int64)

    def labels(self) -> np.ndarray:
        """(n,) compact set index ``0 .. k-1`` of every element, ordered by root."""
        return np.unique(self.roots(), return_inverse=True)[1]

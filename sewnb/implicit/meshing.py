"""From implicit fields to panel meshes and edges (paper §3.1 "Inference", Eq. 5 and 7).

1. A square grid mesh over [-1,1]^2 (two triangles per cell). Faces whose vertices all have
   ``d_c > 0`` are dropped; positive vertices of the remaining (crossing) faces are projected onto
   the zero level, ``v <- v - d_c(v) ∇d_c(v) / |∇d_c(v)|^2`` (the projection of §3.1, gradient
   normalised, which is the same step for an exact SDF), iterated ``n_project`` times.
2. The boundary loop is the chain of unpaired mesh edges, traced in order (CCW). The largest
   connected piece is kept; dropped pieces and extra loops (holes) are counted in ``info``.
3. Endpoints: ``d_p`` on the same grid, keep ``d_p < eps``, descend ``Δx* = argmin d_p(x+Δx)``
   (Eq. 5) with the step ``x <- x - d_p ∇d_p / |∇d_p|^2``, cluster with DBSCAN, take cluster
   centres, snap each to the closest point of the loop -> the loop splits into edges.
4. Eq. 7, differentiable vertices: ``v = v0 - n0 (d_c(v0; z) - d_c(v0; z).detach())`` gives
   ``∂v/∂z = -n0 ∂d_c/∂z`` (MeshSDF's surrogate, no custom autograd function).

All field evaluations are batched over panels: ``field_fn(x (B,N,2)) -> (B,N,2)``; a field that
sets ``accepts_rows`` is called as ``field_fn(x (R,C,2), rows (R,))`` with short rows of one panel
each (``rows[r]`` its panel), which wastes less on padding.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from ..core.errors import MeshingError
from .fields import polyline_distance

DEFAULT_RESOLUTION = 128


@dataclass
class PanelMesh:
    """A meshed panel in normalized units (see module docstring)."""

    vertices: np.ndarray     # (V,2)
    faces: np.ndarray        # (F,3) CCW
    loop: np.ndarray         # (L,) boundary vertex indices, CCW
    endpoints: np.ndarray    # (K,2) = vertices[loop[endpoint_pos]]
    endpoint_pos: np.ndarray  # (K,) positions into ``loop``, increasing
    centres: np.ndarray      # (K,2) the UDF's endpoint estimates (DBSCAN centres), same order
    info: dict = field(default_factory=dict)

    @property
    def n_edges(self) -> int:
        return len(self.endpoint_pos)

    @property
    def edge_ranges(self) -> np.ndarray:
        """(K,2) loop positions [start, end] of each edge; ``end < start`` means it wraps."""
        p = self.endpoint_pos
        return np.stack([p, np.roll(p, -1)], 1) if len(p) else np.zeros((0, 2), int)

    def boundary(self) -> np.ndarray:
        return self.vertices[self.loop]

    def edge_polyline(self, k: int) -> np.ndarray:
        """Points of edge k along the loop, both endpoints included."""
        s, e = self.edge_ranges[k]
        n = len(self.loop)
        idx = np.arange(s, (e if e > s else e + n) + 1) % n
        return self.vertices[self.loop[idx]]

    def area(self) -> float:
        b = self.boundary()
        return 0.5 * float(np.sum(b[:, 0] * np.roll(b[:, 1], -1) - np.roll(b[:, 0], -1) * b[:, 1]))


# ----------------------------------------------------------------------------- grid
@lru_cache(maxsize=8)
def grid_mesh(resolution: int = DEFAULT_RESOLUTION):
    """Vertices (R*R,2) on [-1,1]^2 (index iy*R + ix) and CCW faces (2(R-1)^2, 3)."""
    r = int(resolution)
    xs = np.linspace(-1.0, 1.0, r)
    X, Y = np.meshgrid(xs, xs)
    verts = np.stack([X.ravel(), Y.ravel()], 1)
    iy, ix = np.meshgrid(np.arange(r - 1), np.arange(r - 1), indexing="ij")
    a = (iy * r + ix).ravel()
    b, c, d = a + 1, a + r + 1, a + r
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    verts.setflags(write=False)
    faces.setflags(write=False)
    return verts, faces


PACK_ROWS = 256  # points per row when a field takes ``rows`` (see :func:`_pack`)


def _pack(field_fn, x_list):
    """Ragged per-panel point sets -> one query batch ``X (R, C, 2)``, the panel of each row
    (``None`` for a plain field) and the flat offset of each panel's points in ``X``.

    A field with ``accepts_rows`` (``field_fn(X, rows)``, row r belongs to panel ``rows[r]``) gets
    rows of :data:`PACK_ROWS` points of one panel each, so padding is at most one row's tail per
    panel; any other field gets one zero-padded row per panel (the longest set sets the width,
    about 40 % padding for the fine grid bands of a mixed batch).
    """
    n = np.array([len(x) for x in x_list], dtype=int)
    if getattr(field_fn, "accepts_rows", False):
        C = PACK_ROWS
        k = np.maximum(1, -(-n // C))
        rows = np.repeat(np.arange(len(n)), k)
    else:
        C, k, rows = max(1, int(n.max(initial=1))), np.ones(len(n), int), None
    starts = np.r_[0, np.cumsum(k)[:-1]] * C
    X = np.zeros((int(k.sum()), C, 2))
    flat = X.reshape(-1, 2)
    for s0, x in zip(starts, x_list):
        flat[s0: s0 + len(x)] = x
    return X, rows, starts


def _call(field_fn, xt, rows):
    import torch

    return field_fn(xt) if rows is None else field_fn(xt, torch.as_tensor(rows, dtype=torch.long))


def _eval_with_grad(field_fn, x_list, dtype, channel_list):
    """One batched forward and one backward pass at ragged point sets; per panel the values (n,2)
    and the gradient (n,2) of output channel ``channel_list[i][k]`` (0: d_c, 1: d_p) at point k.

    A field is pointwise (point k's output depends on point k's input only), so the gradient of
    ``sum_k out[k, c_k]`` is every point's own gradient of its chosen channel: the projection needs
    only grad d_c and the endpoint descent only grad d_p, so one backward pass serves both.
    """
    import torch

    X, rows, starts = _pack(field_fn, x_list)
    with torch.enable_grad():
        xt = torch.tensor(X, dtype=dtype, requires_grad=True)
        out = _call(field_fn, xt, rows)
        ch = torch.zeros(X.shape[0] * X.shape[1], dtype=torch.long)
        for s0, c in zip(starts, channel_list):
            ch[s0: s0 + len(c)] = torch.as_tensor(c, dtype=torch.long)
        g, = torch.autograd.grad(out.reshape(-1, 2).gather(-1, ch.unsqueeze(-1)).sum(), xt)
    out, g = (t.detach().double().numpy().reshape(-1, 2) for t in (out, g))
    return [(out[s0: s0 + len(x)], g[s0: s0 + len(x)]) for s0, x in zip(starts, x_list)]


def _eval(field_fn, x_list, dtype):
    """One batched forward pass (no grad) at ragged point sets -> per panel values (n,2)."""
    import torch

    X, rows, starts = _pack(field_fn, x_list)
    with torch.no_grad():
        out = _call(field_fn, torch.tensor(X, dtype=dtype), rows).double().numpy().reshape(-1, 2)
    return [out[s0: s0 + len(x)] for s0, x in zip(starts, x_list)]


def _lattice(r: int, step: int) -> np.ndarray:
    """Grid lines ``0, step, 2 step, ...`` and the last line ``r - 1``."""
    return np.unique(np.r_[np.arange(0, r, step), r - 1])


def _upsample(g: np.ndarray, src: np.ndarray, dst: np.ndarray, xs: np.ndarray) -> np.ndarray:
    """Bilinear values at the vertices (``dst`` x ``dst`` grid lines) of a lattice's values ``g``
    (``src`` x ``src`` lines, trailing channel axes kept)."""
    j = np.clip(np.searchsorted(src, dst, side="right") - 1, 0, len(src) - 2)
    w = (xs[dst] - xs[src[j]]) / (xs[src[j + 1]] - xs[src[j]])
    wy = w.reshape((-1,) + (1,) * (g.ndim - 1))
    gy = g[j] * (1 - wy) + g[j + 1] * wy
    wx = w.reshape((1, -1) + (1,) * (g.ndim - 2))
    return gy[:, j] * (1 - wx) + gy[:, j + 1] * wx


def grid_values(field_fn, batch_size: int, resolution: int, dtype, eps: float, coarse: int = 4):
    """(d_c, d_p) at every grid vertex, (B, R*R, 2), evaluated coarse-to-fine.

    The field is first evaluated every ``coarse`` grid lines. A vertex is *in the band* where the
    bilinear coarse values are within 0.75 coarse-cell diagonals of the zero level (or of
    ``d_p < eps``); elsewhere the interpolated value is kept. For a 1-Lipschitz field the bilinear
    value is off by at most ``sum_i w_i |x - c_i| <= half a diagonal`` (the worst point is the
    cell centre), so its sign there is certain; 0.75 leaves 1.5x for learned fields whose gradient
    norm exceeds 1 a little. Inside the band, lattices of half the step follow (``coarse/2``, ...,
    1): a band vertex whose cell of the previous lattice has four *evaluated* corners is evaluated
    only if it is within 0.75 of that smaller cell's diagonals (the same argument), any other
    band vertex is evaluated. So the evaluated set is a subset of one-step refinement's, with the
    same certainty of sign (on 16 real GCD panels' latents at 128^2: 3.7k instead of 4.8k
    evaluations per panel). ``coarse=1`` evaluates every vertex.
    """
    V, _ = grid_mesh(resolution)
    r, B = int(resolution), int(batch_size)
    if coarse <= 1 or r < 4 * coarse:
        return np.stack(_eval(field_fn, [V] * B, dtype))
    xs, allv = V[:r, 0], np.arange(r)
    prev = _lattice(r, int(coarse))
    got = _eval(field_fn, [V[(prev[:, None] * r + prev[None, :]).ravel()]] * B, dtype)
    # layout (y line, x line, panel, channel): _upsample interpolates the two leading axes
    vals = _upsample(np.stack(got, 1).reshape(len(prev), len(prev), B, 2), prev, allv, xs)
    margin = 0.75 * np.sqrt(2) * np.diff(xs[prev]).max()
    band = (np.abs(vals[..., 0]) < margin) | (vals[..., 1] < eps + margin)              # (r, r, B)
    exact = np.zeros((r, r, B), bool)
    exact[np.ix_(prev, prev)] = True
    step = int(coarse)
    while step > 1:
        step = max(1, step // 2)
        cur = _lattice(r, step)
        margin = 0.75 * np.sqrt(2) * np.diff(xs[prev]).max()
        it = _upsample(vals[np.ix_(prev, prev)], prev, cur, xs)                      # (nc, nc, B, 2)
        corners = _upsample(exact[np.ix_(prev, prev)].astype(float), prev, cur, xs) > 1 - 1e-9
        sub_v, sub_e = vals[np.ix_(cur, cur)], exact[np.ix_(cur, cur)]
        new = ~sub_e & band[np.ix_(cur, cur)]
        near = (np.abs(it[..., 0]) < margin) | (it[..., 1] < eps + margin)
        ask = new & (near | ~corners)
        sub_v[new] = it[new]
        idx = cur[:, None] * r + cur[None, :]
        got = _eval(field_fn, [V[idx[ask[..., b]]] for b in range(B)], dtype)
        for b in range(B):
            sub_v[..., b, :][ask[..., b]] = got[b]
        sub_e |= ask
        vals[np.ix_(cur, cur)], exact[np.ix_(cur, cur)] = sub_v, sub_e
        prev = cur
    vals = vals.transpose(2, 0, 1, 3)
    return vals.reshape(B, r * r, 2)


def _newton_step(x, d, g):
    """``x - d g / |g|^2``: the exact step onto the zero level of a distance field."""
    g2 = np.maximum((g ** 2).sum(-1, keepdims=True), 1e-12)
    return x - d[:, None] * g / g2


def _descent_step(x, d, g):
    """Endpoint descent on d_p: the Newton step ``d g / |g|^2`` where ``|g| >= 1``, else ``d g / |g|``.

    A distance field never asks to move further than its value. A learned d_p has *rounded*
    minima (min d_p > 0, gradient -> 0 at the tip), where the plain Newton step ``d / |g|``
    explodes and scatters the candidates of one endpoint into several DBSCAN clusters; capping
    the step at ``d`` leaves them oscillating within ~min d_p of the tip. Exact fields
    (``|g| = 1``) take the same step as Newton.
    """
    g2 = np.maximum((g ** 2).sum(-1, keepdims=True), 1e-12)
    return x - d[:, None] * g / np.maximum(g2, np.sqrt(g2))


# ----------------------------------------------------------------------------- topology
def _largest_component(faces: np.ndarray) -> tuple[np.ndarray, int]:
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    nv = int(faces.max()) + 1
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    g = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(nv, nv))
    n, lab = connected_components(g, directed=False)
    flab = lab[faces[:, 0]]
    if n == 1:
        return faces, 0
    counts = np.bincount(flab)
    keep = int(np.argmax(counts))
    return faces[flab == keep], int((counts > 0).sum() - 1)


def _compact(idx: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(idx, return_inverse=True)`` for indices in ``[0, n)`` by counting (O(n), ~20x faster)."""
    mark = np.zeros(n, bool)
    mark[idx.ravel()] = True
    return np.flatnonzero(mark), (np.cumsum(mark) - 1)[idx]


def grid_weld_pairs(verts: np.ndarray, moved: np.ndarray, resolution: int, tol: float) -> np.ndarray:
    """The vertex pairs closer than ``tol`` (< half a cell) of a :func:`grid_mesh` whose vertices
    ``moved`` were projected and all others are still at their grid points: pairs among the moved
    ones (a KD-tree over them only), and each moved vertex with the one grid point it can be that
    close to, its nearest. Exactly the pairs a KD-tree over all vertices finds, ~10x faster."""
    from ..core.spatial import kdtree

    moved = np.asarray(moved, np.int64)
    if len(moved) == 0:
        return np.zeros((0, 2), np.int64)
    p = verts[moved]
    mm = kdtree(p).query_pairs(tol, output_type="ndarray")
    r = int(resolution)
    ij = np.clip(np.rint((p + 1.0) * (r - 1) / 2.0).astype(np.int64), 0, r - 1)
    g = ij[:, 1] * r + ij[:, 0]                      # nearest grid vertex (index iy * R + ix)
    is_moved = np.zeros(len(verts), bool)
    is_moved[moved] = True
    near = (np.linalg.norm(p - verts[g], axis=1) <= tol) & ~is_moved[g]
    return np.concatenate([moved[mm].reshape(-1, 2), np.c_[moved[near], g[near]]]).astype(np.int64)


def weld(verts: np.ndarray, faces: np.ndarray, tol: float, pairs: np.ndarray | None = None):
    """Merge vertices closer than ``tol`` (projection sends several to one corner), drop
    degenerate faces and unused vertices. Returns (vertices, faces).

    ``pairs`` (optional, (P, 2) vertex indices): the pairs closer than ``tol``, if the caller knows
    them (:func:`grid_weld_pairs`); by default a KD-tree over the used vertices finds them.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from ..core.spatial import kdtree

    used, _ = _compact(faces, len(verts))
    n = len(used)
    if pairs is None:
        pairs = kdtree(verts[used]).query_pairs(tol, output_type="ndarray")
    else:
        to_local = np.full(len(verts), -1, np.int64)
        to_local[used] = np.arange(n)
        pairs = to_local[np.asarray(pairs, np.int64).reshape(-1, 2)]
        pairs = pairs[(pairs >= 0).all(1)]
    g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, rep = connected_components(g, directed=False)
    remap = np.full(len(verts), -1, np.int64)
    remap[used] = rep
    f = remap[faces]
    f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 2] != f[:, 0])]
    cnt = np.bincount(rep)
    out = np.stack([np.bincount(rep, weights=verts[used, k]) for k in range(2)], -1) / cnt[:, None]
    keep, inv = _compact(f, len(out))
    return out[keep], inv.reshape(-1, 3).astype(np.int64)


def boundary_loops(faces: np.ndarray) -> list[np.ndarray]:
    """Closed chains of unpaired (directed) mesh edges, each as vertex indices in loop order."""
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    nv = int(faces.max()) + 1
    key = np.minimum(e[:, 0], e[:, 1]).astype(np.int64) * nv + np.maximum(e[:, 0], e[:, 1])
    order = np.argsort(key, kind="stable")  # an edge is unpaired iff its key occurs once
    new = np.diff(key[order]) != 0
    single = np.zeros(len(key), bool)
    single[order] = np.r_[True, new] & np.r_[new, True]
    bnd = e[single]
    nxt: dict[int, list[int]] = {}
    for s, t in bnd:
        nxt.setdefault(int(s), []).append(int(t))
    loops = []
    while nxt:
        start = next(iter(nxt))
        loop, v = [start], start
        while True:
            outs = nxt.get(v)
            if not outs:
                break
            w = outs.pop()
            if not outs:
                del nxt[v]
            if w == start:
                break
            loop.append(w)
            v = w
        loops.append(np.array(loop, dtype=np.int64))
    return loops


def _loop_area(p: np.ndarray) -> float:
    return 0.5 * float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))


def _cluster_centres(points: np.ndarray, cluster_eps: float, min_samples: int) -> np.ndarray:
    from sklearn.cluster import DBSCAN

    if len(points) == 0:
        return np.zeros((0, 2))
    lab = DBSCAN(eps=cluster_eps, min_samples=min_samples, algorithm="kd_tree").fit_predict(points)  # exact; ~2x "auto"
    ids = np.unique(lab[lab >= 0])
    return np.array([points[lab == i].mean(0) for i in ids]).reshape(-1, 2)


def _face_with_edge(faces: np.ndarray, a: int, b: int) -> int:
    """The face that holds boundary edge a-b, in either direction (a loop traced against the
    faces' winding, e.g. after a weld flipped a sliver, has the edge as b->a)."""
    hit = np.zeros(len(faces), bool)
    for i, j in ((0, 1), (1, 2), (2, 0)):
        hit |= ((faces[:, i] == a) & (faces[:, j] == b)) | ((faces[:, i] == b) & (faces[:, j] == a))
    found = np.flatnonzero(hit)
    if len(found) == 0:
        raise MeshingError(f"boundary edge {a}-{b} is in no face")
    return int(found[0])


def _split_boundary_edge(vertices, faces, loop, j, point):
    """Insert ``point`` on boundary edge loop[j] -> loop[j+1], splitting its triangle."""
    ia, ib = int(loop[j]), int(loop[(j + 1) % len(loop)])
    vi = len(vertices)
    vertices = np.vstack([vertices, point])
    f = _face_with_edge(faces, ia, ib)
    x = [v for v in faces[f] if v not in (ia, ib)][0]
    faces = faces.copy()
    faces[f] = (ia, vi, x)
    faces = np.vstack([faces, [[vi, ib, x]]])
    return vertices, faces, np.insert(loop, j + 1, vi), vi


def _closest_on_loop(vertices, loop, c):
    a = vertices[loop]
    ab = np.roll(a, -1, 0) - a
    t = np.clip(((c - a) * ab).sum(1) / np.maximum((ab ** 2).sum(1), 1e-300), 0, 1)
    foot = a + t[:, None] * ab
    d = np.linalg.norm(foot - c, axis=1)
    j = int(d.argmin())
    return j, t[j], foot[j], d[j]


def _bilinear(grid: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Bilinear interpolation of an (R,R) grid over [-1,1]^2 (row = y index) at points (m,2)."""
    r = grid.shape[0]
    u = np.clip((pts + 1.0) / 2.0 * (r - 1), 0, r - 1 - 1e-9)
    i0 = np.floor(u).astype(int)
    f = u - i0
    g = grid
    x0, y0 = i0[:, 0], i0[:, 1]
    return ((1 - f[:, 0]) * (1 - f[:, 1]) * g[y0, x0] + f[:, 0] * (1 - f[:, 1]) * g[y0, x0 + 1]
            + (1 - f[:, 0]) * f[:, 1] * g[y0 + 1, x0] + f[:, 0] * f[:, 1] * g[y0 + 1, x0 + 1])


def snap_to_loop(vertices: np.ndarray, faces: np.ndarray, loop: np.ndarray, centres: np.ndarray, reach: float,
                 sdf_grid: np.ndarray | None = None):
    """Snap each endpoint centre onto the boundary loop; each endpoint becomes its own loop vertex.

    Paper: "each detected endpoint is matched to the closest point on the boundary loop". For
    each centre, the closest point of the loop polyline (segment a->b) decides:

    - a centre *outside* the mesh within ``4 reach`` (a sharp tip the grid cut off) is added as
      a new vertex with a new triangle on a->b (or moves the loop vertex it is closest to);
    - else the nearer free vertex of a->b moves onto the centre (within ``reach``) or onto the
      closest point;
    - if both are already endpoints (two endpoints closer than a cell), a->b is split there
      (at its middle when the closest point is a vertex).

    A centre *inside* the mesh farther than ``2 reach`` from the loop is the tip of a notch
    narrower than a cell (a dart): "closest" is ambiguous there (the neighbouring dart's notch
    may be as close). With ``sdf_grid`` (d_c on the grid) it goes to the span between two
    attached endpoints whose nearest loop vertex is joined to it by a straight path with the
    smallest max |d_c| (the collapsed notch, where d_c stays ~0, even when a long dart left only a
    stub in the mesh and another edge is nearer); without, to the span where inserting it
    adds the least length (``|a-c| + |c-b| - |a-b|``).
    A centre outside the mesh farther than ``4 reach`` belongs to a dropped piece and is skipped.
    Returns ``(vertices, faces, loop, endpoint_pos, centres)``: sorted loop positions and the
    centres (exact positions) in the same order.
    """
    from .fields import inside

    vertices, faces, loop = vertices.copy(), faces.copy(), loop.copy()
    ids, kept, deep = [], [], []
    for c in np.asarray(centres, float).reshape(-1, 2):
        j, t, foot, d = _closest_on_loop(vertices, loop, c)
        ia, ib = int(loop[j]), int(loop[(j + 1) % len(loop)])
        outside = not inside(c[None], vertices[loop])[0]
        far = d > 1e-9 * max(reach, 1e-12) and d < 4 * reach and outside
        if not outside and d > 2 * reach:
            deep.append(c)
            continue
        if outside and d >= 4 * reach:   # an endpoint of a dropped piece, not of this panel
            continue
        near_v, other_v = (ia, ib) if t < 0.5 else (ib, ia)
        target = c if (d < reach or far) else foot
        if far and 0.05 < t < 0.95:
            vi = len(vertices)
            vertices = np.vstack([vertices, c])
            faces = np.vstack([faces, [[ib, ia, vi]]])
            loop = np.insert(loop, j + 1, vi)
        elif near_v not in ids:
            vi = near_v
            vertices[vi] = target
        elif other_v not in ids and 0.25 < t < 0.75:
            vi = other_v
            vertices[vi] = target
        else:  # both taken: split a->b at the closest point (or at the middle if that is a vertex)
            if not 1e-6 < t < 1 - 1e-6:
                if t <= 1e-6:  # closest to a: split the segment before a instead
                    j = (j - 1) % len(loop)
                pt = (vertices[loop[j]] + vertices[loop[(j + 1) % len(loop)]]) / 2
            else:
                pt = foot if d >= reach else c
            vertices, faces, loop, vi = _split_boundary_edge(vertices, faces, loop, j, pt)
        ids.append(vi)
        kept.append(c)
    if deep:  # spans between the attached endpoints, fixed before any deep centre is placed
        n = len(loop)
        where = {int(v): i for i, v in enumerate(loop)}
        order = np.argsort([where[int(v)] for v in ids])
        P = np.array([where[int(ids[i])] for i in order], dtype=np.int64)
        E = np.array([kept[i] for i in order]).reshape(-1, 2)
        spans = [np.arange(P[k] + 1, P[(k + 1) % len(P)] + (n if P[(k + 1) % len(P)] <= P[k] else 0)) % n
                 for k in range(len(P))]
        choice = []
        for c in deep:
            dl = np.linalg.norm(vertices[loop] - c, axis=1)
            if len(P) < 2:
                choice.append((int(loop[int(dl.argmin())]), int(dl.argmin())))
                continue
            near = np.array([dl[sp].min() if len(sp) else np.inf for sp in spans])
            if sdf_grid is not None:   # the collapsed notch: |d_c| stays small from c to its loop end
                cost = np.full(len(spans), np.inf)
                for k in np.flatnonzero(np.isfinite(near)):
                    v = vertices[loop[spans[k][np.argmin(dl[spans[k]])]]]
                    seg = c + np.linspace(0, 1, 24)[:, None] * (v - c)
                    cost[k] = np.abs(_bilinear(sdf_grid, seg)).max() + 1e-3 * near[k]
            else:                      # fewest added length |a-c| + |c-b| - |a-b|
                En = np.roll(E, -1, 0)
                cost = np.linalg.norm(E - c, axis=1) + np.linalg.norm(En - c, axis=1) - np.linalg.norm(En - E, axis=1)
                cost[near > np.min(near) + 3 * reach] = np.inf
            k = int(np.argmin(cost)) if np.isfinite(cost).any() else int(np.argmin(near))
            sp = spans[k]
            choice.append((int(loop[sp[np.argmin(dl[sp])]]), None) if len(sp) else (None, int(loop[P[k]])))
        for c, (vid, after) in zip(deep, choice):
            if vid is None or vid in ids:  # no free loop vertex in the span: split an edge
                j = {int(v): i for i, v in enumerate(loop)}[after if vid is None else vid]
                mid = (vertices[loop[j]] + vertices[loop[(j + 1) % len(loop)]]) / 2
                vertices, faces, loop, vid = _split_boundary_edge(vertices, faces, loop, j, mid)
            ids.append(vid)
            kept.append(c)
    where = {int(v): i for i, v in enumerate(loop)}
    pos = np.array([where[int(v)] for v in ids], dtype=np.int64)
    order = np.argsort(pos)
    return vertices, faces, loop, pos[order], np.array(kept).reshape(-1, 2)[order]


# ----------------------------------------------------------------------------- extraction
def extract_meshes(field_fn, batch_size: int, resolution: int = DEFAULT_RESOLUTION, eps: float = 0.03,
                   n_project: int = 2, n_descent: int = 3, cluster_eps: float | None = None,
                   min_samples: int = 1, converge_tol: float | None = None, dtype=None,
                   coarse: int = 4, ridge_tol: float | None = None, ridge_radius: float = 0.15,
                   candidate_stride: int = 1) -> list[PanelMesh]:
    """Mesh ``batch_size`` panels of a batched field (§3.1 Inference); one forward pass per iteration.

    ``eps``: keep grid points with ``d_p < eps`` as endpoint candidates (must exceed half a
    cell diagonal and be below the smallest endpoint separation); ``cluster_eps``: DBSCAN radius
    (default a quarter of a cell); ``converge_tol``: drop candidates whose ``d_p`` is still above
    it after descent (default ``eps / 4``); ``coarse``: coarse-to-fine grid evaluation
    (:func:`grid_values`); ``ridge_tol`` (off by default): merge cluster centres closer than
    ``ridge_radius`` with no d_p ridge between them (:func:`merge_by_ridge`);
    ``candidate_stride``: endpoint candidates only on every n-th grid line (descending fewer
    points into one basin of d_p). Gradients are taken only at the projected vertices and the
    endpoint candidates.
    """
    import torch

    dtype = dtype or torch.float32
    V, Fc = grid_mesh(resolution)
    h = 2.0 / (resolution - 1)
    cluster_eps = h / 4 if cluster_eps is None else cluster_eps
    converge_tol = eps / 4 if converge_tol is None else converge_tol
    B = int(batch_size)
    on_stride = ((np.arange(resolution) % int(candidate_stride)) == 0)
    on_stride = (on_stride[:, None] & on_stride[None, :]).ravel()

    vals = grid_values(field_fn, B, resolution, dtype, eps, coarse)
    state = []
    for b in range(B):
        dc, dp = vals[b, :, 0], vals[b, :, 1]
        keep = (dc[Fc] <= 0).any(1)
        faces = Fc[keep]
        proj = _compact(faces, len(V))[0] if len(faces) else np.zeros(0, int)
        proj = proj[dc[proj] > 0]
        cand = np.flatnonzero((dp < eps) & on_stride)
        state.append(dict(faces=faces, verts=V.copy(), proj=proj, pts=V[cand].copy(), dp=dp[cand],
                          n_cand=len(cand), h=h, res=resolution, dc=dc.reshape(resolution, resolution)))

    for it in range(max(n_project, n_descent)):
        do_p, do_e = it < n_project, it < n_descent
        qs = [np.concatenate([s["verts"][s["proj"]] if do_p else np.zeros((0, 2)),
                              s["pts"] if do_e else np.zeros((0, 2))]) for s in state]
        chans = [np.r_[np.zeros(len(s["proj"]) if do_p else 0, int), np.ones(len(s["pts"]) if do_e else 0, int)]
                 for s in state]
        res = _eval_with_grad(field_fn, qs, dtype, chans)
        for s, (val, g) in zip(state, res):
            m = len(s["proj"]) if do_p else 0
            if do_p:
                s["verts"][s["proj"]] = _newton_step(s["verts"][s["proj"]], val[:m, 0], g[:m])
            if do_e:
                s["dp"] = val[m:, 1]  # d_p before this last step: a conservative convergence test
                s["pts"] = _descent_step(s["pts"], val[m:, 1], g[m:])
    for s in state:
        ok = s["dp"] < converge_tol
        s["converged"] = s["pts"][ok]
        s["centres"] = _cluster_centres(s["converged"], cluster_eps, min_samples)
    if ridge_tol is not None:
        merged = merge_by_ridge(field_fn, [s["centres"] for s in state], ridge_tol, ridge_radius, dtype)
        for s, c in zip(state, merged):
            s["centres"] = c
    return [_finish(s) for s in state]


def merge_by_ridge(field_fn, centres: list, tol: float, radius: float, dtype=None, n_samples: int = 9) -> list:
    """Merge endpoint centres of one endpoint that DBSCAN split: two centres closer than ``radius``
    are the same endpoint when d_p has no ridge between them, i.e. ``max d_p`` on the segment
    exceeds the larger of their own d_p by less than ``tol``. (Between two *distinct* endpoints
    a distance ``s`` apart, d_p rises to ``s / 2`` at the middle; a rounded learned minimum
    stays flat.) Each merged group keeps its member with the smallest d_p. One batched forward
    pass for all panels; ``centres`` is a list of (k_b, 2) arrays, as is the result.
    """
    import torch
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    dtype = dtype or torch.float32
    t = np.linspace(0.0, 1.0, n_samples)
    centres = [np.asarray(c, float).reshape(-1, 2) for c in centres]
    pairs, pts = [], []
    for c in centres:
        i, j = np.triu_indices(len(c), 1)
        near = np.linalg.norm(c[i] - c[j], axis=1) < radius
        i, j = i[near], j[near]
        pairs.append((i, j))
        seg = c[i][:, None] + t[None, :, None] * (c[j] - c[i])[:, None]  # (P, n, 2)
        pts.append(np.concatenate([c, seg.reshape(-1, 2)]))
    if not any(len(i) for i, _ in pairs):
        return centres
    vals = _eval(field_fn, pts, dtype)
    out = []
    for c, (i, j), v in zip(centres, pairs, vals):
        k = len(c)
        own, seg = v[:k, 1], v[k:, 1].reshape(len(i), n_samples)
        flat = seg.max(1) - np.maximum(own[i], own[j]) < tol
        g = coo_matrix((np.ones(int(flat.sum())), (i[flat], j[flat])), shape=(k, k))
        _, group = connected_components(g, directed=False)
        keep = [np.flatnonzero(group == r)[np.argmin(own[group == r])] for r in np.unique(group)]
        out.append(c[np.sort(np.asarray(keep, dtype=np.int64))])
    return out


def _finish(s) -> PanelMesh:
    info = dict(n_candidates=s["n_cand"], n_loops=0, n_dropped_components=0, empty=False, cell=s["h"])
    faces = s["faces"]
    if len(faces) == 0:
        info["empty"] = True
        z2, zi = np.zeros((0, 2)), np.zeros(0, np.int64)
        return PanelMesh(z2, np.zeros((0, 3), np.int64), zi, z2, zi, z2, info)
    faces, info["n_dropped_components"] = _largest_component(faces)
    tol = s["h"] * 1e-2
    verts, faces = weld(s["verts"], faces, tol, grid_weld_pairs(s["verts"], s["proj"], s["res"], tol))
    loops = boundary_loops(faces)
    areas = [abs(_loop_area(verts[lp])) for lp in loops]
    loop = loops[int(np.argmax(areas))]
    info["n_loops"] = len(loops)
    centres = s["centres"]
    info["n_clusters"] = len(centres)
    info["converged"] = s["converged"]
    verts, faces, loop, pos, kept = snap_to_loop(verts, faces, loop, centres, reach=s["h"], sdf_grid=s["dc"])
    info["n_dropped_endpoints"] = len(centres) - len(kept)
    centres = kept
    return PanelMesh(verts, faces, loop, verts[loop[pos]].copy(), pos, centres, info)


# ----------------------------------------------------------------------------- back to a Panel
def _split_at_least(pos: np.ndarray, n_loop: int, k_min: int) -> np.ndarray:
    """Add loop positions in the middle of the longest gaps until there are ``k_min``."""
    pos = np.array(sorted(set(int(p) for p in pos)) or [0])
    while len(pos) < min(k_min, n_loop):
        gaps = (np.roll(pos, -1) - pos) % n_loop
        gaps[gaps == 0] = n_loop
        i = int(np.argmax(gaps))
        pos = np.sort(np.append(pos, (pos[i] + gaps[i] // 2) % n_loop))
    return pos


def mesh_to_panel(mesh: PanelMesh, frame, name: str, fit: bool = True, ccw: bool = True, use_centres: bool = True,
                  tol_cm: float = 0.3, rel_tol: float = 0.005, translation=None, rotation=None, label=None):
    """A :class:`sewnb.pattern.Panel` in cm from a mesh (frame from :func:`sewnb.implicit.fields.normalize_panel`).

    ``fit=True``: one edge per detected edge, fitted to line/circle/quadratic/cubic with
    GarmentCode's relative params (:func:`sewnb.implicit.edge_fit.fit_edge`). ``fit=False``: every loop
    vertex becomes a panel vertex joined by lines (a polyline panel; edge labels ``"seg<k>"``
    name the detected edge). ``use_centres``: corners are the UDF's endpoint estimates
    (``mesh.centres``) rather than their loop vertices (exact where the grid cut a dart tip).
    ``ccw=False`` writes the loop clockwise (GarmentCode back panels). The loop starts at the
    corner nearest the frame's origin (GarmentCode puts vertex 0 there). Fewer than 3 detected
    endpoints are completed by splitting the longest edges. Edges shorter than two grid cells
    are written as lines (the grid cannot resolve their shape).
    """
    from .edge_fit import ORDER, fit_edge
    from ..core.errors import PatternError
    from ..pattern import Edge, Panel

    if mesh.info.get("empty") or len(mesh.loop) < 3:
        raise PatternError("the field has no interior (empty mesh)", panel=name)
    n = len(mesh.loop)
    pts = np.asarray(frame.to_cm(mesh.vertices[mesh.loop]))
    corner = {}
    if use_centres and len(mesh.centres):
        corner = {int(p): c for p, c in zip(mesh.endpoint_pos, np.asarray(frame.to_cm(mesh.centres)))}
    pos = _split_at_least(mesh.endpoint_pos, n, 3)
    if not ccw:
        pts = pts[::-1]
        corner = {(n - 1 - p) % n: c for p, c in corner.items()}
        pos = np.sort((n - 1 - pos) % n)
    verts = np.array([corner.get(int(p), pts[p]) for p in pos])
    first = int(np.argmin((verts ** 2).sum(1)))
    pos, verts = np.roll(pos, -first), np.roll(verts, -first, axis=0)
    # a corner far from its loop vertex (a dart tip the grid did not resolve): loop points of its
    # two edges closer to that vertex than twice the gap zigzag in the unresolved notch; leave them out
    gap = np.linalg.norm(verts - pts[pos], axis=1)
    cell_cm = mesh.info.get("cell", 0.0) * frame.scale
    detached = gap > 2 * cell_cm
    K = len(pos)
    kw = dict(translation=np.zeros(3) if translation is None else translation,
              rotation=np.zeros(3) if rotation is None else rotation, label=label)
    if not fit:
        order = np.arange(pos[0], pos[0] + n) % n
        poly = pts[order].copy()
        at = (pos - pos[0]) % n
        poly[at] = verts
        seg_of = np.searchsorted(at, np.arange(n), side="right") - 1
        edges = [Edge(i, (i + 1) % n, "line", (), f"seg{int(seg_of[i])}") for i in range(n)]
        return Panel(name, poly, edges, **kw)
    edges = []
    for k in range(K):
        s, e = int(pos[k]), int(pos[(k + 1) % K])
        idx = np.arange(s, (e if e > s else e + n) + 1) % n
        p = pts[idx].copy()
        keep = np.ones(len(p), bool)
        for end, kk in ((0, k), (-1, (k + 1) % K)):
            if detached[kk]:
                keep &= np.linalg.norm(p - p[end], axis=1) >= 2 * gap[kk]
        p[0], p[-1] = verts[k], verts[(k + 1) % K]
        keep[0] = keep[-1] = True
        p = p[keep]
        short = np.linalg.norm(p[-1] - p[0]) < 2 * cell_cm    # below the grid: shape not resolved
        f = fit_edge(p, tol=tol_cm, rel_tol=rel_tol, kinds=("line",) if short else ORDER)
        edges.append(Edge(k, (k + 1) % K, f.kind, f.params))
    return Panel(name, verts, edges, **kw)


# ----------------------------------------------------------------------------- Eq. 7
def _dc_and_normal(field_fn_z, z, v0):
    """Unit normal ``n0 = ∇d_c/|∇d_c|`` at v0 (detached)."""
    g = _dc_grad(field_fn_z, z, v0)
    return g / g.norm(dim=-1, keepdim=True).clamp_min(1e-12)


def _dc_grad(field_fn_z, z, v0):
    import torch

    x = v0.detach().requires_grad_(True)
    with torch.enable_grad():
        dc = field_fn_z(x, z.detach())[..., 0]
        g, = torch.autograd.grad(dc.sum(), x)
    return g.detach()


def differentiable_vertices(field_fn_z, z, v0):
    """Eq. 7: ``v = v0 - n0 (d_c(v0; z) - d_c(v0; z).detach())``, so ``∂v/∂z = -n0 ∂d_c/∂z``.

    ``field_fn_z(x (B,N,2), z (B,D)) -> (B,N,2)``; ``v0`` (B,N,2) mesh vertices (constants).
    Returns v with the value of v0 and the iso-contour gradient w.r.t. z. sewnb divides by
    ``|∇d_c|`` as well (``n0 -> ∇d_c/|∇d_c|^2``): identical to Eq. 7 for a true SDF
    (``|∇d_c| = 1``) and still the exact first-order motion of the zero level for a learned
    field whose gradient norm is not exactly 1.
    """
    import torch

    v0 = torch.as_tensor(v0, dtype=z.dtype).detach()
    g = _dc_grad(field_fn_z, z, v0)
    step = g / (g ** 2).sum(-1, keepdim=True).clamp_min(1e-12)
    dc = field_fn_z(v0, z)[..., 0]
    return v0 - step * (dc - dc.detach()).unsqueeze(-1)


def fit_latent_to_contour(decoder, target_points, z0, steps: int = 200, lam: float = 1e-3, lr: float = 0.02,
                          progress: bool = False):
    """Latent recovery (paper §4.3): ``z* = argmin_z Σ_{x∈C} d_c(x, z)^2 + λ ||z||`` with Adam.

    ``decoder(x (B,N,2), z (B,D)) -> (B,N,2)``; ``target_points`` (B,N,2) normalized contour
    points; returns ``(z*, losses)`` where losses is the per-step objective (mean over points).
    """
    import torch
    from tqdm.auto import trange

    x = torch.as_tensor(target_points, dtype=z0.dtype)
    z = z0.detach().clone().requires_grad_(True)
    opt = torch.optim.Adam([z], lr=lr)
    losses = []
    for _ in trange(steps, desc="fit z", disable=not progress):
        opt.zero_grad()
        dc = decoder(x, z)[..., 0]
        loss = (dc ** 2).mean(1).sum() + lam * z.norm(dim=-1).sum()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    return z.detach(), np.array(losses)


def loop_error(mesh: PanelMesh, polygon: np.ndarray) -> float:
    """Max distance (normalized units) of the meshed loop vertices to a reference closed polyline."""
    return float(polyline_distance(mesh.boundary(), polygon).max()) if len(mesh.loop) else float("inf")

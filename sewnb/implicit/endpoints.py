"""Edge endpoints of a panel field and their places on the boundary loop (paper §3.1 "Inference", Eq. 5).

The endpoints of a panel's edges are the minima of its unsigned distance field ``d_p``:

1. candidates: the grid points with ``d_p < eps``;
2. descent ``Δx* = argmin d_p(x+Δx)`` (Eq. 5) with the step ``x <- x - d_p ∇d_p / |∇d_p|^2``,
   capped for the rounded minima of a learned field (:func:`_descent_step`); the descent runs
   in the same batched passes as the zero-level projection (:func:`sewnb.implicit.meshing.extract_meshes`);
3. DBSCAN clusters of the converged candidates, one centre each (:func:`_cluster_centres`), and
   optionally centres of one endpoint that DBSCAN split merged again (:func:`merge_by_ridge`);
4. each centre snapped to the closest point of the mesh's boundary loop, where it becomes its own
   loop vertex and splits the loop into edges (:func:`snap_to_loop`).

Steps 1-3 fit a field whose minima reach (nearly) zero. A decoder whose endpoint channel is a
heatmap (the grid decoder of :mod:`sewnb.models.vae`) has peaks of different heights instead, so its
d_p minima stop at different depths; for it the endpoints are the **local minima** of d_p on the
mesher's grid (non-maximum suppression of the heatmap, as keypoint detectors read theirs) below a
threshold, refined to sub-cell positions by a parabola through each minimum and its neighbours
(:func:`grid_minima`).
"""
from __future__ import annotations

import numpy as np

from ..core.errors import MeshingError
from .field_eval import _eval


# ----------------------------------------------------------------------------- detection on d_p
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


def grid_minima(dp: np.ndarray, tol: float, radius: int) -> np.ndarray:
    """Local minima of a d_p grid ``dp`` (R, R) (row = y, column = x, nodes over [-1, 1]^2) with
    ``d_p < tol`` that are the smallest value within ``radius`` nodes (a (2 radius + 1)^2 window),
    refined per axis by the parabola through the minimum and its two neighbours; (K, 2) as (x, y).
    Ties on a plateau keep one node of each connected run."""
    from scipy import ndimage

    r = dp.shape[0]
    low = (dp == ndimage.minimum_filter(dp, size=2 * int(radius) + 1, mode="nearest")) & (dp < tol)
    lab, n = ndimage.label(low)
    if n == 0:
        return np.zeros((0, 2))
    iy, ix = np.array(ndimage.minimum_position(dp, lab, np.arange(1, n + 1)), int).reshape(-1, 2).T
    h = 2.0 / (r - 1)

    def offset(m, c, p):  # vertex of the parabola through (-1, m), (0, c), (1, p), within half a cell
        den = m - 2 * c + p
        return np.clip(np.where(den > 1e-12, 0.5 * (m - p) / np.maximum(den, 1e-12), 0.0), -0.5, 0.5)

    ym, yp = np.clip(iy - 1, 0, r - 1), np.clip(iy + 1, 0, r - 1)
    xm, xp = np.clip(ix - 1, 0, r - 1), np.clip(ix + 1, 0, r - 1)
    dx = offset(dp[iy, xm], dp[iy, ix], dp[iy, xp])
    dy = offset(dp[ym, ix], dp[iy, ix], dp[yp, ix])
    return np.column_stack([-1.0 + (ix + dx) * h, -1.0 + (iy + dy) * h])


def _cluster_centres(points: np.ndarray, cluster_eps: float, min_samples: int) -> np.ndarray:
    """(k, 2) mean of each DBSCAN cluster of the converged candidates ``points`` (noise dropped)."""
    from sklearn.cluster import DBSCAN

    if len(points) == 0:
        return np.zeros((0, 2))
    lab = DBSCAN(eps=cluster_eps, min_samples=min_samples, algorithm="kd_tree").fit_predict(points)  # exact; ~2x "auto"
    ids = np.unique(lab[lab >= 0])
    return np.array([points[lab == i].mean(0) for i in ids]).reshape(-1, 2)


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


# ----------------------------------------------------------------------------- snapping to the loop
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
    vertices, faces, loop = vertices.copy(), faces.copy(), loop.copy()
    vertices, faces, loop, ids, kept, deep = _snap_near(vertices, faces, loop, centres, reach)
    if deep:  # spans between the attached endpoints, fixed before any deep centre is placed
        choice = _deep_choices(vertices, loop, ids, kept, deep, reach, sdf_grid)
        vertices, faces, loop = _attach_deep(vertices, faces, loop, ids, kept, deep, choice)
    where = {int(v): i for i, v in enumerate(loop)}
    pos = np.array([where[int(v)] for v in ids], dtype=np.int64)
    order = np.argsort(pos)
    return vertices, faces, loop, pos[order], np.array(kept).reshape(-1, 2)[order]


def _snap_near(vertices, faces, loop, centres, reach):
    """The first pass of :func:`snap_to_loop`: every centre near the loop, in turn, becomes a loop
    vertex (:func:`_attach_near`); centres deep inside the mesh are set aside and those of dropped
    pieces skipped. Returns ``(vertices, faces, loop, ids, kept, deep)``: the loop vertex of each
    attached centre, the attached centres and the deep ones."""
    from .fields import inside

    ids, kept, deep = [], [], []
    for c in np.asarray(centres, float).reshape(-1, 2):
        j, t, foot, d = _closest_on_loop(vertices, loop, c)
        outside = not inside(c[None], vertices[loop])[0]
        far = d > 1e-9 * max(reach, 1e-12) and d < 4 * reach and outside
        if not outside and d > 2 * reach:
            deep.append(c)
            continue
        if outside and d >= 4 * reach:   # an endpoint of a dropped piece, not of this panel
            continue
        vertices, faces, loop, vi = _attach_near(vertices, faces, loop, ids, c, (j, t, foot, d), far, reach)
        ids.append(vi)
        kept.append(c)
    return vertices, faces, loop, ids, kept, deep


def _attach_near(vertices, faces, loop, ids, c, closest, far, reach):
    """Centre ``c`` made a loop vertex at loop segment a->b = loop[j] -> loop[j+1], whose point
    ``foot`` at parameter ``t`` is the closest to ``c`` (distance ``d``; ``closest = (j, t, foot, d)``),
    by the rules of :func:`snap_to_loop`; ``ids`` are the loop vertices already taken by endpoints,
    ``far``: ``c`` lies outside the mesh within ``4 reach``. A moved vertex is moved in place.
    Returns ``(vertices, faces, loop, vi)``, ``vi`` the vertex now at the endpoint."""
    j, t, foot, d = closest
    ia, ib = int(loop[j]), int(loop[(j + 1) % len(loop)])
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
    return vertices, faces, loop, vi


def _deep_choices(vertices, loop, ids, kept, deep, reach, sdf_grid):
    """Where each deep centre of :func:`snap_to_loop` goes, with the spans between the attached
    endpoints (``ids`` at ``kept``) fixed: ``(loop vertex, None)``, the span's loop vertex nearest
    the centre, or ``(None, loop vertex)`` for an empty span (an edge after that vertex is split).
    With fewer than two attached endpoints, the nearest loop vertex. The span is the cheapest by
    :func:`_span_cost`."""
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
        cost = _span_cost(c, vertices, loop, spans, dl, near, E, reach, sdf_grid)
        k = int(np.argmin(cost)) if np.isfinite(cost).any() else int(np.argmin(near))
        sp = spans[k]
        choice.append((int(loop[sp[np.argmin(dl[sp])]]), None) if len(sp) else (None, int(loop[P[k]])))
    return choice


def _span_cost(c, vertices, loop, spans, dl, near, E, reach, sdf_grid):
    """Cost of putting the deep centre ``c`` into each span (``dl``: its distance to every loop
    vertex, ``near``: to the nearest of each span, ``E``: the span start endpoints, in order).
    With ``sdf_grid``, the max ``|d_c|`` on the straight path from ``c`` to the span's nearest
    loop vertex (a collapsed notch keeps it ~0); without, the length inserting ``c`` adds between
    the span's endpoints, for spans within ``3 reach`` of the nearest."""
    if sdf_grid is not None:   # the collapsed notch: |d_c| stays small from c to its loop end
        cost = np.full(len(spans), np.inf)
        for k in np.flatnonzero(np.isfinite(near)):
            v = vertices[loop[spans[k][np.argmin(dl[spans[k]])]]]
            seg = c + np.linspace(0, 1, 24)[:, None] * (v - c)
            cost[k] = np.abs(_bilinear(sdf_grid, seg)).max() + 1e-3 * near[k]
        return cost
    # fewest added length |a-c| + |c-b| - |a-b|
    En = np.roll(E, -1, 0)
    cost = np.linalg.norm(E - c, axis=1) + np.linalg.norm(En - c, axis=1) - np.linalg.norm(En - E, axis=1)
    cost[near > np.min(near) + 3 * reach] = np.inf
    return cost


def _attach_deep(vertices, faces, loop, ids, kept, deep, choice):
    """The deep centres placed at their :func:`_deep_choices`: a chosen vertex already taken (or an
    empty span) splits the boundary edge after it at its middle. Appends to ``ids`` and ``kept``;
    returns ``(vertices, faces, loop)``."""
    for c, (vid, after) in zip(deep, choice):
        if vid is None or vid in ids:  # no free loop vertex in the span: split an edge
            j = {int(v): i for i, v in enumerate(loop)}[after if vid is None else vid]
            mid = (vertices[loop[j]] + vertices[loop[(j + 1) % len(loop)]]) / 2
            vertices, faces, loop, vid = _split_boundary_edge(vertices, faces, loop, j, mid)
        ids.append(vid)
        kept.append(c)
    return vertices, faces, loop

"""From implicit fields to panel meshes (paper §3.1 "Inference").

1. A square grid mesh over [-1,1]^2 (two triangles per cell), the fields evaluated on it
   coarse-to-fine (:func:`grid_values`). Faces whose vertices all have ``d_c > 0`` are dropped;
   positive vertices of the remaining (crossing) faces are projected onto the zero level,
   ``v <- v - d_c(v) ∇d_c(v) / |∇d_c(v)|^2`` (the projection of §3.1, gradient normalised, which
   is the same step for an exact SDF), iterated ``n_project`` times.
2. Vertices the projection sent together are welded (:func:`weld`); the boundary loop is the
   chain of unpaired mesh edges, traced in order (CCW). The largest connected piece is kept;
   dropped pieces and extra loops (holes) are counted in ``info``.
3. Endpoints: the minima of ``d_p``, found by descent from the grid points with ``d_p < eps``
   (Eq. 5) in the same batched passes as the projection, clustered with DBSCAN and snapped to
   the loop, which they split into edges (:mod:`sewnb.implicit.endpoints`).
4. :func:`mesh_to_panel` turns a mesh back into a :class:`sewnb.pattern.Panel` in cm.

The differentiable vertices of Eq. 7 and the latent recovery are in
:mod:`sewnb.implicit.differentiable`. All field evaluations are batched over panels
(:mod:`sewnb.implicit.field_eval`): ``field_fn(x (B,N,2)) -> (B,N,2)``, or short rows of one
panel each for a field that sets ``accepts_rows``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from ..core.errors import ConfigError
from .endpoints import _cluster_centres, _descent_step, grid_minima, merge_by_ridge, snap_to_loop
from .field_eval import _eval, _eval_with_grad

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


# ----------------------------------------------------------------------------- extraction
def extract_meshes(field_fn, batch_size: int, resolution: int = DEFAULT_RESOLUTION, eps: float = 0.03,
                   n_project: int = 2, n_descent: int = 3, cluster_eps: float | None = None,
                   min_samples: int = 1, converge_tol: float | None = None, dtype=None,
                   coarse: int = 4, ridge_tol: float | None = None, ridge_radius: float = 0.15,
                   candidate_stride: int = 1, endpoint_mode: str = "descent",
                   minima_radius: float = 0.05) -> list[PanelMesh]:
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

    ``endpoint_mode="minima"`` (for a heatmap endpoint channel): the endpoints are the local
    minima of the grid's d_p below ``converge_tol`` at least ``minima_radius`` apart
    (:func:`sewnb.implicit.endpoints.grid_minima`), with no descent and no clustering.
    """
    import torch

    dtype = dtype or torch.float32
    h = 2.0 / (resolution - 1)
    cluster_eps = h / 4 if cluster_eps is None else cluster_eps
    converge_tol = eps / 4 if converge_tol is None else converge_tol
    if endpoint_mode not in ("descent", "minima"):
        raise ConfigError(f"endpoint_mode must be 'descent' or 'minima', got {endpoint_mode!r}")
    minima = endpoint_mode == "minima"
    vals = grid_values(field_fn, int(batch_size), resolution, dtype, eps, coarse)
    # minima mode: no descent candidates (a threshold below every d_p); the endpoints come from the grid below
    state = _start_state(vals, resolution, -1.0 if minima else eps, candidate_stride)
    _project_and_descend(field_fn, state, n_project, 0 if minima else n_descent, dtype)
    for b, s in enumerate(state):
        if minima:
            dp = vals[b, :, 1].reshape(resolution, resolution)
            s["converged"] = s["centres"] = grid_minima(dp, converge_tol, max(1, round(minima_radius / h)))
            continue
        ok = s["dp"] < converge_tol
        s["converged"] = s["pts"][ok]
        s["centres"] = _cluster_centres(s["converged"], cluster_eps, min_samples)
    if ridge_tol is not None:
        merged = merge_by_ridge(field_fn, [s["centres"] for s in state], ridge_tol, ridge_radius, dtype)
        for s, c in zip(state, merged):
            s["centres"] = c
    return [_finish(s) for s in state]


def _start_state(vals: np.ndarray, resolution: int, eps: float, candidate_stride: int) -> list[dict]:
    """Per panel, from its grid values ``vals[b]`` (R*R, 2): the grid faces that reach the zero
    level (a vertex with ``d_c <= 0``), the vertices of those faces to project (``d_c > 0``), the
    endpoint candidates (``d_p < eps`` on every ``candidate_stride``-th grid line) with their
    ``d_p``, and the grid's d_c (R, R)."""
    V, Fc = grid_mesh(resolution)
    h = 2.0 / (resolution - 1)
    on_stride = ((np.arange(resolution) % int(candidate_stride)) == 0)
    on_stride = (on_stride[:, None] & on_stride[None, :]).ravel()
    state = []
    for b in range(len(vals)):
        dc, dp = vals[b, :, 0], vals[b, :, 1]
        keep = (dc[Fc] <= 0).any(1)
        faces = Fc[keep]
        proj = _compact(faces, len(V))[0] if len(faces) else np.zeros(0, int)
        proj = proj[dc[proj] > 0]
        cand = np.flatnonzero((dp < eps) & on_stride)
        state.append(dict(faces=faces, verts=V.copy(), proj=proj, pts=V[cand].copy(), dp=dp[cand],
                          n_cand=len(cand), h=h, res=resolution, dc=dc.reshape(resolution, resolution)))
    return state


def _project_and_descend(field_fn, state: list[dict], n_project: int, n_descent: int, dtype) -> None:
    """``n_project`` steps of the projected vertices onto ``d_c = 0`` (:func:`_newton_step`) and
    ``n_descent`` steps of the endpoint candidates down ``d_p`` (:func:`_descent_step`), in place,
    one batched forward and backward pass for both per iteration; ``s["dp"]`` ends as each
    candidate's ``d_p`` before its last step."""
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
    from ..core.errors import PatternError
    from ..pattern import Panel

    if mesh.info.get("empty") or len(mesh.loop) < 3:
        raise PatternError("the field has no interior (empty mesh)", panel=name)
    pts, pos, verts = _panel_corners(mesh, frame, ccw, use_centres)
    kw = dict(translation=np.zeros(3) if translation is None else translation,
              rotation=np.zeros(3) if rotation is None else rotation, label=label)
    if not fit:
        return _polyline_panel(name, pts, pos, verts, kw)
    cell_cm = mesh.info.get("cell", 0.0) * frame.scale
    return Panel(name, verts, _fitted_edges(pts, pos, verts, cell_cm, tol_cm, rel_tol), **kw)


def untangle(panel):
    """A panel whose outline does not cross itself: a fitted curve that overshoots a corner or cuts
    across a neighbour (edge fits of a noisy loop can) is replaced by the straight line between its
    endpoints, the most-crossing curve first, until the loop is simple. The corners, and so the edge
    count, stay as detected. Returns ``(panel, n_straightened)``; a loop whose corners alone cross
    stays as it is (the validation reports it)."""
    from ..pattern import Edge

    if not panel.self_intersects():
        return panel, 0
    out, changed = panel.copy(), 0
    while out.self_intersects():
        curved = [i for i in out.crossing_edges() if out.edges[i].kind != "line"]
        if not curved:
            break
        e = out.edges[curved[0]]
        out.edges[curved[0]] = Edge(e.start, e.end, "line", (), e.label)
        changed += 1
    return out, changed


def _panel_corners(mesh: PanelMesh, frame, ccw: bool, use_centres: bool):
    """The loop in cm in the written direction (n, 2), the corners' loop positions (at least 3,
    starting at the corner nearest the frame's origin) and the corner points (the UDF's centres
    where ``use_centres``, else the loop's points), for :func:`mesh_to_panel`."""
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
    return pts, np.roll(pos, -first), np.roll(verts, -first, axis=0)


def _polyline_panel(name: str, pts: np.ndarray, pos: np.ndarray, verts: np.ndarray, kw: dict):
    """The ``fit=False`` panel of :func:`mesh_to_panel`: every loop point a vertex (the corners at
    ``verts``), joined by lines labelled ``"seg<k>"`` after the detected edge k they belong to."""
    from ..pattern import Edge, Panel

    n = len(pts)
    order = np.arange(pos[0], pos[0] + n) % n
    poly = pts[order].copy()
    at = (pos - pos[0]) % n
    poly[at] = verts
    seg_of = np.searchsorted(at, np.arange(n), side="right") - 1
    edges = [Edge(i, (i + 1) % n, "line", (), f"seg{int(seg_of[i])}") for i in range(n)]
    return Panel(name, poly, edges, **kw)


def _fitted_edges(pts: np.ndarray, pos: np.ndarray, verts: np.ndarray, cell_cm: float, tol_cm: float,
                  rel_tol: float) -> list:
    """The ``fit=True`` edges of :func:`mesh_to_panel`: the loop points between corners k and k+1
    (corner points at the ends) fitted to one :class:`sewnb.pattern.Edge` each; an edge shorter
    than two grid cells (``cell_cm``) is a line."""
    from ..pattern import Edge
    from .edge_fit import ORDER, fit_edge

    n, K = len(pts), len(pos)
    # a corner far from its loop vertex (a dart tip the grid did not resolve): loop points of its
    # two edges closer to that vertex than twice the gap zigzag in the unresolved notch; leave them out
    gap = np.linalg.norm(verts - pts[pos], axis=1)
    detached = gap > 2 * cell_cm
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
    return edges

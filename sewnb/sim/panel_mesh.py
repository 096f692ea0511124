"""Panel triangulation at a cm resolution and assembly of a garment mesh with its seams.

* :func:`triangulate_panel` meshes a true panel: its boundary is sampled uniformly in arc length
  per edge (the number of segments per edge is given, so stitched edges can match), interior
  points lie on a hexagonal lattice of spacing ``h`` (kept > 0.55 h from the boundary), and a
  Delaunay triangulation is clipped to the panel. Boundary edges are checked to be present.
* :func:`seam_segment_counts` gives each edge ``ceil(length / h)`` segments, stitched edges
  (connected through stitches) the maximum over the connected group, so both sides of a seam
  have the same vertex count (for gathers the shorter side is sampled more densely).
* :func:`assemble` accepts any per-panel :class:`PanelMesh` (vertices2d, faces, one vertex chain
  per edge) - from :func:`triangulate_panel` or from the implicit meshing of decoded panels -
  and builds a :class:`GarmentMesh`: rest 2D positions, 3D placement ``R [x, y, 0] + T``, seam
  constraints and attachment labels. Equal chains are paired vertex to vertex; unequal chains
  pair every vertex with the point at the same arc-length fraction of the other side.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.errors import PatternError
from ..core.unionfind import UnionFind

ATTACH_LABELS = ("lower_interface", "strapless_top")


def mesh_edges(faces: np.ndarray) -> np.ndarray:
    """Unique undirected edges (E, 2) of a triangle list (F, 3), each as (low, high)."""
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    return np.unique(np.sort(e, 1), axis=0)


@dataclass
class PanelMesh:
    """A panel's 2D mesh: ``vertices`` (n, 2) cm in the panel frame, ``faces`` (m, 3) oriented
    like the panel loop, ``chains[i]`` = vertex indices along edge i from its start to its end."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    chains: list


@dataclass
class GarmentMesh:
    """Panels' meshes concatenated (seam vertices are NOT merged; seams are constraints)."""

    rest2d: np.ndarray          # (V, 2) rest position in the vertex's own panel frame
    x0: np.ndarray              # (V, 3) 3D placement
    faces: np.ndarray           # (F, 3)
    panel_of_vertex: np.ndarray  # (V,)
    panel_names: list
    seams: np.ndarray           # (S, 3) int: vertex i, j, k; constraint x_i = (1 - t) x_j + t x_k
    seam_t: np.ndarray          # (S,)
    attach: np.ndarray          # (V,) bool: vertex on an attachment-labelled edge
    boundary: np.ndarray = field(default=None)  # (V,) bool: vertex on a panel boundary
    resolution: float = 2.0

    @property
    def n_vertices(self) -> int:
        return len(self.rest2d)

    def edges(self) -> np.ndarray:
        """Unique undirected mesh edges (E, 2)."""
        return mesh_edges(self.faces)

    def weld_map(self) -> np.ndarray:
        """(V,) representative vertex of each seam-welded group (pairs with t in {0, 1}): the
        group's smallest vertex index."""
        groups = UnionFind(self.n_vertices)
        for (i, j, k), t in zip(self.seams, self.seam_t):
            if min(t, 1 - t) < 1e-6:
                groups.union(i, j if t < 0.5 else k)
        return groups.roots()

    def welded(self, x: np.ndarray):
        """(vertices, faces, index map) of ``x`` with seam pairs merged (mean position)."""
        rep = self.weld_map()
        uniq, inv = np.unique(rep, return_inverse=True)
        v = np.zeros((len(uniq), 3))
        np.add.at(v, inv, x)
        v /= np.bincount(inv, minlength=len(uniq))[:, None]
        f = inv[self.faces]
        f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])]
        return v, f, inv


# --------------------------------------------------------------------------- triangulation
def _hex_lattice(bbox, h):
    xmin, ymin, xmax, ymax = bbox
    dy = h * np.sqrt(3) / 2
    ys = np.arange(ymin + dy / 2, ymax, dy)
    xs = np.arange(xmin + h / 2, xmax, h)
    X, Y = np.meshgrid(xs, ys)
    X = X + (np.arange(len(ys)) % 2)[:, None] * h / 2
    return np.stack([X.ravel(), Y.ravel()], 1)


def triangulate_polygon(boundary: np.ndarray, h: float, smooth: int = 4, name: str = "?"):
    """Quality triangles (about ``h`` cm) inside the closed loop ``boundary`` (m, 2).

    The boundary points are kept as the first m vertices and every boundary segment is a mesh
    edge. Faces are oriented like the loop. Raises :class:`PatternError` if that fails."""
    import shapely
    from scipy.spatial import Delaunay

    m = len(boundary)
    if m < 3:
        raise PatternError("panel boundary has fewer than 3 points", panel=name)
    poly = shapely.Polygon(boundary)
    if not poly.is_valid or poly.area <= 0:
        raise PatternError("panel boundary is not a simple polygon", panel=name)
    ring = shapely.LinearRing(boundary)
    interior = _hex_lattice(poly.bounds, h)
    if len(interior):
        keep = shapely.contains_xy(poly, interior[:, 0], interior[:, 1])
        interior = interior[keep]
        dist = shapely.distance(ring, shapely.points(interior)) if len(interior) else np.zeros(0)
        interior = interior[dist > 0.55 * h]
    # ghost points on an outward offset keep panel points off the convex hull (collinear hull
    # points would give degenerate or missing triangles); they are dropped after clipping
    ghost_ring = poly.buffer(0.7 * h).exterior
    ghost = shapely.get_coordinates(shapely.line_interpolate_point(
        ghost_ring, np.arange(0, ghost_ring.length, h)))
    seg = np.stack([np.arange(m), (np.arange(m) + 1) % m], 1)
    pts = np.concatenate([boundary, interior])
    allp = np.concatenate([pts, ghost])
    tri = _recover_segments(allp, Delaunay(allp).simplices, seg, name)
    tri = tri[(tri < len(pts)).all(1)]
    cen = pts[tri].mean(1)
    tri = tri[shapely.contains_xy(poly, cen[:, 0], cen[:, 1])]
    tri = tri[np.abs(_signed_areas(pts, tri)) > 1e-9 * h * h]
    sign = np.sign(shapely.Polygon(boundary).exterior.is_ccw - 0.5)
    a = _signed_areas(pts, tri)
    tri = np.where((np.sign(a) == sign)[:, None], tri, tri[:, [0, 2, 1]])
    pts = _smooth_interior(pts, tri, m, smooth, sign)
    return pts, tri


def _orient(a, b, c):
    return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])


def _crosses(p, q, a, b):
    """Segments pq and ab cross properly (vectorised over p, q)."""
    o1, o2 = _orient(p, q, a), _orient(p, q, b)
    o3, o4 = _orient(a, b, p), _orient(a, b, q)
    return (o1 * o2 < 0) & (o3 * o4 < 0)


def _recover_segments(pts, tri, seg, name="?", max_flips=5000):
    """Make every boundary segment a triangulation edge by flipping crossing edges whose two
    triangles form a convex quad (Sloan's segment recovery for constrained triangulations)."""
    tri = tri.copy()
    flips = 0
    for a, b in seg:
        while True:
            e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
            if ((e[:, 0] == a) & (e[:, 1] == b) | (e[:, 0] == b) & (e[:, 1] == a)).any():
                break
            cand = ~np.isin(e, [a, b]).any(1)
            cand &= _crosses(pts[e[:, 0]], pts[e[:, 1]], pts[a], pts[b])
            cross = np.unique(np.sort(e[cand], 1), axis=0)
            flipped = False
            for p, q in cross:
                ts = np.where((tri == p).any(1) & (tri == q).any(1))[0]
                if len(ts) != 2:
                    continue
                r = [v for v in tri[ts[0]] if v != p and v != q][0]
                s_ = [v for v in tri[ts[1]] if v != p and v != q][0]
                if not _crosses(pts[p], pts[q], pts[r], pts[s_]):
                    continue  # quad not convex
                tri[ts[0]] = [r, s_, p]
                tri[ts[1]] = [s_, r, q]
                flipped = True
                flips += 1
                break
            if not flipped or flips > max_flips:
                raise PatternError("triangulation cannot recover a boundary segment", panel=name)
    return tri


def _signed_areas(pts, tri):
    p0, p1, p2 = pts[tri[:, 0]], pts[tri[:, 1]], pts[tri[:, 2]]
    d1, d2 = p1 - p0, p2 - p0
    return 0.5 * (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])


def _smooth_interior(pts, tri, n_fixed, iters, sign):
    """Laplacian smoothing of interior vertices; a step that flips a triangle is undone."""
    if iters <= 0 or len(pts) == n_fixed:
        return pts
    e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    e = np.concatenate([e, e[:, ::-1]])
    deg = np.bincount(e[:, 0], minlength=len(pts))
    for _ in range(iters):
        acc = np.zeros_like(pts)
        np.add.at(acc, e[:, 0], pts[e[:, 1]])
        new = pts.copy()
        new[n_fixed:] = 0.5 * pts[n_fixed:] + 0.5 * acc[n_fixed:] / np.maximum(deg[n_fixed:, None], 1)
        if (np.sign(_signed_areas(new, tri)) != sign).any():
            break
        pts = new
    return pts


def triangulate_panel(panel, segments: list[int], h: float) -> PanelMesh:
    """Mesh a true panel with ``segments[i]`` boundary segments on edge i."""
    parts, chains, start = [], [], 0
    n_b = int(sum(segments))
    for i, n in enumerate(segments):
        pts = panel.edge_sample(i, n=int(n) + 1)
        parts.append(pts[:-1])
        chains.append((start + np.arange(int(n) + 1)) % n_b)
        start += int(n)
    boundary = np.concatenate(parts)
    v, f = triangulate_polygon(boundary, h, name=panel.name)
    return PanelMesh(panel.name, v, f, chains)


def seam_segment_counts(pattern, h: float) -> dict:
    """Segments per (panel, edge): ceil(length / h), shared across stitched edge groups."""
    keys, n = {}, []
    for name, p in pattern.panels.items():
        for i, L in enumerate(p.edge_lengths()):
            keys[(name, i)] = len(n)
            n.append(max(1, int(np.ceil(L / h - 1e-9))))
    groups = UnionFind(len(n))
    for st in pattern.stitches:
        for side in (st.a, st.b):
            if side not in keys:
                raise PatternError(f"stitch names a missing edge {side}", panel=side[0], edge=side[1])
        groups.union(keys[st.a], keys[st.b])
    root = groups.roots()
    best = {}
    for i, r in enumerate(root):
        best[r] = max(best.get(r, 0), n[i])
    return {k: best[root[i]] for k, i in keys.items()}


def mesh_panels(pattern, resolution: float = 2.0) -> dict:
    """:class:`PanelMesh` of every panel at ``resolution`` cm with matched seam counts."""
    counts = seam_segment_counts(pattern, resolution)
    return {name: triangulate_panel(p, [counts[(name, i)] for i in range(p.n_edges)], resolution)
            for name, p in pattern.panels.items()}


# --------------------------------------------------------------------------- assembly
def _chain_fractions(v2d, chain):
    seg = np.linalg.norm(np.diff(v2d[chain], axis=0), axis=1)
    c = np.concatenate([[0.0], np.cumsum(seg)])
    return c / max(c[-1], 1e-12)


def _pair_chains(ca, fa, cb, fb):
    """Constraint rows (i, j, k, t): every vertex of one chain at its fraction on the other."""
    if len(ca) == len(cb):
        return [(i, j, j, 0.0) for i, j in zip(ca, cb)]
    rows = []
    for src, fs, dst, fd in ((ca, fa, cb, fb), (cb, fb, ca, fa)):
        k = np.clip(np.searchsorted(fd, fs, side="right") - 1, 0, len(dst) - 2)
        t = (fs - fd[k]) / np.maximum(fd[k + 1] - fd[k], 1e-12)
        rows += [(int(s), int(dst[a]), int(dst[a + 1]), float(np.clip(tt, 0, 1))) for s, a, tt in zip(src, k, t)]
    return rows


def assemble(pattern, panel_meshes: dict, resolution: float = 2.0) -> GarmentMesh:
    """Garment mesh from per-panel meshes, placed in 3D, with seam constraints."""
    names = [n for n in pattern.panels if n in panel_meshes]
    missing = [n for n in pattern.panels if n not in panel_meshes]
    if missing:
        raise PatternError(f"no mesh for panel(s) {missing}", panel=missing[0])
    offs, rest, x0, faces, pov, attach, bnd = {}, [], [], [], [], [], []
    o = 0
    for pi, name in enumerate(names):
        pm, panel = panel_meshes[name], pattern.panels[name]
        offs[name] = o
        rest.append(pm.vertices)
        x0.append(panel.to_world(pm.vertices))
        faces.append(pm.faces + o)
        pov.append(np.full(len(pm.vertices), pi))
        a = np.zeros(len(pm.vertices), bool)
        b = np.zeros(len(pm.vertices), bool)
        for ei, ch in enumerate(pm.chains):
            b[ch] = True
            if ei < len(panel.edges) and panel.edges[ei].label in ATTACH_LABELS:
                a[ch] = True
        attach.append(a)
        bnd.append(b)
        o += len(pm.vertices)
    rows = []
    for st in pattern.stitches:
        (na, ea), (nb, eb) = st.a, st.b
        for nm, ei in (st.a, st.b):
            if ei >= len(panel_meshes[nm].chains):
                raise PatternError(f"stitch names edge {ei} of a panel with {len(panel_meshes[nm].chains)} edges",
                                   panel=nm, edge=ei)
        ca = panel_meshes[na].chains[ea]
        cb = panel_meshes[nb].chains[eb]
        if not st.right_wrong:
            ca = ca[::-1]  # default: end of side 0 joins the start of side 1
        fa = _chain_fractions(panel_meshes[na].vertices, ca)
        fb = _chain_fractions(panel_meshes[nb].vertices, cb)
        rows += [(i + offs[na], j + offs[nb], k + offs[nb], t) if src_a
                 else (i + offs[nb], j + offs[na], k + offs[na], t)
                 for (i, j, k, t), src_a in _tag_rows(_pair_chains(ca, fa, cb, fb), len(ca), len(cb))]
    seams = np.array([r[:3] for r in rows], np.int64).reshape(-1, 3)
    seam_t = np.array([r[3] for r in rows], float)
    return GarmentMesh(np.concatenate(rest), np.concatenate(x0), np.concatenate(faces), np.concatenate(pov),
                       names, seams, seam_t, np.concatenate(attach), np.concatenate(bnd), resolution)


def _tag_rows(rows, na, nb):
    """Mark which rows start from chain a (the first len(a) rows, or all when counts match)."""
    if na == nb:
        return [(r, True) for r in rows]
    return [(r, idx < na) for idx, r in enumerate(rows)]


def garment_mesh(pattern, resolution: float = 2.0) -> GarmentMesh:
    """Triangulate every panel at ``resolution`` cm and assemble (build failures raise
    :class:`PatternError` naming the panel)."""
    return assemble(pattern, mesh_panels(pattern, resolution), resolution)


def triangle_quality(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """``q = 4 sqrt(3) A / (l1^2 + l2^2 + l3^2)`` per triangle (1 = equilateral; docs/ARCHITECTURE.md §6)."""
    p0, p1, p2 = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    if v.shape[1] == 2:
        A = np.abs(_signed_areas(v, f))
    else:
        A = 0.5 * np.linalg.norm(np.cross(p1 - p0, p2 - p0), axis=1)
    l2 = ((p1 - p0) ** 2).sum(1) + ((p2 - p1) ** 2).sum(1) + ((p0 - p2) ** 2).sum(1)
    return 4 * np.sqrt(3) * A / np.maximum(l2, 1e-12)

"""Signed distances baked on a regular grid, and the zero level of such a grid as a mesh.

An :class:`SDFGrid` holds a body's signed distance (cm, negative inside; the frame of
docs/ARCHITECTURE.md §3) sampled at the nodes of a regular grid. The drape queries it with
trilinear interpolation: :meth:`SDFGrid.query` in numpy (distance and gradient) and
:meth:`SDFGrid.query_torch` in torch (``grid_sample``, differentiable). Outside the grid box the
distance grows with the distance to the box. :meth:`SDFGrid.cached` bakes a grid from any
distance function and caches it in ``sewnb.cache_dir()`` under a key; :meth:`SDFGrid.closed`
gives the grid of the body closed by a ball (slits narrower than its diameter filled).

:func:`surface_nets` extracts the zero level of a grid as a triangle mesh, and
:func:`project_to_zero` moves vertices onto the zero level of an exact SDF by Newton steps.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import torch


class SDFGrid:
    """Signed distance sampled on a regular grid; trilinear queries (numpy or torch)."""

    def __init__(self, values: np.ndarray, origin, spacing: float, key: str | None = None):
        self.values = np.ascontiguousarray(values, dtype=np.float32)  # (nx, ny, nz)
        self.origin = np.asarray(origin, np.float64)
        self.spacing = float(spacing)
        self.key = key  # the cache key it was baked under (None: not cached)
        self.closed_r = 0.0  # > 0: the values are a closing by this radius (closed())
        self._torch = None

    @property
    def shape(self):
        return self.values.shape

    @classmethod
    def cached(cls, key: str, spacing: float, bounds: np.ndarray, fn, cache: bool = True):
        from ..core.config import cache_dir
        from ..core.fileio import atomic_open

        path = Path(cache_dir()) / "sdf" / f"{key}_h{spacing:g}.npz"
        if cache and path.exists():
            z = np.load(path)
            return cls(z["values"], z["origin"], float(z["spacing"]), key)
        lo, hi = bounds
        n = np.ceil((hi - lo) / spacing).astype(int) + 1
        axes = [lo[i] + spacing * np.arange(n[i]) for i in range(3)]
        pts = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
        vals = fn(pts).reshape(tuple(n))
        g = cls(vals, lo, spacing, key)
        if cache:
            with atomic_open(path, "wb") as f:
                np.savez(f, values=g.values, origin=g.origin, spacing=g.spacing)
        return g

    def closed(self, r: float, band: float = 4.0) -> SDFGrid:
        """The SDF of the body closed by a ball of radius ``r`` (dilated by r, then eroded by
        r): slits and notches narrower than ``2 r`` are filled (between the thighs, the
        crotch, the armpits), convex parts are unchanged. With ``e(x)`` the distance to the
        outside of the dilation ``{d >= r}``, the closed body's SDF is ``d`` where ``d >= r``
        and ``r - e`` (a lower bound of the distance to it) elsewhere; ``e`` is the distance
        to the tangent plane of the nearest of dense samples of the ``d = r`` level set (exact
        for planes; KD-tree), for grid points above
        ``-band`` (deeper ones keep ``d``). The result never exceeds ``d``, so a point
        outside the closed body is outside the body. Cached next to the grid."""
        if r <= 0 or self.closed_r >= r:
            return self
        from ..core.config import cache_dir
        from ..core.fileio import atomic_open

        path = Path(cache_dir()) / "sdf" / f"{self.key}_h{self.spacing:g}_closed{r:g}.npz" if self.key else None
        if path is not None and path.exists():
            g = SDFGrid(np.load(path)["values"], self.origin, self.spacing, f"{self.key}_closed{r:g}")
            g.closed_r = r
            return g
        import trimesh

        from ..core.spatial import kdtree

        V = self.values.astype(np.float64)
        sel = (V < r) & (V > -band)
        if not sel.any():
            return self
        v, f = surface_nets(self.values - r, self.origin, self.spacing)
        if not len(f):
            return self
        mesh = trimesh.Trimesh(v, f, process=False)
        n = int(np.ceil(mesh.area / (0.25 * self.spacing) ** 2))
        pts, fid = trimesh.sample.sample_surface(mesh, n, seed=np.random.default_rng(0))
        idx = np.argwhere(sel)
        x = self.origin + self.spacing * idx
        e, j = kdtree(pts).query(x)
        along = np.abs(((x - pts[j]) * mesh.face_normals[fid[j]]).sum(1))  # to the sample's tangent plane
        e = np.where(along > 0.9 * e, along, e)
        out = V.copy()
        out[sel] = np.minimum(V[sel], r - e)
        g = SDFGrid(out, self.origin, self.spacing, f"{self.key}_closed{r:g}" if self.key else None)
        g.closed_r = r
        if path is not None:
            with atomic_open(path, "wb") as fh:
                np.savez(fh, values=g.values)
        return g

    def query(self, p: np.ndarray, with_grad: bool = True):
        """Trilinear SDF (and its gradient) at points (N, 3); outside the grid the distance
        grows with the distance to the grid box."""
        p = np.asarray(p, np.float64)
        u = (p - self.origin) / self.spacing
        n = np.array(self.values.shape)
        uc = np.clip(u, 0, n - 1 - 1e-6)
        i = np.floor(np.nan_to_num(uc)).astype(np.int64)  # NaN points give NaN distances
        f = uc - i
        s0, s1 = n[1] * n[2], n[2]  # the 8 corners in one gather from the flat values
        corners = np.array([a * s0 + b * s1 + cc for a in (0, 1) for b in (0, 1) for cc in (0, 1)])
        base = i[:, 0] * s0 + i[:, 1] * s1 + i[:, 2]
        c = self.values.ravel()[base[:, None] + corners].astype(np.float64).reshape(-1, 2, 2, 2)
        fx, fy, fz = f[:, 0:1, None], f[:, 1], f[:, 2]
        cx = c[:, 0] * (1 - fx) + c[:, 1] * fx  # (N,2,2) over y,z
        cy = cx[:, 0] * (1 - fy[:, None]) + cx[:, 1] * fy[:, None]  # (N,2) over z
        d = cy[:, 0] * (1 - fz) + cy[:, 1] * fz
        outside = np.linalg.norm((u - uc) * self.spacing, axis=1)
        d = d + outside + np.where(np.isfinite(p).all(1), 0.0, np.nan)
        if not with_grad:
            return d
        gz = cy[:, 1] - cy[:, 0]
        gy = (cx[:, 1] - cx[:, 0])
        gy = gy[:, 0] * (1 - fz) + gy[:, 1] * fz
        dxz = c[:, 1] - c[:, 0]  # (N,2,2)
        dxz = dxz[:, 0] * (1 - fy[:, None]) + dxz[:, 1] * fy[:, None]
        gx = dxz[:, 0] * (1 - fz) + dxz[:, 1] * fz
        g = np.stack([gx, gy, gz], 1) / self.spacing
        return d, g

    def query_torch(self, p: torch.Tensor) -> torch.Tensor:
        """Differentiable trilinear SDF at points (N, 3) via ``grid_sample``."""
        if self._torch is None:
            self._torch = torch.from_numpy(self.values).permute(2, 1, 0)[None, None]  # (1,1,z,y,x)
        n = torch.tensor(self.values.shape, dtype=p.dtype)
        u = (p - torch.as_tensor(self.origin, dtype=p.dtype)) / self.spacing
        g = 2 * u / (n - 1) - 1
        V = self._torch.to(p.dtype)
        d = torch.nn.functional.grid_sample(V, g.reshape(1, -1, 1, 1, 3), mode="bilinear",
                                            padding_mode="border", align_corners=True).reshape(-1)
        uc = torch.minimum(torch.maximum(u, torch.zeros_like(u)), n - 1)
        out = (((u - uc) * self.spacing) ** 2).sum(-1)
        return d + torch.sqrt(out + 1e-12) - 1e-6  # smooth at 0: twice differentiable


# --------------------------------------------------------------------------- iso-surfaces
def surface_nets(values: np.ndarray, origin, spacing: float):
    """Zero level of a grid as a quad-dominant mesh (naive surface nets, split to triangles).

    One vertex per cell with a sign change (mean of its edge crossings); one quad per grid
    edge with a sign change, joining the four cells around it, oriented outward.
    """
    v = values
    inside = v < 0
    nx, ny, nz = v.shape
    corners = np.array([[a, b, c] for a in (0, 1) for b in (0, 1) for c in (0, 1)])
    cell_edges = [(i, j) for i in range(8) for j in range(i + 1, 8) if np.abs(corners[i] - corners[j]).sum() == 1]
    cv = np.stack([v[a:nx - 1 + a, b:ny - 1 + b, c:nz - 1 + c] for a, b, c in corners], -1)  # cells x 8
    cin = cv < 0
    active = cin.any(-1) & ~cin.all(-1)
    idx = np.full(active.shape, -1, np.int64)
    cells = np.argwhere(active)
    idx[active] = np.arange(len(cells))
    cva = cv[active]
    acc = np.zeros((len(cells), 3))
    cnt = np.zeros(len(cells))
    for i, j in cell_edges:
        a, b = cva[:, i], cva[:, j]
        cross = (a < 0) != (b < 0)
        t = np.where(cross, a / np.where(cross, a - b, 1.0), 0.0)
        pos = corners[i] + t[:, None] * (corners[j] - corners[i])
        acc += np.where(cross[:, None], pos, 0)
        cnt += cross
    verts = (cells + acc / np.maximum(cnt, 1)[:, None]) * spacing + np.asarray(origin)
    faces = []
    for axis in range(3):
        o1, o2 = [(a) for a in range(3) if a != axis]
        sl_a = [slice(None)] * 3
        sl_b = [slice(None)] * 3
        sl_a[axis] = slice(0, -1)
        sl_b[axis] = slice(1, None)
        ia, ib = inside[tuple(sl_a)], inside[tuple(sl_b)]
        edge = ia != ib
        # interior edges only: the four surrounding cells must exist
        e = np.argwhere(edge)
        ok = (e[:, o1] >= 1) & (e[:, o2] >= 1) & (e[:, o1] < v.shape[o1] - 1) & (e[:, o2] < v.shape[o2] - 1)
        ok &= e[:, axis] < v.shape[axis] - 1
        e = e[ok]
        flip = ia[tuple(e.T)]  # inside -> outside along +axis
        def cell(d1, d2):
            c = e.copy()
            c[:, o1] -= d1
            c[:, o2] -= d2
            return idx[tuple(c.T)]
        q = np.stack([cell(1, 1), cell(0, 1), cell(0, 0), cell(1, 0)], 1)
        q = np.where(flip[:, None], q, q[:, ::-1])
        if axis == 1:
            q = q[:, ::-1]
        faces.append(np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]]))
    f = np.concatenate(faces)
    f = f[(f >= 0).all(1)]
    return verts, f


def project_to_zero(v: np.ndarray, sdf, grad, steps: int = 3) -> np.ndarray:
    """Newton steps ``v <- v - d(v) grad d / |grad d|^2`` onto the zero level."""
    for _ in range(steps):
        d = sdf(v)
        g = grad(v)
        g2 = np.maximum((g * g).sum(1, keepdims=True), 1e-6)
        v = v - np.clip(d[:, None], -1.0, 1.0) * g / g2
    return v

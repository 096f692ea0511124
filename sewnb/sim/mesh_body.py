"""A body given as a triangle mesh (an OBJ or PLY file, e.g. GarmentCode's bodies) for collisions.

:class:`MeshBody` loads the mesh with trimesh, converting metres to cm (GarmentCode's bodies are
in metres; the frame is that of docs/ARCHITECTURE.md §3), and bakes its signed distance to an
:class:`~sewnb.sim.sdf_grid.SDFGrid`: the distance to dense surface samples
(:func:`surface_samples`, KD-tree), signed by the nearest sample's normal, cached by the file's
hash. A mesh body cannot be re-posed or morphed by measurements.
"""
from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import torch

from ..core.errors import SewnbError
from .sdf_grid import SDFGrid


def surface_samples(mesh, n: int, seed: int = 0):
    import trimesh

    pts, fid = trimesh.sample.sample_surface(mesh, n, seed=np.random.default_rng(seed))
    return pts, mesh.face_normals[fid]


class MeshBody:
    """A body given as a triangle mesh (e.g. GarmentCode's OBJ, metres -> cm) for collisions.

    The SDF grid uses the distance to dense surface samples (KD-tree) with the sign of the
    nearest sample's normal, so it is fast (seconds) and cached by file hash.
    """

    kind = "mesh"

    def __init__(self, path, scale: float | None = None):
        import trimesh

        self.path = Path(path)
        if not self.path.exists():
            raise SewnbError(f"body mesh not found: {self.path}", file=str(self.path))
        mesh = trimesh.load(self.path, process=False, force="mesh")
        if scale is None:  # GarmentCode bodies are in metres
            scale = 100.0 if mesh.extents.max() < 5.0 else 1.0
        mesh.apply_scale(scale)
        self.scale = scale
        self.name = self.path.stem
        self.trimesh = mesh
        self._grid = None

    def key(self) -> str:
        return "mesh_" + hashlib.sha1(self.path.read_bytes() + str(self.scale).encode()).hexdigest()[:16]

    def bounds(self, margin: float = 5.0) -> np.ndarray:
        return self.trimesh.bounds + np.array([[-margin], [margin]])

    def sdf_numpy(self, p: np.ndarray, n_samples: int = 400_000, band: float = 4.0) -> np.ndarray:
        """Distance to dense surface samples, signed by the nearest sample's normal. Within
        ``band`` cm a dense KD-tree; farther a coarse one (a KD-tree query far from a surface
        sampled this densely is pathologically slow)."""
        from ..core.spatial import kdtree

        p = np.asarray(p, np.float64)
        pts, nrm = surface_samples(self.trimesh, n_samples, seed=0)
        d, j = kdtree(pts).query(p, distance_upper_bound=band)
        far = ~np.isfinite(d)
        if far.any():
            step = max(1, n_samples // 20_000)
            d[far], jf = kdtree(pts[::step]).query(p[far])
            j[far] = jf * step
        sign = np.sign(((p - pts[j]) * nrm[j]).sum(1))
        sign[sign == 0] = 1
        return (d * sign).astype(np.float32)

    def grid(self, spacing: float = 1.0, cache: bool = True) -> SDFGrid:
        return SDFGrid.cached(self.key(), spacing, self.bounds(), self.sdf_numpy, cache)

    def sdf(self, p) -> torch.Tensor:
        return self.grid().query_torch(torch.as_tensor(p, dtype=torch.float32))

    def mesh(self, spacing: float = 1.0):
        return self.trimesh

"""Front/back images of body + garment by ray casting (trimesh; embree when installed).

An orthographic camera looks along -Z (``front``: the body faces +Z) or +Z (``back``, image
mirrored so the viewer's left is the body's left as seen from behind). One ray per pixel hits
the first triangle; modes:

* ``shaded``  - RGB, Lambert + ambient with smoothly interpolated, camera-facing normals;
* ``silhouette`` - integer label map (0 background, 1 body, 2 garment, ...);
* ``normal``  - camera-space normals mapped to [0, 1] RGB (background 0).
"""
from __future__ import annotations

import numpy as np

VIEWS = ("front", "back")
MODES = ("shaded", "silhouette", "normal")
BODY_COLOR = (0.82, 0.74, 0.68)
GARMENT_COLOR = (0.30, 0.45, 0.75)


def camera(view: str, size: int, center=(0.0, 87.0), extent: float = 184.0):
    """Ray origins/directions (size*size, 3) of an orthographic camera; row 0 is the top."""
    if view not in VIEWS:
        from ..core.errors import ConfigError

        raise ConfigError(f"unknown view {view!r}; choose from {VIEWS}")
    s = (np.arange(size) + 0.5) / size - 0.5
    u, v = np.meshgrid(s * extent, -s * extent)  # u: image right, v: image up
    sign = 1.0 if view == "front" else -1.0
    x = center[0] + sign * u
    y = center[1] + v
    z = np.full_like(x, 200.0 * sign)
    origins = np.stack([x, y, z], -1).reshape(-1, 3)
    dirs = np.tile([0.0, 0.0, -sign], (origins.shape[0], 1))
    return origins, dirs


def _combine(meshes):
    import trimesh

    parts = [m for m in meshes if m is not None and len(m.faces)]
    labels = np.concatenate([np.full(len(m.faces), i + 1) for i, m in enumerate(parts)])
    return trimesh.util.concatenate(parts), labels


def render(meshes, view: str = "front", size: int = 256, mode: str = "shaded", colors=None,
           center=(0.0, 87.0), extent: float = 184.0) -> np.ndarray:
    """Ray-cast ``meshes`` (list of trimesh.Trimesh: body first, then garment(s)).

    Returns (size, size, 3) float RGB in [0, 1] (shaded/normal) or (size, size) int labels."""
    import trimesh

    if mode not in MODES:
        from ..core.errors import ConfigError

        raise ConfigError(f"unknown render mode {mode!r}; choose from {MODES}")
    mesh, labels = _combine(meshes)
    origins, dirs = camera(view, size, center, extent)
    try:
        from trimesh.ray.ray_pyembree import RayMeshIntersector
        ray = RayMeshIntersector(mesh)
    except Exception:  # noqa: BLE001 - embree not installed: trimesh's numpy intersector
        ray = trimesh.ray.ray_triangle.RayMeshIntersector(mesh)
    tri, rid, loc = ray.intersects_id(origins, dirs, multiple_hits=False, return_locations=True)
    n_pix = size * size
    if mode == "silhouette":
        out = np.zeros(n_pix, np.int64)
        out[rid] = labels[tri]
        return out.reshape(size, size)
    bary = trimesh.triangles.points_to_barycentric(mesh.triangles[tri], loc)
    vn = mesh.vertex_normals[mesh.faces[tri]]  # (k,3,3)
    n = (bary[:, :, None] * vn).sum(1)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-9)
    n = np.where(((n * dirs[rid]).sum(1) > 0)[:, None], -n, n)  # two-sided cloth
    if mode == "normal":
        cam = n.copy()
        if view == "back":
            cam[:, 0] *= -1
            cam[:, 2] *= -1
        out = np.zeros((n_pix, 3))
        out[rid] = 0.5 * (cam + 1.0)
        return out.reshape(size, size, 3)
    cols = np.array(colors if colors is not None else [BODY_COLOR] + [GARMENT_COLOR] * 8, float)
    light = -dirs[0] + np.array([0.25, 0.6, 0.0])
    light /= np.linalg.norm(light)
    lam = np.clip((n * light).sum(1), 0.0, 1.0)
    base = cols[(labels[tri] - 1).clip(0, len(cols) - 1)]
    out = np.ones((n_pix, 3))
    out[rid] = base * (0.3 + 0.7 * lam[:, None])
    return out.reshape(size, size, 3)


def render_views(meshes, size: int = 256, mode: str = "shaded", views=VIEWS) -> dict:
    """``{view: image}`` for each view."""
    return {v: render(meshes, v, size, mode) for v in views}


def save_image(img: np.ndarray, path) -> None:
    """PNG via matplotlib (atomic); label maps are scaled to grey levels."""
    import matplotlib.pyplot as plt

    from ..core.fileio import atomic_open

    if img.ndim == 2:
        img = img.astype(float) / max(1, img.max())
    with atomic_open(path, "wb") as f:
        plt.imsave(f, np.clip(img, 0, 1), format="png", cmap="gray" if img.ndim == 2 else None)

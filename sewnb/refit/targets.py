"""Target garment shapes on other bodies by deformation transfer (paper §4.2, after de Goes et al. 2020).

A garment draped on the source body becomes a target shape ``M_t`` on a target body: every garment
point ``p`` follows the body surface point ``s`` it sits over and keeps its offset in the local
frame there. With ``s`` the closest surface point (``s = p - d(p) n(p)``, one projection step along
the SDF's gradient, repeated), the offset in the frame ``(n, t1, t2)`` is ``(d(p), 0, 0)``, so

    p' = s' + d(p) n_t(s'),   s' = Σ_i w_i(s) φ_i(s), projected onto the target body,

where ``φ_i`` carries a point of primitive ``i`` of the source body to the same place on the
target body's primitive ``i`` and ``w_i`` is the softmax of ``-d_i(s) / τ`` (the primitives whose
surface ``s`` is on). The parametric body (:mod:`sewnb.sim.body`) is a blend of primitives that
correspond one to one between any two measurement sets, which gives the maps exactly:

* the lofted torso: the height fraction ``u`` between the torso's ends, and in the elliptic
  section at ``u`` the coordinates scaled by the sections' half-axes;
* a round cone (neck, arm and leg segments): the axial fraction along the segment, the radial part
  rotated with the axis and scaled by the radius at that fraction;
* the head ellipsoid: scaled by its radii.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from ..core.errors import ConfigError
from ..sim.body import N_LEVELS, Body, catmull_rom

TAU = 1.0  # cm: the temperature of the primitive weights (the body's own blend radius)


def _primitives(body: Body) -> list:
    """The body's primitives in the order of :meth:`Body.primitive_distances`."""
    P = body._prims
    prims = [("torso", P["torso_y"], P["levels"]), ("cone", P["neck"][0], P["neck"][1], P["neck_r"][0], P["neck_r"][1]),
             ("ellipsoid", P["head_c"], P["head_r"])]
    mirror = torch.tensor([-1.0, 1.0, 1.0])
    for side in (1.0, -1.0):
        for chain, radii in (("arm", "arm_r"), ("leg", "leg_r")):
            c = P[chain] * (mirror if side < 0 else 1.0)
            r = P[radii]
            prims += [("cone", c[j], c[j + 1], r[j], r[j + 1]) for j in range(3)]
    return prims


def _rotation_between(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """The rotation (3, 3) taking direction ``a`` to direction ``b`` about their common normal."""
    a = a / a.norm()
    b = b / b.norm()
    v = torch.linalg.cross(a, b)
    c = float(a @ b)
    if c < -1 + 1e-9:  # opposite: a half turn about any axis normal to a
        axis = torch.linalg.cross(a, torch.tensor([1.0, 0.0, 0.0]))
        axis = axis if axis.norm() > 1e-6 else torch.linalg.cross(a, torch.tensor([0.0, 1.0, 0.0]))
        axis = axis / axis.norm()
        return 2 * torch.outer(axis, axis) - torch.eye(3)
    K = torch.tensor([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return torch.eye(3) + K + K @ K / (1 + c)


def _map_torso(p, src, dst):
    (y0, y1), lv = src[1], src[2]
    (Y0, Y1), LV = dst[1], dst[2]
    u = (p[:, 1] - y0) / (y1 - y0)
    t = u.clamp(0, 1) * (N_LEVELS - 1)
    a, bf, bb, c = catmull_rom(lv, t).unbind(-1)
    A, BF, BB, C = catmull_rom(LV, t).unbind(-1)
    dz = p[:, 2] - c
    front = dz > 0
    scale_z = torch.where(front, BF / bf, BB / bb)
    return torch.stack([p[:, 0] * A / a, Y0 + u * (Y1 - Y0), C + dz * scale_z], -1)


def _map_cone(p, src, dst):
    _, a, b, r1, r2 = src
    _, A, B, R1, R2 = dst
    ab = b - a
    u = ((p - a) @ ab) / (ab @ ab)
    w = p - a - u[:, None] * ab
    uc = u.clamp(0, 1)
    ratio = (R1 + uc * (R2 - R1)) / (r1 + uc * (r2 - r1))
    R = _rotation_between(ab, B - A)
    return A + u[:, None] * (B - A) + (w @ R.T) * ratio[:, None]


def _map_ellipsoid(p, src, dst):
    return dst[1] + (p - src[1]) * (dst[2] / src[2])


_MAPS = {"torso": _map_torso, "cone": _map_cone, "ellipsoid": _map_ellipsoid}


def map_surface_points(s, source: Body, target: Body, tau: float = TAU) -> np.ndarray:
    """Points ``s`` (N, 3) on (or near) the source body carried to the target body:
    ``Σ_i w_i(s) φ_i(s)`` with ``w = softmax(-d_i(s) / tau)`` (see the module docstring), not yet
    projected onto the target's surface."""
    p = torch.as_tensor(np.asarray(s, np.float64), dtype=torch.float32).reshape(-1, 3)
    src, dst = _primitives(source), _primitives(target)
    if len(src) != len(dst):
        raise ConfigError("source and target bodies have different primitives")
    with torch.no_grad():
        w = torch.softmax(-source.primitive_distances(p) / tau, dim=-1)
        out = torch.zeros_like(p)
        for i, (a, b) in enumerate(zip(src, dst)):
            out += w[:, i:i + 1] * _MAPS[a[0]](p, a, b)
    return out.double().numpy()


def _sdf_and_normal(body: Body, p: np.ndarray):
    x = torch.as_tensor(p, dtype=torch.float32).requires_grad_(True)
    d = body.sdf(x)
    (g,) = torch.autograd.grad(d.sum(), x)
    g = g / g.norm(dim=-1, keepdim=True).clamp_min(1e-9)
    return d.detach().double().numpy(), g.double().numpy()


def project_to_surface(body: Body, p: np.ndarray, steps: int = 8):
    """Closest points on the body's surface (``s = p - d n``, repeated ``steps`` times), and the
    signed distance of ``p`` (before the projection)."""
    p = np.asarray(p, np.float64)
    d0, _ = _sdf_and_normal(body, p)
    s = p.copy()
    for _ in range(steps):
        d, n = _sdf_and_normal(body, s)
        s = s - d[:, None] * n
    return s, d0


def _rotate_between(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rows of ``o`` turned by the smallest rotation taking unit ``a`` to unit ``b`` (row by row)."""
    v = np.cross(a, b)
    c = np.einsum("ij,ij->i", a, b)[:, None]
    k = 1.0 / np.maximum(1.0 + c, 1e-6)
    return o * c + np.cross(v, o) + v * np.einsum("ij,ij->i", v, o)[:, None] * k


def transfer(points, source: Body, target: Body) -> np.ndarray:
    """Garment points (N, 3) on the source body carried to the target body, each keeping its
    offset from the body surface point it sits over, turned from the source's surface normal
    there to the target's (the module docstring; the offset is the normal one up to the
    projection's error, which the identity transfer keeps exactly)."""
    p = np.asarray(points, np.float64).reshape(-1, 3)
    s, _ = project_to_surface(source, p)
    _, n_s = _sdf_and_normal(source, s)
    s_t = map_surface_points(s, source, target)
    s_t, _ = project_to_surface(target, s_t)
    _, n_t = _sdf_and_normal(target, s_t)
    return s_t + _rotate_between(p - s, n_s, n_t)


def target_body(name: str, base: dict | None = None) -> Body:
    """One of the named target bodies of the evaluation (:data:`BODIES`), as a :class:`Body`."""
    if name not in BODIES:
        raise ConfigError(f"unknown target body {name!r}; known: {sorted(BODIES)}")
    from ..garments.body_measurements import MEAN_ALL

    m = dict(base or MEAN_ALL)
    for k, f in BODIES[name].items():
        m[k] = m[k] * f
    return Body(m)


# The target bodies of ``evaluate refit``: factors on mean_all's measurements. ``larger`` and
# ``smaller`` change the circumferences by about 20 % (three clothing sizes); ``tall`` lengthens
# the body by 10 % (17 cm), its vertical measurements with it.
BODIES = {
    "larger": {"bust": 1.2, "underbust": 1.2, "waist": 1.25, "hips": 1.2, "leg_circ": 1.15, "shoulder_w": 1.08},
    "smaller": {"bust": 0.85, "underbust": 0.85, "waist": 0.82, "hips": 0.85, "leg_circ": 0.88, "shoulder_w": 0.94},
    "tall": {"height": 1.1, "waist_line": 1.1, "hips_line": 1.1, "bust_line": 1.1, "head_l": 1.1, "arm_length": 1.1},
}


@dataclass
class Target:
    """A refit problem: the source pattern, its drape on the source body, the target body (its SDF
    grid), the target shape ``M_t`` (the source drape's welded vertices transferred) with the
    source drape's faces, and the unrefitted pattern's drape on the target body (``baseline``:
    its garment mesh and result), where every refit starts."""

    pattern: object
    source_body: Body
    body: Body
    grid: object
    source: tuple       # (GarmentMesh, DrapeResult) on the source body
    shape: np.ndarray   # M_t (N, 3)
    faces: np.ndarray   # (F, 3) faces of M_t
    baseline: tuple     # (GarmentMesh, DrapeResult) of the unrefitted pattern on the target body

    def samples(self) -> np.ndarray:
        """Points on the target surface (:func:`sewnb.refit.loss.surface_samples`)."""
        from .loss import surface_samples

        return surface_samples(self.shape, self.faces)


def make_target(pattern, body: Body, resolution: float = 4.0, source_body: Body | None = None,
                drape_config=None) -> Target:
    """Drape ``pattern`` on the source body (default mean_all) and on ``body``, and transfer the
    source drape to ``body`` (:func:`transfer`). Pants go on both bodies with the legs apart
    (:func:`sewnb.sim.body.drape_body`)."""
    from ..sim.body import drape_body
    from ..sim.config import DrapeConfig
    from ..sim.drape import place_and_drape
    from ..sim.panel_mesh import garment_mesh

    cfg = drape_config or DrapeConfig(resolution=resolution)
    names = list(pattern.panels)
    src = drape_body(names, source_body, cfg.pants_apart)
    dst = drape_body(names, body, cfg.pants_apart)
    gm_s, r_s = place_and_drape(garment_mesh(pattern, resolution), src, src.grid(1.0), cfg)
    v, f, _ = gm_s.welded(r_s.x)
    grid = dst.grid(1.0)
    gm_b, r_b = place_and_drape(garment_mesh(pattern, resolution), dst, grid, cfg)
    return Target(pattern, src, dst, grid, (gm_s, r_s), transfer(v, src, dst), f, (gm_b, r_b))

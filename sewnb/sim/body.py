"""A parametric body in GarmentCode's frame, its smooth signed distance, and OBJ bodies.

Frame (DESIGN.md section 4): cm, Y up, feet at y = 0, facing +Z, A-pose; the body's right side
is at -X. The body is a union of primitives blended with a log-sum-exp smooth minimum
``d = -k log sum_i exp(-d_i / k)``:

* a lofted torso: elliptic cross-sections (separate front/back depth) at levels between crotch
  and neck base, interpolated by Catmull-Rom splines in height;
* round cones (capsules with two radii) for neck, arms (shoulder-elbow-wrist-hand) and legs
  (hip-knee-ankle-toe), and an ellipsoid head.

The primitives of the default body were fitted once (:func:`fit_to_mesh`) to GarmentCode's
``mean_all.obj`` and are embedded below (``FIT_MEAN_ALL``), so sewnb needs no shared data.
Other bodies are obtained from GarmentCode measurement names (``height``, ``waist``, ``bust``,
``hips``, ``shoulder_w``, ``arm_length``, ``arm_pose_angle``, ...): vertical key levels
(hip, waist, bust, neck base) are remapped piecewise-linearly, torso sections scale with the
matching circumference, limbs with ``arm_length``/``leg_circ``/``wrist``. Everything is torch,
so the SDF is differentiable in position and in the measurements.

Any OBJ body can be used for collisions via :class:`MeshBody` (metres are converted to cm);
both body kinds bake to an :class:`SDFGrid` (cached in ``sewnb.cache_dir()``) that the drape
queries with trilinear interpolation (``grid_sample`` in torch).
"""
from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np
import torch

from ..core.errors import ConfigError, SewnbError

# GarmentCode's default body, ``mean_all.yaml`` (GarmentCode, Korosteleva & Sorkine-Hornung
# 2023; shared/data/bodies/mean_all.yaml), cm and degrees.
MEAN_ALL = {
    "arm_length": 53.9697, "arm_pose_angle": 45.483, "armscye_depth": 12.8679,
    "back_width": 47.6761, "bum_points": 18.2342, "bust": 99.8407, "bust_line": 25.6947,
    "bust_points": 16.9463, "crotch_hip_diff": 8.81363, "head_l": 26.3262, "height": 171.99,
    "hip_back_width": 54.8237, "hip_inclination": 9.86489, "hips": 103.478,
    "hips_line": 23.4837, "leg_circ": 60.2039, "neck_w": 18.9328, "shoulder_incl": 21.6777,
    "shoulder_w": 36.4568, "underbust": 86.2455, "vert_bust_line": 21.1388, "waist": 84.3338,
    "waist_back_width": 39.1358, "waist_line": 36.8913, "waist_over_bust_line": 40.5603,
    "wrist": 16.5945,
}

N_LEVELS = 12

# Outward rotation (degrees) of each leg about its hip joint that best matches GarmentCode's
# legs-apart body ``mean_all_apart.obj``: the argmin over 0.5-degree steps of the mean |SDF| of
# the OBJ's leg surface (``fit_leg_spread``; the numbers are printed by benchmarks/bench_drape.py).
APART_LEG_SPREAD = 4.5

# Primitives of mean_all fitted by ``fit_to_mesh`` (see that function; cm). Regenerate with
# ``python -c "import sewnb.sim.body as b; b.print_fit()"`` when shared/data is present.
FIT_MEAN_ALL = {
    'torso_y': [78.961, 151.355],
    'levels': [
        [18.556, 11.06, 8.332, -4.108],
        [18.714, 13.247, 12.87, -2.348],
        [18.095, 13.509, 13.537, -1.323],
        [16.975, 16.035, 9.68, -2.317],
        [15.587, 15.572, 7.742, -1.829],
        [14.652, 14.843, 9.036, -1.242],
        [15.841, 14.631, 9.538, -2.15],
        [17.418, 17.027, 10.796, -2.651],
        [21.22, 13.011, 10.617, -2.975],
        [21.941, 7.86, 9.613, -2.048],
        [12.694, 4.489, 4.76, -3.149],
        [3.757, 9.492, 4.627, 3.764]],
    'neck': [[0.256, 139.792, -1.042],
        [0.145, 150.853, 0.989]],
    'neck_r': [5.89, 5.075],
    'head_c': [0.123, 162.214, 1.697],
    'head_r': [8.096, 9.931, 10.325],
    'arm': [[18.462, 134.471, -2.805],
        [37.327, 115.277, -0.376],
        [57.27, 99.471, 3.363],
        [59.625, 89.306, 6.641]],
    'arm_r': [5.298, 3.726, 2.585, 5.422],
    'leg': [[9.193, 80.58, 0.969],
        [11.381, 36.956, -4.634],
        [10.765, 4.444, -6.11],
        [12.222, 2.099, 10.245]],
    'leg_r': [9.513, 5.122, 3.082, 3.36],
}


def key_levels(m: dict) -> dict:
    """Vertical key levels (cm above the floor) from GarmentCode measurements.

    ``_waist_level = height - head_l - waist_line`` (GarmentCode's derived value, 108.77 for
    mean_all); the hip level is ``hips_line`` below it, bust level ``bust_line`` below the neck.
    """
    g = lambda k: _t(m[k])  # noqa: E731
    neck = g("height") - g("head_l")
    waist = neck - g("waist_line")
    return {"floor": torch.zeros(()), "hip": waist - g("hips_line"), "waist": waist,
            "bust": neck - g("bust_line"), "neck": neck, "top": g("height")}


def _t(v) -> torch.Tensor:
    return v if isinstance(v, torch.Tensor) else torch.tensor(float(v))


# --------------------------------------------------------------------------- primitive SDFs
def sd_round_cone(p, a, b, r1, r2):
    """Signed distance to a round cone (spheres of radii r1 at a, r2 at b, tangent cone)."""
    ba = b - a
    l2 = (ba * ba).sum(-1)
    rr = r1 - r2
    a2 = l2 - rr * rr
    il2 = 1.0 / l2
    pa = p - a
    y = (pa * ba).sum(-1)
    z = y - l2
    q = pa * l2 - ba * y[..., None]
    x2 = (q * q).sum(-1)
    y2 = y * y * l2
    z2 = z * z * l2
    k = torch.sign(rr) * rr * rr * x2
    eps = 1e-9
    d_end = torch.sqrt(x2 + z2 + eps) * il2 - r2
    d_start = torch.sqrt(x2 + y2 + eps) * il2 - r1
    d_mid = (torch.sqrt(x2 * a2 * il2 + eps) + y * rr) * il2 - r1
    return torch.where(torch.sign(z) * a2 * z2 > k, d_end, torch.where(torch.sign(y) * a2 * y2 < k, d_start, d_mid))


def sd_ellipsoid(p, c, r):
    """Quilez's ellipsoid distance bound ``k0 (k0 - 1) / k1`` (exact on the surface)."""
    q = p - c
    k0 = torch.sqrt(((q / r) ** 2).sum(-1) + 1e-12)
    k1 = torch.sqrt(((q / (r * r)) ** 2).sum(-1) + 1e-12)
    return k0 * (k0 - 1.0) / k1


def catmull_rom(P: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
    """Uniform Catmull-Rom spline through rows of ``P`` (K, D) at parameters t in [0, K-1]."""
    K = P.shape[0]
    t = t.clamp(0, K - 1)
    i = t.detach().floor().long().clamp(0, K - 2)
    u = (t - i.to(t.dtype))[..., None]
    p0, p1 = P[(i - 1).clamp(0, K - 1)], P[i]
    p2, p3 = P[i + 1], P[(i + 2).clamp(0, K - 1)]
    u2, u3 = u * u, u * u * u
    return 0.5 * ((2 * p1) + (-p0 + p2) * u + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u2 + (-p0 + 3 * p1 - 3 * p2 + p3) * u3)


def sd_torso(p, y0, y1, levels):
    """Lofted torso: at height y an ellipse in (x, z) with half-width a, front/back depths
    bf/bb about centre c (``levels`` rows = [a, bf, bb, c]), capped at y0 and y1."""
    K = levels.shape[0]
    t = (p[..., 1] - y0) / (y1 - y0) * (K - 1)
    a, bf, bb, c = catmull_rom(levels, t).unbind(-1)
    dz = p[..., 2] - c
    b = torch.where(dz > 0, bf, bb)
    x = p[..., 0]
    k0 = torch.sqrt((x / a) ** 2 + (dz / b) ** 2 + 1e-12)
    k1 = torch.sqrt((x / (a * a)) ** 2 + (dz / (b * b)) ** 2 + 1e-12)
    d2 = k0 * (k0 - 1.0) / k1
    return torch.maximum(d2, torch.maximum(y0 - p[..., 1], p[..., 1] - y1))


def smooth_union(ds: torch.Tensor, k: float) -> torch.Tensor:
    """Log-sum-exp smooth minimum over the last axis (blend radius k cm)."""
    return -k * torch.logsumexp(-ds / k, dim=-1)


# --------------------------------------------------------------------------- parametric body
_PARAM_SHAPES = {
    "torso_y": (2,), "levels": (N_LEVELS, 4), "neck": (2, 3), "neck_r": (2,),
    "head_c": (3,), "head_r": (3,), "arm": (4, 3), "arm_r": (4,), "leg": (4, 3), "leg_r": (4,),
}


def _params_from_flat(flat) -> dict:
    out, i = {}, 0
    for k, shp in _PARAM_SHAPES.items():
        n = int(np.prod(shp))
        out[k] = flat[i:i + n].reshape(shp)
        i += n
    return out


def _flat_from_params(params: dict) -> torch.Tensor:
    return torch.cat([torch.as_tensor(params[k], dtype=torch.float32).reshape(-1) for k in _PARAM_SHAPES])


class Body:
    """Parametric body from GarmentCode measurements (defaults: ``MEAN_ALL``).

    ``measurements`` values may be floats or torch tensors (with ``requires_grad`` to
    differentiate the SDF with respect to them). ``blend`` is the smooth-union radius in cm.
    """

    kind = "parametric"

    def __init__(self, measurements: dict | None = None, params: dict | None = None, blend: float = 1.0,
                 leg_spread: float = 0.0):
        m = dict(MEAN_ALL)
        unknown = set(measurements or {}) - set(MEAN_ALL) - {"_" + k for k in MEAN_ALL}
        if unknown:
            raise ConfigError(f"unknown body measurement(s) {sorted(unknown)}; known: {sorted(MEAN_ALL)}")
        for k, v in (measurements or {}).items():
            if not k.startswith("_"):
                m[k] = v
        self.measurements = m
        self.blend = blend
        self.leg_spread = float(leg_spread)
        self.base = {k: torch.as_tensor(v, dtype=torch.float32) for k, v in (params or FIT_MEAN_ALL).items()}
        self.name = ("mean_all" if measurements is None else "custom") + ("_apart" if leg_spread else "")
        self._prims = self._morph()

    def apart(self, spread: float | None = None) -> "Body":
        """The same body with the legs apart (``APART_LEG_SPREAD`` degrees each, the pose of
        GarmentCode's ``mean_all_apart.obj``, on which GarmentCodeData drapes pants)."""
        spread = APART_LEG_SPREAD if spread is None else spread
        meas = None if self.name.startswith("mean_all") else self.measurements
        return Body(meas, {k: v.detach() for k, v in self.base.items()}, self.blend, leg_spread=spread)

    # ---- measurement-driven morph of the fitted mean_all primitives
    def _morph(self) -> dict:
        P = {k: v.clone() for k, v in self.base.items()}
        m0 = {k: torch.tensor(v) for k, v in MEAN_ALL.items()}
        m = {k: _t(v).float() for k, v in self.measurements.items()}
        L0, L = key_levels(m0), key_levels(m)
        names = ["floor", "hip", "waist", "bust", "neck", "top"]
        y0s = torch.stack([L0[n] for n in names])
        y1s = torch.stack([L[n] for n in names])

        def remap_y(y):  # piecewise-linear map of heights, mean_all -> these measurements
            i = torch.bucketize(y.detach().contiguous(), y0s[1:-1].detach().contiguous())
            u = (y - y0s[i]) / (y0s[i + 1] - y0s[i])
            return y1s[i] + u * (y1s[i + 1] - y1s[i])

        def ratio_at(y):  # horizontal scale of torso sections, by circumference at that level
            ys = torch.stack([L0["hip"], L0["waist"], L0["bust"], L0["neck"]])
            rs = torch.stack([m["hips"] / m0["hips"], m["waist"] / m0["waist"], m["bust"] / m0["bust"],
                              m["shoulder_w"] / m0["shoulder_w"]])
            i = torch.bucketize(y.detach().contiguous(), ys[1:-1].detach().contiguous()).clamp(0, 2)
            u = ((y - ys[i]) / (ys[i + 1] - ys[i])).clamp(0, 1)
            return rs[i] + u * (rs[i + 1] - rs[i])

        ty0, ty1 = P["torso_y"][0], P["torso_y"][1]
        lev_y = torch.linspace(0, 1, N_LEVELS) * (ty1 - ty0) + ty0
        r = ratio_at(lev_y)
        lv = P["levels"]
        P["levels"] = torch.stack([lv[:, 0] * r, lv[:, 1] * r, lv[:, 2] * r, lv[:, 3] * r], -1)
        P["torso_y"] = torch.stack([remap_y(ty0), remap_y(ty1)])
        for k in ("neck", "head_c", "leg"):
            q = P[k]
            P[k] = torch.cat([q[..., :1], remap_y(q[..., 1:2]), q[..., 2:]], -1)
        P["head_r"] = P["head_r"] * (m["head_l"] / m0["head_l"])
        # legs: hip joint spreads with the hips, thickness follows the thigh circumference
        hip_r = m["hips"] / m0["hips"]
        P["leg"] = torch.cat([P["leg"][:, :1] * hip_r, P["leg"][:, 1:]], -1)
        P["leg_r"] = P["leg_r"] * torch.stack([m["leg_circ"] / m0["leg_circ"]] * 2 + [torch.ones(())] * 2)
        if self.leg_spread:  # legs apart: each chain rotated outwards about its hip joint (frontal plane)
            a = math.radians(self.leg_spread)
            hip = P["leg"][0]
            rel = P["leg"] - hip
            rx = math.cos(a) * rel[:, 0] - math.sin(a) * rel[:, 1]
            ry = math.sin(a) * rel[:, 0] + math.cos(a) * rel[:, 1]
            P["leg"] = hip + torch.stack([rx, ry, rel[:, 2]], -1)
        # arms: shoulder joint at the shoulder width, chain scaled by arm length and rotated
        # about the shoulder (in the frontal plane) by the change of the A-pose angle
        arm = P["arm"]
        s_old = arm[0]
        s_new = torch.stack([s_old[0] * m["shoulder_w"] / m0["shoulder_w"], remap_y(s_old[1]), s_old[2]])
        rel = (arm - s_old) * (m["arm_length"] / m0["arm_length"])
        da = torch.deg2rad(m["arm_pose_angle"] - m0["arm_pose_angle"])
        c, s = torch.cos(da), torch.sin(da)
        # the left arm (+X) points down-out; a larger pose angle lowers it (rotation towards -Y)
        rx = c * rel[:, 0] + s * rel[:, 1]
        ry = -s * rel[:, 0] + c * rel[:, 1]
        P["arm"] = s_new + torch.stack([rx, ry, rel[:, 2]], -1)
        P["arm_r"] = P["arm_r"] * torch.stack([torch.ones(())] * 2 + [m["wrist"] / m0["wrist"]] * 2)
        return P

    # ---- SDF
    def primitive_distances(self, p: torch.Tensor) -> torch.Tensor:
        """(N, n_prims) signed distances of points (N, 3) to every primitive."""
        P = self._prims
        p = p.float()
        ds = [sd_torso(p, P["torso_y"][0], P["torso_y"][1], P["levels"])]
        n = P["neck"]
        ds.append(sd_round_cone(p, n[0], n[1], P["neck_r"][0], P["neck_r"][1]))
        ds.append(sd_ellipsoid(p, P["head_c"], P["head_r"]))
        mirror = torch.tensor([-1.0, 1.0, 1.0])
        for side in (1.0, -1.0):
            for chain, radii in (("arm", "arm_r"), ("leg", "leg_r")):
                c = P[chain] * (mirror if side < 0 else 1.0)
                r = P[radii]
                for j in range(3):
                    ds.append(sd_round_cone(p, c[j], c[j + 1], r[j], r[j + 1]))
        return torch.stack(ds, -1)

    def sdf(self, p) -> torch.Tensor:
        """Smooth signed distance (cm, negative inside) at points (..., 3); torch in, torch out."""
        p = torch.as_tensor(p, dtype=torch.float32)
        shp = p.shape[:-1]
        return smooth_union(self.primitive_distances(p.reshape(-1, 3)), self.blend).reshape(shp)

    def sdf_numpy(self, p: np.ndarray, chunk: int = 200_000) -> np.ndarray:
        p = np.asarray(p, dtype=np.float32).reshape(-1, 3)
        out = np.empty(len(p), np.float32)
        with torch.no_grad():
            for i in range(0, len(p), chunk):
                out[i:i + chunk] = self.sdf(torch.from_numpy(p[i:i + chunk])).numpy()
        return out

    def bounds(self, margin: float = 5.0) -> np.ndarray:
        P = {k: v.detach().numpy() for k, v in self._prims.items()}
        arm = np.abs(P["arm"][:, 0]).max() + P["arm_r"].max()
        top = float(P["head_c"][1] + P["head_r"][1])
        lo = np.array([-arm, 0.0, -25.0]) - margin
        hi = np.array([arm, max(top, float(key_levels(self.measurements)["top"])), 25.0]) + margin
        return np.stack([lo, hi])

    def key(self) -> str:
        vals = [float(_t(self.measurements[k])) for k in sorted(MEAN_ALL)]
        extra = [self.leg_spread] if self.leg_spread else []  # keeps the keys of straight bodies
        h = hashlib.sha1(np.array(vals + [self.blend] + extra, np.float64).tobytes())
        h.update(_flat_from_params({k: v.detach() for k, v in self.base.items()}).numpy().tobytes())
        return "param_" + h.hexdigest()[:16]

    def grid(self, spacing: float = 1.0, cache: bool = True) -> "SDFGrid":
        """The SDF baked on a regular grid (cached in ``sewnb.cache_dir()``)."""
        return SDFGrid.cached(self.key(), spacing, self.bounds(), self.sdf_numpy, cache)

    def mesh(self, spacing: float = 1.0):
        """Display mesh: surface nets on the SDF grid, vertices projected to the zero level."""
        g = self.grid(spacing)
        v, f = surface_nets(g.values, g.origin, g.spacing)
        v = project_to_zero(v, self.sdf_numpy, self.grad_numpy)
        import trimesh

        return trimesh.Trimesh(v, f, process=False)

    def grad_numpy(self, p: np.ndarray) -> np.ndarray:
        x = torch.as_tensor(np.asarray(p, np.float32)).requires_grad_(True)
        d = self.sdf(x)
        (g,) = torch.autograd.grad(d.sum(), x)
        return g.numpy()


# --------------------------------------------------------------------------- SDF grids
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

    def closed(self, r: float, band: float = 4.0) -> "SDFGrid":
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


def load_body(spec=None, **measurements):
    """``None``/"mean_all" -> default parametric body; a dict or YAML path of GarmentCode
    measurements -> parametric body; an ``.obj``/``.ply`` path -> :class:`MeshBody`."""
    if spec is None or spec == "mean_all":
        return Body(measurements or None)
    if isinstance(spec, dict):
        return Body({**spec, **measurements})
    path = Path(spec)
    if path.suffix.lower() in (".yaml", ".yml"):
        import yaml

        try:
            data = yaml.safe_load(path.read_text())
        except Exception as e:  # noqa: BLE001
            raise ConfigError(f"cannot read body measurements: {e}", file=str(path)) from e
        data = data.get("body", data) if isinstance(data, dict) else None
        if not isinstance(data, dict):
            raise ConfigError("body measurements YAML must map names to numbers", file=str(path))
        return Body({k: v for k, v in data.items() if k in MEAN_ALL})
    return MeshBody(path)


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


# --------------------------------------------------------------------------- fitting & checks
def mean_all_obj() -> Path | None:
    from ..core.config import shared_data_dir

    d = shared_data_dir()
    p = d / "bodies" / "mean_all.obj" if d else None
    return p if p and p.exists() else None


def surface_samples(mesh, n: int, seed: int = 0):
    import trimesh

    pts, fid = trimesh.sample.sample_surface(mesh, n, seed=np.random.default_rng(seed))
    return pts, mesh.face_normals[fid]


def torso_mask(pts: np.ndarray, m: dict = MEAN_ALL) -> np.ndarray:
    """Points of the torso: between hip and neck levels and within the shoulder width."""
    L = {k: float(v) for k, v in key_levels(m).items()}
    return (pts[:, 1] > L["hip"]) & (pts[:, 1] < L["neck"]) & (np.abs(pts[:, 0]) < 0.55 * m["shoulder_w"])


def compare_to_mesh(body: Body, mesh, n: int = 20_000) -> dict:
    """Distances (cm) of ``mesh``'s surface samples to the body's zero level.

    ``sdf_*`` use |SDF| (a bound on the distance); ``mesh_*`` use the exact distance to the
    display mesh (trimesh closest point)."""
    pts, _ = surface_samples(mesh, n, seed=1)
    d = np.abs(body.sdf_numpy(pts))
    m = {k: float(_t(v)) for k, v in body.measurements.items()}
    t = torso_mask(pts, m)
    legs = pts[:, 1] < float(key_levels(m)["hip"]) - 5.0
    return {"sdf_mean_all": float(d.mean()), "sdf_mean_torso": float(d[t].mean()), "sdf_mean_legs": float(d[legs].mean()),
            "sdf_p95_all": float(np.percentile(d, 95)), "sdf_p95_torso": float(np.percentile(d[t], 95))}


def fit_leg_spread(mesh, body: Body | None = None, angles=np.arange(0.0, 10.01, 0.5), n: int = 20_000):
    """(best angle, {angle: mean |SDF| of the mesh's leg surface}) over ``angles`` (degrees)."""
    body = body or Body()
    err = {float(a): compare_to_mesh(body.apart(float(a)), mesh, n)["sdf_mean_legs"] for a in angles}
    return min(err, key=err.get), err


def initial_params_from_mesh(mesh) -> dict:
    """Starting primitives read off the mesh (torso slices) and the A-pose skeleton."""
    v = mesh.vertices
    y0, y1 = 80.0, 150.0
    lev = []
    for y in np.linspace(y0, y1, N_LEVELS):
        s = v[(np.abs(v[:, 1] - y) < 1.5) & (np.abs(v[:, 0]) < 24)]
        a = np.abs(s[:, 0]).max()
        c = 0.5 * (s[:, 2].max() + s[:, 2].min())
        lev.append([a, s[:, 2].max() - c, c - s[:, 2].min(), c])
    return {
        "torso_y": [y0, y1], "levels": lev, "neck": [[0, 142, -2.0], [0, 155, 1.0]], "neck_r": [6.0, 5.5],
        "head_c": [0, 161, 2.0], "head_r": [8.0, 11.0, 10.0],
        "arm": [[18, 132, -2.0], [37, 115, -1.0], [56, 98, 3.0], [63, 89, 5.0]], "arm_r": [5.5, 4.2, 3.0, 2.5],
        "leg": [[10, 86, -1.0], [10.5, 48, -2.0], [10.5, 9, -3.0], [10.5, 2.5, 8.0]], "leg_r": [9.0, 5.8, 3.6, 3.0],
    }


def fit_to_mesh(mesh, steps: int = 1500, n: int = 30_000, lr: float = 0.05, seed: int = 0, verbose=True) -> dict:
    """Fit the primitives so that ``sdf(p + delta n) = delta`` for surface samples p with
    normals n and offsets delta in [-2, 3] cm (L1), by Adam. Returns the parameter dict."""
    from tqdm.auto import tqdm

    pts, nrm = surface_samples(mesh, n, seed)
    rng = np.random.default_rng(seed)
    delta = np.where(rng.random(n) < 0.4, 0.0, rng.uniform(-2.0, 3.0, n))
    x = torch.tensor(pts + delta[:, None] * nrm, dtype=torch.float32)
    target = torch.tensor(delta, dtype=torch.float32)
    w = torch.tensor(np.where(torso_mask(pts), 2.0, 1.0), dtype=torch.float32)
    flat = _flat_from_params(initial_params_from_mesh(mesh)).clone().requires_grad_(True)
    opt = torch.optim.Adam([flat], lr=lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, steps)
    bar = tqdm(range(steps), disable=not verbose, desc="fit body")
    for _ in bar:
        body = Body(params=_params_from_flat(flat))
        d = smooth_union(body.primitive_distances(x), body.blend)
        loss = (w * (d - target).abs()).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        bar.set_postfix(loss=float(loss.detach()))
    return {k: np.round(v.detach().numpy().astype(np.float64), 3).tolist() for k, v in _params_from_flat(flat).items()}


def print_fit(steps: int = 400):
    """Fit to shared/data's mean_all.obj and print the ``FIT_MEAN_ALL`` literal."""
    import trimesh

    p = mean_all_obj()
    if p is None:
        raise SewnbError("shared/data/bodies/mean_all.obj is absent; cannot fit")
    mesh = trimesh.load(p, process=False)
    mesh.apply_scale(100.0)
    fit = fit_to_mesh(mesh, steps=steps)
    print("FIT_MEAN_ALL = {")
    for k, v in fit.items():
        print(f"    {k!r}: {v},")
    print("}")
    print(compare_to_mesh(Body(params=fit), mesh))
    return fit

"""A parametric body in GarmentCode's frame, its smooth signed distance, and the draped-on body.

Frame (docs/ARCHITECTURE.md §3): cm, Y up, feet at y = 0, facing +Z, A-pose; the body's right side
is at -X. The body is a union of primitives blended with a log-sum-exp smooth minimum
``d = -k log sum_i exp(-d_i / k)``:

* a lofted torso: elliptic cross-sections (separate front/back depth) at levels between crotch
  and neck base, interpolated by Catmull-Rom splines in height;
* round cones (capsules with two radii) for neck, arms (shoulder-elbow-wrist-hand) and legs
  (hip-knee-ankle-toe), and an ellipsoid head.

The primitives of the default body were fitted once (:func:`sewnb.sim.body_fit.fit_to_mesh`) to
GarmentCode's ``mean_all.obj`` and are embedded below (``FIT_MEAN_ALL``), so sewnb needs no
shared data. Other bodies are obtained from GarmentCode measurement names (``height``, ``waist``,
``bust``, ``hips``, ``shoulder_w``, ``arm_length``, ``arm_pose_angle``, ...; defaults
``MEAN_ALL`` from :mod:`sewnb.garments.body_measurements`): vertical key levels (hip, waist,
bust, neck base) are remapped piecewise-linearly, torso sections scale with the matching
circumference, limbs with ``arm_length``/``leg_circ``/``wrist``. Everything is torch, so the SDF
is differentiable in position and in the measurements.

:func:`load_body` opens a body from a spec (the default body, measurements, a measurements YAML
or a mesh file, the latter as a :class:`~sewnb.sim.mesh_body.MeshBody`); :func:`drape_body` picks
the body a garment is draped on (legs apart for pants). Both body kinds bake to an
:class:`~sewnb.sim.sdf_grid.SDFGrid` (cached in ``sewnb.cache_dir()``) that the drape queries
with trilinear interpolation.
"""
from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np
import torch

from ..core.errors import ConfigError
from ..garments.body_measurements import MEAN_ALL, load_measurements
from .mesh_body import MeshBody
from .sdf_grid import SDFGrid, project_to_zero, surface_nets

N_LEVELS = 12

# Outward rotation (degrees) of each leg about its hip joint that best matches GarmentCode's
# legs-apart body ``mean_all_apart.obj``: the argmin over 0.5-degree steps of the mean |SDF| of
# the OBJ's leg surface (``body_fit.fit_leg_spread``; the numbers are printed by benchmarks/bench_drape.py).
APART_LEG_SPREAD = 4.5

# Primitives of mean_all fitted by ``body_fit.fit_to_mesh`` (see that function; cm). Regenerate with
# ``python -c "import sewnb.sim.body_fit as f; f.print_fit()"`` when shared/data is present.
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

    def apart(self, spread: float | None = None) -> Body:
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

    def grid(self, spacing: float = 1.0, cache: bool = True) -> SDFGrid:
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


def load_body(spec=None, **measurements):
    """``None``/"mean_all" -> default parametric body; a dict or YAML path of GarmentCode
    measurements -> parametric body; an ``.obj``/``.ply`` path -> :class:`MeshBody`."""
    if spec is None or spec == "mean_all":
        return Body(measurements or None)
    if isinstance(spec, dict):
        return Body({**spec, **measurements})
    path = Path(spec)
    if path.suffix.lower() in (".yaml", ".yml"):  # derived ``_`` keys and unknown names are dropped
        return Body({k: v for k, v in load_measurements(path).items() if k in MEAN_ALL})
    return MeshBody(path)


def has_pants(panel_names) -> bool:
    """GarmentCode names pants panels ``pant_*`` (``pant_f_l``, ``pant_r_cuff_b``, ...)."""
    return any(str(n).lower().startswith("pant") for n in panel_names)


def drape_body(panel_names, body=None, pants_apart: bool = True):
    """The body a garment is draped on: ``body`` (default mean_all), or, for a garment with
    pants and ``pants_apart``, that parametric body with its legs apart
    (:meth:`sewnb.sim.body.Body.apart`). GarmentCodeData does the same: its sampler drapes every
    design with pants on ``mean_all_apart`` (thighs a few cm apart), since between straight
    legs the crotch seam is pulled up into the slit between the thighs, narrower than the
    cloth's collision offset, where no position is outside the body. Mesh bodies are used as
    given (they cannot be re-posed)."""
    body = load_body() if body is None else body
    if pants_apart and isinstance(body, Body) and not body.leg_spread and has_pants(panel_names):
        return body.apart()
    return body

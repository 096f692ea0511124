"""Fit of the parametric body's primitives to GarmentCode's ``mean_all.obj``, and checks against it.

:func:`fit_to_mesh` fits the primitives of :class:`~sewnb.sim.body.Body` to a triangle mesh by
Adam, starting from primitives read off the mesh (:func:`initial_params_from_mesh`). It was run
once on GarmentCode's ``mean_all.obj``; the result is embedded in :mod:`sewnb.sim.body` as
``FIT_MEAN_ALL``, and :func:`print_fit` prints that literal again when ``shared/data`` is present.
:func:`compare_to_mesh` measures how far a mesh's surface lies from a body's zero level, and
:func:`fit_leg_spread` finds the legs-apart angle (``APART_LEG_SPREAD``) that best matches
``mean_all_apart.obj``.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from ..core.errors import SewnbError
from .body import MEAN_ALL, N_LEVELS, Body, _flat_from_params, _params_from_flat, _t, key_levels, smooth_union
from .mesh_body import surface_samples

__all__ = ["mean_all_obj", "surface_samples", "torso_mask", "compare_to_mesh", "fit_leg_spread",
           "initial_params_from_mesh", "fit_to_mesh", "print_fit"]


def mean_all_obj() -> Path | None:
    from ..core.config import shared_data_dir

    d = shared_data_dir()
    p = d / "bodies" / "mean_all.obj" if d else None
    return p if p and p.exists() else None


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
    return {"sdf_mean_all": float(d.mean()), "sdf_mean_torso": float(d[t].mean()),
            "sdf_mean_legs": float(d[legs].mean()),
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

"""The refit's outer loop, shared by both representations (paper §4.2).

One outer step: the representation's parameters give panel meshes (decode latents → Eq. 7
vertices → implicit grid mesh, or control points → curve samples → the fixed triangulation), the
meshes are draped on the target body from the previous step's drape (:mod:`sewnb.refit.drape_step`),
the loss of Eq. 8 (:mod:`sewnb.refit.loss`) is taken on the drape and the rest shape, and its
gradient flows back through the drape's equilibrium to the parameters; Adam takes one step.
Both refits get the same budget: the same number of outer steps, so the same number of drapes
and implicit gradients. The parameters of the step with the lowest loss are the result.

The result is then checked as any pattern is: its panel meshes (as the refit made them) are
draped cold, from the flat panels wrapped around the target body, and that drape gives the
Chamfer distance to the target, the draping success (:func:`sewnb.sim.dsr.check`) and the view.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import torch

from ..sim import dsr
from ..sim.drape import place_and_drape
from ..sim.panel_mesh import assemble, triangle_quality
from . import loss as L
from .drape_step import StepConfig, drape_meshes


@dataclass(frozen=True)
class RefitConfig:
    """Budget and weights of a refit (the defaults are the ones ``evaluate refit`` measures)."""

    steps: int = 10
    weights: L.LossWeights = field(default_factory=L.LossWeights)
    step: StepConfig = field(default_factory=StepConfig)


@dataclass
class RefitResult:
    """What a refit returns: the refitted pattern, its panel meshes, the loss terms per step
    (``history``: dicts), the best step, the cold drape of the result (``gm``, ``drape``) and the
    wall time of the outer loop (``seconds``)."""

    pattern: object
    meshes: dict
    history: list
    best: int
    gm: object = None
    drape: object = None
    seconds: float = 0.0
    failed: str = ""


def mesh_quality(meshes: dict) -> float:
    """Mean triangle quality ``q = 4√3 A / (l1² + l2² + l3²)`` over all triangles of the panel
    meshes (their 2D rest shape, cm)."""
    q = [triangle_quality(m.vertices, m.faces) for m in meshes.values()]
    return float(np.concatenate(q).mean())


def remeshed_quality(pattern, resolution: float) -> float:
    """:func:`mesh_quality` of a pattern triangulated afresh by the drape's mesher; nan when a
    panel cannot be triangulated (a written edge fit that crosses another edge)."""
    from ..core.errors import SewnbError
    from ..sim.panel_mesh import mesh_panels

    try:
        return mesh_quality(mesh_panels(pattern, resolution))
    except SewnbError:
        return float("nan")


def refit(rep, target, cfg: RefitConfig | None = None, progress: bool = False, callback=None) -> RefitResult:
    """Refit ``rep`` (:class:`sewnb.refit.latent.Latents` or :class:`sewnb.refit.control.ControlPoints`)
    to ``target`` (:class:`sewnb.refit.targets.Target`); ``callback(step, row)`` sees every step."""
    from tqdm.auto import trange

    cfg = cfg or RefitConfig()
    w = cfg.weights
    pattern = target.pattern
    ratio0, la0 = L.source_ratios(pattern)
    shape = target.samples()
    gm_b, r_b = target.baseline
    prev = (gm_b.rest2d, r_b.x, gm_b.panel_of_vertex)
    opt = torch.optim.Adam(rep.param_groups())
    history, best, best_loss, best_state = [], 0, np.inf, rep.state()
    t0 = time.perf_counter()
    bar = trange(cfg.steps, desc=f"refit ({rep.name})", disable=not progress, leave=False)
    for k in bar:
        opt.zero_grad()
        state = rep.state()
        meshes, rest2d, chains = rep.meshes()
        d = drape_meshes(pattern, meshes, rest2d, _warm(prev, meshes, pattern), target.grid, cfg.step)
        lc = L.chamfer(d.x, d.gm.faces, shape)
        ll = L.welded_laplacian(d.x, d.gm.weld_map(), d.gm.faces)
        lengths = L.seam_lengths(pattern, rest2d, chains)
        ls = L.seam_term(lengths, ratio0, la0)
        total = w.chamfer * lc + w.laplacian * ll + w.seam * ls
        total.backward()
        row = {"step": k, "loss": float(total.detach()), "chamfer": float(lc.detach()), "laplacian": float(ll.detach()),
               "seam": float(ls.detach()),
               "chamfer_cm": L.chamfer_cm(d.x.detach().numpy(), d.gm.faces, shape),
               "seam_mismatch": float(L.seam_mismatch(lengths, ratio0).max(initial=0.0)),
               "static": bool(d.result.static), "frames": int(d.result.frames)}
        history.append(row)
        if row["loss"] < best_loss:
            best, best_loss, best_state = k, row["loss"], state
        bar.set_postfix(loss=f"{row['loss']:.3g}", chamfer_cm=f"{row['chamfer_cm']:.2f}")
        if callback is not None:
            callback(k, row)
        opt.step()
        prev = (d.gm.rest2d, d.result.x, d.gm.panel_of_vertex)
    rep.load_state(best_state)
    meshes, _, _ = rep.meshes()
    return RefitResult(rep.pattern(meshes), meshes, history, best, seconds=time.perf_counter() - t0)


def _warm(prev, meshes: dict, pattern) -> np.ndarray:
    from .drape_step import warm_start

    names = [n for n in pattern.panels]
    rest = np.concatenate([meshes[n].vertices for n in names])
    pov = np.concatenate([np.full(len(meshes[n].vertices), i) for i, n in enumerate(names)])
    return warm_start(prev[0], prev[1], prev[2], rest, pov)


def drape_cold(pattern, meshes: dict, target, drape_config):
    """The cold drape of panel meshes on the target body (module docstring): ``(gm, result)``."""
    gm = assemble(pattern, meshes, drape_config.resolution)
    return place_and_drape(gm, target.body, target.grid, drape_config)


def scores(gm, result, target) -> dict:
    """Chamfer distance (cm) of a drape to the target shape and its draping check."""
    v, f, _ = gm.welded(result.x)
    row = dsr.check(gm, result, target.grid, dsr.Thresholds(resolution=gm.resolution), body=target.body)
    return {"chamfer_cm": L.chamfer_cm(v, f, target.samples()), "draped": not row["failures"],
            "failures": ",".join(row["failures"])}

"""One differentiable drape of a refit step: warm start, solve, implicit gradient.

Each outer step of a refit drapes the current panel meshes on the target body and needs the
gradient of a loss on the drape with respect to the meshes' 2D rest positions. sewnb does it in
three parts:

1. **Warm start.** The new meshes' vertices start where the previous step's drape put the same
   place of the same panel: every new vertex takes the 3D position interpolated linearly at its
   2D rest position in the previous mesh of its panel (nearest vertex outside it). The first step
   starts from the unrefitted pattern's drape on the target body.
2. **Solve.** The projective-dynamics solver (:class:`sewnb.sim.cloth.ClothSolver`) runs from the
   warm start to static, as every drape does (seams that are already closed close in its minimum
   of frames).
3. **Implicit gradient.** The solver's end state is taken as the equilibrium of the drape's torch
   energy with the contact vertices anchored where they came to rest
   (:func:`sewnb.sim.energy.energy_model_for`), polished by ``polish`` Newton steps, and
   :func:`sewnb.sim.energy.equilibrium` differentiates it: ``dL/dX = -(∂²E/∂X∂x) H⁻¹ dL/dx``.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import torch

from ..sim.cloth import ClothSolver
from ..sim.config import DrapeConfig
from ..sim.energy import energy_model_for, equilibrium
from ..sim.panel_mesh import assemble


@dataclass(frozen=True)
class StepConfig:
    """The drape of one refit step (the defaults are the ones ``evaluate refit`` measures)."""

    resolution: float = 4.0   # cm: the panels' triangle size (tutorial resolution)
    max_frames: int = 150     # solver frames from the warm start (a cold drape gets the DrapeConfig's)
    polish: int = 5           # Newton steps on the torch energy before the implicit gradient
    polish_cg: int = 30       # CG iterations of each of those Newton steps
    backward_iters: int = 60  # CG iterations of the implicit gradient's linear solve
    reg: float = 1.0          # Tikhonov term of that solve (g/s², against the Hessian's near-zero modes)

    def drape_config(self, **kw) -> DrapeConfig:
        return DrapeConfig(resolution=self.resolution, **kw)


def warm_start(prev_rest, prev_x, prev_panel, rest, panel) -> np.ndarray:
    """3D start positions (V, 3) of a mesh with 2D rest positions ``rest`` (V, 2) and panel ids
    ``panel`` (V,), from a draped mesh (``prev_rest``, ``prev_x``, ``prev_panel``) of the same
    panels (module docstring, 1)."""
    from scipy.interpolate import LinearNDInterpolator

    from ..core import config
    from ..core.spatial import kdtree

    out = np.zeros((len(rest), 3))
    for pi in np.unique(panel):
        m, pm = panel == pi, prev_panel == pi
        src, val = prev_rest[pm], prev_x[pm]
        near = val[kdtree(src).query(rest[m])[1]]
        was_on = config.flush_denormal_on()  # qhull, like scipy's k-d tree build, runs with denormals kept
        torch.set_flush_denormal(False)
        try:
            lin = LinearNDInterpolator(src, val)(rest[m])
        except Exception:  # noqa: BLE001  (degenerate point sets: qhull refuses them)
            lin = near
        finally:
            torch.set_flush_denormal(was_on)
        out[m] = np.where(np.isfinite(lin), lin, near)
    return out


@dataclass
class Drape:
    """The drape of one step: the garment mesh (``x0`` = its start), the solver's result and the
    differentiable equilibrium ``x`` (V, 3) torch."""

    gm: object
    result: object
    x: torch.Tensor


def drape_meshes(pattern, meshes: dict, rest2d: torch.Tensor, x0: np.ndarray, grid, cfg: StepConfig,
                 drape_cfg: DrapeConfig | None = None) -> Drape:
    """Drape panel meshes (``meshes``: name -> :class:`sewnb.sim.panel_mesh.PanelMesh`, placed by
    ``pattern``) from ``x0`` on the body ``grid``; ``rest2d`` (V, 2) is their vertices as a torch
    tensor that carries the gradient (same values as the meshes, in the pattern's panel order)."""
    dc = drape_cfg or cfg.drape_config()
    gm = assemble(pattern, meshes, cfg.resolution)
    gm.x0 = np.asarray(x0, np.float64)
    solver = ClothSolver(gm, grid, replace(dc, max_frames=cfg.max_frames, min_close_frames=5))
    result = solver.run()
    model = energy_model_for(result, gm, grid, dc)
    x = equilibrium(model, rest2d.to(torch.float64), result.x, max_iter=cfg.polish, tol=1e-6, reg=cfg.reg,
                    backward_iters=cfg.backward_iters, cg_iters=cfg.polish_cg)
    return Drape(gm, result, x)

"""Differentiable cloth drape: projective dynamics to static equilibrium, implicit gradients.

Cloth model (cm, g, s), rest shape = the 2D panels (:class:`sewnb.sim.panel_mesh.GarmentMesh`):

* stretching, co-rotational / as-rigid-as-possible per triangle
  ``E_s = k_s sum_t A_t ||F_t - R_t||^2`` with ``F_t = Ds Dm^-1`` (3x2 deformation gradient of
  the 2D rest triangle) and ``R_t`` its polar rotation (Bouaziz et al. 2014);
* bending ``E_b = k_b sum_i |(L x)_i - |(L X)_i| (L x)_i / |(L x)_i||^2 / A_i`` with the cotangent
  Laplacian of the rest mesh (the projective-dynamics bending of Bouaziz et al. 2014): zero for the
  flat rest panels, boundaries included (plain ``|L x|^2`` pulls every hem and neckline inwards);
* seams: ``E_seam = k_seam sum_c |x_i - (1 - t) x_j - t x_k - g_c|^2`` where the target gap
  ``g_c`` shrinks to zero while the garment closes (GarmentCode-style sewing); stitched vertex
  pairs (t in {0, 1}) closer than ``weld_distance`` are welded into one simulated vertex at the
  start, and all of them (``weld_all``) when the closing ends (GarmentCodeData welds too), so
  closed seams cannot reopen; rest shapes stay per triangle, so each side keeps its own panel
  geometry; seam rows blocked by a shallow ridge of the body (a shoulder between the front and
  back strap) pass through it while closing and are pushed out over it when closing ends
  (:meth:`sewnb.sim.cloth.ClothSolver.shallow_seam_vertices`);
* gravity, attachments (``lower_interface`` / ``strapless_top`` vertices held at their height
  by springs while the garment settles), body collision at a thickness ``eps`` against an SDF
  grid with Coulomb friction; the grid is the body *closed* by a ball of ``body_closing`` cm
  (:meth:`sewnb.sim.sdf_grid.SDFGrid.closed`: no vertex fits at ``eps`` from both walls of a narrower
  slit); vertices that start more than ``free_depth`` inside the body pass through it while the
  seams close; garments with pants go on the legs-apart body (:func:`sewnb.sim.body.drape_body`); edges too
  (``edge_contact``, on by default; < 0: off): an edge whose quarter or mid point comes within
  ``edge_contact`` of the body is held off it, by a projection with friction and by accumulated
  forces (:meth:`sewnb.sim.cloth.ClothSolver.edge_contact`,
  :meth:`sewnb.sim.cloth.ClothSolver.edge_contact_forces`), since at
  2 cm a stretched edge spans a limb with both ends outside it (not a term of :class:`sewnb.sim.energy.EnergyModel`);
* cloth-cloth contact: vertices closer than ``self_distance`` that are more than two rings apart
  in the mesh (seams count as edges) are pushed apart (KD-tree pairs), before the body
  collision of every local/global iteration, so folds and layers do not pass through each other.

By default (``prewrap``) the flat panels are first wrapped around the body
(:mod:`sewnb.sim.prewrap`), so side seams start nearly closed instead of crossing the arms.

Solver: projective dynamics (Liu et al. 2013) with implicit Euler steps, ``substeps`` per frame
of ``dt``: per step a few local (polar projections) / global (one prefactored sparse solve per
axis) iterations, each followed by the collision projection ``x <- x + (eps - d) n`` with
friction (frames are what the static test, damping, seam closing and the step cap count).
Stitched pairs within ``weld_distance`` are welded at the start, every stitched pair when the seams
have closed (``weld_all``; otherwise those within ``weld_distance``), and those that come within it
every ``reweld_every`` frames after. Once the seams have closed the body's support also enters
the global solves as per-vertex contact forces accumulated from the projections
(:meth:`sewnb.sim.cloth.ClothSolver._contact_forces`), so it holds up the cloth that hangs from the contacts, and
the friction cone is that of the force a contact carries. A frame counts as static when fewer
than 1.5 % of vertices move more than 0.03 cm (GarmentCodeData's criterion).

Gradients w.r.t. the rest 2D vertices: the drape's end state is an equilibrium of the torch
energy :class:`sewnb.sim.energy.EnergyModel` (with the collision as a penalty ``k_c max(eps - d, 0)^3`` and lagged
friction anchors); :func:`sewnb.sim.energy.equilibrium` polishes it with Newton-CG and its backward is implicit
differentiation ``dL/dX = -(d^2E/dX dx) H^-1 dL/dx`` (CG on Hessian-vector products).
"""
from __future__ import annotations

from .body import drape_body
from .cloth import ClothSolver, DrapeResult
from .config import DrapeConfig
from .panel_mesh import garment_mesh
from .placement import WrapConfig
from .prewrap import prewrap


def place_and_drape(gm, body, grid, cfg: DrapeConfig | None = None, progress=False):
    """Pre-wrap ``gm`` around ``body`` (if ``cfg.prewrap``, :func:`sewnb.sim.prewrap.prewrap`) and
    drape it against ``grid``; returns (the wrapped GarmentMesh, DrapeResult)."""
    cfg = cfg or DrapeConfig()
    if cfg.prewrap:
        gm = prewrap(gm, body, grid, WrapConfig(armhole_bend=cfg.armhole_bend, max_lift=cfg.max_lift))
    return gm, ClothSolver(gm, grid, cfg).run(progress=progress)


def drape(gm, body=None, cfg: DrapeConfig | None = None, progress=False) -> DrapeResult:
    """Drape a :class:`GarmentMesh` on ``body`` (default: the mean_all parametric body; the
    legs-apart pose for pants, :func:`drape_body`)."""
    cfg = cfg or DrapeConfig()
    body = drape_body(gm.panel_names, body, cfg.pants_apart)
    return place_and_drape(gm, body, body.grid(1.0), cfg, progress)[1]


def drape_pattern(pattern, body=None, cfg: DrapeConfig | None = None, progress=False):
    """Triangulate ``pattern`` at ``cfg.resolution``, pre-wrap it around the body (if
    ``cfg.prewrap``) and drape it; returns (GarmentMesh with the wrapped ``x0``, DrapeResult)."""
    cfg = cfg or DrapeConfig()
    gm = garment_mesh(pattern, cfg.resolution)
    body = drape_body(gm.panel_names, body, cfg.pants_apart)
    return place_and_drape(gm, body, body.grid(1.0), cfg, progress)

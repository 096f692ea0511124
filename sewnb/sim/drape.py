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
  (:meth:`ClothSolver.shallow_seam_vertices`);
* gravity, attachments (``lower_interface`` / ``strapless_top`` vertices held at their height
  by springs while the garment settles), body collision at a thickness ``eps`` against an SDF
  grid with Coulomb friction; the grid is the body *closed* by a ball of ``body_closing`` cm
  (:meth:`sewnb.sim.body.SDFGrid.closed`: no vertex fits at ``eps`` from both walls of a narrower
  slit); vertices that start more than ``free_depth`` inside the body pass through it while the
  seams close; garments with pants go on the legs-apart body (:func:`drape_body`); edges too
  (``edge_contact``, on by default; < 0: off): an edge whose quarter or mid point comes within
  ``edge_contact`` of the body is held off it, by a projection with friction and by accumulated
  forces (:meth:`ClothSolver.edge_contact`, :meth:`ClothSolver.edge_contact_forces`), since at
  2 cm a stretched edge spans a limb with both ends outside it (not a term of :class:`EnergyModel`);
* cloth-cloth contact: vertices closer than ``self_distance`` that are more than two rings apart
  in the mesh (seams count as edges) are pushed apart (KD-tree pairs), before the body
  collision of every local/global iteration, so folds and layers do not pass through each other.

By default (``prewrap``) the flat panels are first wrapped around the body
(:mod:`sewnb.sim.placement`), so side seams start nearly closed instead of crossing the arms.

Solver: projective dynamics (Liu et al. 2013) with implicit Euler steps, ``substeps`` per frame
of ``dt``: per step a few local (polar projections) / global (one prefactored sparse solve per
axis) iterations, each followed by the collision projection ``x <- x + (eps - d) n`` with
friction (frames are what the static test, damping, seam closing and the step cap count).
Stitched pairs within ``weld_distance`` are welded at the start, every stitched pair when the seams
have closed (``weld_all``; otherwise those within ``weld_distance``), and those that come within it
every ``reweld_every`` frames after. Once the seams have closed the body's support also enters
the global solves as per-vertex contact forces accumulated from the projections
(:meth:`ClothSolver._contact_forces`), so it holds up the cloth that hangs from the contacts, and
the friction cone is that of the force a contact carries. A frame counts as static when fewer
than 1.5 % of vertices move more than 0.03 cm (GarmentCodeData's criterion).

Gradients w.r.t. the rest 2D vertices: the drape's end state is an equilibrium of the torch
energy :class:`EnergyModel` (with the collision as a penalty ``k_c max(eps - d, 0)^3`` and lagged
friction anchors); :func:`equilibrium` polishes it with Newton-CG and its backward is implicit
differentiation ``dL/dX = -(d^2E/dX dx) H^-1 dL/dx`` (CG on Hessian-vector products).
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import torch

from ..core.errors import SewnbError
from .panel_mesh import mesh_edges
from .placement import WrapConfig, prewrap


class DrapeDiverged(SewnbError):
    """The simulation produced non-finite or exploding positions."""


@dataclass
class DrapeConfig:
    resolution: float = 2.0    # cm, panel triangulation
    density: float = 0.02      # g / cm^2 (200 g/m^2)
    stretch: float = 5.0e4     # k_s, g / s^2 (softer than real cloth: PD converges in few iterations)
    bend: float = 3.0e4        # k_b, g cm^2 / s^2: gravity bending length (k_b / rho g)^(1/3) = 11.5 cm (real cloth 2-4 cm, but softer cloth crumples at the 2 cm triangle scale and folds through itself). Every 5th generated garment drapes 29/31/36/34 of 40 at k_b = 3e5/1e5/3e4/1e4 (at 3e5, 25 cm, short sleeves stood out from the arm like card and the arm root cut through them)
    seam: float = 5.0e5        # k_seam per constraint, g / s^2
    compression: float = 1.0   # smallest principal stretch the cloth takes for free (strain_target): 1 is as-rigid-as-possible (compression resisted
                               # like stretch); below 1, triangles may shrink to it at no cost, as real cloth buckles below the 2 cm mesh instead of resisting.
                               # At 0.7 the 99 sleeved generated garments drape 59/99 vs 72/99 (17 gained, 30 lost, p = 0.079; more self_intersection and slid_off), at 0.85 64/99 (p = 0.24)
    max_stretch: float = 0.0   # strain limiting (ClothSolver.limit_strain): after each global solve, triangles stretched beyond this (largest principal stretch) are scaled back to it; 0: off.
                               # At 1.3 the 99 sleeved generated garments drape 75/99 vs 71/99 (16 gained, 12 lost, p = 0.57): fewer over the crossing threshold, more seams open
    attach: float = 2.0e4      # attachment spring, g / s^2
    gravity: float = 981.0     # cm / s^2
    dt: float = 1 / 30         # s per frame (frames are what the static test, damping, close_speed and max_step count)
    substeps: int = 1          # implicit-Euler steps of dt / substeps per frame. At 1/30 s one step lets cloth fall 1.1 cm before the contact forces catch it: a strip over a 3 cm bar crept round it and tore in 4 of 6 meshings, all 6 held with 2 (test_contact_forces_carry_a_strip_over_a_bar_by_the_capstan_law); but on every 5th generated garment 2 steps gave 22/40 vs 30/40 (seams_open 12 vs 6, not_static 9 vs 2) at 3.5x the time
    damping: float = 0.5       # fraction of velocity removed per frame (quasi-static settling)
    iterations: int = 5        # local/global iterations per frame
    thickness: float = 1.5     # cm, collision offset eps: ~0.75 resolution, so the chords of (stretched) 2 cm edges stay outside a curved body
    sleeve_thickness: float = 0.5  # cm: the offset of sleeve and cuff vertices (contact_offsets): around a 3-5 cm arm, 1.5 cm adds 9.4 cm to the girth a sleeve must reach
    offset_ramp: float = 0.25  # cm of offset per cm of cloth from a sleeve to the thickness elsewhere (0: a step at the armhole seam)
    body_closing: float = 1.5  # cm: the cloth collides with the body closed by a ball of this radius (SDFGrid.closed): slits narrower than twice the offset (between the thighs, the crotch) have no position at the offset from both walls (0: off)
    friction: float = 0.5      # Coulomb coefficient
    close_speed: float = 1.5   # cm per frame, seam closing
    max_step: float = 2.0      # cm, displacement cap per frame
    min_close_frames: int = 15
    ccd_margin: float = 0.25   # cm: only vertices farther than thickness + this from the body at a frame's start are rewound to where they crossed it
    free_depth: float = 1.5    # cm: vertices starting deeper than this inside the body pass through it while the seams close (0: off)
    seam_pass_depth: float = 4.0  # cm: while closing, a seam row whose gap midpoint is at most this deep inside the body (a shoulder) passes through it (0: off)
    self_distance: float = 1.5  # cm: cloth-cloth repulsion between vertices > 2 rings apart (0: off)
    self_sided: bool = False   # cloth-cloth pairs are pushed apart along their separation at the step's start, so they cannot swap sides within a step. Off: on the first 179 GCD garments 135 vs 133 succeed (13 gained, 11 lost: chaos), self_intersection 25 vs 26
    weld_distance: float = 1.5  # cm: stitched pairs this close are welded (start, and when the seams have closed); 0: off
    weld_all: bool = True      # when the seams have closed, weld every stitched vertex pair however far apart (GarmentCodeData welds them all before it simulates), not only those within weld_distance (weld_groups: except pairs that would collapse a triangle; rows ending inside an edge stay springs; needs weld_distance > 0).
                               # Alone it changes 57 of the 200 generated garments (47/57 vs 42/57: 9 gained, 4 lost, p = 0.27; seams_open 8 -> 0); with edge_contact and max_frames see edge_contact
    reweld_every: int = 30     # frames: after the seams have closed, weld the pairs that came within weld_distance since (0: only once)
    prewrap: bool = True       # wrap the flat panels around the body first (sewnb.sim.placement)
    armhole_bend: float = WrapConfig.armhole_bend  # cm (24): bend each wrapped sleeve's armhole onto the bodice's over this length of sleeve (WrapConfig.armhole_bend; 0: off). The 128 GCD garments starting with >= 30 sleeve-bodice crossings: 80/128 vs 64/128 without (27 gained, 11 lost, McNemar p = 0.014); all 357 GCD 286 vs 269 (29 gained, 12 lost, p = 0.012); the 99 sleeved generated garments 72/99 vs 77/99 (13 gained, 18 lost, p = 0.47, within the noise)
    max_lift: float = WrapConfig.max_lift  # cm (10): the most the pre-wrap lifts the garment so that its bodice can be bent over the shoulders (WrapConfig.max_lift). At 3 the 99 sleeved generated garments drape 58/99 vs 72/99 (11 gained, 25 lost, p = 0.029)
    pants_apart: bool = True   # garments with pants go on the legs-apart pose of a parametric body (drape_body)
    max_frames: int = 2400     # GarmentCodeData allows 2,400 frames before it calls a drape not static; at 400, 34 of the 39 generated garments that failed only not_static (gen200) were still settling; edge contact settles slower (see edge_contact)
    static_move: float = 0.03  # cm per 1/30 s (GarmentCodeData: per frame), scaled by dt
    static_fraction: float = 0.015
    static_frames: int = 3
    contact_forces: bool = True   # the body's support enters the global step as accumulated contact forces (ClothSolver._contact_forces)
    contact_release: float = 1.0  # cm beyond its offset at which a vertex's contact force is dropped
    edge_contact: float = 0.25  # cm: cloth edges whose midpoint/quarter points are closer than this to the body (both ends outside it) are pushed out whole, with friction,
                                # and (with contact_forces) held off it by accumulated forces in the global solve (ClothSolver.edge_contact_forces); <0: off.
                                # Alone (1,200 frames, weld_all off) the 99 sleeved generated garments drape 71/99 vs 71/99 off (12 gained, 12 lost): body_penetration 0 vs 21, but not_static 16 vs 0, seams_open 12 vs 8.
                                # Together with weld_all and 2,400 frames (these defaults) against all three off (benchmarks/results, bench_dsr.py --baseline): generated 190/200 vs 170/200
                                # (25 gained, 5 lost, McNemar p = 3.3e-4; sleeved 93/99 vs 72/99), GCD 299/357 vs 286/357 (26 gained, 13 lost, p = 0.053; body_penetration 24 vs 55, seams_open 0 vs 7, not_static 37 vs 6); 2-3x the time per garment (medians: sleeved generated 89 vs 27 s, GCD 18.6 vs 10.3 s)
    collision_penalty: float = 1.0e5  # k_c of the differentiable energy


# --------------------------------------------------------------------------- rest quantities
def rest_terms(rest2d: torch.Tensor, faces: torch.Tensor):
    """Per-triangle ``B`` (T, 3, 2) with ``F = [x0 x1 x2] B``, rest areas (T,), and the
    cotangent weights (T, 3) of the edge opposite each corner."""
    p = rest2d[faces]  # (T,3,2)
    d1, d2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    Dm = torch.stack([d1, d2], -1)  # (T,2,2) columns
    det = Dm[:, 0, 0] * Dm[:, 1, 1] - Dm[:, 0, 1] * Dm[:, 1, 0]
    inv = torch.stack([torch.stack([Dm[:, 1, 1], -Dm[:, 0, 1]], -1),
                       torch.stack([-Dm[:, 1, 0], Dm[:, 0, 0]], -1)], -2) / det[:, None, None]
    S = torch.tensor([[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]], dtype=rest2d.dtype)
    B = S @ inv  # (T,3,2)
    area = 0.5 * det.abs()
    cot = []
    for k in range(3):
        a, b = p[:, (k + 1) % 3] - p[:, k], p[:, (k + 2) % 3] - p[:, k]
        cross = (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]).abs()
        cot.append((a * b).sum(-1) / cross.clamp_min(1e-12))
    return B, area, torch.stack(cot, -1)


def rest_laplacian_norm(gm, inv: np.ndarray | None = None) -> np.ndarray:
    """|(L X)_i| of the flat rest panels at each (simulated) vertex: zero inside a panel, the
    in-plane curvature vector's length at its boundary (hems, necklines, open seams). Vertices
    welded across a seam (``inv`` groups of several garment vertices) count as inside."""
    X = torch.as_tensor(gm.rest2d, dtype=torch.float64)
    F = torch.as_tensor(gm.faces, dtype=torch.long)
    _, _, cot = rest_terms(X, F)
    ell = laplacian_apply(X, F, cot).norm(dim=-1).numpy()
    if inv is None:
        return ell
    n = int(np.max(inv)) + 1 if len(inv) else 0
    out = np.zeros(n)
    np.add.at(out, inv, ell)
    out[np.bincount(inv, minlength=n) > 1] = 0.0
    return out


def vertex_areas(area: torch.Tensor, faces: torch.Tensor, n: int) -> torch.Tensor:
    return torch.zeros(n, dtype=area.dtype).index_add_(0, faces.reshape(-1), (area / 3).repeat_interleave(3))


def laplacian_apply(x: torch.Tensor, faces: torch.Tensor, cot: torch.Tensor) -> torch.Tensor:
    """``(L x)_i = sum_j w_ij (x_i - x_j) / 2`` with cotangent weights (rest mesh)."""
    out = torch.zeros_like(x)
    for k in range(3):
        i, j = faces[:, (k + 1) % 3], faces[:, (k + 2) % 3]
        w = 0.5 * cot[:, k : k + 1]
        d = w * (x[i] - x[j])
        out = out.index_add(0, i, d).index_add(0, j, -d)
    return out


def polar_rotation(F: np.ndarray) -> np.ndarray:
    """Closest rotation-like 3x2 (orthonormal columns) to each F (T, 3, 2)."""
    C = np.einsum("tki,tkj->tij", F, F)
    det = C[:, 0, 0] * C[:, 1, 1] - C[:, 0, 1] ** 2
    sd = np.sqrt(np.maximum(det, 0))
    tr = C[:, 0, 0] + C[:, 1, 1]
    s = np.sqrt(np.maximum(tr + 2 * sd, 1e-30))
    sq = (C + sd[:, None, None] * np.eye(2)) / s[:, None, None]  # sqrt(C)
    dsq = sq[:, 0, 0] * sq[:, 1, 1] - sq[:, 0, 1] ** 2
    ok = dsq > 1e-10
    inv = np.empty_like(sq)
    inv[:, 0, 0], inv[:, 1, 1] = sq[:, 1, 1], sq[:, 0, 0]
    inv[:, 0, 1] = inv[:, 1, 0] = -sq[:, 0, 1]
    inv /= np.where(ok, dsq, 1.0)[:, None, None]
    R = F @ inv
    if not ok.all():
        bad = ~ok
        U, _, Vt = np.linalg.svd(F[bad] + 1e-9 * np.random.default_rng(0).standard_normal(F[bad].shape),
                                 full_matrices=False)
        R[bad] = U @ Vt
    return R


def _principal_stretches(C):
    """Singular values (s1 >= s2) of F from ``C = F^T F`` (..., 2, 2), and ``C``'s eigenvector
    angle ``theta`` (v1 = (cos, sin)); works on numpy arrays and torch tensors."""
    lib = torch if isinstance(C, torch.Tensor) else np
    a, b, d = C[..., 0, 0], C[..., 0, 1], C[..., 1, 1]
    half_tr, disc = 0.5 * (a + d), lib.sqrt(0.25 * (a - d) ** 2 + b ** 2 + 1e-18)
    l2 = half_tr - disc
    l2 = l2.clamp_min(0.0) if lib is torch else np.maximum(l2, 0.0)
    return lib.sqrt(half_tr + disc), lib.sqrt(l2), 0.5 * lib.arctan2(2 * b, a - d)


def clamp_stretches(F: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """``U clamp(S, lo, hi) V^T`` for each F (T, 3, 2) = U S V^T, formed as the polar rotation
    ``U V^T`` times ``V diag(clamp(S)) V^T``: no division by S, so a collapsed triangle (S_2 = 0)
    gets stretch ``lo`` across it."""
    R = polar_rotation(F)  # U V^T
    s1, s2, th = _principal_stretches(np.einsum("tki,tkj->tij", F, F))
    g1, g2 = np.clip(s1, lo, hi), np.clip(s2, lo, hi)
    c, sn = np.cos(th), np.sin(th)
    M = np.empty(F.shape[:1] + (2, 2))
    M[:, 0, 0] = g1 * c * c + g2 * sn * sn
    M[:, 1, 1] = g1 * sn * sn + g2 * c * c
    M[:, 0, 1] = M[:, 1, 0] = (g1 - g2) * c * sn
    return R @ M


def strain_target(F: np.ndarray, compression: float = 1.0) -> np.ndarray:
    """The projection of each F (T, 3, 2) onto the deformations whose principal stretches lie in
    ``[compression, 1]``: ``U clamp(S, compression, 1) V^T``. At ``compression = 1`` it is the
    polar rotation (:func:`polar_rotation`, as-rigid-as-possible); below 1 a triangle may shrink
    along a direction down to that stretch at no cost while stretching is resisted as before: a
    tension-field cloth, which buckles into folds finer than the mesh rather than pushing back.
    (Tried so that a sleeve's underarm could gather into the armpit; it drapes fewer garments, see
    ``DrapeConfig.compression``.)"""
    return polar_rotation(F) if compression >= 1.0 else clamp_stretches(F, compression, 1.0)


def contact_offsets(gm, cfg: "DrapeConfig") -> np.ndarray:
    """(V,) collision offset eps of each garment vertex: ``sleeve_thickness`` on sleeves and
    cuffs (GarmentCode names, pants cuffs excluded), rising by ``offset_ramp`` cm per cm of cloth
    (mesh edges at their rest length, seam rows at zero) away from them, up to ``thickness``.
    A 1.5 cm offset keeps the chords of stretched 2 cm edges outside the torso, but on a limb it
    makes the girth to reach 2 pi eps = 9.4 cm longer than the arm's, more than a fitted sleeve's
    ease. The ramp gives both sides of an armhole seam the same offset: with a step there, the
    collision held the torso side 1 cm farther out than the sleeve side, an open seam."""
    from scipy.sparse.csgraph import dijkstra

    from .placement import is_sleeve_name

    sleeve = np.array([is_sleeve_name(n) for n in gm.panel_names], bool)
    thin = sleeve[gm.panel_of_vertex]
    eps = np.where(thin, cfg.sleeve_thickness, cfg.thickness)
    rise = cfg.thickness - cfg.sleeve_thickness
    if not thin.any() or thin.all() or rise <= 0 or cfg.offset_ramp <= 0:
        return eps
    e = gm.edges()
    w = np.linalg.norm(gm.rest2d[e[:, 0]] - gm.rest2d[e[:, 1]], axis=1)
    if len(gm.seams):  # a stitched vertex sits where its partners' interpolation is: (almost) zero length
        i, j, k = gm.seams.T
        e = np.concatenate([e, np.stack([i, j], 1), np.stack([i, k], 1)])
        w = np.concatenate([w, np.full(2 * len(i), 1e-9)])
    V = gm.n_vertices
    G = sp.coo_matrix((w, (e[:, 0], e[:, 1])), shape=(V, V)).tocsr()
    dist = dijkstra(G, directed=False, indices=np.where(thin)[0], min_only=True, limit=rise / cfg.offset_ramp)
    return np.minimum(eps, cfg.sleeve_thickness + cfg.offset_ramp * dist)


# --------------------------------------------------------------------------- the solver
@dataclass
class DrapeResult:
    x: np.ndarray               # (V, 3) final positions (unwelded)
    frames: int
    static: bool
    diverged: bool
    seconds: float
    seam_gap_max: float
    moving_fraction: float
    history: list               # per frame: moving fraction
    anchors: np.ndarray         # (V,) bool: vertices in contact at the end (lagged friction)
    seam_gap_closed: float = float("nan")  # cm: the largest seam gap when the closing phase ended (weld_all welds the vertex pairs among these rows)

    def summary(self) -> dict:
        d = {k: v for k, v in asdict(self).items() if k not in ("x", "history", "anchors")}
        return d


def _factorize(M):
    lu = spla.splu(M.tocsc(), permc_spec="MMD_ATA")
    return lambda rhs: lu.solve(np.ascontiguousarray(rhs))


class ClothSolver:
    """Projective-dynamics drape of a :class:`GarmentMesh` against an :class:`SDFGrid`."""

    def __init__(self, gm, sdf_grid, cfg: DrapeConfig | None = None, weld: np.ndarray | None = None):
        """``weld``: optional (V,) map of the garment's vertices to simulated vertices (seam pairs
        merged, :func:`weld_groups`); rest shapes stay per triangle, so panels keep their own
        2D geometry on both sides of a welded seam."""
        self.cfg = c = cfg or DrapeConfig()
        self.gm, self.grid = gm, sdf_grid.closed(c.body_closing)
        Vg = gm.n_vertices
        self.inv = np.arange(Vg) if weld is None else np.asarray(weld, np.int64)
        V = int(self.inv.max()) + 1 if Vg else 0
        self.n = V
        self._count = np.bincount(self.inv, minlength=V).astype(float)
        self.eps = np.full(V, np.inf)
        np.minimum.at(self.eps, self.inv, contact_offsets(gm, self.cfg))
        F = self.inv[gm.faces]
        T = len(F)
        tri2d = torch.as_tensor(gm.rest2d[gm.faces].reshape(-1, 2), dtype=torch.float64)
        B, area, cot = (t.numpy() for t in rest_terms(tri2d, torch.arange(3 * T).reshape(T, 3)))
        if not np.isfinite(B).all() or (area <= 1e-9).any():
            raise SewnbError("degenerate rest triangle in the garment mesh")
        if (F[:, 0] == F[:, 1]).any() or (F[:, 1] == F[:, 2]).any() or (F[:, 0] == F[:, 2]).any():
            raise SewnbError("welding collapsed a triangle (seam pairs inside one triangle)")
        self.B, self.area = B, area
        rest_tri = gm.rest2d[gm.faces]
        self._rest_centred = rest_tri - rest_tri.mean(1, keepdims=True)  # (T,3,2), for limit_strain
        self.mass = c.density * vertex_areas(torch.as_tensor(area), torch.as_tensor(F), V).numpy()
        # stretching: sum_t k_s A_t S_t^T B_t B_t^T S_t
        Kt = c.stretch * area[:, None, None] * np.einsum("tai,tbi->tab", B, B)
        rows = np.repeat(F, 3, axis=1).reshape(-1)
        cols = np.tile(F, (1, 3)).reshape(-1)
        K = sp.coo_matrix((Kt.reshape(-1), (rows, cols)), shape=(V, V)).tocsr()
        # bending: k_b L^T diag(1/A) L, cotangent L
        Lr, Lc, Lv = [], [], []
        for k in range(3):
            i, j = F[:, (k + 1) % 3], F[:, (k + 2) % 3]
            w = 0.5 * cot[:, k]
            Lr += [i, j, i, j]
            Lc += [i, j, j, i]
            Lv += [w, w, -w, -w]
        L = sp.coo_matrix((np.concatenate(Lv), (np.concatenate(Lr), np.concatenate(Lc))), shape=(V, V)).tocsr()
        Av = np.maximum(self.mass / c.density, 1e-6)
        K = K + c.bend * (L.T @ sp.diags(1 / Av) @ L)
        self.L, self._bend_w = L, c.bend / Av
        self._ell = rest_laplacian_norm(gm, self.inv)
        # seams (rows whose vertices were all merged by the weld are dropped)
        seams, t = gm.seams, gm.seam_t
        if len(seams):
            si = self.inv[seams]
            keep = ~((si[:, 0] == si[:, 1]) & (si[:, 0] == si[:, 2])
                     | (si[:, 0] == si[:, 1]) & (t < 1e-6) | (si[:, 0] == si[:, 2]) & (t > 1 - 1e-6))
            si, t = si[keep], t[keep]
        else:
            si = np.zeros((0, 3), np.int64)
        self.seams, self.seam_t = si, t
        S = len(si)
        if S:
            i, j, k = si.T
            A = sp.coo_matrix((np.concatenate([np.ones(S), -(1 - t), -t]),
                               (np.tile(np.arange(S), 3), np.concatenate([i, j, k]))), shape=(S, V)).tocsr()
        else:
            A = sp.csr_matrix((0, V))
        self.A = A
        K = K + c.seam * (A.T @ A)
        self.att = np.zeros(V)
        np.maximum.at(self.att, self.inv, gm.attach.astype(float) * c.attach)
        self.substeps = max(1, int(c.substeps))
        self.h = c.dt / self.substeps  # s per implicit step
        self.solve = _factorize(sp.diags(self.mass / self.h**2) + sp.diags(self.att) + K)
        self.F = F
        self._wB = c.stretch * area[:, None, None] * B
        self._scatter = sp.csr_matrix((np.ones(3 * T), (F.reshape(-1), np.arange(3 * T))), shape=(V, 3 * T))

    def pool(self, x):
        """Garment (V, ...) values -> simulated vertices (mean over each welded group)."""
        out = np.zeros((self.n,) + x.shape[1:])
        np.add.at(out, self.inv, x)
        return out / self._count.reshape((-1,) + (1,) * (x.ndim - 1))

    def unpool(self, x):
        return x[self.inv]

    def _rhs_bend(self, x):
        """Local step of the bending term (Bouaziz et al. 2014): the rest Laplacian's length in
        the current Laplacian's direction, ``t_i = |(L X)_i| (L x)_i / |(L x)_i|``; returns
        ``k_b L^T diag(1/A) t``. Zero inside the panels (flat rest), so only boundaries feel it:
        a flat hem keeps its in-plane curvature instead of being pulled straight inwards."""
        if not self._ell.any():
            return 0.0
        Lx = self.L @ x
        n = np.linalg.norm(Lx, axis=1, keepdims=True)
        t = self._ell[:, None] * Lx / np.maximum(n, 1e-12)
        return self.L.T @ (self._bend_w[:, None] * t)

    def _rhs_stretch(self, x):
        """Local step: polar rotations R_t of F_t, and sum_t k_s A_t S_t^T B_t R_t^T."""
        B = self.B
        xf = x[self.F]  # (T,3,3)
        Fd = xf[:, 0, :, None] * B[:, 0, None, :] + xf[:, 1, :, None] * B[:, 1, None, :] + xf[:, 2, :, None] * B[:, 2, None, :]
        R = strain_target(Fd, self.cfg.compression)  # (T,3,2)
        contrib = self._wB[:, :, None, 0] * R[:, None, :, 0] + self._wB[:, :, None, 1] * R[:, None, :, 1]  # (T,3v,3k)
        return self._scatter @ contrib.reshape(-1, 3)

    def limit_strain(self, x):
        """Strain limiting (Provot 1995), a projection after the global solve: each triangle whose
        largest principal stretch exceeds ``max_stretch`` is moved onto ``U min(S, max_stretch) V^T``
        about its centroid (:func:`clamp_stretches`); a vertex of several such triangles takes the
        mean of their positions. The stretch energy alone lets cloth near the armpits stretch 3-5x
        (edges of 2 cm reach 10 cm, and cut through the arm between their ends)."""
        Fd = np.einsum("tka,tkb->tab", x[self.F], self.B)  # (T,3,2) = sum_k x_k B_k^T
        s1, _, _ = _principal_stretches(np.einsum("tki,tkj->tij", Fd, Fd))
        over = np.flatnonzero(s1 > self.cfg.max_stretch)
        if not len(over):
            return x
        Ft = clamp_stretches(Fd[over], 0.0, self.cfg.max_stretch)
        f = self.F[over]
        target = x[f].mean(1, keepdims=True) + np.einsum("tab,tkb->tka", Ft, self._rest_centred[over])
        acc = np.zeros_like(x)
        np.add.at(acc, f.reshape(-1), target.reshape(-1, 3))
        cnt = np.bincount(f.reshape(-1), minlength=len(x))
        out = x.copy()
        moved = cnt > 0
        out[moved] = acc[moved] / cnt[moved, None]
        return out

    def _collide(self, x, x_start, d_start=None, friction=None, rows=None, load=None):
        """Collision response: displacement capped at ``max_step`` per frame (``max_step /
        substeps`` per step); a vertex that
        came from farther than its offset ``eps`` + ``ccd_margin`` and crossed the surface during the
        frame goes back along its path to the crossing (continuous collision, no tunnelling
        through thin limbs); vertices closer than eps are projected out along the SDF normal,
        with Coulomb friction on the tangential displacement of the frame. Vertices resting at
        the offset are only projected, so they can slide: rewinding them too (``ccd_margin =
        0``) sent a resting vertex pulled into the body back to where it started, every frame,
        pinning it while its neighbours moved on (edges stretched to several times their length).
        ``rows``: the simulated vertices that ``x`` holds (default all), for their offsets.
        ``load``: (V,) cm added to the penetration in the friction cone (the displacement per frame
        that the friction of a contact's accumulated normal force can cancel, :meth:`_contact_forces`)."""
        c = self.cfg
        mu = c.friction if friction is None else friction
        eps = self.eps if rows is None else self.eps[rows]
        step = x - x_start
        ln = np.linalg.norm(step, axis=1, keepdims=True)
        cap = c.max_step * self.h / c.dt
        x = x_start + step * np.minimum(1.0, cap / np.maximum(ln, 1e-12))
        d, n = self.grid.query(x)
        hit = d < eps
        if d_start is not None:
            cross = hit & (d_start >= eps + c.ccd_margin) & (d < 0.0)
            if cross.any():
                t = np.clip((d_start[cross] - eps[cross]) / np.maximum(d_start[cross] - d[cross], 1e-9), 0, 1)
                x[cross] = x_start[cross] + t[:, None] * (x[cross] - x_start[cross])
                d[cross], n[cross] = self.grid.query(x[cross])
        if hit.any():
            nh = n[hit] / np.maximum(np.linalg.norm(n[hit], axis=1, keepdims=True), 1e-9)
            pen = np.maximum(eps[hit] - d[hit], 0.0)
            xh = x[hit] + pen[:, None] * nh
            dx = xh - x_start[hit]
            tang = dx - (dx * nh).sum(1, keepdims=True) * nh
            tl = np.linalg.norm(tang, axis=1)
            cone = mu * pen if load is None else mu * pen + load[hit]
            scale = np.where(tl <= cone, 1.0, cone / np.maximum(tl, 1e-12))
            x[hit] = xh - scale[:, None] * tang
        return x, hit

    def _contact_forces(self, r, xs, p, hit, mu):
        """Accumulated contact forces: an integral controller on the collision projection.
        A post-projection alone moves the contact vertices out and leaves the global step's
        centre of mass at the inertial target's: the body's support never reaches the rest of
        the cloth, which falls away from what rests on the body (strained 5-20x at the
        shoulders of a hanging top). Each iteration, for a vertex near the body (within its
        offset + ``contact_release`` at the solve's result ``xs``), its normal force grows by ``m /
        h^2 (eps - d)`` (shrinks where it is outside the offset) and its tangential force by ``m /
        h^2`` times the friction correction the projection ``p`` gave it; ``r`` enters the next
        global solves' right-hand side and is kept in the friction cone: ``r . n >= 0`` and ``|r_t| <= mu r . n``
        (kinetic friction when it is at the cone; no positional stick, so sliding is not
        throttled). Vertices that have left the body drop theirs. Returns ``r`` and the friction
        budget in cm per step, ``(mu r_n - |r_t|) h^2 / m`` (h: the step, ``dt / substeps``), for the next projection."""
        c = self.cfg
        w = self.mass / self.h**2
        d, n = self.grid.query(xs)
        n = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-9)
        near = d < self.eps + c.contact_release
        dp = p - xs
        slip = np.where(hit[:, None], dp - (dp * n).sum(1, keepdims=True) * n, 0.0)  # tangential correction
        rn = np.where(near, np.maximum((r * n).sum(1) + w * (self.eps - d), 0.0), 0.0)
        rt = np.where(near[:, None], r - (r * n).sum(1, keepdims=True) * n + w[:, None] * slip, 0.0)
        tl = np.linalg.norm(rt, axis=1)
        rt *= np.minimum(1.0, mu * rn / np.maximum(tl, 1e-12))[:, None]
        r = rn[:, None] * n + rt
        budget = np.maximum(mu * rn - np.linalg.norm(rt, axis=1), 0.0) / w
        return r, budget

    def _edge_points(self, x, margin: float, also=None, reach: float = 0.0):
        """The cloth edges (both ends outside the body) one of whose points at t = 1/4, 1/2, 3/4
        (those the DSR's crossing test samples) comes closer than ``margin`` to the body: (edge
        rows into :meth:`edges`, t, SDF and unit normal at the deepest such point). A point can
        only reach if ``max(d_a - t|ab|, d_b - (1-t)|ab|) < margin`` (the SDF is 1-Lipschitz), so
        only those are queried. ``also``: (E,) bool, edges also returned while their deepest
        point is closer than ``reach``."""
        e = self.edges()
        dv = self.grid.query(x, with_grad=False)
        rows = np.flatnonzero((dv[e[:, 0]] >= 0) & (dv[e[:, 1]] >= 0))
        a, b = x[e[rows, 0]], x[e[rows, 1]]
        da, db = dv[e[rows, 0]], dv[e[rows, 1]]
        ln = np.linalg.norm(b - a, axis=1)
        best = np.full(len(rows), np.inf)
        tt, nrm = np.zeros(len(rows)), np.zeros((len(rows), 3))
        keep = np.zeros(len(rows), bool) if also is None else also[rows]
        for t in (0.25, 0.5, 0.75):
            near = np.flatnonzero((np.maximum(da - t * ln, db - (1 - t) * ln) < margin) | keep)
            if not len(near):
                continue
            d, n = self.grid.query(a[near] + t * (b[near] - a[near]))
            deeper = d < best[near]
            k = near[deeper]
            best[k], tt[k], nrm[k] = d[deeper], t, n[deeper]
        hit = (best < margin) | keep & (best < reach)
        n = nrm[hit] / np.maximum(np.linalg.norm(nrm[hit], axis=1, keepdims=True), 1e-9)
        return rows[hit], tt[hit], best[hit], n

    def edge_contact(self, x, x_start=None, mu: float = 0.0, fe=None):
        """Edge-body contact: an edge with both ends outside the body whose quarter or mid point
        comes closer than ``edge_contact`` to it (a cloth edge spanning a limb thinner than the
        mesh, or cutting a corner of the body; vertex contacts never see these) is moved out
        rigidly along the normal at its deepest point by the penetration there; a vertex of
        several such edges takes their mean (:meth:`_edge_points`). With ``x_start`` (the step's
        start) and friction ``mu``, the edge's mean tangential motion since then is cancelled up
        to ``mu`` times that penetration plus the displacement per step of its accumulated
        normal force ``fe`` (:meth:`edge_contact_forces`), as for a vertex (:meth:`_collide`):
        frictionless edges let the cloth they hold creep round a limb."""
        m = self.cfg.edge_contact
        rows, _, d, n = self._edge_points(x, m)
        if not len(rows):
            return x
        e = self.edges()[rows]
        pen = m - d
        push = pen[:, None] * n
        if x_start is not None and mu > 0:
            mv = 0.5 * ((x[e[:, 0]] - x_start[e[:, 0]]) + (x[e[:, 1]] - x_start[e[:, 1]]))
            tang = mv - (mv * n).sum(1, keepdims=True) * n
            tl = np.linalg.norm(tang, axis=1, keepdims=True)
            cone = pen if fe is None else pen + fe[rows] * self.h**2 / (0.5 * (self.mass[e[:, 0]] + self.mass[e[:, 1]]))
            push = push - np.minimum(1.0, mu * cone[:, None] / np.maximum(tl, 1e-12)) * tang
        dx = np.zeros_like(x)
        np.add.at(dx, e[:, 0], push)
        np.add.at(dx, e[:, 1], push)
        cnt = np.bincount(e.reshape(-1), minlength=len(x))[:, None]
        return x + dx / np.maximum(cnt, 1)

    def edge_contact_forces(self, fe, xs):
        """Accumulated edge contact forces, the edge counterpart of :meth:`_contact_forces`: a
        post-projection alone (:meth:`edge_contact`) is undone by the next global solve, which
        still pulls the edge into the limb, so the edge jitters and the cloth never comes to
        rest. Each iteration the normal force of an edge grows by ``m / h^2 (edge_contact - d)``
        at its deepest point of the solve's result ``xs`` (m: its ends' mean mass, shared among
        the edges an end belongs to, so the step cannot overshoot; shrinks once the point is
        outside), and enters the next global solves as the forces ``(1 - t) f n``
        and ``t f n`` on its ends, so the solve itself places the edge outside and the
        projection comes to nothing at rest. ``fe``: (E,) normal force per edge of :meth:`edges`
        (no friction). Returns ``fe`` and the (V, 3) vertex forces."""
        m = self.cfg.edge_contact
        e = self.edges()
        rows, t, d, n = self._edge_points(xs, m, also=fe > 0, reach=m + self.cfg.contact_release)
        ends = e[rows]
        share = np.bincount(ends.reshape(-1), minlength=len(xs))  # a vertex may end several such edges
        w = 0.5 * (self.mass[ends[:, 0]] + self.mass[ends[:, 1]]) / self.h**2 / np.maximum(share[ends].max(1), 1)
        out = np.zeros_like(fe)
        out[rows] = np.maximum(fe[rows] + w * (m - d), 0.0)
        f = out[rows][:, None] * n
        r = np.zeros_like(xs)
        np.add.at(r, e[rows, 0], (1 - t)[:, None] * f)
        np.add.at(r, e[rows, 1], t[:, None] * f)
        return out, r

    def edges(self) -> np.ndarray:
        """(E, 2) unique mesh edges of the simulated (welded) vertices."""
        if getattr(self, "_edges", None) is None:
            self._edges = mesh_edges(self.F)
        return self._edges

    def _ring2(self):
        """Sparse (V, V) pattern of vertex pairs at most 2 edges apart (mesh edges and seam rows)."""
        if getattr(self, "_r2", None) is None:
            V = self.n
            e = self.edges()
            if len(self.seams):
                i, j, k = self.seams.T
                e = np.concatenate([e, np.stack([i, j], 1), np.stack([i, k], 1)])
            A = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(V, V)).tocsr()
            A = (A + A.T + sp.identity(V, format="csr")).astype(bool).astype(np.int8)
            self._r2 = (A @ A).astype(bool).tocsr()
        return self._r2

    def self_repel(self, x, x_start=None):
        """Cloth-cloth contact: vertex pairs closer than ``self_distance`` that are not mesh
        neighbours (> 2 rings apart) are pushed apart symmetrically to that distance. With
        ``x_start`` (the step's start) and ``self_sided``, along their separation ``u`` there:
        the half-space ``(x_j - x_i) . u >= r``, so a pair that passed through each other during
        the step is put back on its own sides."""
        from ..core.spatial import kdtree

        r = self.cfg.self_distance
        pairs = kdtree(x).query_pairs(r, output_type="ndarray")
        sided = self.cfg.self_sided and x_start is not None
        if sided:  # and the pairs that were that close at the step's start (they may have crossed since)
            if getattr(self, "_start_key", None) is not x_start:
                self._start_key, self._start_pairs = x_start, kdtree(x_start).query_pairs(r, output_type="ndarray")
            if len(self._start_pairs):
                V = np.int64(len(x))
                key = np.union1d(pairs[:, 0] * V + pairs[:, 1], self._start_pairs[:, 0] * V + self._start_pairs[:, 1])
                pairs = np.stack([key // V, key % V], 1)
        if len(pairs) == 0:
            return x
        near = np.asarray(self._ring2()[pairs[:, 0], pairs[:, 1]]).ravel()
        pairs = pairs[~near]
        if len(pairs) == 0:
            return x
        d = x[pairs[:, 1]] - x[pairs[:, 0]]
        if sided:
            u = x_start[pairs[:, 1]] - x_start[pairs[:, 0]]
            lu = np.linalg.norm(u, axis=1, keepdims=True)
            u = np.where(lu > 1e-6, u / np.maximum(lu, 1e-12), d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-9))
            ln = (d * u).sum(1, keepdims=True)
            act = ln[:, 0] < r
            pairs, u, ln = pairs[act], u[act], ln[act]
            push = 0.5 * (r - ln) * u
        else:
            ln = np.linalg.norm(d, axis=1, keepdims=True)
            push = 0.5 * (r - ln) * d / np.maximum(ln, 1e-9)
        dx = np.zeros_like(x)
        np.add.at(dx, pairs[:, 0], -push)
        np.add.at(dx, pairs[:, 1], push)
        cnt = np.bincount(pairs.reshape(-1), minlength=len(x))[:, None]
        return x + dx / np.maximum(cnt, 1)

    def shallow_seam_vertices(self, x) -> np.ndarray:
        """Vertices of the seam rows blocked by a shallow ridge of the body: the midpoint of the
        row's gap is closer than ``thickness`` to the body but at most ``seam_pass_depth``
        inside it (the two sides of a shoulder seam on either side of the shoulder, where a
        straight pull presses both into the body instead of over it). While the seams close
        these vertices pass through the body; the closed seam is pushed out when closing ends,
        along the SDF gradient at a shallow point, i.e. over the ridge."""
        if not len(self.seams) or self.cfg.seam_pass_depth <= 0:
            return np.zeros(0, np.int64)
        i, j, k = self.seams.T
        t = self.seam_t
        m = 0.5 * (x[i] + (1 - t)[:, None] * x[j] + t[:, None] * x[k])
        dm = self.grid.query(m, with_grad=False)
        rows = (dm < self.cfg.thickness) & (dm > -self.cfg.seam_pass_depth)
        return np.unique(np.concatenate([i[rows], j[rows & (t < 1)], k[rows & (t > 0)]]))

    def push_out(self, x, rows=None):
        """Move vertices that start inside the body (or closer than eps) out along the normal
        (``rows``: which simulated vertices ``x`` holds, default all)."""
        for _ in range(3 * self.substeps):  # up to 3 max_step in all
            x, _ = self._collide(x, x, rows=rows)
        return x

    def welded_with(self, xg: np.ndarray, dist: float) -> "ClothSolver":
        """A solver with every stitched vertex pair (t in {0, 1}) closer than ``dist`` at the
        garment positions ``xg`` merged (on top of this solver's welds); ``self`` if none is new."""
        inv = weld_groups(self.gm, xg, dist, self.inv)
        if inv.max() + 1 == self.n:
            return self
        return ClothSolver(self.gm, self.grid, self.cfg, weld=inv)

    def run(self, x0=None, progress=False, callback=None) -> DrapeResult:
        """Simulate to static (or ``max_frames``); ``callback(frame, x)`` sees every frame
        (garment vertices). With ``weld_distance > 0`` stitched pairs within that distance are
        welded into one vertex at the start and again when the seams have closed (with
        ``weld_all``, then every stitched pair)."""
        from tqdm.auto import tqdm

        c, gm = self.cfg, self.gm
        t0 = time.time()
        xg = np.array(gm.x0 if x0 is None else x0, dtype=np.float64)
        if not np.isfinite(xg).all():
            return DrapeResult(xg, 0, False, True, 0.0, float("nan"), 1.0, [], np.zeros(len(xg), bool))
        S = self
        if c.weld_distance > 0:
            S = S.welded_with(xg, c.weld_distance)
        x = S.pool(xg)
        # vertices starting deep inside the body (a sleeve cap wrapped into the shoulder) ignore
        # it while the seams close and are pushed out when they have: along the SDF normal from
        # deep inside, neighbours would go out on opposite sides of a limb
        deep = np.where(S.grid.query(x, with_grad=False) < -c.free_depth)[0] if c.free_depth > 0 else np.zeros(0, np.int64)
        out = np.setdiff1d(np.arange(len(x)), deep)
        x[out] = S.push_out(x[out], out)
        v = np.zeros_like(x)
        gap0 = S.A @ x
        close = max(1, c.min_close_frames, int(np.ceil(np.linalg.norm(gap0, axis=1).max(initial=0) / c.close_speed)))
        y_att = x[:, 1].copy()
        h, k = S.h, S.substeps
        keep_v = (1.0 - c.damping) ** (1.0 / k)  # per step, so a frame removes ``damping``
        mh = (S.mass / h**2)[:, None]
        hist, static_run, static = [], 0, False
        gap_closed = float("nan")
        frames = 0
        hit = np.zeros(len(x), bool)
        r = np.zeros_like(x)  # accumulated contact forces (contact_forces)
        fe = r_edge = None  # and those of edges (edge_contact), once the seams have closed
        budget = np.zeros(len(x))
        bar = tqdm(total=c.max_frames, disable=not progress, desc="drape", leave=False)
        for frame in range(c.max_frames):
            frames = frame + 1
            if frame == close:
                gap_closed = float(np.linalg.norm(self.A @ S.unpool(x), axis=1).max(initial=0.0))
            reweld = c.reweld_every > 0 and frame > close and (frame - close) % c.reweld_every == 0
            if c.weld_distance > 0 and (frame == close or reweld):  # weld the stitched pairs within reach
                W = S.welded_with(S.unpool(x), np.inf if c.weld_all and frame == close else c.weld_distance)
                if W is not S:
                    x, v, y_att, budget = (W.pool(S.unpool(a)) for a in (x, v, y_att, budget))
                    r = W.pool(S.unpool(r / S._count[:, None])) * W._count[:, None]  # a merged vertex carries both forces
                    S = W
                    fe = r_edge = None  # the edges changed: built up again
                    gap0 = np.zeros((S.A.shape[0], 3))
                    mh = (S.mass / h**2)[:, None]
            g = c.gravity * float(np.clip((frame - close) / 10.0 + 1.0, 0.0, 1.0))
            closing = frame < close
            solve, mu = S.solve, (0.0 if closing else c.friction)
            forces = c.contact_forces and not closing
            x_frame = x
            for sub in range(k):
                y = x + h * v
                y[:, 1] -= h**2 * g
                if sub == 0 and frame == close and (c.seam_pass_depth > 0 or len(deep)):
                    x = S.push_out(x)  # seams closed through a shoulder (or from inside it): back out, over it
                    x_frame = x
                # seam gaps shrink linearly to zero; no gravity and no friction while closing
                target = gap0 * max(0.0, 1.0 - (frame * k + sub + 1) / (close * k))
                rhs_fixed = mh * y + c.seam * (S.A.T @ target)
                d_start = S.grid.query(x, with_grad=False)
                free = np.union1d(S.shallow_seam_vertices(x), deep) if closing else np.zeros(0, np.int64)
                xn = y.copy()
                for _ in range(c.iterations):
                    att = xn.copy()
                    att[:, 1] = y_att
                    rhs = rhs_fixed + S._rhs_stretch(xn) + S._rhs_bend(xn) + S.att[:, None] * att
                    xn = solve(rhs) if not forces else solve(rhs + r) if r_edge is None else solve(rhs + r + r_edge)
                    if c.max_stretch > 0:
                        xn = S.limit_strain(xn)
                    if c.self_distance > 0:
                        xn = S.self_repel(xn, x)
                    keep = xn[free]
                    xs = xn
                    xn, hit = S._collide(xn, x, d_start, mu, load=budget if forces else None)
                    if forces:
                        hit[free] = False
                        r, budget = S._contact_forces(r, xs, xn, hit, mu)
                        r[free], budget[free] = 0.0, 0.0
                    if c.edge_contact >= 0 and not closing:
                        if forces:
                            fe, r_edge = S.edge_contact_forces(np.zeros(len(S.edges())) if fe is None else fe, xs)
                        xn = S.edge_contact(xn, x, mu, fe if forces else None)
                    xn[free] = keep  # blocked by a shoulder: they pass through it
                if not np.isfinite(xn).all() or np.abs(xn).max() > 1e4:
                    bar.close()
                    return DrapeResult(S.unpool(x), frames, False, True, time.time() - t0, float("nan"), 1.0, hist,
                                       S.unpool(hit))
                v = (xn - x) / h * keep_v
                x = xn
            move = np.linalg.norm(x - x_frame, axis=1)
            frac = float((move > c.static_move * c.dt * 30.0).mean())
            hist.append(frac)
            bar.update(1)
            if callback is not None:
                callback(frame, S.unpool(x))
            if g == c.gravity and not closing:
                static_run = static_run + 1 if frac < c.static_fraction else 0
                if static_run >= c.static_frames:
                    static = True
                    break
        bar.close()
        xg = S.unpool(x)
        gap = np.linalg.norm(self.A @ xg, axis=1).max(initial=0.0)
        return DrapeResult(xg, frames, static, False, time.time() - t0, float(gap), hist[-1] if hist else 0.0, hist,
                           S.unpool(hit), gap_closed)


def weld_groups(gm, x: np.ndarray, dist: float, inv: np.ndarray | None = None) -> np.ndarray:
    """(V,) compact group index of every garment vertex: stitched vertex pairs (seam rows with
    t in {0, 1}) closer than ``dist`` at positions ``x`` are merged, on top of the groups
    ``inv``. Pairs whose merge would collapse a triangle (two corners in one group) are skipped."""
    from collections import defaultdict

    V = gm.n_vertices
    parent = np.arange(V)
    if inv is not None:  # union-find over group representatives (each group's smallest vertex)
        first = np.full(int(np.max(inv)) + 1, V)
        np.minimum.at(first, inv, np.arange(V))
        parent = first[inv]

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    faces_of = defaultdict(set)  # faces touching each group, to forbid collapses
    for fi, f in enumerate(gm.faces):
        for a in f:
            faces_of[find(a)].add(fi)
    for (i, j, k), t in zip(gm.seams, gm.seam_t):
        if min(t, 1 - t) > 1e-6:
            continue
        o = j if t < 0.5 else k
        if np.linalg.norm(x[i] - x[o]) >= dist:
            continue
        ra, rb = find(i), find(o)
        if ra == rb or faces_of[ra] & faces_of[rb]:
            continue  # already one vertex, or they share a triangle
        lo, hi = min(ra, rb), max(ra, rb)
        parent[hi] = lo
        faces_of[lo] = faces_of[lo] | faces_of.pop(hi, set())
    roots = np.array([find(a) for a in range(V)])
    return np.unique(roots, return_inverse=True)[1]


def has_pants(panel_names) -> bool:
    """GarmentCode names pants panels ``pant_*`` (``pant_f_l``, ``pant_r_cuff_b``, ...)."""
    return any(str(n).lower().startswith("pant") for n in panel_names)


def drape_body(panel_names, body=None, cfg: DrapeConfig | None = None):
    """The body a garment is draped on: ``body`` (default mean_all), or, for a garment with
    pants and ``cfg.pants_apart``, that parametric body with its legs apart
    (:meth:`sewnb.sim.body.Body.apart`). GarmentCodeData does the same: its sampler drapes every
    design with pants on ``mean_all_apart`` (thighs a few cm apart), since between straight
    legs the crotch seam is pulled up into the slit between the thighs, narrower than the
    cloth's collision offset, where no position is outside the body. Mesh bodies are used as
    given (they cannot be re-posed)."""
    from .body import Body, load_body

    cfg = cfg or DrapeConfig()
    body = load_body() if body is None else body
    if cfg.pants_apart and isinstance(body, Body) and not body.leg_spread and has_pants(panel_names):
        return body.apart()
    return body


def place_and_drape(gm, body, grid, cfg: DrapeConfig | None = None, progress=False):
    """Pre-wrap ``gm`` around ``body`` (if ``cfg.prewrap``, :func:`sewnb.sim.placement.prewrap`) and
    drape it against ``grid``; returns (the wrapped GarmentMesh, DrapeResult)."""
    cfg = cfg or DrapeConfig()
    if cfg.prewrap:
        gm = prewrap(gm, body, grid, WrapConfig(armhole_bend=cfg.armhole_bend, max_lift=cfg.max_lift))
    return gm, ClothSolver(gm, grid, cfg).run(progress=progress)


def drape(gm, body=None, cfg: DrapeConfig | None = None, progress=False) -> DrapeResult:
    """Drape a :class:`GarmentMesh` on ``body`` (default: the mean_all parametric body; the
    legs-apart pose for pants, :func:`drape_body`)."""
    cfg = cfg or DrapeConfig()
    body = drape_body(gm.panel_names, body, cfg)
    return place_and_drape(gm, body, body.grid(1.0), cfg, progress)[1]


def drape_pattern(pattern, body=None, cfg: DrapeConfig | None = None, progress=False):
    """Triangulate ``pattern`` at ``cfg.resolution``, pre-wrap it around the body (if
    ``cfg.prewrap``) and drape it; returns (GarmentMesh with the wrapped ``x0``, DrapeResult)."""
    from .panel_mesh import garment_mesh

    cfg = cfg or DrapeConfig()
    gm = garment_mesh(pattern, cfg.resolution)
    body = drape_body(gm.panel_names, body, cfg)
    return place_and_drape(gm, body, body.grid(1.0), cfg, progress)


# --------------------------------------------------------------------------- differentiable energy
class EnergyModel:
    """Torch energy of the drape (the same terms as the solver; collision as a penalty)."""

    def __init__(self, gm, sdf_grid, cfg: DrapeConfig | None = None, anchors=None, anchor_pos=None,
                 attach_y=None, dtype=torch.float64):
        self.cfg = cfg or DrapeConfig()
        self.grid = sdf_grid.closed(self.cfg.body_closing)
        self.dtype = dtype
        self.faces = torch.as_tensor(gm.faces, dtype=torch.long)
        self.seams = torch.as_tensor(gm.seams, dtype=torch.long)
        self.seam_t = torch.as_tensor(gm.seam_t, dtype=dtype)
        self.attach = torch.as_tensor(gm.attach, dtype=torch.bool)
        self.attach_y = None if attach_y is None else torch.as_tensor(attach_y, dtype=dtype)
        self.anchors = None if anchors is None else torch.as_tensor(anchors, dtype=torch.bool)
        self.anchor_pos = None if anchor_pos is None else torch.as_tensor(anchor_pos, dtype=dtype)
        self.n = gm.n_vertices
        self.eps = torch.as_tensor(contact_offsets(gm, self.cfg), dtype=dtype)

    def __call__(self, x: torch.Tensor, rest2d: torch.Tensor) -> torch.Tensor:
        c = self.cfg
        B, area, cot = rest_terms(rest2d, self.faces)
        Fd = torch.einsum("tvk,tvi->tki", x[self.faces], B)
        C = Fd.transpose(1, 2) @ Fd
        if c.compression >= 1.0:  # ||F - R||^2 = tr(C) - 2 tr(sqrt C) + 2, tr(sqrt C) = s
            sd = (C[:, 0, 0] * C[:, 1, 1] - C[:, 0, 1] ** 2).clamp_min(1e-20).sqrt()
            s = (C[:, 0, 0] + C[:, 1, 1] + 2 * sd).sqrt()
            e_s = c.stretch * (area * (C[:, 0, 0] + C[:, 1, 1] - 2 * s + 2)).sum()
        else:  # ||F - strain_target(F)||^2: only stretches above 1 or below `compression` cost
            s1, s2, _ = _principal_stretches(C)
            excess = [torch.relu(v - 1.0) ** 2 + torch.relu(c.compression - v) ** 2 for v in (s1, s2)]
            e_s = c.stretch * (area * (excess[0] + excess[1])).sum()
        Av = vertex_areas(area, self.faces, self.n)
        Lx = laplacian_apply(x, self.faces, cot)
        Ln = ((Lx**2).sum(-1) + 1e-18).sqrt()
        ell = ((laplacian_apply(rest2d, self.faces, cot) ** 2).sum(-1) + 1e-18).sqrt()  # |L X|, 0 inside
        e_b = c.bend * ((Ln - ell) ** 2 / Av.clamp_min(1e-9)).sum()  # |Lx - |LX| Lx/|Lx||^2
        i, j, k = self.seams.T
        t = self.seam_t[:, None]
        e_seam = c.seam * ((x[i] - (1 - t) * x[j] - t * x[k]) ** 2).sum()
        mass = c.density * Av
        e_g = c.gravity * (mass * x[:, 1]).sum()
        d = self.grid.query_torch(x)
        e_c = c.collision_penalty * (torch.relu(self.eps - d) ** 3).sum()
        e = e_s + e_b + e_seam + e_g + e_c
        if self.attach_y is not None and self.attach.any():
            e = e + 0.5 * c.attach * ((x[self.attach, 1] - self.attach_y[self.attach]) ** 2).sum()
        if self.anchors is not None and self.anchors.any():
            e = e + 0.5 * c.attach * ((x[self.anchors] - self.anchor_pos[self.anchors]) ** 2).sum()
        return e


def minimize(model: EnergyModel, x0: torch.Tensor, rest2d: torch.Tensor, max_iter: int = 100, tol: float = 1e-7,
             cg_iters: int = 100):
    """Newton-CG with backtracking (Armijo) on the energy from ``x0``; stops when the largest
    force component is below ``tol``. Returns x* (no graph)."""
    x = x0.detach().clone().to(model.dtype)
    X = rest2d.detach().to(model.dtype)
    for _ in range(max_iter):
        xr = x.clone().requires_grad_(True)
        e = model(xr, X)
        (g,) = torch.autograd.grad(e, xr, create_graph=True)
        if not torch.isfinite(g).all():
            raise DrapeDiverged("non-finite forces in the energy minimisation")
        if g.abs().max() < tol:
            break
        hvp = lambda v: torch.autograd.grad(g, xr, v, retain_graph=True)[0]  # noqa: E731
        p = conjugate_gradient(hvp, -g.detach(), iters=cg_iters, tol=1e-8)
        gp = float((p * g.detach()).sum())
        if not gp < 0:
            p, gp = -g.detach(), -float((g * g).sum())
        e0, step = float(e.detach()), 1.0
        with torch.no_grad():
            while step > 1e-10:
                xn = x + step * p
                if float(model(xn, X)) <= e0 + 1e-4 * step * gp:
                    break
                step *= 0.5
        x = xn.detach()
    if not torch.isfinite(x).all():
        raise DrapeDiverged("energy minimisation produced non-finite positions")
    return x


def conjugate_gradient(hvp, b, iters: int = 500, tol: float = 1e-10, reg: float = 0.0):
    """CG for ``(H + reg I) x = b``; truncated at negative curvature (Steihaug)."""
    x = torch.zeros_like(b)
    r = b.clone()
    p = r.clone()
    rr = (r * r).sum()
    b2 = rr.clamp_min(1e-300)
    for _ in range(iters):
        Ap = hvp(p) + reg * p
        pAp = (p * Ap).sum()
        if pAp <= 0:
            return x if x.abs().max() > 0 else b.clone()
        alpha = rr / pAp
        x = x + alpha * p
        r = r - alpha * Ap
        rr_new = (r * r).sum()
        if rr_new / b2 < tol**2:
            break
        p = r + (rr_new / rr) * p
        rr = rr_new
    return x


class _Equilibrium(torch.autograd.Function):
    @staticmethod
    def forward(ctx, rest2d, x_star, model, reg):
        ctx.model, ctx.reg = model, reg
        ctx.save_for_backward(rest2d.detach(), x_star.detach())
        return x_star.detach().clone()

    @staticmethod
    def backward(ctx, g):
        rest2d, x_star = ctx.saved_tensors
        with torch.enable_grad():
            x = x_star.clone().requires_grad_(True)
            X = rest2d.clone().requires_grad_(True)
            (gx,) = torch.autograd.grad(ctx.model(x, X), x, create_graph=True)
            hvp = lambda v: torch.autograd.grad(gx, x, v, retain_graph=True)[0]  # noqa: E731
            w = conjugate_gradient(hvp, g.to(x.dtype), iters=300, reg=ctx.reg)
            (gX,) = torch.autograd.grad(gx, X, w)
        gX = -gX
        if not torch.isfinite(gX).all():
            raise DrapeDiverged("non-finite implicit gradient (singular Hessian at the equilibrium?)")
        return gX.to(rest2d.dtype), None, None, None


def equilibrium(model: EnergyModel, rest2d: torch.Tensor, x_init, max_iter: int = 100, tol: float = 1e-7,
                reg: float = 0.0) -> torch.Tensor:
    """x*(rest2d) = argmin_x E(x; rest2d) from ``x_init``, differentiable in ``rest2d`` by
    implicit differentiation at the equilibrium (``reg`` adds a Tikhonov term to the Hessian)."""
    x_star = minimize(model, torch.as_tensor(x_init, dtype=model.dtype), rest2d, max_iter, tol)
    return _Equilibrium.apply(rest2d, x_star, model, reg)


def energy_model_for(result: DrapeResult, gm, sdf_grid, cfg: DrapeConfig | None = None) -> EnergyModel:
    """The energy whose minimiser the drape ``result`` approximates: attachments at their
    starting heights, contact vertices anchored where they came to rest (lagged friction)."""
    return EnergyModel(gm, sdf_grid, cfg, anchors=result.anchors, anchor_pos=result.x, attach_y=gm.x0[:, 1])

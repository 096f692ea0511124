"""Where a garment's panels sit relative to the body: body sections, panel frames and parts, contact offsets.

* :class:`BodySections`: horizontal cross-sections of the body's SDF grid by height: the torso's
  centre, equivalent radius, half-width and half-depth, the leg axes and the crotch height;
  :func:`arm_chain` and :func:`arm_radii`: the arm axis and radii of the parametric body
  (``FIT_MEAN_ALL`` for a mesh body);
* :func:`panel_frame`: a placed panel's in-plane axes and normal; :func:`panel_parts`: the body
  part each panel dresses: ``arm_l``/``arm_r`` (sleeves and cuffs: GarmentCode names, or a panel
  rotated in its plane beside the torso), ``pants`` (legs below the crotch, torso above), ``flat``
  (hoods and anything above the neck: left as placed) or ``torso`` (everything else: bodices,
  skirts, waistbands, collars);
* :class:`WrapConfig`: the settings of the pre-wrap around the body (:mod:`sewnb.sim.prewrap`),
  which uses all of the above;
* :func:`contact_offsets`: the drape's collision offset of every vertex, thinner on sleeves.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import scipy.sparse as sp

PARTS = ("torso", "arm_l", "arm_r", "pants", "flat")


@dataclasses.dataclass
class WrapConfig:
    """Settings of :func:`sewnb.sim.prewrap.prewrap` (``neck_y`` also of :func:`panel_parts`)."""

    margin: float = 2.0        # cm outside the body's equivalent cross-section radius
    bin: float = 2.0           # cm, height bins of the girth W(s)
    neck_y: float = 146.0      # cm: panels centred above this stay flat (hoods)
    chest_y: float = 115.0     # cm: above this the torso wrap radius does not shrink upwards
    lift: bool = True          # lift the garment so that bodice shoulder seams lie above the body
    max_lift: float = 10.0     # cm, the most it is lifted
    shoulders: bool = True     # fold bodice tops over the shoulders (prewrap.bend_shoulders)
    ellipse: bool = True       # torso panels go around an ellipse fitted to the body's section (else a circle)
    blend: float = 6.0         # cm: pants blend from the leg wrap to the torso wrap over +-blend around the crotch
    centre_sleeves: bool = True  # centre each sleeve panel's width on the arm axis before wrapping
    #                              (prewrap._centre_across)
    armhole_fit: bool = True   # slide and turn each wrapped sleeve along/about its arm onto the bodice's armhole
    #                            (prewrap.fit_along_axis)
    armhole_bend: float = 24.0  # cm (> 0): bend each wrapped sleeve's armhole onto the bodice's, the displacement
    #                             fading to none this far along the arm (prewrap._bend_onto_partners); 0: off.
    #                             On 12 GCD garments whose sleeves started through the bodice, sleeve-bodice
    #                             crossings at the start 1,491 / 1,338 / 618 / 206 / 52 at 0 / 8 / 16 / 24 / 36 cm,
    #                             the 99th-percentile sleeve edge stretch 1.3-8x before, up to 5.5x at 36
    #                             (a scan over these lengths); DSR in DrapeConfig.armhole_bend
    fill_tight: float = 0.0    # (> 1) where a group's girth is shorter than the wrap's perimeter (a cuff smaller
    #                            than the arm), stretch it round the whole perimeter instead of leaving its seams
    #                            open across the limb, by at most this factor (arms only; 0: off)


# --------------------------------------------------------------------------- body sections
class BodySections:
    """Horizontal cross-sections of an SDF grid: torso centre/radius and leg centres by height."""

    def __init__(self, grid, torso_half_width: float = 22.0):
        v = grid.values < 0
        o, h = grid.origin, grid.spacing
        nx, ny, nz = v.shape
        xs = o[0] + h * np.arange(nx)
        zs = o[2] + h * np.arange(nz)
        self.y = o[1] + h * np.arange(ny)
        X, Z = np.meshgrid(xs, zs, indexing="ij")
        tor = np.abs(X) < torso_half_width
        self.zc = np.full(ny, np.nan)
        self.r = np.zeros(ny)
        self.hw = np.zeros(ny)  # half-width (x) and half-depth (z) of the torso section
        self.hd = np.zeros(ny)
        self.leg_x = np.full(ny, np.nan)
        self.leg_z = np.full(ny, np.nan)
        self.leg_r = np.zeros(ny)
        centre = np.zeros(ny, bool)
        for j in range(ny):
            m = v[:, j, :] & tor
            if m.any():
                self.zc[j] = Z[m].mean()
                self.r[j] = np.sqrt(m.sum() * h * h / np.pi)
                self.hw[j] = np.abs(X[m]).max() + 0.5 * h
                self.hd[j] = 0.5 * (Z[m].max() - Z[m].min()) + 0.5 * h
            c = v[np.abs(xs) < 1.5 * h, j, :]
            centre[j] = c.any()
            ml = v[:, j, :] & (X > 0) & tor
            if ml.any():
                self.leg_x[j], self.leg_z[j] = X[ml].mean(), Z[ml].mean()
                self.leg_r[j] = np.sqrt(ml.sum() * h * h / np.pi)
        ok = np.isfinite(self.zc)
        self.zc = np.interp(self.y, self.y[ok], self.zc[ok]) if ok.any() else np.zeros(ny)
        # crotch: the lowest height from which the body is solid at x = 0 up to the hips
        solid = np.where(centre & (self.y > 40) & (self.y < 110))[0]
        self.crotch = float(self.y[solid.min()]) if len(solid) else 75.0
        okl = np.isfinite(self.leg_x)
        self.leg_x = np.interp(self.y, self.y[okl], self.leg_x[okl]) if okl.any() else np.full(ny, 10.0)
        self.leg_z = np.interp(self.y, self.y[okl], self.leg_z[okl]) if okl.any() else np.zeros(ny)

    def at(self, name, s):
        return np.interp(s, self.y, getattr(self, name))


def arm_chain(body=None) -> np.ndarray:
    """(4, 3) left-arm joints (shoulder, elbow, wrist, hand) of ``body`` (mean_all if unknown)."""
    from .body import FIT_MEAN_ALL

    prims = getattr(body, "_prims", None)
    if prims is not None:
        return prims["arm"].detach().numpy().astype(float)
    return np.asarray(FIT_MEAN_ALL["arm"], float)


def arm_radii(body=None) -> np.ndarray:
    from .body import FIT_MEAN_ALL

    prims = getattr(body, "_prims", None)
    if prims is not None:
        return prims["arm_r"].detach().numpy().astype(float)
    return np.asarray(FIT_MEAN_ALL["arm_r"], float)


# --------------------------------------------------------------------------- panel frames
def panel_frame(gm, i):
    """(vertex indices, 3x2 in-plane axes M with x0 ~ rest2d @ M.T + t, unit normal)."""
    idx = np.where(gm.panel_of_vertex == i)[0]
    X2, X3 = gm.rest2d[idx], gm.x0[idx]
    A = np.c_[X2 - X2.mean(0)]
    M, *_ = np.linalg.lstsq(A, X3 - X3.mean(0), rcond=None)  # (2, 3)
    n = np.cross(M[0], M[1])
    n /= max(np.linalg.norm(n), 1e-12)
    return idx, M.T, n


def is_sleeve_name(name: str) -> bool:
    """GarmentCode's sleeve and cuff panels by name (pants cuffs excluded)."""
    nm = name.lower()
    return ("sleeve" in nm or "cuff" in nm) and "pant" not in nm


def panel_parts(gm, cfg: WrapConfig | None = None) -> list[str]:
    """Body part of every panel of ``gm`` (see the module docstring)."""
    cfg = cfg or WrapConfig()
    parts = []
    for i, name in enumerate(gm.panel_names):
        nm = name.lower()
        idx, M, n = panel_frame(gm, i)
        c = gm.x0[idx].mean(0)
        rot = np.degrees(np.arctan2(M[1, 0], M[0, 0]))  # in-plane rotation of the panel's x axis
        if "hood" in nm or c[1] > cfg.neck_y:
            parts.append("flat")
        elif is_sleeve_name(name) and c[1] > 85:
            parts.append("arm_l" if c[0] > 0 else "arm_r")
        elif abs(abs(rot) - 0) > 10 and abs(abs(rot) - 180) > 10 and abs(c[0]) > 12 and c[1] > 95:
            parts.append("arm_l" if c[0] > 0 else "arm_r")
        elif "pant" in nm or "leg" in nm:
            parts.append("pants")
        else:
            parts.append("torso")
    return parts


def contact_offsets(gm, cfg) -> np.ndarray:
    """(V,) collision offset eps of each garment vertex: ``sleeve_thickness`` on sleeves and
    cuffs (GarmentCode names, pants cuffs excluded), rising by ``offset_ramp`` cm per cm of cloth
    (mesh edges at their rest length, seam rows at zero) away from them, up to ``thickness``.
    A 1.5 cm offset keeps the chords of stretched 2 cm edges outside the torso, but on a limb it
    makes the girth to reach 2 pi eps = 9.4 cm longer than the arm's, more than a fitted sleeve's
    ease. The ramp gives both sides of an armhole seam the same offset: with a step there, the
    collision held the torso side 1 cm farther out than the sleeve side, an open seam."""
    from scipy.sparse.csgraph import dijkstra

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

"""The cloth solver: projective dynamics (Liu et al. 2013) of a garment mesh to static equilibrium
against a body SDF grid, with seams that close, welds, contact forces and friction.

The model, its energies and the phases of a drape are described in :mod:`sewnb.sim.drape`; the
elastic terms live in :mod:`sewnb.sim.elastic`, the welds in :mod:`sewnb.sim.weld`.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import torch

from ..core.errors import SewnbError
from .config import DrapeConfig
from .elastic import clamp_stretches, principal_stretches, rest_laplacian_norm, rest_terms, strain_target, vertex_areas
from .panel_mesh import mesh_edges
from .placement import contact_offsets
from .weld import weld_groups


class DrapeDiverged(SewnbError):
    """The simulation produced non-finite or exploding positions."""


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
    # cm: the largest seam gap when the closing phase ended (weld_all welds the vertex pairs among these rows)
    seam_gap_closed: float = float("nan")

    def summary(self) -> dict:
        d = {k: v for k, v in asdict(self).items() if k not in ("x", "history", "anchors")}
        return d


def _factorize(M):
    lu = spla.splu(M.tocsc(), permc_spec="MMD_ATA")
    return lambda rhs: lu.solve(np.ascontiguousarray(rhs))


def cotangent_laplacian(F: np.ndarray, cot: np.ndarray, V: int) -> sp.csr_matrix:
    """(V, V) cotangent Laplacian of the rest mesh (faces ``F`` over simulated vertices, per-corner
    cotangents ``cot`` of :func:`sewnb.sim.elastic.rest_terms`)."""
    Lr, Lc, Lv = [], [], []
    for k in range(3):
        i, j = F[:, (k + 1) % 3], F[:, (k + 2) % 3]
        w = 0.5 * cot[:, k]
        Lr += [i, j, i, j]
        Lc += [i, j, j, i]
        Lv += [w, w, -w, -w]
    return sp.coo_matrix((np.concatenate(Lv), (np.concatenate(Lr), np.concatenate(Lc))), shape=(V, V)).tocsr()


def seam_rows(gm, inv: np.ndarray, V: int):
    """The seam constraints over simulated vertices: rows ``(i, j, k)`` with weights ``t``
    (``x_i - (1 - t) x_j - t x_k``, the gap of a stitched vertex to its partner edge), without the
    rows whose vertices the weld merged, and the (S, V) matrix ``A`` that maps positions to gaps."""
    seams, t = gm.seams, gm.seam_t
    if len(seams):
        si = inv[seams]
        keep = ~((si[:, 0] == si[:, 1]) & (si[:, 0] == si[:, 2])
                 | (si[:, 0] == si[:, 1]) & (t < 1e-6) | (si[:, 0] == si[:, 2]) & (t > 1 - 1e-6))
        si, t = si[keep], t[keep]
    else:
        si = np.zeros((0, 3), np.int64)
    S = len(si)
    if S:
        i, j, k = si.T
        A = sp.coo_matrix((np.concatenate([np.ones(S), -(1 - t), -t]),
                           (np.tile(np.arange(S), 3), np.concatenate([i, j, k]))), shape=(S, V)).tocsr()
    else:
        A = sp.csr_matrix((0, V))
    return si, t, A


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
        L = cotangent_laplacian(F, cot, V)  # bending: k_b L^T diag(1/A) L
        Av = np.maximum(self.mass / c.density, 1e-6)
        K = K + c.bend * (L.T @ sp.diags(1 / Av) @ L)
        self.L, self._bend_w = L, c.bend / Av
        self._ell = rest_laplacian_norm(gm, self.inv)
        self.seams, self.seam_t, A = seam_rows(gm, self.inv, V)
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
        Fd = (xf[:, 0, :, None] * B[:, 0, None, :] + xf[:, 1, :, None] * B[:, 1, None, :]
              + xf[:, 2, :, None] * B[:, 2, None, :])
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
        s1, _, _ = principal_stretches(np.einsum("tki,tkj->tij", Fd, Fd))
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
        budget in cm per step, ``(mu r_n - |r_t|) h^2 / m`` (h: the step, ``dt / substeps``), for the next
        projection."""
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
            d_unit = d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-9)
            u = np.where(lu > 1e-6, u / np.maximum(lu, 1e-12), d_unit)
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

    def welded_with(self, xg: np.ndarray, dist: float) -> ClothSolver:
        """A solver with every stitched vertex pair (t in {0, 1}) closer than ``dist`` at the
        garment positions ``xg`` merged (on top of this solver's welds); ``self`` if none is new."""
        inv = weld_groups(self.gm, xg, dist, self.inv)
        if inv.max() + 1 == self.n:
            return self
        return ClothSolver(self.gm, self.grid, self.cfg, weld=inv)

    def local_global(self, y, x, y_att, rhs_fixed, d_start, mu, free, closing, forces, hit, r, budget, fe, r_edge):
        """The ``iterations`` local/global iterations of one implicit step from ``x`` towards the
        inertial target ``y``: local projections (stretch, bending), one prefactored global solve
        (with the accumulated contact forces ``r`` and edge forces ``r_edge`` once ``forces`` are on),
        strain limiting, cloth-cloth repulsion, the body collision with friction ``mu``, and edge
        contact. ``free`` vertices pass through the body (seams closing over a shoulder).
        Returns ``(x_new, hit, r, budget, fe, r_edge)``, the contact state carried to the next step."""
        c = self.cfg
        xn = y.copy()
        for _ in range(c.iterations):
            att = xn.copy()
            att[:, 1] = y_att
            rhs = rhs_fixed + self._rhs_stretch(xn) + self._rhs_bend(xn) + self.att[:, None] * att
            if forces:
                rhs = rhs + r if r_edge is None else rhs + r + r_edge
            xn = self.solve(rhs)
            if c.max_stretch > 0:
                xn = self.limit_strain(xn)
            if c.self_distance > 0:
                xn = self.self_repel(xn, x)
            keep = xn[free]
            xs = xn
            xn, hit = self._collide(xn, x, d_start, mu, load=budget if forces else None)
            if forces:
                hit[free] = False
                r, budget = self._contact_forces(r, xs, xn, hit, mu)
                r[free], budget[free] = 0.0, 0.0
            if c.edge_contact >= 0 and not closing:
                if forces:
                    fe, r_edge = self.edge_contact_forces(np.zeros(len(self.edges())) if fe is None else fe, xs)
                xn = self.edge_contact(xn, x, mu, fe if forces else None)
            xn[free] = keep  # blocked by a shoulder: they pass through it
        return xn, hit, r, budget, fe, r_edge

    def start(self, xg: np.ndarray):
        """The first state of a drape from garment positions ``xg``: the solver with the stitched
        pairs within ``weld_distance`` welded, the simulated positions pushed out of the body, and
        the vertices that start deep inside it (a sleeve cap wrapped into the shoulder). Those
        ignore the body while the seams close and are pushed out when they have: along the SDF
        normal from deep inside, neighbours would go out on opposite sides of a limb.
        Returns ``(solver, x, deep)``."""
        c = self.cfg
        S = self.welded_with(xg, c.weld_distance) if c.weld_distance > 0 else self
        x = S.pool(xg)
        deep = np.zeros(0, np.int64)
        if c.free_depth > 0:
            deep = np.where(S.grid.query(x, with_grad=False) < -c.free_depth)[0]
        out = np.setdiff1d(np.arange(len(x)), deep)
        x[out] = S.push_out(x[out], out)
        return S, x, deep

    # run() keeps the frame loop in one function: its phases (seams closing, welds, the gravity ramp,
    # the static test) change the solver and its contact state between frames, in this order; the
    # work of each implicit step is in local_global().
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
        S, x, deep = self.start(xg)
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
                    # a merged vertex carries both forces
                    r = W.pool(S.unpool(r / S._count[:, None])) * W._count[:, None]
                    S = W
                    fe = r_edge = None  # the edges changed: built up again
                    gap0 = np.zeros((S.A.shape[0], 3))
                    mh = (S.mass / h**2)[:, None]
            g = c.gravity * float(np.clip((frame - close) / 10.0 + 1.0, 0.0, 1.0))
            closing = frame < close
            mu = 0.0 if closing else c.friction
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
                xn, hit, r, budget, fe, r_edge = S.local_global(
                    y, x, y_att, rhs_fixed, d_start, mu, free, closing, forces, hit, r, budget, fe, r_edge)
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

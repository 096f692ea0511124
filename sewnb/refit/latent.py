"""The latent refit's representation: every panel's VAE latent and its frame, meshed afresh each step.

The parameters are, per panel, the latent ``z`` (the shape) and the frame's centre and log scale
(``[cx, cy, log s]``, cm: the panel's size and where it sits in its own 2D frame, which the latent
does not hold, docs/ARCHITECTURE.md §3). Growing a panel for a larger body is mostly a change of
scale, which a latent of a normalised shape cannot express; optimising the frame with it is sewnb's
choice for the paper's "latents".

**Start.** The source panels are encoded by the VAE's encoder and the latents polished so that
the zero level passes through the panel's outline, ``z* = argmin Σ_{x∈C} d_c(x, z)² + λ||z||``
(:func:`sewnb.implicit.differentiable.fit_latent_to_contour`, the paper's recovery).

**Mesh of a step.** Each panel's field is meshed by the implicit mesher
(:func:`sewnb.implicit.meshing.extract_meshes`) on a grid whose cell is about the drape's triangle
size (at least three cells across the panel's short side). The boundary loop vertices move with
the latent by Eq. 7 (:func:`sewnb.implicit.differentiable.differentiable_vertices`) and every
vertex with the frame, ``v_cm = s v + c``. The panel's edges are the loop between its corners,
tracked from step to step: each corner is the loop vertex nearest the corner of the previous
step (the source panel's corners at the start), so the edges keep their index and the stitches
of the source pattern stay valid. A refitted panel is written back as a GarmentCode panel with
one fitted edge (line, arc, quadratic or cubic) per edge of the loop.
"""
from __future__ import annotations

import numpy as np
import torch

from ..core.errors import MeshingError
from ..implicit.differentiable import differentiable_vertices, fit_latent_to_contour
from ..implicit.evaluate import encode_panels
from ..implicit.meshing import extract_meshes
from ..pattern import Edge, Panel, Pattern
from ..sim.panel_mesh import PanelMesh

MIN_GRID, MAX_GRID = 12, 64


def grid_resolution(scale: float, short_side: float, h: float) -> int:
    """Grid points per side for a panel of frame ``scale`` (cm per unit) at triangle size ``h``
    cm, with at least three cells across its ``short_side`` (cm)."""
    cell = min(h, short_side / 3.0)
    return int(np.clip(round(2.0 * scale / max(cell, 1e-6)) + 1, MIN_GRID, MAX_GRID))


def _resample(poly: np.ndarray, n: int) -> np.ndarray:
    """n points uniform in arc length along a closed polyline."""
    q = np.vstack([poly, poly[:1]])
    c = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(q, axis=0), axis=1))]
    s = np.linspace(0, c[-1], n, endpoint=False)
    return np.stack([np.interp(s, c, q[:, 0]), np.interp(s, c, q[:, 1])], 1)


class Latents:
    """The latent representation of a pattern (module docstring) for :func:`sewnb.refit.optimize.refit`."""

    name = "latent"

    def __init__(self, pattern: Pattern, vae, vae_config: dict, resolution: float, lr: float = 0.005,
                 lr_frame: float = 0.015, fit_steps: int = 100, n_contour: int = 192):
        self.source, self.vae, self.h = pattern, vae, float(resolution)
        self.lr, self.lr_frame = float(lr), float(lr_frame)
        panels = list(pattern.panels.values())
        self.names = [p.name for p in panels]
        self.ccw = [bool(p.is_ccw) for p in panels]
        z0, frames = encode_panels(vae, panels, vae_config)
        contours = np.stack([_resample((p.polygon(spacing=0.5) - f[:2]) / f[2], n_contour)
                             for p, f in zip(panels, frames)])
        dec = lambda x, z: vae.decoder(x, mod=vae.decoder.modulation(z))  # noqa: E731
        vae.eval()
        z, self.fit_loss = fit_latent_to_contour(dec, contours, torch.as_tensor(z0), steps=fit_steps, lr=0.02)
        self.z = z.clone().requires_grad_(True)
        self.centre = torch.tensor(frames[:, :2], dtype=torch.float64, requires_grad=True)
        self.log_scale = torch.tensor(np.log(frames[:, 2]), dtype=torch.float64, requires_grad=True)
        self.corners = [(p.endpoints() - f[:2]) / f[2] for p, f in zip(panels, frames)]
        # the short side of each panel's bounding box in normalised units (it scales with the frame)
        self.short = [float(min(np.ptp(p.polygon(spacing=1.0), axis=0))) / f[2] for p, f in zip(panels, frames)]
        self.last = None  # the implicit meshes of the last step

    def param_groups(self) -> list[dict]:
        return [{"params": [self.z], "lr": self.lr}, {"params": [self.log_scale], "lr": self.lr_frame},
                {"params": [self.centre], "lr": self.lr_frame * 30}]

    def state(self):
        return [self.z.detach().clone(), self.centre.detach().clone(), self.log_scale.detach().clone(),
                [c.copy() for c in self.corners]]

    def load_state(self, state) -> None:
        with torch.no_grad():
            for t, s in zip((self.z, self.centre, self.log_scale), state[:3]):
                t.copy_(s)
        self.corners = [c.copy() for c in state[3]]

    def _field(self, i: int):
        return lambda x, z: self.vae.field_fn(z)(x)

    def _mesh(self, i: int):
        scale = float(torch.exp(self.log_scale[i].detach()))
        res = grid_resolution(scale, self.short[i] * scale, self.h)
        with torch.no_grad():
            m = extract_meshes(self.vae.field_fn(self.z[i:i + 1].detach()), 1, resolution=res, eps=0.03,
                               n_project=3, n_descent=1)[0]
        if m.info.get("empty") or len(m.loop) < 3:
            raise MeshingError("the decoded field has no interior", panel=self.names[i])
        return m

    def _chains(self, i: int, m) -> list[np.ndarray]:
        """The vertex chains of the panel's edges along the mesh loop, between tracked corners."""
        loop_pts = m.vertices[m.loop]
        L = len(m.loop)
        pos = np.array([int(np.argmin(((loop_pts - c) ** 2).sum(1))) for c in self.corners[i]])
        step = 1 if self.ccw[i] else -1
        rel = ((pos - pos[0]) * step) % L
        if len(set(pos.tolist())) < len(pos) or np.any(np.diff(rel) <= 0):
            raise MeshingError("the tracked corners are out of order on the decoded outline", panel=self.names[i])
        lens = np.diff(np.r_[rel, L])
        chains = [m.loop[(p + step * np.arange(n + 1)) % L] for p, n in zip(pos, lens)]
        self.corners[i] = loop_pts[pos].copy()
        return chains

    def meshes(self):
        """``(meshes, rest2d, chains)`` as :meth:`sewnb.refit.control.ControlPoints.meshes`."""
        meshes, rests, chains, off, last = {}, [], {}, 0, []
        for i, name in enumerate(self.names):
            m = self._mesh(i)
            last.append(m)
            ch = self._chains(i, m)
            v = torch.as_tensor(m.vertices, dtype=torch.float32)
            vd = differentiable_vertices(self._field(i), self.z[i:i + 1], v[m.loop][None])[0]
            v = v.clone()
            v[torch.as_tensor(m.loop)] = vd
            rest = v.double() * torch.exp(self.log_scale[i]) + self.centre[i]
            faces = m.faces if self.ccw[i] else m.faces[:, [0, 2, 1]]
            meshes[name] = PanelMesh(name, rest.detach().numpy().copy(), faces, ch)
            chains.update({(name, k): c + off for k, c in enumerate(ch)})
            rests.append(rest)
            off += len(rest)
        self.last = last
        return meshes, torch.cat(rests), chains

    def pattern(self, meshes: dict | None = None) -> Pattern:
        """The refitted pattern: one fitted GarmentCode edge per edge chain (module docstring)."""
        from ..implicit.edge_fit import ORDER, fit_edge

        meshes = meshes or self.meshes()[0]
        p = self.source.copy()
        for name, src in self.source.panels.items():
            pm = meshes[name]
            verts = np.array([pm.vertices[c[0]] for c in pm.chains])
            edges = []
            for k, c in enumerate(pm.chains):
                pts = pm.vertices[c]
                short = np.linalg.norm(pts[-1] - pts[0]) < 2 * self.h / 2
                f = fit_edge(pts, tol=0.3, kinds=("line",) if short or len(pts) < 3 else ORDER)
                edges.append(Edge(k, (k + 1) % len(pm.chains), f.kind, f.params, src.edges[k].label))
            p.panels[name] = Panel(name, verts, edges, src.translation.copy(), src.rotation.copy(), src.label)
        return p

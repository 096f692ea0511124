"""The latent refit's representation: every panel's VAE latent and its frame, meshed afresh each step.

The parameters are, per panel, the latent ``z`` (the shape) and the frame's centre and log scale
(``[cx, cy, log s]``, cm: the panel's size and where it sits in its own 2D frame, which the latent
does not hold, docs/ARCHITECTURE.md §3). Growing a panel for a larger body is mostly a change of
scale, which a latent of a normalised shape cannot express; optimising the frame with it is sewnb's
choice for the paper's "latents".

**Start.** The source panels are encoded by the VAE's encoder and the latents polished so that
the zero level passes through the panel's outline, ``z* = argmin Σ_{x∈C} d_c(x, z)² + λ||z||``
(:func:`sewnb.implicit.differentiable.fit_latent_to_contour`, the paper's recovery).

**Mesh of a step.** Each panel's field is evaluated on a grid of about 1 cm cells
(:func:`sewnb.implicit.meshing.grid_values`) and its zero level traced (marching squares): the
panel's outline, exactly on ``d_c = 0`` up to the grid's interpolation. Its points move with the
latent by Eq. 7 (:func:`sewnb.implicit.differentiable.differentiable_vertices`) and with the
frame, ``v_cm = s v + c``. The outline is split into the panel's edges at its corners, tracked
from step to step (each corner is the outline point nearest the corner of the previous step; the
source panel's corners at the start), so the edges keep their index and the stitches of the
source pattern stay valid. Every edge is resampled uniformly in arc length with the drape's
seam-matched segment count (:func:`sewnb.sim.panel_mesh.seam_segment_counts` of the source
pattern) and the panel is triangulated afresh by the drape's mesher
(:func:`sewnb.sim.panel_mesh.triangulate_polygon`); the interior vertices follow the boundary by
the harmonic extension of its motion over that mesh, as in :mod:`sewnb.refit.control`.

sewnb traces the zero level rather than taking the boundary loop of the grid mesh
(:func:`sewnb.implicit.meshing.extract_meshes`) because at the drape's triangle size that loop runs
through grid vertices inside the panel as well as projected ones: a sawtooth of one cell's height
(measured on a four-panel top at 4 cm cells: stitched edges 1.6-2.1 times their length, so the
seam-length term starts at a mismatch of 110 %). The grid mesh itself scores a mean triangle quality
of about 0.82 at that size (its interior is right isosceles triangles, q = 0.87, and its boundary
cells are cut by the zero level); a fresh triangulation of the traced outline scores about 0.97. A
refitted panel is written back as a GarmentCode panel with one fitted edge (line, arc, quadratic or
cubic) per edge of the outline.
"""
from __future__ import annotations

import numpy as np
import torch

from ..core.errors import MeshingError
from ..implicit.differentiable import differentiable_vertices, fit_latent_to_contour
from ..implicit.evaluate import encode_panels
from ..implicit.meshing import grid_values
from ..pattern import Edge, Panel, Pattern
from ..sim.panel_mesh import PanelMesh, seam_segment_counts, triangulate_polygon
from .control import _harmonic_weights

CELL_CM = 1.0               # cm: grid cell of the zero-level trace
MIN_GRID, MAX_GRID = 32, 128


def grid_resolution(scale: float, cell_cm: float = CELL_CM) -> int:
    """Grid points per side for a panel of frame ``scale`` (cm per unit) with cells of about ``cell_cm``."""
    return int(np.clip(round(2.0 * scale / cell_cm) + 1, MIN_GRID, MAX_GRID))


def zero_level(values: np.ndarray, resolution: int) -> np.ndarray:
    """The longest closed zero line (N, 2), counter-clockwise, of grid values (R*R,) over [-1, 1]²
    (index iy * R + ix), by marching squares."""
    import contourpy

    xs = np.linspace(-1.0, 1.0, resolution)
    lines = contourpy.contour_generator(xs, xs, values.reshape(resolution, resolution)).lines(0.0)
    lines = [ln[:-1] if np.allclose(ln[0], ln[-1]) else ln for ln in lines if len(ln) >= 4]
    if not lines:
        return np.zeros((0, 2))
    best = max(lines, key=lambda ln: abs(_area(ln)))
    return best if _area(best) > 0 else best[::-1].copy()


def _area(p: np.ndarray) -> float:
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _resample_open(p, n: int):
    """n + 1 points uniform in arc length along an open polyline (torch, differentiable in ``p``)."""
    seg = (p[1:] - p[:-1]).norm(dim=1).detach().numpy()
    c = np.r_[0.0, np.cumsum(seg)]
    s = np.linspace(0.0, c[-1], n + 1)
    j = np.clip(np.searchsorted(c, s, side="right") - 1, 0, len(p) - 2)
    w = torch.as_tensor((s - c[j]) / np.maximum(c[j + 1] - c[j], 1e-12), dtype=p.dtype)[:, None]
    j = torch.as_tensor(j)
    return (1 - w) * p[j] + w * p[j + 1]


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
        counts = seam_segment_counts(pattern, resolution)
        self.segments = [[counts[(p.name, k)] for k in range(p.n_edges)] for p in panels]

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

    def _outline(self, i: int) -> np.ndarray:
        """The panel's zero level (N, 2) in normalised units, counter-clockwise."""
        res = grid_resolution(float(torch.exp(self.log_scale[i].detach())))
        with torch.no_grad():
            vals = grid_values(self.vae.field_fn(self.z[i:i + 1].detach()), 1, res, torch.float32, 0.0)[0]
        loop = zero_level(vals[:, 0], res)
        if len(loop) < 8:
            raise MeshingError("the decoded field has no outline", panel=self.names[i])
        return loop

    def _split(self, i: int, loop: np.ndarray) -> list[np.ndarray]:
        """Index runs along the outline (in the source panel's direction) of each edge, between
        tracked corners."""
        L = len(loop)
        pos = np.array([int(np.argmin(((loop - c) ** 2).sum(1))) for c in self.corners[i]])
        step = 1 if self.ccw[i] else -1
        rel = ((pos - pos[0]) * step) % L
        if len(set(pos.tolist())) < len(pos) or np.any(np.diff(rel) <= 0):
            raise MeshingError("the tracked corners are out of order on the decoded outline", panel=self.names[i])
        self.corners[i] = loop[pos].copy()
        lens = np.diff(np.r_[rel, L])
        return [(p + step * np.arange(n + 1)) % L for p, n in zip(pos, lens)]

    def meshes(self):
        """``(meshes, rest2d, chains)`` as :meth:`sewnb.refit.control.ControlPoints.meshes`."""
        meshes, rests, chains, off = {}, [], {}, 0
        for i, name in enumerate(self.names):
            loop = self._outline(i)
            runs = self._split(i, loop)
            v0 = torch.as_tensor(loop, dtype=torch.float32)
            v = differentiable_vertices(self._field(i), self.z[i:i + 1], v0[None])[0].double()
            v = v * torch.exp(self.log_scale[i]) + self.centre[i]
            parts = [_resample_open(v[torch.as_tensor(r)], n)[:-1] for r, n in zip(runs, self.segments[i])]
            b = torch.cat(parts)
            bn = b.detach().numpy()
            pts, faces = triangulate_polygon(bn, self.h, name=name)
            W = torch.as_tensor(_harmonic_weights(len(pts), len(bn), faces))
            rest = torch.cat([b, torch.as_tensor(pts[len(bn):]) + W @ (b - b.detach())])
            m, start, ch = len(bn), 0, []
            for n in self.segments[i]:
                ch.append((start + np.arange(n + 1)) % m)
                start += n
            meshes[name] = PanelMesh(name, rest.detach().numpy().copy(), faces, ch)
            chains.update({(name, k): c + off for k, c in enumerate(ch)})
            rests.append(rest)
            off += len(rest)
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

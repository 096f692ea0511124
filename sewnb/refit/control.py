"""The control-point refit's representation: panel vertices and curve control points, optimised directly.

The baseline of the paper's comparison (§4.2). The parameters are every panel's corner vertices
(n, 2) and the absolute control points of its curved edges (one for a quadratic Bézier, two for a
cubic), in cm in the panel's frame. A circular arc becomes the cubic Bézier that fits it best
(:func:`sewnb.implicit.edge_fit.fit_bezier`) when the refit starts: an arc is no control-point
curve, and the cubic follows it within a few hundredths of a centimetre.

Its mesh is the one this representation can differentiate: the panels are triangulated once at
the start (:func:`sewnb.sim.panel_mesh.triangulate_polygon`, the drape's own mesher, with the
drape's seam-matched segment counts); boundary vertex ``j`` of an edge sits at a fixed curve
parameter ``t_j`` (uniform in arc length at the start), and the interior vertices follow the
boundary by the harmonic extension of its displacement over the starting mesh
(``x_I = x_I0 + W (x_B − x_B0)``, ``W = −L_II⁻¹ L_IB`` of the uniform graph Laplacian), so every rest
vertex is a linear function of the boundary samples and the drape's gradient reaches the
control points. The mesh is never re-triangulated during the refit: a shape that moves far from
the start stretches its triangles, which is what the triangle quality measures.
"""
from __future__ import annotations

import numpy as np
import torch

from ..core.errors import PatternError
from ..pattern import Edge, Panel, Pattern
from ..pattern import geometry as G
from ..sim.panel_mesh import PanelMesh, seam_segment_counts, triangulate_polygon

N_CONTROL = {"line": 0, "quadratic": 1, "cubic": 2}


def _bernstein(n: int, t: torch.Tensor) -> torch.Tensor:
    from math import comb

    return torch.stack([comb(n, k) * t ** k * (1 - t) ** (n - k) for k in range(n + 1)], -1)


def _controls_of(edge: Edge, s, e) -> tuple[str, np.ndarray]:
    """(kind, absolute control points (k, 2)) of an edge; circles as their best cubic."""
    if edge.kind == "circle":
        from ..implicit.edge_fit import fit_bezier

        pts = G.curve_points("circle", edge.params_array(), s, e, np.linspace(0, 1, 33))
        return "cubic", G.rel_to_abs(np.asarray(fit_bezier(pts, 3), float).reshape(2, 2), s, e)
    if edge.kind not in N_CONTROL:
        raise PatternError(f"unknown edge kind {edge.kind!r}")
    k = N_CONTROL[edge.kind]
    return edge.kind, (G.rel_to_abs(edge.params_array(), s, e) if k else np.zeros((0, 2)))


def _arclength_t(ctrl: np.ndarray, n: int) -> np.ndarray:
    """n + 1 curve parameters at uniform arc-length fractions of a Bézier with all controls (k+2, 2)."""
    tt = np.linspace(0, 1, 513)
    B = _bernstein(len(ctrl) - 1, torch.as_tensor(tt)).numpy()
    p = B @ ctrl
    c = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))]
    return np.interp(np.linspace(0, 1, n + 1) * c[-1], c, tt)


def _harmonic_weights(n_all: int, n_b: int, faces: np.ndarray) -> np.ndarray:
    """``W = −L_II⁻¹ L_IB`` (n_all − n_b, n_b) of the uniform graph Laplacian (boundary first)."""
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    e = np.unique(np.sort(e, 1), axis=0)
    L = np.zeros((n_all, n_all))
    np.add.at(L, (e[:, 0], e[:, 1]), -1.0)
    np.add.at(L, (e[:, 1], e[:, 0]), -1.0)
    L[np.arange(n_all), np.arange(n_all)] = -L.sum(1)
    if n_all == n_b:
        return np.zeros((0, n_b))
    return -np.linalg.solve(L[n_b:, n_b:], L[n_b:, :n_b])


class _PanelControls:
    """One panel's parameters, fixed curve parameters and starting mesh."""

    def __init__(self, panel: Panel, segments: list[int], h: float):
        edges = panel.edges
        for i, e in enumerate(edges):
            if e.end != edges[(i + 1) % len(edges)].start:
                raise PatternError("edges do not run in loop order", panel=panel.name, edge=i)
        self.panel = panel
        self.vertices = torch.tensor(panel.vertices, dtype=torch.float64, requires_grad=True)
        self.kinds, ctrls, self.t = [], [], []
        for i, e in enumerate(edges):
            s, en = panel.vertices[e.start], panel.vertices[e.end]
            kind, c = _controls_of(e, s, en)
            self.kinds.append(kind)
            ctrls.append(c)
            self.t.append(torch.as_tensor(_arclength_t(np.vstack([s, c, en]), int(segments[i]))))
        flat = np.concatenate([c for c in ctrls if len(c)]) if any(len(c) for c in ctrls) else np.zeros((0, 2))
        self.controls = torch.tensor(flat, dtype=torch.float64, requires_grad=True)
        self.ctrl_slices, k = [], 0
        for c in ctrls:
            self.ctrl_slices.append(slice(k, k + len(c)))
            k += len(c)
        b0 = self.boundary().detach().numpy()
        pts, faces = triangulate_polygon(b0, h, name=panel.name)
        self.n_b = len(b0)
        self.faces = faces
        self.interior0 = torch.as_tensor(pts[self.n_b:])
        self.b0 = torch.as_tensor(b0)
        self.W = torch.as_tensor(_harmonic_weights(len(pts), self.n_b, faces))
        self.chains, start = [], 0
        for t in self.t:
            n = len(t) - 1
            self.chains.append((start + np.arange(n + 1)) % self.n_b)
            start += n

    def edge_controls(self, i: int) -> torch.Tensor:
        e = self.panel.edges[i]
        return torch.cat([self.vertices[e.start:e.start + 1], self.controls[self.ctrl_slices[i]],
                          self.vertices[e.end:e.end + 1]])

    def boundary(self) -> torch.Tensor:
        parts = []
        for i, t in enumerate(self.t):
            ctrl = self.edge_controls(i)
            parts.append((_bernstein(len(ctrl) - 1, t) @ ctrl)[:-1])
        return torch.cat(parts)

    def rest(self) -> torch.Tensor:
        b = self.boundary()
        return torch.cat([b, self.interior0 + self.W @ (b - self.b0)])

    def to_panel(self) -> Panel:
        v = self.vertices.detach().numpy()
        edges = []
        for i, e in enumerate(self.panel.edges):
            c = self.controls[self.ctrl_slices[i]].detach().numpy()
            s, en = v[e.start], v[e.end]
            params = () if self.kinds[i] == "line" else tuple(map(tuple, G.abs_to_rel(c, s, en)))
            edges.append(Edge(e.start, e.end, self.kinds[i], params, e.label))
        p = self.panel
        return Panel(p.name, v.copy(), edges, p.translation.copy(), p.rotation.copy(), p.label)


class ControlPoints:
    """The control-point representation of a pattern (module docstring) for :func:`sewnb.refit.optimize.refit`."""

    name = "control points"

    def __init__(self, pattern: Pattern, resolution: float, lr: float = 1.0):
        self.source = pattern
        self.lr = float(lr)
        counts = seam_segment_counts(pattern, resolution)
        self.panels = {n: _PanelControls(p, [counts[(n, i)] for i in range(p.n_edges)], resolution)
                       for n, p in pattern.panels.items()}

    def param_groups(self) -> list[dict]:
        params = [t for pc in self.panels.values() for t in (pc.vertices, pc.controls) if t.numel()]
        return [{"params": params, "lr": self.lr}]

    def state(self):
        return [t.detach().clone() for pc in self.panels.values() for t in (pc.vertices, pc.controls)]

    def load_state(self, state) -> None:
        ts = [t for pc in self.panels.values() for t in (pc.vertices, pc.controls)]
        with torch.no_grad():
            for t, s in zip(ts, state):
                t.copy_(s)

    def meshes(self):
        """``(meshes, rest2d, chains)``: name -> :class:`sewnb.sim.panel_mesh.PanelMesh` (cm), the rest
        positions (V, 2) as one differentiable tensor in the pattern's panel order, and
        ``chains[(panel, edge)]`` = global vertex chains into it."""
        meshes, rests, chains, off = {}, [], {}, 0
        for name, pc in self.panels.items():
            r = pc.rest()
            meshes[name] = PanelMesh(name, r.detach().numpy().copy(), pc.faces, [c.copy() for c in pc.chains])
            chains.update({(name, i): c + off for i, c in enumerate(pc.chains)})
            rests.append(r)
            off += len(r)
        return meshes, torch.cat(rests), chains

    def pattern(self, meshes: dict | None = None) -> Pattern:
        """The refitted pattern (circles written as the cubics they became)."""
        p = self.source.copy()
        p.panels = {n: pc.to_panel() for n, pc in self.panels.items()}
        return p

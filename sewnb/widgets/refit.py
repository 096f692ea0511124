"""Notebook 10's widgets: body sliders for the target body and the transferred target shape, and
the before/after views of a refit.

:func:`target_preview` (pure) makes the target body from measurement factors and transfers the
source drape onto it (:func:`sewnb.refit.targets.transfer`). :class:`TargetExplorer` owns a figure
with the source garment on the source body and the target shape on the target body (front and
side silhouettes) and :meth:`TargetExplorer.update` redraws it; :func:`target_widget` builds a
slider per measurement around it and returns ``(widget, controller)``, so a test can move a slider
and check what changed (``state``, ``n_updates``). :func:`draw_refit` draws the flat patterns
before and after a refit side by side.
"""
from __future__ import annotations

import numpy as np

from .figure import FigureView

SLIDERS = ("height", "bust", "waist", "hips")  # GarmentCode measurement names


def target_preview(source_body, source_points, factors: dict):
    """``(target body, target points)``: the source body's measurements times ``factors``
    (measurement name -> factor) and the source garment's points transferred onto it."""
    from ..refit.targets import transfer
    from ..sim.body import Body

    m = dict(source_body.measurements)
    for k, f in factors.items():
        m[k] = float(m[k]) * float(f)
    if "height" in factors:  # the vertical measurements grow with the height
        for k in ("waist_line", "hips_line", "bust_line", "head_l"):
            m[k] = float(m[k]) * float(factors["height"])
    body = Body(m)
    if source_body.leg_spread:
        body = body.apart(source_body.leg_spread)
    return body, transfer(source_points, source_body, body)


def _silhouette(ax, body, view: str, colour: str) -> None:
    """The body's outline seen from the front (x right, y up) or the side (z right, y up)."""
    g = body.grid(2.0)
    n = g.values.shape  # indexed [ix, iy, iz]
    axes = [g.origin[k] + g.spacing * np.arange(n[k]) for k in range(3)]
    if view == "front":
        ax.contour(axes[0], axes[1], (g.values < 0).any(axis=2).T.astype(float), levels=[0.5], colors=colour,
                   linewidths=1.0)
    else:
        ax.contour(axes[2], axes[1], (g.values < 0).any(axis=0).astype(float), levels=[0.5], colors=colour,
                   linewidths=1.0)


class TargetExplorer(FigureView):
    """The source drape and the target shape on the target body; :meth:`update` redraws."""

    def __init__(self, source_body, source_points):
        import matplotlib.pyplot as plt

        self.source_body, self.points = source_body, np.asarray(source_points, float)
        self.fig, self.ax = plt.subplots(1, 2, figsize=(8, 4.2))
        self.state: dict = {}
        self.n_updates = 0
        self.body = self.target = None

    def update(self, **factors) -> dict:
        body, target = target_preview(self.source_body, self.points, factors)
        self.body, self.target = body, target
        for a, view in zip(self.ax, ("front", "side")):
            a.clear()
            _silhouette(a, self.source_body, view, "0.6")
            _silhouette(a, body, view, "k")
            c = (0, 1) if view == "front" else (2, 1)
            a.scatter(self.points[:, c[0]], self.points[:, c[1]], s=1, color="tab:blue", label="source drape")
            a.scatter(target[:, c[0]], target[:, c[1]], s=1, color="tab:red", label="target shape M_t")
            a.set_aspect("equal")
            a.set_title(f"{view} (grey: source body, black: target)", fontsize=9)
        self.ax[0].legend(fontsize=7, loc="lower left", markerscale=5)
        moved = np.linalg.norm(target - self.points, axis=1)
        self.state = {**{k: float(v) for k, v in factors.items()}, "mean_move_cm": float(moved.mean()),
                      "max_move_cm": float(moved.max())}
        self.n_updates += 1
        self._redraw()
        return self.state


def target_widget(source_body, source_points, factors: dict | None = None):
    """A slider per measurement of :data:`SLIDERS` (a factor on the source body's value) and the
    figure; returns ``(widget, controller)``. ``widget.children``: [sliders..., output]."""
    import ipywidgets as W
    import matplotlib.pyplot as plt

    ctl = TargetExplorer(source_body, source_points)
    plt.close(ctl.fig)  # shown through the Output widget only
    factors = {k: 1.0 for k in SLIDERS} | dict(factors or {})
    sliders = [W.FloatSlider(value=factors[k], min=0.8, max=1.25, step=0.01, description=k,
                             continuous_update=False) for k in SLIDERS]
    out = W.Output()
    ctl.output = out

    def go(_=None):
        ctl.update(**{s.description: s.value for s in sliders})

    for s in sliders:
        s.observe(go, names="value")
    go()
    return W.VBox([*sliders, out]), ctl


def draw_refit(before, afters: dict, axes) -> None:
    """The flat source pattern (grey) under every refitted pattern (``afters``: title -> Pattern),
    one axis each, in the same layout."""
    from ..pattern.export import layout_2d

    offsets = layout_2d(before, gap=8.0)
    for ax, (title, p) in zip(axes, afters.items()):
        ax.clear()
        for name, panel in before.panels.items():
            a = panel.polygon(spacing=1.0) + offsets[name]
            ax.fill(a[:, 0], a[:, 1], color="0.85")
            if name in p.panels:
                b = p.panels[name].polygon(spacing=1.0) + offsets[name]
                ax.plot(*b[[*range(len(b)), 0]].T, color="tab:red", lw=1.0)
        ax.set_aspect("equal")
        ax.set_axis_off()
        ax.set_title(f"{title} (grey: source)", fontsize=9)

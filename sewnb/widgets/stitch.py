"""Notebook 06's widget: pick an edge, see where the stitch model would sew it.

:class:`StitchExplorer` owns a figure with the garment placed in 3D and laid out flat, and the
model's probabilities for one garment (:func:`sewnb.stitching.predict.stitch_probabilities`);
:meth:`StitchExplorer.select` highlights one edge (red) and its ``top`` most probable partners
(coloured by their pair probability, labelled with it), in both views. :func:`stitch_widget`
builds an edge dropdown around it and returns ``(widget, controller)``, so a test can change the
dropdown and check what was drawn (``state``) and that the figure was redisplayed (``n_updates``).
"""
from __future__ import annotations

import numpy as np

from .figure import FigureView


class StitchExplorer(FigureView):
    """The figure and the probabilities of one garment; :meth:`select` redraws."""

    def __init__(self, pattern, model, n_points: int = 16, top: int = 3):
        import matplotlib.pyplot as plt

        from ..pattern.export import layout_2d
        from ..stitching.predict import stitch_probabilities

        self.pattern, self.top = pattern, int(top)
        self.edges, self.sew, self.pair = stitch_probabilities(model, pattern, n_points)
        self.offsets = layout_2d(pattern, gap=8.0)
        self.fig = plt.figure(figsize=(11, 4.8))
        self.ax3d = self.fig.add_subplot(1, 2, 1, projection="3d")
        self.ax2d = self.fig.add_subplot(1, 2, 2)
        self.state: dict = {}
        self.n_updates = 0
        self.output = None  # an ipywidgets.Output set by the builder

    def partners(self, row: int) -> list[tuple[int, float]]:
        """The ``top`` most probable partners of edge ``row``: ``[(row, probability), ...]``."""
        order = np.argsort(-self.pair[row])[: self.top]
        return [(int(j), float(self.pair[row, j])) for j in order]

    def _draw_edge(self, row, color, lw, label=None):
        name, i = self.edges.keys[row]
        w = self.edges.points[row]
        self.ax3d.plot(w[:, 0], w[:, 2], w[:, 1], color=color, lw=lw)
        panel = self.pattern.panels[name]
        flat = panel.edge_sample(i, n=16) + self.offsets[name]
        self.ax2d.plot(flat[:, 0], flat[:, 1], color=color, lw=lw)
        if label:
            m = flat[len(flat) // 2]
            self.ax2d.text(m[0], m[1], label, color=color, fontsize=7, ha="center", va="bottom")
            self.ax3d.text(w[len(w) // 2, 0], w[len(w) // 2, 2], w[len(w) // 2, 1], label, color=color, fontsize=7)

    def select(self, row: int) -> dict:
        """Highlight edge ``row`` and its most probable partners; returns ``state``."""
        import matplotlib.pyplot as plt

        row = int(np.clip(row, 0, len(self.edges) - 1))
        self.ax3d.clear()
        self.ax2d.clear()
        for name, panel in self.pattern.panels.items():
            flat = panel.polygon(spacing=1.0) + self.offsets[name]
            self.ax2d.fill(flat[:, 0], flat[:, 1], color="0.94", zorder=0)
            self.ax2d.text(*flat.mean(0), name, fontsize=6, ha="center", va="center", color="0.4")
        for r in range(len(self.edges)):
            self._draw_edge(r, "0.75", 0.6)
        cmap = plt.get_cmap("viridis")
        partners = self.partners(row)
        for j, p in partners[::-1]:
            self._draw_edge(j, cmap(0.15 + 0.8 * p), 2.5, f"{p:.2f}")
        self._draw_edge(row, "tab:red", 3.0)
        name, i = self.edges.keys[row]
        self.ax3d.set_title(f"{name} edge {i}: sewn with p = {self.sew[row]:.2f}", fontsize=9)
        self.ax3d.set_axis_off()
        self.ax2d.set_aspect("equal")
        self.ax2d.set_axis_off()
        self.ax2d.set_title("its most probable partners (pair probability)", fontsize=9)
        self.n_updates += 1
        self.state = {"edge": (name, i), "sew": float(self.sew[row]),
                      "partners": [(self.edges.keys[j], p) for j, p in partners]}
        self._redraw()
        return self.state



def stitch_widget(pattern, model, n_points: int = 16, start=None):
    """An edge dropdown and the figure; returns ``(widget, controller)``. ``widget.children``:
    [dropdown, output]. ``start`` is the ``(panel, edge)`` shown first (default: the first sewn edge)."""
    import ipywidgets as W
    import matplotlib.pyplot as plt

    ctl = StitchExplorer(pattern, model, n_points)
    plt.close(ctl.fig)  # shown through the Output widget only
    keys = ctl.edges.keys
    if start is None:
        sewn = np.nonzero(ctl.sew >= 0.5)[0]
        start = keys[int(sewn[0])] if len(sewn) else keys[0]
    options = [(f"{n} · edge {i}", r) for r, (n, i) in enumerate(keys)]
    pick = W.Dropdown(options=options, value=keys.index(tuple(start)), description="edge")
    out = W.Output()
    ctl.output = out
    pick.observe(lambda ch: ctl.select(ch["new"]), names="value")
    ctl.select(pick.value)
    return W.VBox([pick, out]), ctl

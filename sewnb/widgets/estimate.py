"""Notebook 08's widget: pick an image, draw an estimate, compare it with the true pattern.

:class:`EstimateExplorer` owns a figure with the input sheet's shaded views, the estimated flat
pattern and the true one; :meth:`EstimateExplorer.run` estimates the chosen image with one seed
(:func:`sewnb.estimation.estimate.estimate_patterns`, the count drawn from the count head so
seeds differ) and redraws. :func:`estimate_widget` wraps it in a dropdown, a seed slider and a
button and returns ``(widget, controller)``; ``state`` and ``n_updates`` say what was drawn.
"""
from __future__ import annotations

from .figure import FigureView


def draw_flat(pattern, ax, title: str = "", colour: str = "tab:blue") -> None:
    """A pattern's panels laid out flat (:func:`sewnb.pattern.export.layout_2d`)."""
    from ..pattern.export import layout_2d

    ax.clear()
    ax.set_axis_off()
    ax.set_title(title, fontsize=9)
    if pattern is None:
        return
    offsets = layout_2d(pattern, gap=8.0)
    for name, panel in pattern.panels.items():
        flat = panel.polygon(spacing=1.0) + offsets[name]
        ax.fill(flat[:, 0], flat[:, 1], color=colour, alpha=0.2)
        ax.plot(*flat[[*range(len(flat)), 0]].T, color=colour, lw=1.0)
    ax.set_aspect("equal")


def shaded_views(sheet):
    """The top row of a view sheet: the shaded front and back views side by side."""
    return sheet[: sheet.shape[0] // 2]


class EstimateExplorer(FigureView):
    """Test pairs, the estimator and the figure; :meth:`run` estimates one image and redraws."""

    def __init__(self, est, pairs):
        import matplotlib.pyplot as plt

        self.est, self.pairs = est, pairs
        self.fig, self.ax = plt.subplots(1, 3, figsize=(12, 4), gridspec_kw={"width_ratios": [1.4, 1, 1]})
        self.state: dict = {}
        self.n_updates = 0
        self.estimate = None

    def run(self, index: int = 0, seed: int = 0) -> dict:
        """Estimate pair ``index`` with ``seed``; returns ``state``."""
        from ..estimation.estimate import estimate_patterns
        from ..estimation.evaluate import score_garment
        from ..pattern import load_pattern

        i = int(index)
        sheet = self.pairs.sheets[i]
        d, = estimate_patterns(self.est, sheet[None], [self.pairs.names[i]], 1, int(seed), count="sample")
        truth = load_pattern(self.pairs.specs[i])
        p = self.estimate = d["pattern"]
        s = score_garment(p, truth)
        self.ax[0].clear()
        self.ax[0].imshow(shaded_views(sheet))
        self.ax[0].set_axis_off()
        self.ax[0].set_title(f"input: {self.pairs.names[i]} (front | back)", fontsize=9)
        n = p.n_panels if p is not None else 0
        draw_flat(p, self.ax[1], f"estimate, seed {seed}: {n} panels, Panel IoU {s['iou']:.2f}")
        draw_flat(truth, self.ax[2], f"true pattern: {truth.n_panels} panels", colour="0.35")
        self.state = {"index": i, "seed": int(seed), "panels": n, "true_panels": truth.n_panels,
                      "iou": s["iou"], "stitches": len(p.stitches) if p is not None else 0}
        self.n_updates += 1
        self._redraw()
        return self.state


def estimate_widget(est, pairs, index: int = 0):
    """A dropdown of the pairs, a seed slider, a button and the figure; returns ``(widget, controller)``.
    ``widget.children``: [dropdown, seed slider, button, output]."""
    import ipywidgets as W
    import matplotlib.pyplot as plt

    ctl = EstimateExplorer(est, pairs)
    plt.close(ctl.fig)  # shown through the Output widget only
    pick = W.Dropdown(options=[(n, k) for k, n in enumerate(pairs.names)], value=int(index), description="image")
    seed = W.IntSlider(value=0, min=0, max=20, description="seed")
    button = W.Button(description="estimate", button_style="primary")
    out = W.Output()
    ctl.output = out

    def go(_=None):
        ctl.run(pick.value, seed.value)

    button.on_click(go)
    pick.observe(go, names="value")
    go()
    return W.VBox([pick, seed, button, out]), ctl

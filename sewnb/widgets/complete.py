"""Notebook 09's widget: tick the panels to keep, complete the garment, look at the result.

:class:`CompletionExplorer` owns a figure with the flat pattern (given panels in colour, completed
ones in grey) and its 3D placement; :meth:`CompletionExplorer.run` completes the garment around
the ticked panels with one seed (:func:`sewnb.completion.pipeline.complete_pattern`) and redraws.
:func:`completion_widget` builds a checkbox per panel, a seed slider and a button around it and
returns ``(widget, controller)``, so a test can tick boxes, press the button and check what was
drawn (``state``) and that the figure was redisplayed (``n_updates``).
"""
from __future__ import annotations

from .figure import FigureView

GIVEN_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink",
                 "tab:olive", "tab:cyan")


def draw_completion(pattern, given, ax2d, ax3d, title: str = "") -> None:
    """The flat layout and the 3D placement of a completed pattern; panels named in ``given`` in colour."""
    from ..pattern.export import layout_2d

    ax2d.clear()
    ax3d.clear()
    offsets = layout_2d(pattern, gap=8.0)
    colour = {n: GIVEN_COLOURS[i % len(GIVEN_COLOURS)] for i, n in enumerate(given)}
    for name, panel in pattern.panels.items():
        c = colour.get(name, "0.6")
        flat = panel.polygon(spacing=1.0) + offsets[name]
        ax2d.fill(flat[:, 0], flat[:, 1], color=c, alpha=0.35 if name in colour else 0.15)
        ax2d.plot(*flat[[*range(len(flat)), 0]].T, color=c, lw=1.2)
        ax2d.text(*flat.mean(0), name, fontsize=6, ha="center", va="center")
        w = panel.to_world(panel.polygon(spacing=2.0))
        w = w[[*range(len(w)), 0]]
        ax3d.plot(w[:, 0], w[:, 2], w[:, 1], color=c, lw=1.5 if name in colour else 0.8)
    ax2d.set_aspect("equal")
    ax2d.set_axis_off()
    ax2d.set_title(title, fontsize=9)
    ax3d.set_axis_off()
    ax3d.view_init(elev=10, azim=-70)
    ax3d.set_title("3D placement (given panels in colour)", fontsize=9)


class CompletionExplorer(FigureView):
    """A garment, the flow bundle and the figure; :meth:`run` completes and redraws."""

    def __init__(self, bundle, garment, recover=None, guide=None):
        import matplotlib.pyplot as plt

        self.bundle, self.garment = bundle, garment
        self.recover, self.guide = recover, guide
        self.fig = plt.figure(figsize=(11, 4.6))
        self.ax2d = self.fig.add_subplot(1, 2, 1)
        self.ax3d = self.fig.add_subplot(1, 2, 2, projection="3d")
        self.state: dict = {}
        self.n_updates = 0
        self.completion = None

    def run(self, keep, seed: int = 0) -> dict:
        """Complete around the panels ``keep`` with ``seed``; returns ``state``."""
        from ..completion.pipeline import complete_pattern

        keep = [k for k in self.garment.panel_order if k in set(keep)]
        if not keep or len(keep) >= self.garment.n_panels:
            self.state = {"keep": keep, "error": "tick at least one panel and leave at least one out"}
            self.ax2d.clear()
            self.ax2d.set_axis_off()
            self.ax2d.set_title(self.state["error"], fontsize=9)
        else:
            c, = complete_pattern(self.bundle, self.garment, keep, n=1, seed=int(seed), recover=self.recover,
                                  guide=self.guide)
            self.completion = c
            p = c.pattern
            title = (f"{len(keep)} given + {p.n_panels - len(keep)} completed panels, {len(p.stitches)} stitches "
                     f"(the garment had {self.garment.n_panels})")
            draw_completion(p, keep, self.ax2d, self.ax3d, title)
            self.state = {"keep": keep, "seed": int(seed), "panels": p.n_panels, "stitches": len(p.stitches),
                          "added": [n for n in p.panel_order if n not in keep]}
        self.n_updates += 1
        self._redraw()
        return self.state


def completion_widget(bundle, garment, keep=None, recover=None, guide=None):
    """Checkboxes (one per panel), a seed slider, a button and the figure; returns
    ``(widget, controller)``. ``widget.children``: [checkbox box, seed slider, button, output]."""
    import ipywidgets as W
    import matplotlib.pyplot as plt

    ctl = CompletionExplorer(bundle, garment, recover, guide)
    plt.close(ctl.fig)  # shown through the Output widget only
    keep = set(keep if keep is not None else garment.panel_order[:1])
    boxes = [W.Checkbox(value=n in keep, description=n, indent=False, layout=W.Layout(width="150px"))
             for n in garment.panel_order]
    seed = W.IntSlider(value=0, min=0, max=20, description="seed")
    button = W.Button(description="complete", button_style="primary")
    out = W.Output()
    ctl.output = out

    def go(_=None):
        ctl.run([b.description for b in boxes if b.value], seed.value)

    button.on_click(go)
    go()
    return W.VBox([W.HBox(boxes, layout=W.Layout(flex_flow="row wrap")), seed, button, out]), ctl

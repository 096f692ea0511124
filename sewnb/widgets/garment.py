"""Interactive generator: a family dropdown and design sliders that redraw the flat pattern
and its 3D placement live.

- :func:`garment_for` — pure: (family, {"group.name": value}) → :class:`Pattern`;
- :class:`GarmentController` — owns the figure and redraws its two axes from a pattern;
- :func:`garment_widget` — builds the ipywidgets and returns ``(widget, controller)`` so a
  test can set ``controller.sliders["skirt.length"].value`` and check what was drawn.
"""
from __future__ import annotations

from ..garments.assemble import generate_garment
from ..garments.design import FAMILIES, SPECS, default_design

SLIDERS = ("top.neck_depth", "top.ease", "sleeve.length", "skirt.length", "skirt.flare", "skirt.n_gores",
           "pants.length", "waistband.width")
DROPDOWNS = ("skirt.kind", "top.neckline", "collar.kind")


def garment_for(family: str, values: dict | None = None, body: dict | None = None):
    """The garment of ``family`` with the defaults overridden by ``values`` (dotted keys)."""
    design = default_design(family)
    for key, v in (values or {}).items():
        group, name = key.split(".")
        design[group][name] = v
    return generate_garment(family, design, body)


class GarmentController:
    """Draws a pattern flat (left) and placed in 3D (right) on one figure."""

    def __init__(self, figsize=(11, 5)):
        import matplotlib.pyplot as plt

        self.fig = plt.figure(figsize=figsize)
        self.ax2d = self.fig.add_subplot(1, 2, 1)
        self.ax3d = self.fig.add_subplot(1, 2, 2, projection="3d")
        self.pattern = None
        self.redraws = 0
        plt.close(self.fig)  # shown explicitly (inline backend), not at cell end

    def draw(self, pattern):
        from ..pattern.export import plot_pattern_2d, plot_pattern_3d

        self.pattern = pattern
        self.ax2d.clear()
        self.ax3d.clear()
        plot_pattern_2d(pattern, ax=self.ax2d, edge_numbers=False)
        plot_pattern_3d(pattern, ax=self.ax3d, spacing=2.0)
        self.ax2d.set_title(f"{pattern.name}: {pattern.n_panels} panels, {len(pattern.stitches)} stitches")
        self.redraws += 1
        return pattern

    def outline(self) -> list:
        """Vertex data of the drawn 2D panel outlines (what a test compares)."""
        return [line.get_xydata().copy() for line in self.ax2d.lines]


def garment_widget(family: str = "dress", body: dict | None = None):
    """``(widget, controller)``; ``controller.sliders``/``controller.dropdowns`` by dotted key."""
    import ipywidgets as W
    from IPython.display import display

    ctl = GarmentController()
    out = W.Output()
    fam = W.Dropdown(options=list(FAMILIES), value=family, description="family")
    sliders = {}
    for key in SLIDERS:
        p = SPECS[key]
        cls = W.IntSlider if p.kind == "int" else W.FloatSlider
        sliders[key] = cls(value=p.default, min=p.low, max=p.high, description=key, continuous_update=False,
                           style={"description_width": "initial"})
    drops = {key: W.Dropdown(options=list(SPECS[key].choices), value=SPECS[key].default, description=key,
                             style={"description_width": "initial"}) for key in DROPDOWNS}
    ctl.family, ctl.sliders, ctl.dropdowns, ctl.output = fam, sliders, drops, out

    def values():
        return {**{k: s.value for k, s in sliders.items()}, **{k: d.value for k, d in drops.items()}}

    def redraw(*_):
        ctl.draw(garment_for(fam.value, values(), body))
        with out:
            out.clear_output(wait=True)
            display(ctl.fig)

    for w in [fam, *sliders.values(), *drops.values()]:
        w.observe(redraw, names="value")
    redraw()
    controls = W.VBox([fam, *drops.values(), *sliders.values()])
    return W.HBox([controls, out]), ctl

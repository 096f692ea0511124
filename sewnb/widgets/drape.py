"""Notebook 07 helpers: a demo garment, drape-and-render, and the body-measurement widget.

Widget pattern (docs/ARCHITECTURE.md §3): :func:`drape_on_body` is the pure compute function,
:class:`DrapeController` updates matplotlib artists, :func:`measurement_widget` returns
``(widget, controller)`` so tests can set ``slider.value`` and check what changed.
"""
from __future__ import annotations

import numpy as np

from ..pattern import Edge, Panel, Pattern, Stitch
from ..sim.body import MEAN_ALL, Body, key_levels
from .figure import FigureView


def demo_skirt(length: float = 45.0, flare: float = 12.0, ease: float = 8.0) -> Pattern:
    """A two-panel A-line skirt for mean_all: waist edges labelled ``lower_interface``,
    side seams stitched, front at z = +25, back at z = -20 (GarmentCode placement)."""
    top = (MEAN_ALL["hips"] + ease) / 2
    bottom = top + 2 * flare
    y0 = float(key_levels(MEAN_ALL)["waist"]) - length

    def panel(name, z, cw):
        v = np.array([[-bottom / 2, 0], [bottom / 2, 0], [top / 2, length], [-top / 2, length]])
        edges = [Edge(0, 1), Edge(1, 2), Edge(2, 3, label="lower_interface"), Edge(3, 0)]
        if cw:  # back panels: mirrored (CW loop, outward normal -Z), rotation 0
            v[:, 0] *= -1
        return Panel(name, v, edges, translation=np.array([0.0, y0, z]), rotation=np.zeros(3))

    front, back = panel("skirt_front", 25.0, False), panel("skirt_back", -20.0, True)
    return Pattern("demo_skirt", {"skirt_front": front, "skirt_back": back},
                   [Stitch(("skirt_front", 1), ("skirt_back", 3)), Stitch(("skirt_front", 3), ("skirt_back", 1))])


def drape_on_body(pattern, measurements: dict | None = None, resolution: float = 4.0, max_frames: int = 250,
                  grid_spacing: float = 1.0):
    """Pure compute: (body, garment mesh, drape result, DSR row) for one set of measurements
    (the body SDF grid at ``grid_spacing`` cm; coarser re-bakes faster for new bodies)."""
    from ..sim.body import drape_body
    from ..sim.config import DrapeConfig
    from ..sim.drape import place_and_drape
    from ..sim.dsr import Thresholds, check
    from ..sim.panel_mesh import garment_mesh

    cfg = DrapeConfig(resolution=resolution, max_frames=max_frames)
    gm = garment_mesh(pattern, resolution)
    body = drape_body(gm.panel_names, Body(measurements), cfg.pants_apart)  # legs apart for pants
    grid = body.grid(grid_spacing)
    gm, res = place_and_drape(gm, body, grid, cfg)  # pre-wrapped round the body, as `drape` does
    return body, gm, res, check(gm, res, grid, Thresholds(resolution=resolution))


def garment_trimesh(gm, x):
    import trimesh

    v, f, _ = gm.welded(x)
    return trimesh.Trimesh(v, f, process=False)


class DrapeController(FigureView):
    """Re-drapes the pattern when a measurement changes and redraws front/back images (shown
    through ``output`` once the builder sets it; ``n_updates`` counts the redraws)."""

    def __init__(self, pattern, names=("waist", "hips", "height"), resolution: float = 6.0, size: int = 128):
        import matplotlib.pyplot as plt

        self.pattern, self.names, self.resolution, self.size = pattern, tuple(names), resolution, size
        self.measurements = {k: MEAN_ALL[k] for k in self.names}
        self.fig, self.axes = plt.subplots(1, 2, figsize=(6, 3.2))
        blank = np.ones((size, size, 3))
        self.images = [ax.imshow(blank) for ax in self.axes]
        for ax, t in zip(self.axes, ("front", "back")):
            ax.set_title(t)
            ax.axis("off")
        self.text = self.fig.suptitle("")
        self.row = None
        self.n_updates = 0
        self.output = None  # an ipywidgets.Output set by measurement_widget
        self.update()

    def update(self, **changes):
        from ..sim.render import render

        self.measurements.update(changes)
        body, gm, res, row = drape_on_body(self.pattern, dict(self.measurements), self.resolution, grid_spacing=2.0)
        self.row = row
        meshes = [body.mesh(2.0), garment_trimesh(gm, res.x)]
        for im, view in zip(self.images, ("front", "back")):
            im.set_data(render(meshes, view, self.size))
        status = "ok" if not row["failures"] else ",".join(row["failures"])
        self.text.set_text(" ".join(f"{k}={v:.0f}" for k, v in self.measurements.items()) + f" | {status}")
        self.fig.canvas.draw_idle()
        self.n_updates += 1
        self._redraw()
        return row


def measurement_widget(pattern=None, names=("waist", "hips"), resolution: float = 6.0, size: int = 128):
    """Sliders for body measurements that re-drape ``pattern`` at a coarse resolution.

    Returns ``(widget, controller)``; ``widget.children`` are the sliders (in ``names`` order),
    then the output that shows the images."""
    import ipywidgets as W
    import matplotlib.pyplot as plt

    ctrl = DrapeController(pattern or demo_skirt(), names, resolution, size)
    plt.close(ctrl.fig)  # shown through the Output widget only
    sliders = []
    for k in names:
        v = MEAN_ALL[k]
        s = W.FloatSlider(value=v, min=0.8 * v, max=1.2 * v, step=0.02 * v, description=k, continuous_update=False)
        s.observe(lambda ch, k=k: ctrl.update(**{k: ch["new"]}), names="value")
        sliders.append(s)
    out = W.Output()
    ctrl.output = out
    ctrl._redraw()
    return W.VBox([*sliders, out]), ctrl

"""Notebook 05's widget: draw a garment by seed and scrub its flow trajectory step by step.

Three pieces (docs/ARCHITECTURE.md §3): :func:`garment_trajectory` and :func:`decode_estimate`
compute; :class:`FlowScrubber` owns the figure and redraws it; :func:`flow_widget` builds the
controls and returns ``(widget, controller)``, so a test can set a control and check the effect.

At step i of the ODE the state is ``x_t`` (t = i / steps); the clean estimate
``x̂1 = x_t + (1 − t) v`` is what the model currently believes the garment will be. The widget
decodes x̂1 (VAE → mesh → edges → placement) and shows it flat and placed in 3D: early steps
show a blurred average garment, late steps the garment the sample settles on. The panel count
is drawn first (from the training garments' distribution), so it stays fixed along the path.
"""
from __future__ import annotations

import numpy as np
import torch

from .figure import FigureView


def garment_trajectory(bundle, seed: int, steps: int = 16, method: str | None = None) -> list:
    """``[(t, x_t, x̂1), ...]`` (``steps + 1`` entries, tensors (1, N, D)) of one garment drawn with
    ``seed`` (its panel count drawn as :func:`sewnb.flow.generate.sample_tokens` draws it)."""
    from ..flow.generate import finish, panel_counts, slot_mask
    from ..flow.path import trajectory

    mask = slot_mask(panel_counts(bundle, 1, seed), bundle.max_panels)
    g = torch.Generator().manual_seed(int(seed))
    shape = (1, bundle.max_panels, bundle.layout.dim)
    traj = trajectory(bundle.model, shape, steps=steps, method=method or bundle.sampling["method"], generator=g,
                      mask=mask)
    return [(t, finish(x_t, mask), finish(x1_hat, mask)) for t, x_t, x1_hat in traj]


def decode_estimate(bundle, x1_hat) -> dict:
    """One decoded clean estimate (no stitches: they would not change the picture)."""
    from ..flow.decode import decode_tokens

    x = x1_hat.numpy() if isinstance(x1_hat, torch.Tensor) else np.asarray(x1_hat)
    return decode_tokens(x, bundle.vae, bundle.stats, bundle.layout, bundle.sampling.get("threshold", 0.0),
                         stitch=False)[0]


class FlowScrubber(FigureView):
    """Owns the figure (flat layout | 3D placement); :meth:`set_seed` draws a new trajectory,
    :meth:`set_step` shows the decoded clean estimate of one step. ``state`` holds what the last
    update drew; decoded steps are cached per (seed, step)."""

    def __init__(self, bundle, steps: int = 16, seed: int = 0):
        import matplotlib.pyplot as plt

        self.bundle, self.steps = bundle, int(steps)
        self.fig = plt.figure(figsize=(10, 4.2))
        self.ax2d = self.fig.add_subplot(1, 2, 1)
        self.ax3d = self.fig.add_subplot(1, 2, 2, projection="3d")
        self.cache: dict = {}
        self.state: dict = {}
        self.n_updates = 0
        self.output = None  # an ipywidgets.Output set by the builder
        self.seed, self.step, self.traj = None, self.steps, []
        self.set_seed(seed)

    def set_seed(self, seed: int):
        self.seed = int(seed)
        self.traj = garment_trajectory(self.bundle, self.seed, self.steps)
        return self.set_step(self.step)

    def decoded(self, step: int) -> dict:
        key = (self.seed, int(step))
        if key not in self.cache:
            self.cache[key] = decode_estimate(self.bundle, self.traj[int(step)][2])
        return self.cache[key]

    def set_step(self, step: int):
        from ..pattern.export import plot_pattern_2d, plot_pattern_3d

        self.step = int(np.clip(step, 0, self.steps))
        t, _, _ = self.traj[self.step]
        d = self.decoded(self.step)
        self.ax2d.clear()
        self.ax3d.clear()
        p = d["pattern"]
        if p is not None:
            plot_pattern_2d(p, ax=self.ax2d, edge_numbers=False, stitches=False)
            plot_pattern_3d(p, ax=self.ax3d, stitches=False)
        self.ax2d.set_title(f"decoded x̂1 at t = {t:.2f}: {d['n_slots']} panels", fontsize=9)
        self.ax3d.set_title("placed in 3D (T, R of each token)", fontsize=9)
        self.fig.suptitle(f"seed {self.seed}, step {self.step} of {self.steps}", fontsize=10)
        self.n_updates += 1
        self.state = dict(seed=self.seed, step=self.step, t=t, n_panels=0 if p is None else p.n_panels,
                          n_slots=d["n_slots"], failed=list(d["failed"]))
        self._redraw()
        return d



def flow_widget(bundle, steps: int = 16, seed: int = 0):
    """Seed box, step slider and the figure; returns ``(widget, controller)``.

    ``widget.children``: [seed, step, output]."""
    import ipywidgets as W
    import matplotlib.pyplot as plt

    ctl = FlowScrubber(bundle, steps, seed)
    plt.close(ctl.fig)  # shown through the Output widget only
    seed_box = W.BoundedIntText(value=seed, min=0, max=10**6, description="seed")
    step = W.IntSlider(value=ctl.step, min=0, max=steps, description="ODE step", continuous_update=False)
    out = W.Output()
    ctl.output = out
    seed_box.observe(lambda ch: ctl.set_seed(ch["new"]), names="value")
    step.observe(lambda ch: ctl.set_step(ch["new"]), names="value")
    ctl._redraw()
    return W.VBox([seed_box, step, out]), ctl

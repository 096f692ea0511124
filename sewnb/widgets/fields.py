"""Widgets and helpers of notebooks 02 (fields and samples) and 04 (meshing and edges).

Each widget is three pieces (docs/ARCHITECTURE.md §3): a pure compute function (:func:`field_images`,
:func:`mesh_stages`), a controller that updates matplotlib artists (:class:`FieldsController`,
:class:`MeshingController`) and a builder returning ``(widget, controller)``
(:func:`fields_widget`, :func:`meshing_widget`) so a test can set ``controller.<control>.value``
and check what changed.
"""
from __future__ import annotations

import numpy as np

from ..implicit import fields as F
from ..implicit import meshing as M
from ..pattern.folders import find_specs


# ----------------------------------------------------------------------------- panels to look at
def sample_panels(limit: int = 12, max_patterns: int = 3):
    """``(panels {"pattern/panel": Panel}, source)`` from sewnb's sample patterns, else the real GCD
    samples, else :func:`sewnb.implicit.fields.demo_panel` (built in code)."""
    from ..core import config
    from ..pattern import load_pattern

    sources = [("sewnb sample patterns", config.patterns_dir())]
    shared = config.shared_data_dir()
    if shared is not None:
        sources.append(("real GCD samples", shared / "gcd_samples"))
    for what, root in sources:
        files = find_specs(root)[:max_patterns] if root.is_dir() else []
        panels = {}
        for f in files:
            pat = load_pattern(f)
            for n in pat.panel_order:
                panels[f"{pat.name}/{n}"] = pat.panels[n]
        if panels:
            keys = sorted(panels, key=lambda k: -panels[k].area())        # big to small: cuffs last
            pick = keys[:: max(1, len(keys) // limit)][: limit - 1] + [keys[-1]]
            return {k: panels[k] for k in dict.fromkeys(pick)}, what
    p = F.demo_panel()
    return {p.name: p}, "a panel built in code"


def load_vae(name: str | None = None):
    """``(vae, info)`` of a trained panel VAE in ``data_samples/checkpoints`` (the first whose name
    starts with "vae" unless ``name``), or ``(None, message)`` when none is shipped yet."""
    from ..core import config
    from ..core.errors import CheckpointError
    from ..learn import checkpoints
    from ..models.vae import build_vae

    root = config.checkpoint_dir()
    names = [name] if name else sorted(p.name for p in root.glob("vae*") if p.is_dir()) if root.is_dir() else []
    for n in names:
        try:
            return checkpoints.load(n, build_vae)
        except CheckpointError as e:
            return None, f"checkpoint {n!r} could not be loaded: {e}"
    return None, f"no VAE checkpoint in {root} yet (train one with `python -m sewnb train vae ...`)"


def small_decoder(z_dim: int = 4, seed: int = 0):
    """A small MLP decoder ``f(x, z) -> (d_c, d_p)`` (float64) for Eq. 7 demos without a trained
    VAE: a circle SDF bent by ``0.15 tanh(MLP(x, z))``; ``d_p`` a softplus output."""
    import torch

    class Decoder(torch.nn.Module):
        def __init__(self):
            super().__init__()
            g = torch.Generator().manual_seed(seed)
            self.net = torch.nn.Sequential(torch.nn.Linear(2 + z_dim, 32), torch.nn.Tanh(), torch.nn.Linear(32, 2))
            for prm in self.net.parameters():
                prm.data = torch.randn(prm.shape, generator=g) * 0.5
            self.double()

        def forward(self, x, z):
            h = self.net(torch.cat([x, z[:, None, :].expand(-1, x.shape[1], -1)], -1))
            return torch.stack([x.norm(dim=-1) - 0.5 + 0.15 * torch.tanh(h[..., 0]),
                                torch.nn.functional.softplus(h[..., 1])], -1)

    return Decoder()


# ----------------------------------------------------------------------------- notebook 02
def field_images(panel, resolution: int = 128) -> dict:
    """Exact d_c and d_p of a panel on a ``resolution``² grid over [-1,1]² (normalized frame)."""
    frame, poly, ends = F.panel_outline(panel)
    xs = np.linspace(-1, 1, resolution)
    X, Y = np.meshgrid(xs, xs)
    q = np.c_[X.ravel(), Y.ravel()]
    return dict(dc=F.sdf(q, poly).reshape(X.shape), dp=F.udf(q, ends).reshape(X.shape), polygon=poly,
                endpoints=ends, frame=frame, xs=xs)


class FieldsController:
    """d_c and d_p heat maps (zero level, endpoints) and the query sample cloud of one panel."""

    def __init__(self, figsize=(13, 4.2)):
        import matplotlib.pyplot as plt

        self.fig, self.axes = plt.subplots(1, 3, figsize=figsize)
        self.images, self.contours, self.panel = {}, [], None
        self.counts = (0, 0, 0)
        self.redraws = 0
        plt.close(self.fig)

    def show_panel(self, panel, resolution: int = 128):
        im = field_images(panel, resolution)
        self.panel, self.current = panel, im
        for ax, key, cmap, title in ((self.axes[0], "dc", "RdBu_r", "$d_c$ (SDF, Eq. 1)"),
                                     (self.axes[1], "dp", "magma", "$d_p$ (UDF, Eq. 2)")):
            v = np.abs(im[key]).max()
            if key not in self.images:
                self.images[key] = ax.imshow(im[key], origin="lower", extent=(-1, 1, -1, 1), cmap=cmap)
                self.fig.colorbar(self.images[key], ax=ax, shrink=0.8)
                ax.set_title(title)
            self.images[key].set_data(im[key])
            self.images[key].set_clim(-v if key == "dc" else 0, v)
        for c in self.contours:
            c.remove()
        self.contours = [ax.contour(im["xs"], im["xs"], im["dc"], levels=[0], colors="k", linewidths=1)
                         for ax in self.axes[:2]]
        for ax in self.axes[:2]:
            for art in list(ax.collections):
                if art.get_label() == "endpoints":
                    art.remove()
            ax.scatter(*im["endpoints"].T, s=14, c="lime", edgecolors="k", zorder=3, label="endpoints")

    def show_samples(self, mix: F.QueryMix, n: int = 1500, seed: int = 0):
        rng = np.random.default_rng(seed)
        im = self.current
        q = F.sample_queries(im["polygon"], im["endpoints"], n, mix, rng)
        self.counts = mix.counts(n)
        self.samples = q
        ax = self.axes[2]
        ax.clear()
        d = F.sdf(q, im["polygon"])
        ax.scatter(*q.T, s=2, c=np.sign(d), cmap="coolwarm", vmin=-1, vmax=1)
        ax.plot(*np.vstack([im["polygon"], im["polygon"][:1]]).T, "k-", lw=0.8)
        ax.set(xlim=(-1, 1), ylim=(-1, 1), aspect="equal",
               title=f"queries: {self.counts[0]} uniform, {self.counts[1]} boundary, {self.counts[2]} endpoint")
        self.redraws += 1


def fields_widget(panels: dict, n_query: int = 1500):
    """``(widget, controller)``: panel dropdown and query-mix sliders (controller.panel_picker,
    controller.sliders["uniform" | "near_boundary" | "near_endpoint"])."""
    import ipywidgets as W
    from IPython.display import display

    ctl = FieldsController()
    out = W.Output()
    pick = W.Dropdown(options=list(panels), description="panel", layout=W.Layout(width="380px"))
    sliders = {k: W.FloatSlider(value=v, min=0.0, max=1.0, step=0.05, description=k, continuous_update=False,
                                style={"description_width": "initial"})
               for k, v in (("uniform", 0.25), ("near_boundary", 0.5), ("near_endpoint", 0.25))}
    ctl.panel_picker, ctl.sliders, ctl.output = pick, sliders, out

    def redraw_samples(*_):
        w = [s.value for s in sliders.values()]
        ctl.show_samples(F.QueryMix(*w) if sum(w) > 0 else F.QueryMix(), n_query)
        with out:
            out.clear_output(wait=True)
            display(ctl.fig)

    def redraw_panel(*_):
        ctl.show_panel(panels[pick.value])
        redraw_samples()

    pick.observe(redraw_panel, names="value")
    for s in sliders.values():
        s.observe(redraw_samples, names="value")
    redraw_panel()
    return W.VBox([W.HBox([pick, *sliders.values()]), out]), ctl


# ----------------------------------------------------------------------------- notebook 04
def mesh_stages(field_fn, resolution: int = 64, eps: float = 0.03, **kw) -> dict:
    """The meshing stages of one panel (batch of 1): the grid's kept faces before projection,
    the final mesh (:class:`PanelMesh`), endpoint candidates and where descent took them."""
    import torch

    V, Fc = M.grid_mesh(resolution)
    vals = M.grid_values(field_fn, 1, resolution, kw.get("dtype") or torch.float32, eps)[0]
    kept = Fc[(vals[:, 0][Fc] <= 0).any(1)]
    mesh = M.extract_meshes(field_fn, 1, resolution=resolution, eps=eps, **kw)[0]
    return dict(grid=V, kept_faces=kept, mesh=mesh, candidates=V[vals[:, 1] < eps],
                converged=mesh.info.get("converged", np.zeros((0, 2))), resolution=resolution)


class MeshingController:
    """Three axes: kept grid faces, the projected mesh with its loop, endpoints and edges."""

    def __init__(self, figsize=(13, 4.4)):
        import matplotlib.pyplot as plt

        self.fig, self.axes = plt.subplots(1, 3, figsize=figsize)
        self.stages = None
        self.redraws = 0
        plt.close(self.fig)

    def draw(self, stages: dict, polygon=None):
        self.stages = stages
        a0, a1, a2 = self.axes
        for ax in self.axes:
            ax.clear()
            ax.set(xlim=(-1, 1), ylim=(-1, 1), aspect="equal")
        V, kept, m = stages["grid"], stages["kept_faces"], stages["mesh"]
        a0.triplot(V[:, 0], V[:, 1], kept, lw=0.3, color="tab:orange")
        a0.set_title(f"grid {stages['resolution']}²: {len(kept)} kept faces")
        if len(m.faces):
            a1.triplot(m.vertices[:, 0], m.vertices[:, 1], m.faces, lw=0.3, color="0.6")
            a1.plot(*np.vstack([m.boundary(), m.boundary()[:1]]).T, "-", color="tab:purple", lw=1.2)
        a1.set_title(f"projected: loop of {len(m.loop)} vertices")
        for ax in (a1, a2):
            if polygon is not None:
                ax.plot(*np.vstack([polygon, polygon[:1]]).T, "k--", lw=0.6)
        a2.scatter(*stages["candidates"].T, s=3, c="0.7", label="$d_p<\\epsilon$")
        if len(stages["converged"]):
            a2.scatter(*stages["converged"].T, s=6, c="tab:red", label="after descent")
        for k in range(m.n_edges):
            a2.plot(*m.edge_polyline(k).T, lw=1.6)
        if m.n_edges:
            a2.scatter(*m.centres.T, s=30, marker="x", c="k", label="DBSCAN centres", zorder=4)
        a2.legend(loc="lower right", fontsize=7)
        a2.set_title(f"{m.n_edges} endpoints -> {m.n_edges} edges")
        self.redraws += 1


def meshing_widget(panels: dict):
    """``(widget, controller)``: panel dropdown, grid resolution and ε sliders
    (controller.panel_picker, controller.resolution, controller.eps) on exact fields."""
    import ipywidgets as W
    from IPython.display import display

    ctl = MeshingController()
    out = W.Output()
    pick = W.Dropdown(options=list(panels), description="panel", layout=W.Layout(width="380px"))
    res = W.IntSlider(value=64, min=24, max=160, step=8, description="resolution", continuous_update=False)
    eps = W.FloatSlider(value=0.04, min=0.01, max=0.1, step=0.005, description="ε", continuous_update=False,
                        readout_format=".3f")
    ctl.panel_picker, ctl.resolution, ctl.eps, ctl.output = pick, res, eps, out

    def redraw(*_):
        field = F.ExactField([panels[pick.value]])
        ctl.draw(mesh_stages(field, res.value, eps.value), polygon=field.polygons[0])
        with out:
            out.clear_output(wait=True)
            display(ctl.fig)

    for w in (pick, res, eps):
        w.observe(redraw, names="value")
    redraw()
    return W.VBox([W.HBox([pick, res, eps]), out]), ctl

"""Latent explorer for notebook 03: slide between two panels' latents, or along PCA directions.

Three layers (the widget convention of docs/ARCHITECTURE.md §3):

* pure compute -- :func:`interpolate`, :func:`pca_basis` / :func:`pca_latent`, :func:`decode_view`
  (the decoded d_c / d_p on a grid, plus the mesh loop and the endpoints for one latent);
* :class:`LatentExplorer` -- a controller that owns a matplotlib figure (d_c heat map with the
  zero level, the meshed loop, the endpoints, the d_p heat map) and updates its artists;
* :func:`build_latent_explorer` -- ipywidgets (two panel pickers, an interpolation slider, PCA
  sliders) wired to the controller; returns ``(widget, controller)`` so tests can set
  ``slider.value`` and assert on ``controller.state``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from .figure import FigureView


# ----------------------------------------------------------------------------- pure compute
def interpolate(z_a: torch.Tensor, z_b: torch.Tensor, t: float) -> torch.Tensor:
    """Linear interpolation ``(1 - t) z_a + t z_b``."""
    return (1.0 - t) * z_a + t * z_b


@dataclass
class PCABasis:
    mean: np.ndarray        # (D,)
    components: np.ndarray  # (k, D) orthonormal rows
    std: np.ndarray         # (k,) standard deviation of the latents along each component
    explained: np.ndarray   # (k,) fraction of variance


def pca_basis(Z, k: int = 3) -> PCABasis:
    """Principal directions of latents ``Z`` (P, D) by SVD of the centred matrix."""
    Z = np.asarray(Z, dtype=np.float64)
    mean = Z.mean(0)
    _, s, vt = np.linalg.svd(Z - mean, full_matrices=False)
    k = min(k, len(s))
    var = s ** 2 / max(1, len(Z) - 1)
    return PCABasis(mean, vt[:k], np.sqrt(var[:k]), var[:k] / max(var.sum(), 1e-30))


def pca_latent(basis: PCABasis, coeffs, origin=None) -> torch.Tensor:
    """``origin + sum_i coeffs_i * std_i * component_i`` (coefficients in standard deviations)."""
    origin = basis.mean if origin is None else np.asarray(origin, dtype=np.float64)
    c = np.asarray(coeffs, dtype=np.float64)[: len(basis.std)]
    z = origin + (c * basis.std[: len(c)]) @ basis.components[: len(c)]
    return torch.as_tensor(z, dtype=torch.float32)[None]


@dataclass
class View:
    dc: np.ndarray         # (R, R) d_c on the grid (rows = y)
    dp: np.ndarray         # (R, R) d_p on the grid
    loop: np.ndarray       # (L, 2) meshed boundary loop, normalized units
    endpoints: np.ndarray  # (K, 2)
    area: float            # of the loop, normalized units


def decode_view(model, z: torch.Tensor, resolution: int = 96, mesh_resolution: int = 64) -> View:
    """Decode one latent (1, D): the two fields on a ``resolution``^2 grid, and its mesh (with the
    mesher settings of the model's design, :func:`sewnb.implicit.evaluate.mesh_settings`)."""
    from ..implicit.evaluate import mesh_settings
    from ..implicit.meshing import extract_meshes

    g = np.linspace(-1, 1, resolution)
    xy = np.stack(np.meshgrid(g, g), -1).reshape(1, -1, 2)
    with torch.no_grad():
        f = model.decode(torch.as_tensor(xy, dtype=torch.float32), z).numpy()[0]
    mesh = extract_meshes(model.field_fn(z), 1, **{**mesh_settings(model), "resolution": mesh_resolution})[0]
    loop = mesh.boundary() if len(mesh.loop) else np.zeros((0, 2))
    return View(f[:, 0].reshape(resolution, resolution), f[:, 1].reshape(resolution, resolution), loop,
                np.asarray(mesh.endpoints).reshape(-1, 2), abs(mesh.area()) if len(mesh.loop) else 0.0)


# ----------------------------------------------------------------------------- controller
class LatentExplorer(FigureView):
    """Owns the figure; :meth:`show` draws a latent, :meth:`set_pair` / :meth:`set_t` /
    :meth:`set_pca` change it. ``state`` holds what the last update drew."""

    def __init__(self, model, latents: torch.Tensor, names: list[str], basis: PCABasis | None = None,
                 resolution: int = 96, mesh_resolution: int = 64):
        import matplotlib.pyplot as plt

        self.model, self.latents, self.names = model, latents, list(names)
        self.basis = basis or pca_basis(latents.numpy(), k=3)
        self.resolution, self.mesh_resolution = resolution, mesh_resolution
        self.a, self.b, self.t = 0, min(1, len(names) - 1), 0.0
        self.coeffs = np.zeros(len(self.basis.std))
        self.fig, (self.ax_c, self.ax_p) = plt.subplots(1, 2, figsize=(8.5, 4))
        blank = np.zeros((resolution, resolution))
        kw = dict(extent=(-1, 1, -1, 1), origin="lower")
        self.im_c = self.ax_c.imshow(blank, cmap="RdBu_r", vmin=-0.5, vmax=0.5, **kw)
        self.im_p = self.ax_p.imshow(blank, cmap="magma", vmin=0, vmax=0.3, **kw)
        (self.loop_line,) = self.ax_c.plot([], [], "k-", lw=1.2, label="mesh loop (d_c = 0)")
        (self.ends_c,) = self.ax_c.plot([], [], "o", color="gold", mec="k", ms=6, label="endpoints")
        (self.ends_p,) = self.ax_p.plot([], [], "o", color="cyan", mec="k", ms=5)
        self.ax_c.set_title("d_c (signed distance)")
        self.ax_p.set_title("d_p (distance to endpoints)")
        self.ax_c.legend(loc="lower left", fontsize=7)
        self.fig.colorbar(self.im_c, ax=self.ax_c, shrink=0.8)
        self.fig.colorbar(self.im_p, ax=self.ax_p, shrink=0.8)
        self.fig.tight_layout()
        self.state: dict = {}
        self.n_updates = 0
        self.output = None  # an ipywidgets.Output set by the builder

    def current_latent(self) -> torch.Tensor:
        z = interpolate(self.latents[self.a:self.a + 1], self.latents[self.b:self.b + 1], self.t)
        if np.any(self.coeffs):
            z = z + pca_latent(self.basis, self.coeffs, origin=np.zeros_like(self.basis.mean))
        return z

    def show(self, z: torch.Tensor | None = None) -> View:
        z = self.current_latent() if z is None else z
        v = decode_view(self.model, z, self.resolution, self.mesh_resolution)
        self.im_c.set_data(v.dc)
        self.im_p.set_data(v.dp)
        closed = np.vstack([v.loop, v.loop[:1]]) if len(v.loop) else v.loop
        self.loop_line.set_data(closed[:, 0], closed[:, 1]) if len(closed) else self.loop_line.set_data([], [])
        self.ends_c.set_data(v.endpoints[:, 0], v.endpoints[:, 1])
        self.ends_p.set_data(v.endpoints[:, 0], v.endpoints[:, 1])
        label = f"{self.names[self.a]} -> {self.names[self.b]}  t={self.t:.2f}"
        if np.any(self.coeffs):
            label += "  pca=" + ",".join(f"{c:+.1f}" for c in self.coeffs)
        self.fig.suptitle(label + f"  |  {len(v.endpoints)} edges", fontsize=9)
        self.n_updates += 1
        self.state = dict(a=self.a, b=self.b, t=self.t, coeffs=self.coeffs.copy(), n_edges=len(v.endpoints),
                          area=v.area, loop_points=len(v.loop), z=z.detach().clone(), view=v)
        self._redraw()
        return v


    def set_pair(self, a: int, b: int):
        self.a, self.b = int(a), int(b)
        return self.show()

    def set_t(self, t: float):
        self.t = float(t)
        return self.show()

    def set_pca(self, i: int, value: float):
        self.coeffs[i] = float(value)
        return self.show()


# ----------------------------------------------------------------------------- widget
def build_latent_explorer(model, latents: torch.Tensor, names: list[str], n_pca: int = 3, **kw):
    """ipywidgets UI over a :class:`LatentExplorer`; returns ``(widget, controller)``.

    ``widget.children``: [panel A dropdown, panel B dropdown, t slider, PCA sliders..., output].
    """
    import ipywidgets as W
    import matplotlib.pyplot as plt

    ctl = LatentExplorer(model, latents, names, pca_basis(latents.numpy(), k=n_pca), **kw)
    plt.close(ctl.fig)  # shown through the Output widget only
    options = [(n, i) for i, n in enumerate(names)]
    dd_a = W.Dropdown(options=options, value=ctl.a, description="panel A")
    dd_b = W.Dropdown(options=options, value=ctl.b, description="panel B")
    t = W.FloatSlider(value=0.0, min=0.0, max=1.0, step=0.05, description="A -> B", continuous_update=False)
    pcs = [W.FloatSlider(value=0.0, min=-3.0, max=3.0, step=0.25, continuous_update=False,
                         description=f"PC{i + 1} ({100 * ctl.basis.explained[i]:.0f}%)")
           for i in range(len(ctl.basis.std))]
    out = W.Output()
    ctl.output = out
    dd_a.observe(lambda ch: ctl.set_pair(ch["new"], ctl.b), names="value")
    dd_b.observe(lambda ch: ctl.set_pair(ctl.a, ch["new"]), names="value")
    t.observe(lambda ch: ctl.set_t(ch["new"]), names="value")
    for i, s in enumerate(pcs):
        s.observe(lambda ch, i=i: ctl.set_pca(i, ch["new"]), names="value")
    box = W.VBox([dd_a, dd_b, t, *pcs, out])
    ctl.show()
    return box, ctl

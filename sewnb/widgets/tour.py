"""The notebook map, the pipeline figure and the garment widget of the tour.

``NOTEBOOKS`` is the single list of the tutorial's notebooks (number, slug, title, paper section).
Numbers are contiguous; an entry whose file does not exist yet is *planned*.
The hygiene test checks every file in ``notebooks/`` against this list.

The widget follows docs/ARCHITECTURE.md §3: :func:`flat_and_draped` computes, :class:`TourController`
draws, :func:`tour_widget` returns ``(widget, controller)``.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..core.config import REPO_DIR
from .figure import FigureView


@dataclass(frozen=True)
class NotebookEntry:
    number: int
    slug: str
    title: str
    paper: str   # the paper's section / equations it follows

    @property
    def filename(self) -> str:
        return f"{self.number:02d}_{self.slug}.ipynb"

    @property
    def path(self) -> Path:
        return notebooks_dir() / self.filename

    @property
    def status(self) -> str:
        return "ready" if self.path.is_file() else "planned"


NOTEBOOKS = [
    NotebookEntry(0, "tour", "Tour: the pipeline, run modes, the map", "Fig. 2"),
    NotebookEntry(1, "sewing_patterns", "Sewing patterns: panels, edges, stitches, GarmentCode, a generator", "Sec. 3"),
    NotebookEntry(2, "sdf_udf_samples", "Implicit fields: SDF and UDF samples of a panel", "Sec. 3.1, implicit fields"),
    NotebookEntry(3, "panel_vae", "The panel VAE: point-transformer encoder, MLP decoder", "Sec. 3.1, VAE loss"),
    NotebookEntry(4, "meshing_and_edges", "Meshing, endpoints by DBSCAN, differentiable vertices",
                  "Sec. 3.1, inference, Eq. 7"),
    NotebookEntry(5, "latent_flow", "Latent flow matching over panel tokens with a DiT", "Sec. 3.2, flow loss"),
    NotebookEntry(6, "stitch_prediction", "Stitch prediction: edge descriptors and pair logits",
                  "Sec. 3.3, pair logit + BCE"),
    NotebookEntry(7, "draping", "Body, 3D assembly and a differentiable drape", "Sec. 4, DSR"),
    NotebookEntry(8, "image_estimation", "Sewing patterns from images", "Sec. 4.1"),
    NotebookEntry(9, "pattern_completion", "Pattern completion with guided sampling", "Sec. 4.3, recovery + guidance"),
    NotebookEntry(10, "refitting", "Refitting a garment to a new body through the latent space",
                  "Sec. 4.2, refit loss"),
]

PIPELINE = [
    # (box label, column, row) for the pipeline figure (docs/ARCHITECTURE.md §1)
    ("Pattern\n(panels, stitches)", 0, 1), ("SDF/UDF\nsamples", 1, 1), ("panel VAE\nz per panel", 2, 1),
    ("tokens\n[z, T, R]", 3, 1), ("DiT flow\n(± image, ± guidance)", 3, 0), ("meshing +\nendpoints", 2, 0),
    ("edges in 3D", 1, 0), ("stitch model", 0, 0), ("drape on body", 0, 2), ("render", 1, 2), ("estimation", 2, 2),
]
PIPELINE_ARROWS = [(0, 1), (1, 2), (2, 3), (3, 4), (4, 5), (5, 6), (6, 7), (7, 0), (0, 8), (8, 9), (9, 10), (10, 4)]


def notebooks_dir() -> Path:
    return REPO_DIR / "notebooks"


def notebook_table() -> list[dict]:
    return [{"#": f"{e.number:02d}", "notebook": e.filename, "topic": e.title, "paper": e.paper, "status": e.status}
            for e in NOTEBOOKS]


def draw_pipeline(ax=None):
    """The paper's Fig. 2 data flow as boxes and arrows (matplotlib); arrows run between box
    edges, never across a label."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyBboxPatch

    if ax is None:
        _, ax = plt.subplots(figsize=(11, 4.4))
    w, h = 2.2, 0.9  # box size (data units)
    pos = {}
    for i, (label, col, row) in enumerate(PIPELINE):
        x, y = col * 3.0, (2 - row) * 1.6
        pos[i] = (x, y)
        ax.add_patch(FancyBboxPatch((x - w / 2, y - h / 2), w, h, boxstyle="round,pad=0.05",
                                    fc="#eef3fb" if row != 2 else "#f6efe6", ec="#345", zorder=2))
        ax.text(x, y, label, ha="center", va="center", fontsize=9, zorder=3)
    for a, b in PIPELINE_ARROWS:
        (x0, y0), (x1, y1) = pos[a], pos[b]
        if y0 == y1:  # same row: from the side of one box to the side of the next
            sx = 1 if x1 > x0 else -1
            start, end = (x0 + sx * (w / 2 + 0.06), y0), (x1 - sx * (w / 2 + 0.06), y1)
        elif x0 == x1:  # same column: top to bottom
            sy = 1 if y1 > y0 else -1
            start, end = (x0, y0 + sy * (h / 2 + 0.06)), (x1, y1 - sy * (h / 2 + 0.06))
        else:  # across rows and columns: out of the side, round the far side of the target, into it
            sx = 1 if x1 > x0 else -1
            start, end = (x0 + sx * (w / 2 + 0.06), y0), (x1 + sx * (w / 2 + 0.06), y1)
            xm = x1 + sx * (w / 2 + 0.4)
            ax.plot([start[0], xm, xm], [y0, y0, y1], color="#345", lw=1.2, zorder=1)
            start = (xm, y1)
        ax.annotate("", xy=end, xytext=start, zorder=1,
                    arrowprops=dict(arrowstyle="->", color="#345", lw=1.2, shrinkA=0, shrinkB=0))
    ax.set_xlim(-1.5, 11.0)
    ax.set_ylim(-0.8, 4.0)
    ax.set_axis_off()
    ax.set_title("sewnb: the pipeline of the paper (Fig. 2)")
    return ax


# ----------------------------------------------------------------------------- the tour's widget
TOUR_FAMILIES = ("skirt", "pants", "top", "dress", "jumpsuit")


def flat_and_draped(family: str, resolution: float = 8.0, max_frames: int = 150, size: int = 200) -> dict:
    """Pure compute: the default garment of ``family``, draped on the mean_all body at a coarse
    ``resolution`` (cm) for at most ``max_frames`` frames; its front render and its DSR row."""
    from ..garments.assemble import generate_garment
    from ..sim.render import render
    from .drape import drape_on_body, garment_trimesh

    pattern = generate_garment(family)
    body, gm, res, row = drape_on_body(pattern, None, resolution, max_frames=max_frames, grid_spacing=2.0)
    image = render([body.mesh(2.0), garment_trimesh(gm, res.x)], "front", size)
    return {"pattern": pattern, "image": image, "row": row, "frames": int(res.frames)}


class TourController(FigureView):
    """Left: the flat pattern; right: the same garment draped (front view). A family drawn once is
    kept, so picking it again redraws at once; ``n_updates`` counts the redraws."""

    def __init__(self, family: str = "skirt", **drape):
        import matplotlib.pyplot as plt

        self.drape, self.cache, self.n_updates = drape, {}, 0
        self.fig, (self.ax_flat, self.ax_3d) = plt.subplots(1, 2, figsize=(10, 4.2),
                                                            gridspec_kw={"width_ratios": [1.4, 1]})
        plt.close(self.fig)  # shown through the Output widget only
        self.output = None
        self.show(family)

    def show(self, family: str) -> dict:
        from ..pattern.export import plot_pattern_2d

        if family not in self.cache:
            self.cache[family] = flat_and_draped(family, **self.drape)
        d = self.state = {"family": family, **self.cache[family]}
        self.ax_flat.clear()
        plot_pattern_2d(d["pattern"], ax=self.ax_flat, edge_numbers=False)
        self.ax_flat.set_title(f"{family}, flat: {d['pattern'].n_panels} panels, "
                               f"{len(d['pattern'].stitches)} stitches", fontsize=10)
        self.ax_3d.clear()
        self.ax_3d.imshow(d["image"])
        self.ax_3d.set_axis_off()
        status = "static" if not d["row"]["failures"] else ", ".join(d["row"]["failures"])
        self.ax_3d.set_title(f"draped ({d['frames']} frames): {status}", fontsize=10)
        self.n_updates += 1
        self._redraw()
        return d


def tour_widget(family: str = "skirt", **drape):
    """``(widget, controller)``: a garment-family dropdown above the flat and draped garment."""
    import ipywidgets as W

    ctl = TourController(family, **drape)
    pick = W.Dropdown(options=list(TOUR_FAMILIES), value=family, description="garment")
    pick.observe(lambda ch: ctl.show(ch["new"]), names="value")
    out = W.Output()
    ctl.picker, ctl.output = pick, out
    ctl._redraw()
    return W.VBox([pick, out]), ctl

"""The notebook map and the pipeline figure of the tour.

``NOTEBOOKS`` is the single list of the tutorial's notebooks (number, slug, title, paper section).
Numbers are contiguous; an entry whose file does not exist yet is *planned*.
The hygiene test checks every file in ``notebooks/`` against this list.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..core.config import REPO_DIR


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
    """The paper's Fig. 2 data flow as boxes and arrows (matplotlib)."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyBboxPatch

    if ax is None:
        _, ax = plt.subplots(figsize=(11, 4.2))
    pos = {}
    for i, (label, col, row) in enumerate(PIPELINE):
        x, y = col * 3.0, (2 - row) * 1.6
        pos[i] = (x, y)
        ax.add_patch(FancyBboxPatch((x - 1.1, y - 0.45), 2.2, 0.9, boxstyle="round,pad=0.05",
                                    fc="#eef3fb" if row != 2 else "#f6efe6", ec="#345"))
        ax.text(x, y, label, ha="center", va="center", fontsize=9)
    for a, b in PIPELINE_ARROWS:
        (x0, y0), (x1, y1) = pos[a], pos[b]
        ax.annotate("", xy=(x1, y1), xytext=(x0, y0),
                    arrowprops=dict(arrowstyle="->", color="#345", shrinkA=28, shrinkB=28, lw=1.2))
    ax.set_xlim(-1.5, 10.5)
    ax.set_ylim(-0.8, 4.0)
    ax.set_axis_off()
    ax.set_title("sewnb: the pipeline of the paper (Fig. 2) and the module that implements each box")
    return ax

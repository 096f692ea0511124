"""Pattern export: 1:1 SVG sheets, placed-panel meshes (trimesh OBJ/PLY) and matplotlib plots.

Stitches get one label ``S<k>`` and one colour, drawn on both sewn edges, so a reader can
match them by eye.
"""
from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np

from ..core.errors import ConfigError
from ..core.fileio import atomic_write_bytes, atomic_write_text
from .model import Panel, Pattern


# ------------------------------------------------------------------------------ layout
def layout_2d(pattern: Pattern, gap: float = 5.0, row_width: float | None = None) -> dict:
    """Offsets that lay the panels out flat, row by row in panel order (shelf packing).

    Returns ``{name: offset (2,)}``: add it to a panel's 2D points. Rows run left to right,
    the first row on top; ``row_width`` defaults to ~1.5× the square root of the total
    bounding-box area.
    """
    boxes = {n: np.array(p.bbox()) for n, p in pattern.panels.items()}
    if not boxes:
        return {}
    sizes = {n: b[2:] - b[:2] for n, b in boxes.items()}
    if row_width is None:
        area = sum(float(w * h) for w, h in sizes.values())
        row_width = max(1.5 * np.sqrt(area), max(float(s[0]) for s in sizes.values()))
    rows, row, width = [], [], 0.0
    for n in pattern.panels:
        w = float(sizes[n][0])
        if row and width + w > row_width:
            rows.append(row)
            row, width = [], 0.0
        row.append(n)
        width += w + gap
    rows.append(row)
    offsets, top = {}, 0.0
    for row in rows:
        h = max(float(sizes[n][1]) for n in row)
        x = 0.0
        for n in row:
            offsets[n] = np.array([x, top - h]) - boxes[n][:2]
            x += float(sizes[n][0]) + gap
        top -= h + gap
    return offsets


def _edge_mid(panel: Panel, i: int) -> tuple[np.ndarray, np.ndarray]:
    """Midpoint of edge ``i`` and the unit normal pointing into the panel."""
    p = panel.edge_at_fractions(i, [0.45, 0.5, 0.55])
    t = p[2] - p[0]
    t = t / (np.linalg.norm(t) or 1.0)
    left = np.array([-t[1], t[0]])
    return p[1], left if panel.is_ccw else -left


def stitch_colors(n: int) -> list[str]:
    """``n`` distinct hex colours: tab20's dark shades first, then its light ones, cycled."""
    from matplotlib import colormaps
    from matplotlib.colors import to_hex

    cmap = colormaps["tab20"]
    order = list(range(0, 20, 2)) + list(range(1, 20, 2))
    return [to_hex(cmap(order[k % 20])) for k in range(n)]


def _stitch_labels(pattern: Pattern) -> dict:
    """``{(panel, edge): (stitch index, colour)}`` for every stitched edge."""
    cols = stitch_colors(len(pattern.stitches))
    out = {}
    for k, st in enumerate(pattern.stitches):
        for side in st.sides:
            out[side] = (k, cols[k])
    return out


# ------------------------------------------------------------------------------ SVG
def to_svg(pattern: Pattern, path=None, gap: float = 5.0, spacing: float = 0.5, font_cm: float = 1.5,
           margin: float = 5.0) -> str:
    """SVG sheet at 1:1 scale (``width``/``height`` in cm, one user unit = 1 cm).

    Panel outlines with their names, edge numbers inside each edge and stitch labels ``S<k>``
    (same text and colour on both sewn edges) outside. Written atomically when ``path`` is
    given; the SVG text is returned either way.
    """
    offsets = layout_2d(pattern, gap=gap + 2 * font_cm)
    labels = _stitch_labels(pattern)
    polys = {n: p.polygon(spacing=spacing) + offsets[n] for n, p in pattern.panels.items()}
    allp = np.concatenate(list(polys.values())) if polys else np.zeros((1, 2))
    lo = allp.min(0) - margin - 2 * font_cm
    hi = allp.max(0) + margin + 2 * font_cm
    w, h = hi - lo

    def xy(p):  # panel frame (y up) -> SVG (y down)
        return p[0] - lo[0], hi[1] - p[1]

    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w:.3f}cm" height="{h:.3f}cm" '
           f'viewBox="0 0 {w:.3f} {h:.3f}">',
           f"<title>{escape(pattern.name)}</title>",
           f'<g font-family="sans-serif" font-size="{font_cm:.3g}" text-anchor="middle" '
           'dominant-baseline="middle">']
    for name, panel in pattern.panels.items():
        off = offsets[name]
        pts = " ".join("{:.3f},{:.3f}".format(*xy(p)) for p in polys[name])
        out.append(f'<g id="{escape(name)}"><polygon points="{pts}" fill="#f2f2f2" stroke="#222" '
                   'stroke-width="0.15"/>')
        c = xy(polys[name].mean(0))
        out.append(f'<text x="{c[0]:.3f}" y="{c[1]:.3f}" font-size="{1.5 * font_cm:.3g}">{escape(name)}</text>')
        for i in range(panel.n_edges):
            mid, inward = _edge_mid(panel, i)
            p = xy(mid + off + inward * font_cm)
            out.append(f'<text class="edge" x="{p[0]:.3f}" y="{p[1]:.3f}" fill="#555">{i}</text>')
            if (name, i) in labels:
                k, col = labels[(name, i)]
                seam = " ".join("{:.3f},{:.3f}".format(*xy(q)) for q in panel.edge_sample(i, spacing=spacing) + off)
                out.append(f'<polyline class="seam" points="{seam}" fill="none" stroke="{col}" stroke-width="0.4"/>')
                p = xy(mid + off - inward * font_cm)
                out.append(f'<text class="stitch" x="{p[0]:.3f}" y="{p[1]:.3f}" fill="{col}" '
                           f'font-weight="bold">S{k}</text>')
        out.append("</g>")
    out += ["</g>", "</svg>"]
    text = "\n".join(out) + "\n"
    if path is not None:
        atomic_write_text(path, text)
    return text


# ------------------------------------------------------------------------------ meshes
def triangulate_panel(panel: Panel, spacing: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """Earcut triangulation of the panel outline: ``(vertices (m, 2), faces (k, 3))``.

    Faces wind like the panel loop, so their 3D normals point where GarmentCode's loop
    direction says the outside is.
    """
    import trimesh
    from shapely.geometry import Polygon

    v, f = trimesh.creation.triangulate_polygon(Polygon(panel.polygon(spacing=spacing)), engine="earcut")
    v = np.asarray(v, dtype=float)[:, :2]
    f = np.asarray(f, dtype=np.int64)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    flip = (cross > 0) != panel.is_ccw
    f[flip] = f[flip][:, ::-1]
    return v, f


def to_trimesh(pattern: Pattern, spacing: float = 2.0):
    """All panels triangulated and placed in 3D as one ``trimesh.Trimesh``.

    ``mesh.metadata["panel_faces"][name] = (first_face, end_face)`` and
    ``mesh.metadata["face_panel"]`` (per-face panel index in panel order) locate each panel.
    """
    import trimesh

    verts, faces, face_panel, ranges = [], [], [], {}
    nv = nf = 0
    for k, (name, panel) in enumerate(pattern.panels.items()):
        v2, f = triangulate_panel(panel, spacing)
        verts.append(panel.to_world(v2))
        faces.append(f + nv)
        face_panel.append(np.full(len(f), k))
        ranges[name] = (nf, nf + len(f))
        nv += len(v2)
        nf += len(f)
    mesh = trimesh.Trimesh(np.concatenate(verts) if verts else np.zeros((0, 3)),
                           np.concatenate(faces) if faces else np.zeros((0, 3), int), process=False)
    mesh.metadata["panel_faces"] = ranges
    mesh.metadata["face_panel"] = np.concatenate(face_panel) if face_panel else np.zeros(0, int)
    return mesh


def save_mesh(pattern: Pattern, path, spacing: float = 2.0) -> Path:
    """Write the placed, triangulated panels as OBJ or PLY (by suffix), atomically."""
    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in ("obj", "ply"):
        raise ConfigError(f"mesh format must be .obj or .ply, got {path.suffix!r}", file=path)
    data = to_trimesh(pattern, spacing).export(file_type=fmt)
    if isinstance(data, str):
        return atomic_write_text(path, data)
    return atomic_write_bytes(path, data)


# ------------------------------------------------------------------------------ plots
def plot_pattern_2d(pattern: Pattern, ax=None, edge_numbers: bool = True, stitches: bool = True,
                    spacing: float = 0.5, gap: float = 8.0):
    """Flat layout of all panels (cm) with names, edge numbers and matching stitch labels."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(8, 6))
    offsets = layout_2d(pattern, gap=gap)
    labels = _stitch_labels(pattern) if stitches else {}
    for name, panel in pattern.panels.items():
        off = offsets[name]
        p = panel.polygon(spacing=spacing) + off
        ax.fill(p[:, 0], p[:, 1], color="0.93", zorder=0)
        ax.plot(*np.vstack([p, p[:1]]).T, color="0.2", lw=0.8)
        ax.text(*p.mean(0), name, ha="center", va="center", fontsize=7)
        for i in range(panel.n_edges):
            mid, inward = _edge_mid(panel, i)
            if (name, i) in labels:
                k, col = labels[(name, i)]
                e = panel.edge_sample(i, spacing=spacing) + off
                ax.plot(e[:, 0], e[:, 1], color=col, lw=2.0)
                ax.text(*(mid + off - 2.5 * inward), f"S{k}", color=col, fontsize=6, ha="center", va="center")
            if edge_numbers:
                ax.text(*(mid + off + 2.5 * inward), str(i), color="0.4", fontsize=6, ha="center", va="center")
    ax.set_aspect("equal")
    ax.set_xlabel("cm")
    ax.set_title(pattern.name)
    return ax


def plot_pattern_3d(pattern: Pattern, ax=None, spacing: float = 1.0, stitches: bool = True, fill: bool = True):
    """Panels placed around the body; GarmentCode's Y (up) is drawn as matplotlib's z."""
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    if ax is None:
        ax = plt.figure(figsize=(6, 7)).add_subplot(projection="3d")

    def xyz(w):
        return w[:, 0], w[:, 2], w[:, 1]

    allw = []
    for panel in pattern.panels.values():
        w = panel.to_world(panel.polygon(spacing=spacing))
        allw.append(w)
        if fill:
            ax.add_collection3d(Poly3DCollection([np.stack(xyz(w), 1)], alpha=0.25, facecolor="tab:blue",
                                                 edgecolor="none"))
        ax.plot(*xyz(np.vstack([w, w[:1]])), color="0.2", lw=0.6)
    if stitches and pattern.stitches:
        cols = stitch_colors(len(pattern.stitches))
        pts = pattern.stitch_points(n=3)
        for k in range(len(pts)):
            for side in range(2):
                ax.plot(*xyz(pts[k, :, side]), color=cols[k], lw=2.0)
    if allw:
        w = np.concatenate(allw)
        c = (w.max(0) + w.min(0)) / 2
        r = (w.max(0) - w.min(0)).max() / 2
        ax.set_xlim(c[0] - r, c[0] + r)
        ax.set_ylim(c[2] - r, c[2] + r)
        ax.set_zlim(c[1] - r, c[1] + r)
    ax.set_xlabel("x (cm)")
    ax.set_ylabel("z (cm)")
    ax.set_zlabel("y (cm)")
    ax.set_title(pattern.name)
    return ax

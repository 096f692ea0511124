"""Pattern validation: every problem at once, each named by a short stable ``kind``.

Structural kinds (the reader cannot build a panel past them, so :func:`load_pattern` raises):
``unreadable`` (no such file / not text), ``malformed_json``, ``missing_key``, ``bad_type``,
``bad_number`` (NaN/inf/non-numeric/beyond 1e6), ``unknown_curvature``, ``bad_params``
(wrong number of curvature params), ``bad_index`` (edge endpoint not a vertex), ``open_loop``
(consecutive edges do not chain / no edges), ``multiple_loops`` (the loop passes a vertex twice).

Geometric and stitch kinds (the pattern loads; :meth:`Pattern.validate` lists them):
``zero_length_edge``, ``out_of_range`` (an edge or vertex beyond 100 m), ``zero_area``,
``self_intersection``, ``missing_stitch_panel``, ``missing_stitch_edge``, ``edge_in_two_stitches``.
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np

from ..core.errors import PatternError
from .geometry import KINDS

ZERO_LENGTH_CM = 1e-6
ZERO_AREA_CM2 = 1e-3
MAX_EXTENT_CM = 1e4  # 100 m: no garment panel is larger
MAX_ABS = 1e6  # any coordinate, angle or curvature parameter beyond this is a broken number


@dataclass
class Problem:
    kind: str
    message: str
    file: str | None = None
    panel: str | None = None
    edge: int | None = None

    def error(self) -> PatternError:
        return PatternError(self.message, file=self.file, panel=self.panel, edge=self.edge, kind=self.kind)

    def __str__(self) -> str:
        return str(self.error())


def raise_first(problems: list[Problem]) -> None:
    """Raise the first problem as a :class:`PatternError` (with ``.problems`` = all of them)."""
    if not problems:
        return
    err = problems[0].error()
    if len(problems) > 1:
        err = PatternError(f"{problems[0].message} (and {len(problems) - 1} more problem(s))",
                           file=problems[0].file, panel=problems[0].panel, edge=problems[0].edge,
                           kind=problems[0].kind)
    err.problems = problems
    raise err


N_PARAMS = {"line": 0, "quadratic": 1, "cubic": 2}


def panel_structure_problems(panel, file=None) -> list[Problem]:
    """Numbers, curve kinds, vertex indices and the single closed loop of one panel."""
    out = []

    def add(kind, msg, edge=None):
        out.append(Problem(kind, msg, file, panel.name, edge))

    for what, arr in (("vertices", panel.vertices), ("translation", panel.translation), ("rotation", panel.rotation)):
        if not np.all(np.isfinite(arr)):
            add("bad_number", f"{what} contain NaN or infinite values")
        elif arr.size and np.abs(arr).max() > MAX_ABS:
            add("bad_number", f"{what} contain implausibly large values (|x| > {MAX_ABS:g})")
    n = len(panel.vertices)
    if not panel.edges:
        add("open_loop", "panel has no edges")
        return out
    for i, e in enumerate(panel.edges):
        if e.kind not in KINDS:
            add("unknown_curvature", f"unknown curvature type {e.kind!r} (expected one of {', '.join(KINDS)})", i)
            continue
        if not (0 <= e.start < n and 0 <= e.end < n):
            add("bad_index", f"endpoints [{e.start}, {e.end}] are not vertex indices (panel has {n} vertices)", i)
        try:
            p = e.params_array()
            ok = len(p) == 3 if e.kind == "circle" else p.shape == (N_PARAMS[e.kind], 2)
        except (TypeError, ValueError):
            ok, p = False, np.zeros(0)
        if not ok:
            add("bad_params", f"{e.kind} curvature has malformed params {e.params!r}", i)
        elif not np.all(np.isfinite(p)):
            add("bad_number", f"{e.kind} curvature params contain NaN or infinite values", i)
        elif p.size and np.abs(p).max() > MAX_ABS:
            add("bad_number", f"{e.kind} curvature params are implausibly large (|x| > {MAX_ABS:g})", i)
    for i, e in enumerate(panel.edges):
        nxt = panel.edges[(i + 1) % len(panel.edges)]
        if e.end != nxt.start:
            add("open_loop", f"edge ends at vertex {e.end} but the next edge "
                f"({(i + 1) % len(panel.edges)}) starts at vertex {nxt.start}: the loop is not closed", i)
    starts = Counter(e.start for e in panel.edges)
    for v, c in starts.items():
        if c > 1:
            i = next(k for k, e in enumerate(panel.edges) if e.start == v)
            add("multiple_loops", f"vertex {v} starts {c} edges: not a single simple loop", i)
    return out


def _flat(panel, tol_cm: float = 1e-3) -> bool:
    """Whether the panel's outline lies on one line (its points' smallest principal spread is
    under ``tol_cm``): a zero-area panel that is not flat is a self-crossing one (a bow-tie)."""
    p = panel.polygon(spacing=max(float(panel.edge_lengths().sum()) / 256, 1e-3), split_lines=False)
    if len(p) < 3:
        return True
    return float(np.linalg.svd(p - p.mean(0), compute_uv=False)[-1]) / np.sqrt(len(p)) < tol_cm


def panel_geometry_problems(panel, file=None) -> list[Problem]:
    """Zero-length edges, zero area, self-intersection of a structurally sound panel."""
    out = []
    for i in range(panel.n_edges):
        s, e = panel.edge_ends(i)
        if np.linalg.norm(e - s) < ZERO_LENGTH_CM:
            out.append(Problem("zero_length_edge", f"edge endpoints coincide ({s[0]:.4g}, {s[1]:.4g})",
                               file, panel.name, i))
    if out:
        return out
    lengths = panel.edge_lengths()
    if not np.all(lengths < MAX_EXTENT_CM) or np.abs(panel.vertices).max() >= MAX_EXTENT_CM:
        i = int(np.argmax(np.nan_to_num(lengths, nan=np.inf)))
        return [Problem("out_of_range", f"panel is larger than {MAX_EXTENT_CM:g} cm (edge length "
                        f"{lengths[i]:.4g} cm): wrong units or a broken curvature", file, panel.name, i)]
    area = panel.area()
    if area < ZERO_AREA_CM2 and _flat(panel):
        out.append(Problem("zero_area", f"panel encloses {area:.3g} cm² (zero area)", file, panel.name))
    elif area < ZERO_AREA_CM2 or panel.self_intersects():  # lobes of opposite sign cancel: a bow-tie
        out.append(Problem("self_intersection", "panel boundary crosses itself", file, panel.name))
    return out


def stitch_problems(pattern, file=None) -> list[Problem]:
    out = []
    uses = Counter()
    unloaded = set(pattern.meta.get("unloaded_panels", ()))  # already reported by the reader
    for k, st in enumerate(pattern.stitches):
        for side in st.sides:
            name, ei = side
            panel = pattern.panels.get(name)
            if name in unloaded:
                continue
            if panel is None:
                out.append(Problem("missing_stitch_panel", f"stitch {k} names panel {name!r}, which does not exist",
                                   file, name, ei))
            elif not 0 <= ei < panel.n_edges:
                out.append(Problem("missing_stitch_edge", f"stitch {k} names edge {ei}, but the panel has "
                                   f"{panel.n_edges} edges", file, name, ei))
            else:
                uses[side] += 1
    for (name, ei), c in uses.items():
        if c > 1:
            ks = [k for k, st in enumerate(pattern.stitches) if (name, ei) in st.sides]
            out.append(Problem("edge_in_two_stitches", f"edge is sewn by {c} stitches {ks}", file, name, ei))
    return out


def validate_pattern(pattern, file=None) -> list[Problem]:
    """All problems of an in-memory :class:`Pattern` (geometry only for sound panels)."""
    file = None if file is None else str(file)
    out = []
    for panel in pattern.panels.values():
        structural = panel_structure_problems(panel, file)
        out += structural or panel_geometry_problems(panel, file)
    return out + stitch_problems(pattern, file)

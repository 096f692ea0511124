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


SPACING_CM = 0.5  # the outline's sampling for the self-crossing test (as Panel.self_intersects)


def panel_geometry_problems(panel, file=None) -> list[Problem]:
    """Zero-length edges, zero area, self-intersection of a structurally sound panel."""
    return _geometry_problems([panel], file)[0]


def pattern_geometry_problems(panels, file=None) -> list[Problem]:
    """:func:`panel_geometry_problems` of many structurally sound panels, in their order."""
    return [p for per_panel in _geometry_problems(list(panels), file) for p in per_panel]


def _self_crossing(panel, file) -> Problem:
    """The ``self_intersection`` problem of a panel, naming the edge that meets others most."""
    crossing = panel.crossing_edges(SPACING_CM)
    where = ""
    if crossing:
        where = f" at edge {crossing[0]}" + (f" (edges {', '.join(map(str, crossing))} cross)"
                                              if len(crossing) > 1 else " (the edge crosses itself)")
    return Problem("self_intersection", f"panel boundary crosses itself{where}", file, panel.name,
                   crossing[0] if crossing else None)


def _geometry_problems(panels: list, file=None) -> list[list[Problem]]:
    """The geometric problems of each panel, all panels at once: their edges go through each curve
    computation (lengths, area terms, outline points) in one batch per curve kind, and their
    outlines through one vectorised simple-ring test (``shapely.is_simple``), so a pattern costs a
    few numpy calls rather than a few per panel. The tests are :meth:`Panel.edge_lengths`,
    :meth:`Panel.area` and :meth:`Panel.self_intersects` (the outline sampled every
    :data:`SPACING_CM` cm, straight edges as one segment), computed together."""
    import shapely

    from . import geometry as G

    out = [[] for _ in panels]
    if not panels:
        return out
    n_e = np.array([p.n_edges for p in panels])
    off = np.concatenate([[0], np.cumsum(n_e)])
    owner = np.repeat(np.arange(len(panels)), n_e)
    edges = [e for p in panels for e in p.edges]
    kinds = np.array([e.kind for e in edges])
    S = np.concatenate([p.vertices[[e.start for e in p.edges]] for p in panels])
    E = np.concatenate([p.vertices[[e.end for e in p.edges]] for p in panels])
    by_kind = []  # (kind, edge ids, params, starts, ends), built once
    for kind in G.KINDS:
        ids = np.flatnonzero(kinds == kind)
        if len(ids):
            by_kind.append((kind, ids, np.stack([edges[i].params_array() for i in ids]), S[ids], E[ids]))

    def groups(sel):
        for kind, ids, prm, s, e in by_kind:
            m = sel[ids]
            if m.all():
                yield kind, ids, prm, s, e
            elif m.any():
                yield kind, ids[m], prm[m], s[m], e[m]

    alive = np.ones(len(panels), bool)
    for g in np.flatnonzero(np.linalg.norm(E - S, axis=1) < ZERO_LENGTH_CM):
        k = owner[g]
        s = S[g]
        out[k].append(Problem("zero_length_edge", f"edge endpoints coincide ({s[0]:.4g}, {s[1]:.4g})",
                              file, panels[k].name, int(g - off[k])))
        alive[k] = False
    lengths = np.zeros(len(edges))
    for kind, ids, prm, s, e in groups(alive[owner]):
        lengths[ids] = G.curve_length(kind, prm, s, e)
    for k in np.flatnonzero(alive):
        L = lengths[off[k]:off[k + 1]]
        if not np.all(L < MAX_EXTENT_CM) or np.abs(panels[k].vertices).max() >= MAX_EXTENT_CM:
            i = int(np.argmax(np.nan_to_num(L, nan=np.inf)))
            out[k].append(Problem("out_of_range", f"panel is larger than {MAX_EXTENT_CM:g} cm (edge length "
                                  f"{L[i]:.4g} cm): wrong units or a broken curvature", file, panels[k].name, i))
            alive[k] = False
    area = np.zeros(len(panels))
    for kind, ids, prm, s, e in groups(alive[owner]):  # summed per kind, then over kinds, as Panel.signed_area
        area = area + np.bincount(owner[ids], weights=G.curve_area_term(kind, prm, s, e), minlength=len(panels))
    area = np.abs(0.5 * area)
    ring = alive.copy()
    for k in np.flatnonzero(alive & (area < ZERO_AREA_CM2)):
        ring[k] = False
        if _flat(panels[k]):
            out[k].append(Problem("zero_area", f"panel encloses {area[k]:.3g} cm² (zero area)", file,
                                  panels[k].name))
        else:  # lobes of opposite sign cancel: a bow-tie
            out[k].append(_self_crossing(panels[k], file))
    if ring.any():  # the outlines of the rest, as Panel.polygon(SPACING_CM, split_lines=False) samples them
        sel = ring[owner]
        per_cm = np.nan_to_num(lengths / SPACING_CM, nan=0.0, posinf=0.0)
        counts = np.clip(np.ceil(per_cm).astype(np.int64) + 1, 2, G.MAX_POINTS_PER_EDGE)
        counts[kinds == "line"] = 2
        counts = np.where(sel, counts - 1, 0)  # each edge's end point is the next one's start
        idx = np.repeat(np.arange(len(edges)), counts)
        first = np.repeat(np.cumsum(counts) - counts, counts)
        frac = (np.arange(len(idx)) - first) / counts[idx]
        pts = np.empty((len(idx), 2))
        for kind, ids, prm, s, e in groups(sel):
            local = np.full(len(edges), -1)
            local[ids] = np.arange(len(ids))
            m = local[idx] >= 0
            pts[m] = G.arclength_points(kind, prm, s, e, local[idx[m]], frac[m])
        which = np.flatnonzero(ring)
        n_pts = np.bincount(owner[idx], minlength=len(panels))[which]
        big = n_pts >= 3  # fewer than 3 points cannot enclose anything: crossing, as Panel.self_intersects
        keep = np.isin(owner[idx], which[big])
        rank = np.full(len(panels), -1)
        rank[which[big]] = np.arange(int(big.sum()))
        simple = np.ones(len(which), bool)
        if big.any():
            simple[big] = shapely.is_simple(shapely.linearrings(pts[keep], indices=rank[owner[idx[keep]]]))
        simple[~big] = False
        for k in which[~simple]:
            out[k].append(_self_crossing(panels[k], file))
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


def validate_pattern(pattern, file=None, structure: bool = True) -> list[Problem]:
    """All problems of an in-memory :class:`Pattern` (geometry only for sound panels).
    ``structure=False`` leaves out the structural checks, for a pattern the reader has just built
    (it holds only panels that passed them)."""
    file = None if file is None else str(file)
    panels = list(pattern.panels.values())
    structural = [panel_structure_problems(p, file) if structure else [] for p in panels]
    sound = [k for k, s in enumerate(structural) if not s]
    geometric = dict(zip(sound, _geometry_problems([panels[k] for k in sound], file)))
    out = [p for k in range(len(panels)) for p in (structural[k] or geometric[k])]
    return out + stitch_problems(pattern, file)

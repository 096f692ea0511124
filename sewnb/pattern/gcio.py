"""GarmentCode specification JSON ⇄ :class:`Pattern` (docs/ARCHITECTURE.md §4).

Reads GCD specs, GarmentCode's examples (``panel_order`` optional) and legacy templates
(bare-list curvature = quadratic, ``units_in_meter`` ≠ 100 rescaled to cm, absolute curvature
coordinates converted to relative, edge loops not of the form ``[i, (i+1) % n]``). Everything
else read (``parameters``, ``parameter_order``, ``properties``, unknown keys) is kept in
``Pattern.meta`` and written back.

The writer emits a GCD-style spec: vertices renumbered in loop order so that
``edges[i] = [i, (i+1) % n]`` (edge order, hence stitch indices, unchanged),
``curvature_coords: relative``, ``units_in_meter: 100``, ``normalized_edge_loops: true``.
Legacy ``parameters`` blocks are written back untouched (their values stay in the units of
the source template).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..core.errors import PatternError
from ..core.fileio import atomic_write_text
from .geometry import KINDS, abs_to_rel
from .model import Edge, Panel, Pattern, Stitch
from .validate import Problem, panel_structure_problems, raise_first, validate_pattern

PANEL_KEYS = ("translation", "rotation", "vertices", "edges", "label")
PATTERN_KEYS = ("panels", "stitches", "panel_order")
TOP_KEYS = ("pattern", "parameters", "parameter_order", "properties")


def pattern_name(path) -> str:
    stem = Path(path).stem
    return stem[: -len("_specification")] if stem.endswith("_specification") else stem


class _Reader:
    """Builds a Pattern from a spec dict, collecting every structural problem on the way."""

    def __init__(self, file=None):
        self.file = None if file is None else str(file)
        self.problems: list[Problem] = []

    def add(self, kind, message, panel=None, edge=None):
        self.problems.append(Problem(kind, message, self.file, panel, edge))

    def numbers(self, value, shape, what, panel=None, edge=None, shape_kind="bad_type"):
        """``value`` as a float array of ``shape`` (-1 = any length), or None after a problem."""
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            self.add("bad_number", f"{what} must be numbers, got {json.dumps(value)[:60]}", panel, edge)
            return None
        if arr.ndim != len(shape) or any(s not in (-1, a) for s, a in zip(shape, arr.shape)):
            self.add(shape_kind, f"{what} must have shape {shape}, got {arr.shape}", panel, edge)
            return None
        return arr

    # ------------------------------------------------------------------ edges
    def curvature(self, cv, s, e, absolute, scale, panel, i):
        """Edge kind and relative params from a ``curvature`` entry (dict or legacy list)."""
        if cv is None:
            return "line", ()
        if isinstance(cv, list):  # legacy: a bare [u, v] is a quadratic control point
            kind, params = "quadratic", [cv]
        elif isinstance(cv, dict):
            if "type" not in cv:
                self.add("missing_key", "curvature has no 'type'", panel, i)
                return None
            kind, params = cv["type"], cv.get("params")
            if kind not in KINDS:
                self.add("unknown_curvature", f"unknown curvature type {kind!r} (expected one of "
                         f"{', '.join(KINDS)})", panel, i)
                return None
            if params is None and kind != "line":
                self.add("missing_key", f"{kind} curvature has no 'params'", panel, i)
                return None
        else:
            self.add("bad_type", f"curvature must be an object or a list, got {type(cv).__name__}", panel, i)
            return None
        if kind == "line":
            return "line", ()
        if kind == "circle":
            p = self.numbers(params, (3,), f"{kind} curvature params", panel, i, "bad_params")
            if p is None:
                return None
            return "circle", (float(p[0]) * scale, bool(p[1]), bool(p[2]))
        n = 1 if kind == "quadratic" else 2
        p = self.numbers(params, (n, 2), f"{kind} curvature params", panel, i, "bad_params")
        if p is None:
            return None
        if absolute:
            p = abs_to_rel(p * scale, s, e)
        return kind, tuple((float(u), float(v)) for u, v in p)

    # ------------------------------------------------------------------ panels
    def panel(self, name, d, scale, absolute):
        if not isinstance(d, dict):
            self.add("bad_type", f"panel must be an object, got {type(d).__name__}", name)
            return None
        missing = [k for k in ("vertices", "edges") if k not in d]
        for k in missing:
            self.add("missing_key", f"panel has no {k!r}", name)
        if missing:
            return None
        n0 = len(self.problems)
        verts = self.numbers(d["vertices"], (-1, 2), "vertices", name)
        trans = self.numbers(d.get("translation", [0, 0, 0]), (3,), "translation", name)
        rot = self.numbers(d.get("rotation", [0, 0, 0]), (3,), "rotation", name)
        if not isinstance(d["edges"], list):
            self.add("bad_type", "edges must be a list", name)
        if len(self.problems) > n0:
            return None
        verts = verts * scale
        edges = []
        for i, ed in enumerate(d["edges"]):
            if not isinstance(ed, dict) or "endpoints" not in ed:
                self.add("missing_key", "edge has no 'endpoints'", name, i)
                continue
            ends = ed["endpoints"]
            if (not isinstance(ends, list) or len(ends) != 2
                    or not all(isinstance(v, int) and not isinstance(v, bool) for v in ends)):
                self.add("bad_index", f"endpoints must be two vertex indices, got {json.dumps(ends)[:40]}", name, i)
                continue
            a, b = ends
            if not (0 <= a < len(verts) and 0 <= b < len(verts)):
                self.add("bad_index", f"endpoints {ends} are not vertex indices (panel has {len(verts)} vertices)",
                         name, i)
                continue
            kp = self.curvature(ed.get("curvature"), verts[a], verts[b], absolute, scale, name, i)
            if kp is not None:
                edges.append(Edge(a, b, kp[0], kp[1], ed.get("label")))
        if len(self.problems) > n0:
            return None
        panel = Panel(name, verts, edges, trans * scale, rot, d.get("label"))
        problems = panel_structure_problems(panel, self.file)
        self.problems += problems
        return None if problems else panel

    # ------------------------------------------------------------------ stitches
    def stitch(self, k, st):
        if not isinstance(st, list) or len(st) < 2:
            self.add("bad_type", f"stitch {k} must be a list of two sides, got {json.dumps(st)[:60]}")
            return None
        sides = []
        for side in st[:2]:
            if not isinstance(side, dict) or "panel" not in side or "edge" not in side:
                self.add("missing_key", f"stitch {k} side needs 'panel' and 'edge', got {json.dumps(side)[:60]}")
                return None
            if not isinstance(side["edge"], int) or isinstance(side["edge"], bool):
                self.add("bad_index", f"stitch {k} edge must be an integer, got {side['edge']!r}",
                         str(side["panel"]))
                return None
            sides.append((str(side["panel"]), side["edge"]))
        return Stitch(sides[0], sides[1], right_wrong="right_wrong" in st[2:])

    # ------------------------------------------------------------------ pattern
    def header(self, d):
        """``(pattern dict, cm per unit, absolute curvature?)`` of a spec's top level, or None
        (with the problem recorded) when it cannot be read."""
        if not isinstance(d, dict):
            self.add("bad_type", f"a spec must be a JSON object, got {type(d).__name__}")
            return None
        if "pattern" not in d:
            self.add("missing_key", "spec has no 'pattern'")
            return None
        pat = d["pattern"]
        if not isinstance(pat, dict) or "panels" not in pat:
            self.add("missing_key", "'pattern' has no 'panels'")
            return None
        for key, typ in (("properties", dict), ("parameters", dict), ("parameter_order", list)):
            if key in d and not isinstance(d[key], typ):
                self.add("bad_type", f"'{key}' must be a JSON {'object' if typ is dict else 'list'}")
                return None
        props = d.get("properties", {})
        units = props.get("units_in_meter", 100)
        if not isinstance(units, (int, float)) or not math.isfinite(units) or units <= 0:
            self.add("bad_number", f"properties.units_in_meter must be a positive number, got {units!r}")
            return None
        coords = props.get("curvature_coords", "relative")
        if coords not in ("relative", "absolute"):
            self.add("bad_type", f"properties.curvature_coords must be 'relative' or 'absolute', got {coords!r}")
            return None
        if not isinstance(pat["panels"], dict):
            self.add("bad_type", "'pattern.panels' must be an object {name: panel}")
            return None
        return pat, 100.0 / units, coords == "absolute"

    def stitches(self, pat) -> list:
        raw = pat.get("stitches", [])
        if not isinstance(raw, list):
            self.add("bad_type", "'pattern.stitches' must be a list")
            raw = []
        return [s for s in (self.stitch(k, st) for k, st in enumerate(raw)) if s is not None]

    def meta(self, d, pat, broken) -> dict:
        """What the data model does not hold, kept so that a written spec keeps it: parameters,
        properties, unknown keys at every level, the source file, the panels that did not load."""
        meta = {k: d[k] for k in ("parameters", "parameter_order", "properties") if k in d}
        extra = {k: v for k, v in d.items() if k not in TOP_KEYS}
        if extra:
            meta["extra"] = extra
        pextra = {k: v for k, v in pat.items() if k not in PATTERN_KEYS}
        if pextra:
            meta["pattern_extra"] = pextra
        panel_extra = {n: {k: v for k, v in p.items() if k not in PANEL_KEYS}
                       for n, p in pat["panels"].items() if isinstance(p, dict)}
        panel_extra = {n: v for n, v in panel_extra.items() if v}
        if panel_extra:
            meta["panel_extra"] = panel_extra
        if self.file:
            meta["source"] = self.file
        if broken:  # only seen by validate_file: load_pattern raises on these
            meta["unloaded_panels"] = sorted(broken)
        return meta

    def pattern(self, d, name):
        """``(pattern or None, problems)``; the pattern holds only the sound panels."""
        head = self.header(d)
        if head is None:
            return None
        pat, scale, absolute = head
        order = pat.get("panel_order", [])
        if not isinstance(order, list) or not all(isinstance(n, str) for n in order):
            self.add("bad_type", "'pattern.panel_order' must be a list of panel names")
            order = []
        names = [n for n in order if n in pat["panels"]]
        names += [n for n in pat["panels"] if n not in set(names)]
        panels, broken = {}, set()
        for pname in names:
            p = self.panel(pname, pat["panels"][pname], scale, absolute)
            if p is None:
                broken.add(pname)
            else:
                panels[pname] = p
        return Pattern(name, panels, self.stitches(pat), self.meta(d, pat, broken))


def read_pattern_dict(d, file=None, name=None):
    """``(pattern or None, structural problems)`` without raising."""
    r = _Reader(file)
    p = r.pattern(d, name or (pattern_name(file) if file else "pattern"))
    return p, r.problems


MAX_SPEC_BYTES = 64 * 2**20  # the largest GarmentCodeData spec is under 1 MB


def read_pattern_file(path):
    """``(pattern or None, structural problems)`` of a spec file, without raising. Files over
    :data:`MAX_SPEC_BYTES` and JSON nested deeper than Python's parser allows are problems too."""
    path = Path(path)
    try:
        if path.stat().st_size > MAX_SPEC_BYTES:
            return None, [Problem("too_large", f"file is {path.stat().st_size / 2**20:.0f} MB, more than a spec "
                                  f"can be ({MAX_SPEC_BYTES / 2**20:.0f} MB)", str(path))]
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        return None, [Problem("unreadable", f"cannot read file: {e}", str(path))]
    constants = []  # NaN / Infinity literals: checked where they hold numbers, found below elsewhere

    def constant(c):
        constants.append(c)
        return float(c)

    try:
        d = json.loads(text, parse_constant=constant)
    except json.JSONDecodeError as e:
        return None, [Problem("malformed_json", f"invalid JSON: {e.msg} at line {e.lineno} column {e.colno}",
                              str(path))]
    except RecursionError:
        return None, [Problem("malformed_json", "invalid JSON: nested too deeply to be a spec", str(path))]
    pattern, problems = read_pattern_dict(d, file=str(path))
    if constants and pattern is not None and not problems:
        where = _non_finite(d)
        if where is not None:  # e.g. a label: the pattern could never be written back as JSON
            panel = where[2] if where[:2] == ("pattern", "panels") and len(where) > 2 else None
            problems = [Problem("bad_number", f"{'.'.join(map(str, where))} is {_at(d, where)}, not a finite "
                                "value", str(path), panel)]
    return pattern, problems


def _non_finite(d, prefix=()):
    """The path of the first NaN or infinite float in a JSON tree, or None."""
    if isinstance(d, float) and not math.isfinite(d):
        return prefix
    items = d.items() if isinstance(d, dict) else enumerate(d) if isinstance(d, list) else ()
    for k, v in items:
        if (found := _non_finite(v, prefix + (k,))) is not None:
            return found
    return None


def _at(d, path):
    for k in path:
        d = d[k]
    return d


def validate_file(path) -> list[Problem]:
    """Every problem of a spec file: structural ones from the reader, then the pattern's."""
    pattern, problems = read_pattern_file(path)
    if pattern is not None:
        problems = problems + validate_pattern(pattern, file=str(path), structure=False)
    return problems


def load_valid_pattern(path) -> Pattern:
    """Read a spec and check it as ``validate`` does (structure, geometry, stitches): the sound
    :class:`Pattern`, or a :class:`PatternError` naming the file, panel and edge of the first
    problem (``.problems`` holds all). Commands that build on a pattern (reconstruct, drape) read
    through this, so a stitch to a missing edge or a degenerate panel never reaches them. The file
    is parsed once."""
    pattern, problems = read_pattern_file(path)
    if pattern is not None:
        problems = problems + validate_pattern(pattern, file=str(path), structure=False)
    raise_first(problems)
    return pattern


def load_valid_patterns(paths) -> tuple[list, list]:
    """``(patterns, bad)`` of spec files read by :func:`load_valid_pattern`: the sound patterns in
    order, and ``(path, PatternError)`` for each file left out (the error names file, panel, edge)."""
    good, bad = [], []
    for f in paths:
        try:
            good.append(load_valid_pattern(f))
        except PatternError as e:
            bad.append((Path(f), e))
    return good, bad


def pattern_from_dict(d, file=None, name=None) -> Pattern:
    """A Pattern from a spec dict; raises :class:`PatternError` on structural problems."""
    p, problems = read_pattern_dict(d, file, name)
    raise_first(problems)
    return p


def load_pattern(path) -> Pattern:
    """Read a GarmentCode spec (GCD, official example or legacy template); cm after load.

    Raises :class:`PatternError` (naming file, panel, edge) on problems it cannot load past;
    stitch and geometric problems are left to :meth:`Pattern.validate`.
    """
    p, problems = read_pattern_file(path)
    raise_first(problems)
    return p


# ---------------------------------------------------------------------------------- writer
def _edge_dict(edge: Edge, i: int, n: int) -> dict:
    out = {"endpoints": [i, (i + 1) % n]}
    if edge.kind == "circle":
        r, large, right = edge.params
        out["curvature"] = {"type": "circle", "params": [float(r), int(bool(large)), int(bool(right))]}
    elif edge.kind != "line":
        out["curvature"] = {"type": edge.kind, "params": [[float(u), float(v)] for u, v in edge.params]}
    if edge.label is not None:
        out["label"] = edge.label
    return out


def panel_to_dict(panel: Panel) -> dict:
    """GCD panel JSON: vertices in loop order, ``edges[i] = [i, (i+1) % n]``."""
    n = panel.n_edges
    d = {
        "translation": [float(v) for v in panel.translation],
        "rotation": [float(v) for v in panel.rotation],
        "vertices": [[float(x), float(y)] for x, y in panel.endpoints()],
        "edges": [_edge_dict(e, i, n) for i, e in enumerate(panel.edges)],
    }
    if panel.label is not None:
        d["label"] = panel.label
    return d


def pattern_to_dict(pattern: Pattern) -> dict:
    """GCD-style spec dict of a pattern (metadata from ``pattern.meta`` written back)."""
    meta = pattern.meta
    panel_extra = meta.get("panel_extra", {})
    panels = {}
    for name, p in pattern.panels.items():
        panels[name] = panel_to_dict(p)
        panels[name].update(panel_extra.get(name, {}))
    stitches = []
    for st in pattern.stitches:
        s = [{"panel": st.a[0], "edge": int(st.a[1])}, {"panel": st.b[0], "edge": int(st.b[1])}]
        if st.right_wrong:
            s.append("right_wrong")
        stitches.append(s)
    props = dict(meta.get("properties") or {})
    props.update({"curvature_coords": "relative", "normalize_panel_translation": False,
                  "normalized_edge_loops": True, "units_in_meter": 100})
    out = {
        "pattern": {"panels": panels, "stitches": stitches, "panel_order": pattern.panel_order,
                    **meta.get("pattern_extra", {})},
        "parameters": meta.get("parameters") or {},
        "parameter_order": meta.get("parameter_order") or [],
        "properties": props,
    }
    out.update(meta.get("extra", {}))
    return out


def save_pattern(pattern: Pattern, path) -> Path:
    """Write ``pattern`` as a GCD-style spec JSON (atomically); returns the path."""
    try:
        text = json.dumps(pattern_to_dict(pattern), indent=2, allow_nan=False)
    except ValueError as e:
        raise PatternError(f"cannot write a pattern with NaN/infinite numbers ({e})", file=path,
                           kind="bad_number") from e
    return atomic_write_text(path, text + "\n")

"""The VAE round trip of whole garments: every panel encoded, decoded, meshed and fitted back into a
GarmentCode panel with its original name, placement, label and loop direction, a fitted curve that
makes the outline cross itself straightened (:func:`decode_garments`), and the original stitches
carried onto the decoded edges one to one where that is possible (:func:`rebuild`).
``python -m sewnb reconstruct`` writes the result as GCD-layout specs (only those that pass
``validate``: :func:`written_problems`); the stitch model trains on these decoded edges
(:mod:`sewnb.stitching.data`).
"""
from __future__ import annotations

import json

import numpy as np

# the mesher's settings for whole garments (flow samples, round trips for stitching): a coarser grid
# than the VAE evaluation's (128) keeps decoding a garment within about half a second; edges are
# still fitted by curves
DECODE_MESH = dict(resolution=96)

def _midpoints(panel) -> np.ndarray:
    return np.array([panel.edge_points(i, np.array([0.5]))[0] for i in range(panel.n_edges)])


def edge_map(original, decoded) -> dict:
    """Original edge index -> decoded edge index with the nearest midpoint."""
    a, b = _midpoints(original), _midpoints(decoded)
    d = np.linalg.norm(a[:, None] - b[None], axis=-1)
    return {i: int(j) for i, j in enumerate(d.argmin(1))}


def rebuild(pattern, decoded: dict):
    """A copy of ``pattern`` with the decoded panels (name -> Panel) and remapped stitches.

    Returns ``(pattern, dropped)``. A decoded panel with fewer edges than the original can map two
    stitched edges onto one decoded edge; GarmentCode allows an edge in one stitch only, so every
    stitch that would share a decoded edge with another is dropped (not silently merged) and
    listed in ``dropped`` as ``{"a": [panel, edge], "b": [panel, edge]}`` (original indices).
    """
    from collections import Counter

    from ..pattern import Pattern, Stitch

    maps = {n: edge_map(pattern.panels[n], p) for n, p in decoded.items()}
    panels = {n: decoded.get(n, pattern.panels[n].copy()) for n in pattern.panel_order}

    def side(s):
        n, e = s
        return (n, maps[n][e]) if n in maps else (n, e)

    mapped = [(s, side(s.a), side(s.b)) for s in pattern.stitches]
    use = Counter(x for _, a, b in mapped for x in (a, b))
    stitches, dropped = [], []
    for s, a, b in mapped:
        if use[a] > 1 or use[b] > 1:
            dropped.append({"a": list(s.a), "b": list(s.b)})
        else:
            stitches.append(Stitch(a, b, s.right_wrong))
    return Pattern(pattern.name, panels, stitches, dict(pattern.meta)), dropped


def decode_garments(model, info, patterns, batch: int = 16, mesh_kw: dict | None = None, progress: bool = False):
    """Encode, decode and mesh every panel of ``patterns``; returns ``(rows, decoded, failed)``:
    the per-panel score rows (each with ``straightened``, the fitted curves that
    :func:`sewnb.implicit.meshing.untangle` made straight so the outline does not cross itself; the
    scores are the mesh's, before the fit), one ``{panel name: decoded Panel}`` per pattern (with
    the original name, placement, label and loop direction) and the panels that failed, with their
    error. A panel whose corners alone make its outline cross itself stays in ``decoded`` as it
    is (untangling keeps the corners): :func:`written_problems` names it."""
    from ..core.errors import SewnbError
    from ..implicit import evaluate as vae_eval
    from ..implicit.meshing import mesh_to_panel, untangle

    items = [(p.name, n, p.panels[n]) for p in patterns for n in p.panel_order]
    ds = vae_eval.panel_dataset(items, info.config)
    rows, meshes = vae_eval.reconstruct(model, ds, batch, mesh_kw, progress=progress, keep_meshes=True)
    decoded, failed, k = [], [], 0
    for pat in patterns:
        panels = {}
        for name in pat.panel_order:
            orig, mesh, frame = pat.panels[name], meshes[k], ds.frames[k]
            k += 1
            rows[k - 1]["straightened"] = 0
            if mesh is None:
                failed.append({"pattern": pat.name, "panel": name, "error": rows[k - 1]["error"]})
                continue
            try:
                panel = mesh_to_panel(mesh, frame, name, fit=True, ccw=orig.is_ccw,
                                      translation=orig.translation, rotation=orig.rotation, label=orig.label)
            except SewnbError as e:
                failed.append({"pattern": pat.name, "panel": name, "error": str(e)})
                continue
            panels[name], rows[k - 1]["straightened"] = untangle(panel)
        decoded.append(panels)
    return rows, decoded, failed


def written_problems(pattern, path) -> list:
    """What ``validate`` would find in ``pattern`` written to ``path``: the problems
    (:class:`sewnb.pattern.validate.Problem`, naming the file, panel and edge) of the spec as it
    would be read back, so a garment is written only when this is empty."""
    from ..core.errors import PatternError
    from ..pattern import pattern_to_dict
    from ..pattern.gcio import read_pattern_dict
    from ..pattern.validate import Problem, validate_pattern

    try:
        back, problems = read_pattern_dict(json.loads(json.dumps(pattern_to_dict(pattern), allow_nan=False)),
                                           file=str(path), name=pattern.name)
    except (ValueError, PatternError) as e:  # a NaN or infinite number cannot be written
        return [Problem("bad_number", f"cannot write a pattern with NaN/infinite numbers ({e})", str(path))]
    if back is not None:
        problems = problems + validate_pattern(back, file=str(path), structure=False)
    return problems


def not_written(folder) -> dict:
    """``{garment: reason}`` of the garments ``reconstruct`` decoded into ``folder`` but did not
    write (invalid after decoding), from its ``reconstruct_report.json`` (empty without one). A
    garment without a spec is decoded again by every run, so the latest report lists them all."""
    from pathlib import Path

    report = Path(folder) / "reconstruct_report.json"
    try:
        rows = json.loads(report.read_text()).get("not_written", [])
    except (OSError, ValueError, AttributeError):
        return {}
    return {r["pattern"]: r.get("error", "") for r in rows if isinstance(r, dict) and "pattern" in r}

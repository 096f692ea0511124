"""``python -m sewnb reconstruct --data DIR --out OUT [--checkpoint NAME]``: VAE round trip of garments.

Every panel of every garment is encoded, decoded and meshed (:mod:`sewnb.implicit.evaluate`), converted back
to a GarmentCode panel (edges fitted to line / Bézier / arc, :func:`sewnb.implicit.meshing.mesh_to_panel`)
with the original name, placement, label and loop direction, and written as a GCD-layout spec
``OUT/<garment>/<garment>_specification.json`` so any tool can compare it with the original.
Stitches are carried over: each stitched original edge maps to the decoded edge of the same panel
whose midpoint is nearest (cm); panels that fail to decode keep their original outline and are
listed in ``OUT/reconstruct_report.json``, with the stitches that could not be mapped one-to-one
(a decoded panel with too few edges; see :func:`rebuild`), so every written spec validates.
"""
from __future__ import annotations

import numpy as np


def register(sub):
    from ._common import add_json_option

    p = sub.add_parser("reconstruct", help="encode + decode + mesh every panel; write GCD-layout specs")
    p.add_argument("--data", required=True, help="GCD-layout folder")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--checkpoint", default="vae_tutorial")
    p.add_argument("--split", default="all", help="all | train | val | test | auto")
    p.add_argument("--limit", type=int, default=None, help="at most this many garments")
    p.add_argument("--batch", type=int, default=16)
    add_json_option(p)
    p.set_defaults(func=run)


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


def run(args) -> int:
    from pathlib import Path

    from ..core import config
    from ..core.errors import SewnbError
    from ..core.fileio import atomic_write_json
    from ..core.report import emit
    from ..implicit import evaluate as vae_eval
    from ..implicit.meshing import mesh_to_panel
    from ..pattern import load_pattern, save_pattern
    from .evaluate import resolve_split

    config.setup(0)
    model, info = vae_eval.load_vae(args.checkpoint)
    split, files = resolve_split(args.data, args.split)
    files = files[: args.limit]
    patterns = [load_pattern(f) for f in files]
    items = [(p.name, n, p.panels[n]) for p in patterns for n in p.panel_order]
    ds = vae_eval.panel_dataset(items, info.config)
    rows, meshes = vae_eval.reconstruct(model, ds, args.batch, keep_meshes=True)
    out = Path(args.out)
    failed, dropped, k = [], [], 0
    for pat in patterns:
        decoded = {}
        for name in pat.panel_order:
            orig, mesh, frame = pat.panels[name], meshes[k], ds.frames[k]
            k += 1
            if mesh is None:
                failed.append({"pattern": pat.name, "panel": name, "error": rows[k - 1]["error"]})
                continue
            try:
                decoded[name] = mesh_to_panel(mesh, frame, name, fit=True, ccw=orig.is_ccw,
                                              translation=orig.translation, rotation=orig.rotation, label=orig.label)
            except SewnbError as e:
                failed.append({"pattern": pat.name, "panel": name, "error": str(e)})
        rebuilt, lost = rebuild(pat, decoded)
        dropped += [{"pattern": pat.name, **d} for d in lost]
        save_pattern(rebuilt, out / pat.name / f"{pat.name}_specification.json")
    atomic_write_json(out / "reconstruct_report.json", {"checkpoint": args.checkpoint, "data": str(args.data),
                                                        "split": split, "n_garments": len(patterns),
                                                        "n_panels": len(items), "failed": failed,
                                                        "dropped_stitches": dropped})
    summary = vae_eval.summarize(rows)
    emit(summary, f"reconstructed {len(patterns)} garments ({len(items)} panels, {len(failed)} failed, "
         f"{len(dropped)} of {sum(len(p.stitches) for p in patterns)} stitches dropped) -> {out}",
         args.json, key="group")
    return 0

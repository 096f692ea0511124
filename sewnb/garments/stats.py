"""Dataset statistics used to calibrate the generator against real GarmentCodeData
(docs/ARCHITECTURE.md §4): garment-type mix, panels and stitches per pattern, edges per panel, edge-type
mix and panel sizes. The garment type is read from panel names for both sides, so sewnb and
GCD folders are classified by the same rule.
"""
from __future__ import annotations

from collections import Counter

import numpy as np

from ..pattern.geometry import KINDS
from .design import FAMILIES


def garment_type(names) -> str:
    """dress / top / skirt / pants / jumpsuit (or other) from GarmentCode panel names."""
    names = list(names)
    torso = any("torso" in n for n in names)
    pants = any(n.startswith("pant_") for n in names)
    skirt = any("skirt" in n and not n.startswith("sl_") and not n.startswith("pant_") for n in names)
    if torso and pants:
        return "jumpsuit"
    if pants:
        return "pants"
    if torso and skirt:
        return "dress"
    if torso:
        return "top"
    return "skirt" if skirt else "other"


def pattern_record(pattern) -> dict:
    """The per-pattern numbers the statistics aggregate."""
    edges, kinds, areas, sizes = [], Counter(), [], []
    for p in pattern.panels.values():
        edges.append(p.n_edges)
        kinds.update(e.kind for e in p.edges)
        areas.append(p.area())
        poly = p.polygon(n_per_edge=6)
        sizes.append(float(np.max(poly.max(0) - poly.min(0))))
    return {"type": garment_type(pattern.panels), "panels": pattern.n_panels, "stitches": len(pattern.stitches),
            "edges": edges, "kinds": kinds, "areas": areas, "sizes": sizes}


def summarize(records: list[dict]) -> dict:
    """Flat ``{metric: value}`` over many :func:`pattern_record` results."""
    if not records:
        return {"patterns": 0}
    types = Counter(r["type"] for r in records)
    edges = np.concatenate([r["edges"] for r in records])
    kinds = sum((r["kinds"] for r in records), Counter())
    n_edges = sum(kinds.values())
    panels = np.array([r["panels"] for r in records])
    stitches = np.array([r["stitches"] for r in records])
    out = {"patterns": len(records)}
    for t in FAMILIES:
        out[f"type {t} %"] = 100.0 * types[t] / len(records)
    out.update({
        "panels/pattern median": float(np.median(panels)), "panels/pattern mean": float(panels.mean()),
        "panels/pattern max": int(panels.max()),
        "edges/panel median": float(np.median(edges)), "edges/panel mode": int(np.bincount(edges).argmax()),
        "edges/panel p95": float(np.percentile(edges, 95)), "edges/panel mean": float(edges.mean()),
    })
    for k in KINDS:
        out[f"edges {k} %"] = 100.0 * kinds[k] / max(n_edges, 1)
    out.update({
        "stitches/pattern median": float(np.median(stitches)), "stitches/pattern mean": float(stitches.mean()),
        "panel area median cm2": float(np.median(np.concatenate([r["areas"] for r in records]))),
        "panel size median cm": float(np.median(np.concatenate([r["sizes"] for r in records]))),
    })
    return out


def compare_rows(a: dict, b: dict | None, names=("sewnb", "reference")) -> list[dict]:
    """Rows ``metric | a | b | rel_gap`` (``(a - b) / b``) for :func:`sewnb.core.report.emit`."""
    rows = []
    for k, va in a.items():
        row = {"metric": k, names[0]: va}
        if b is not None:
            vb = b.get(k, float("nan"))
            row[names[1]] = vb
            row["rel_gap"] = (va - vb) / vb if vb else float("nan")
        rows.append(row)
    return rows


# Calibration targets: each within 25 % (relative) of real GCD.
CALIBRATED = ("panels/pattern median", "edges/panel median", "edges line %", "edges quadratic %",
              "edges circle %", "edges cubic %")

"""``python -m sewnb evaluate complete``: pattern completion on held-out garments, three ways.

Cases: for each of the first ``n`` test garments (never seen by the VAE, the flow or the stitch
model) and each m of ``ms`` below its panel count, one random subset of m of its panels is given
(its outlines, corners and placements); the other panels are to be completed. Three methods fill
them in, on the same cases:

* ``guided`` — latents recovered from the given outlines, flow sampling guided towards the given
  panels (:mod:`sewnb.completion.guide`), the given slots are the given panels;
* ``unguided`` — the same flow, the same noise and the same count rule, no guidance; the given
  panels are matched to the sample's panels afterwards (Hungarian, on the garment distance's panel
  cost) and the unmatched panels are its completion — the test of what guidance adds;
* ``guided_residual``, ``guided_prior`` — guided, with the other two panel-count rules of
  :mod:`sewnb.completion.guide` instead of the learned count;
* ``guided_true_n`` — guided, with the true panel count instead of the count rule: not a method
  (the count is not given), the measure of how much of the error is the count's;
* ``retrieval`` — the training garment (of ``n_train`` drawn from the train split) whose panels
  match the given ones best (the same Hungarian cost, summed), its other panels as the completion.

Every method's written garment is the given panels as the user gave them plus its completed
panels, sewn by the same stitch model. Per case and method:

* ``fidelity`` — mean IoU (cm, exact polygons, each panel in its own 2D frame) of the given
  panels as the method's output decodes them against the given outlines (guided: the given slots;
  unguided: the matched panels; retrieval copies them, so it has none). Next to it, for the same
  panels: ``recovered`` (the recovered latent decoded directly, before any flow) and ``encoder``
  (the VAE encoder's own latent decoded), the first item of the issue;
* ``count`` — whether the written garment has the true number of panels;
* ``missing_iou`` — the completed panels against the true missing ones: Hungarian matching on the
  panel cost of :func:`sewnb.flow.metrics.panel_cost_matrix` (shape IoU and position), the
  raster IoU of each matched pair (240-cm window, 1.875 cm per pixel, centred shapes) summed and
  divided by the larger of the two counts, so a missing or an extra panel counts as IoU 0;
* ``valid`` — :func:`sewnb.flow.metrics.pattern_validity` of the written garment;
* ``dsr`` — draping success, when ``dsr_rows`` holds the rows of ``python -m sewnb drape`` on the
  written garments (``--write DIR`` writes them as ``DIR/<method>/``).
"""
from __future__ import annotations

import time
from dataclasses import asdict, replace

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..flow.metrics import garment_features, panel_cost_matrix, panel_iou_matrix, pattern_validity
from ..pattern import metrics as M
from .recover import RecoverConfig

METHODS = ("guided", "guided_residual", "guided_prior", "unguided", "retrieval", "guided_true_n")
DEFAULT_MS = (1, 2, 3, 4, 6, 8)


def cases(patterns, ms, seed: int = 0) -> list[tuple]:
    """``(pattern, m, keep_names)`` for every pattern and every m below its panel count."""
    out = []
    for g, p in enumerate(patterns):
        for m in ms:
            if m < p.n_panels:
                rng = np.random.default_rng([int(seed), g, int(m)])
                keep = sorted(rng.choice(p.n_panels, size=int(m), replace=False).tolist())
                out.append((p, int(m), [p.panel_order[k] for k in keep]))
    return out


def _pattern_of(panels: dict, name: str):
    from ..pattern import Pattern

    return Pattern(name, panels, [])


def assemble(name: str, given_panels, added_panels, stitcher):
    """The written garment: the given panels as given, the completed ones as ``added_XX``, sewn by ``stitcher``."""
    panels = {p.name: p.copy() for p in given_panels}
    for i, p in enumerate(added_panels):
        q = p.copy()
        q.name = f"added_{i:02d}"
        panels[q.name] = q
    pattern = _pattern_of(panels, name)
    if not stitcher:
        return pattern
    from ..flow.decode import add_stitches

    return stitcher(pattern) if callable(stitcher) else add_stitches(pattern)  # True: the geometric baseline


def match(panels_a, panels_b) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hungarian matching of two panel lists on the garment distance's panel cost; returns
    ``(rows, cols, iou)`` with the raster IoU of every matched pair."""
    if not panels_a or not panels_b:
        return np.zeros(0, int), np.zeros(0, int), np.zeros(0)
    fa = garment_features([_pattern_of({f"a{i}": p for i, p in enumerate(panels_a)}, "a")])
    fb = garment_features([_pattern_of({f"b{i}": p for i, p in enumerate(panels_b)}, "b")])
    r, c = linear_sum_assignment(panel_cost_matrix(fa, fb))
    iou = panel_iou_matrix(fa.masks, fb.masks)
    return r, c, np.asarray(iou[r, c], float)


def missing_iou(added, missing) -> float:
    """Completed panels against the true missing panels (module docstring)."""
    n = max(len(added), len(missing))
    if n == 0:
        return 1.0
    _, _, iou = match(list(added), list(missing))
    return float(iou.sum() / n)


def outline_iou(decoded, given) -> float:
    """Exact IoU of a decoded panel's outline and a given panel's, in cm in the panel's own frame."""
    return M.polygon_iou(decoded.polygon(spacing=0.5), given.polygon(spacing=0.5))


class Retrieval:
    """Nearest training garment containing the given panels (the retrieval baseline)."""

    def __init__(self, train_patterns):
        self.patterns = list(train_patterns)
        self.features = garment_features(self.patterns)

    def complete(self, given_panels) -> tuple[object, list]:
        """``(training pattern, its panels left after matching the given ones)``."""
        fg = garment_features([_pattern_of({p.name: p for p in given_panels}, "given")])
        cost = panel_cost_matrix(fg, self.features)
        off, m = self.features.offsets, len(given_panels)
        best, best_cost, best_cols = None, np.inf, None
        for j in range(len(self.patterns)):
            if off[j + 1] - off[j] <= m:
                continue
            block = cost[:, off[j]:off[j + 1]]
            r, c = linear_sum_assignment(block)
            total = float(block[r, c].sum())
            if total < best_cost:
                best, best_cost, best_cols = j, total, set(c.tolist())
        if best is None:
            return None, []
        p = self.patterns[best]
        return p, [p.panels[n] for k, n in enumerate(p.panel_order) if k not in best_cols]


def _decode_one_each(vae, z) -> list:
    """The meshes of latents ``z`` (P, z_dim) at the decoding resolution (None where meshing fails)."""
    import torch

    from ..core.errors import SewnbError
    from ..implicit.evaluate import decode_meshes
    from ..implicit.roundtrip import DECODE_MESH

    try:
        with torch.enable_grad():
            return decode_meshes(vae, torch.as_tensor(np.asarray(z), dtype=torch.float32), DECODE_MESH)[0]
    except SewnbError:
        return [None] * len(z)


def latent_ious(vae, z, frames, panels) -> list[float]:
    """IoU of each latent's decoded outline (mapped to cm by its frame) against the given panel."""
    from ..implicit.fields import PanelFrame

    out = []
    for mesh, frame, panel in zip(_decode_one_each(vae, z), frames, panels):
        if mesh is None or len(mesh.loop) < 3:
            out.append(0.0)
            continue
        out.append(M.polygon_iou(PanelFrame.from_array(frame).to_cm(mesh.boundary()), panel.polygon(spacing=0.5)))
    return out


def _guided_split(c, m: int):
    """Given slots and completed panels of a guided completion's raw decoded pattern."""
    raw = c.raw
    given = [raw.panels.get(f"panel_{j:02d}") for j in range(m)]
    added = [raw.panels[f"panel_{j:02d}"] for j in range(m, c.count) if f"panel_{j:02d}" in raw.panels]
    return given, added


def _unguided_split(c, given_panels):
    """The sample's panels matched to the given ones, and the rest."""
    panels = [c.raw.panels[k] for k in c.raw.panel_order] if c.raw is not None else []
    r, cols, _ = match(list(given_panels), panels)
    matched = [None] * len(given_panels)
    for i, j in zip(r, cols):
        matched[i] = panels[j]
    used = set(cols.tolist())
    return matched, [p for k, p in enumerate(panels) if k not in used]


def evaluate_complete(bundle, data_dir, n: int = 30, ms=DEFAULT_MS, seed: int = 0, n_train: int = 1000,
                      guide=None, recover=None, write=None, dsr_rows=None, progress: bool = True) -> dict:
    """Every number of the evaluation (rows per m and method, and per-case records)."""
    from pathlib import Path

    from tqdm.auto import tqdm

    from ..implicit.evaluate import encode_panels
    from ..learn.data import GCDDataset
    from ..pattern import save_pattern
    from .guide import GuideConfig
    from .pipeline import complete, given_of_pattern

    guide = guide or GuideConfig()
    test = GCDDataset(data_dir, split="test")
    patterns = [test.load(sid) for sid in test.ids[:n]]
    train_ds = GCDDataset(data_dir, split="train")
    pick = sorted(np.random.default_rng([seed, 5]).choice(len(train_ds), size=min(n_train, len(train_ds)),
                                                            replace=False))
    retrieval = Retrieval([train_ds[int(i)] for i in pick])
    from ..flow.generate import _vae_config

    vae_cfg = _vae_config(bundle)
    records = []
    for k, (pattern, m, keep) in enumerate(tqdm(cases(patterns, ms, seed), desc="complete", disable=not progress)):
        missing = [pattern.panels[nm] for nm in pattern.panel_order if nm not in keep]
        t0 = time.perf_counter()
        given, rec, panels = given_of_pattern(bundle, pattern, keep, recover)
        t_rec = time.perf_counter() - t0
        base = {"garment": pattern.name, "m": m, "n": pattern.n_panels,
                "recovered": float(np.mean(latent_ious(bundle.vae, rec.z, rec.frames, panels))),
                "encoder": float(np.mean(latent_ious(bundle.vae, *encode_panels(bundle.vae, panels, vae_cfg), panels)))}
        name = f"{pattern.name}_m{m}"
        for method in METHODS:
            t0 = time.perf_counter()
            if method == "retrieval":
                src, added = retrieval.complete(panels)
                dec_given, extra = None, {"retrieved": src.name if src is not None else None}
            else:
                cfg = replace(guide, count=method.split("_")[1]) if method in ("guided_residual", "guided_prior") \
                    else guide
                c, = complete(bundle, given, keep, 1, seed + k, cfg, guided=method != "unguided", prefix=name,
                              count=pattern.n_panels if method == "guided_true_n" else None)
                dec_given, added = _unguided_split(c, panels) if method == "unguided" else _guided_split(c, m)
                extra = {"slots": c.count, "failed": len(c.failed)}
            out = assemble(name, panels, added, bundle.stitcher)
            seconds = time.perf_counter() - t0 + (t_rec if method.startswith("guided") else 0.0)
            ok, _ = pattern_validity(out)
            fid = (float(np.mean([outline_iou(d, g) if d is not None else 0.0 for d, g in zip(dec_given, panels)]))
                   if dec_given is not None else float("nan"))
            records.append({**base, **extra, "method": method, "fidelity": fid,
                            "count": out.n_panels == pattern.n_panels, "panels": out.n_panels,
                            "missing_iou": missing_iou(added, missing), "valid": bool(ok),
                            "stitches": len(out.stitches), "seconds": seconds})
            if write is not None:
                save_pattern(out, Path(write) / method / name / f"{name}_specification.json")
    if dsr_rows is not None:
        _attach_dsr(records, Path(dsr_rows))
    return {"rows": summarize(records), "records": records, "settings": {
        "n": n, "ms": list(ms), "seed": seed, "n_train": len(retrieval.patterns), "guide": asdict(guide),
        "recover": asdict(recover or RecoverConfig())}}


def _attach_dsr(records: list[dict], root) -> None:
    """``dsr`` of every record whose drape row exists under ``root/<method>/<name>/<name>_drape.json``."""
    import json

    for r in records:
        name = f"{r['garment']}_m{r['m']}"
        f = root / r["method"] / name / f"{name}_drape.json"
        if f.exists():
            row = json.loads(f.read_text()).get("row", {})
            r["dsr"] = not row.get("failures")


def summarize(records: list[dict]) -> list[dict]:
    """One row per (m, method) and one per method over all m."""
    def agg(rs, m):
        row = {"m": m, "method": rs[0]["method"], "cases": len(rs)}
        for key in ("fidelity", "recovered", "encoder", "missing_iou"):
            vals = [r[key] for r in rs if np.isfinite(r[key])]
            row[key] = float(np.mean(vals)) if vals else float("nan")
        for key in ("count", "valid"):
            row[key] = float(np.mean([r[key] for r in rs]))
        d = [r["dsr"] for r in rs if "dsr" in r]
        row["dsr"] = float(np.mean(d)) if d else float("nan")
        row["draped"] = len(d)
        row["seconds"] = float(np.median([r["seconds"] for r in rs]))
        return row

    rows = []
    ms = sorted({r["m"] for r in records})
    for m in [*ms, "all"]:
        for method in METHODS:
            rs = [r for r in records if r["method"] == method and (m == "all" or r["m"] == m)]
            if rs:
                rows.append(agg(rs, m))
    return rows


__all__ = ["METHODS", "DEFAULT_MS", "cases", "assemble", "match", "missing_iou", "outline_iou", "Retrieval",
           "latent_ious", "evaluate_complete", "summarize"]

"""``python -m sewnb evaluate stitch``: the stitch model against the geometric baseline, per garment.

Every garment of a GCD-layout folder (its test split when it declares one) is given to both
predictors with its stitches removed:

* ``--edges true``: the pattern's own panels and edges;
* ``--edges roundtrip``: its panels after the VAE round trip (encode, decode, mesh, fit edges; the
  panels keep their names and placements), read from a ``reconstruct`` output folder when one is
  given, else decoded here.

Predicted edges are mapped to true edges within the same panel (each predicted edge to the true
edge most of it lies on, :func:`sewnb.stitching.edges.map_edges`; on true edges this is the
identity except for the parts of a flattened edge), then scored by per-garment precision, recall
and F1 (:mod:`sewnb.stitching.metrics`), averaged over garments. Also per predictor: the share of
garments whose stitches are valid (every stitch names existing edges, no edge in two stitches:
:func:`sewnb.pattern.validate.stitch_problems`), the share whose whole pattern validates (decoded
panels can fail on their own geometry), and the prediction time per garment.
"""
from __future__ import annotations

import time

import numpy as np

from .metrics import mean_stitch_scores, stitch_scores


def stitch_valid(pattern) -> bool:
    """No stitch problem: every stitch names existing edges and no edge is in two stitches."""
    from ..pattern.validate import stitch_problems

    return not stitch_problems(pattern)


def score_prediction(pred, truth) -> dict:
    """Scores of one predicted pattern against its ground truth (module docstring)."""
    from .edges import map_edges

    s = stitch_scores(pred, truth, map_edges(truth, pred))
    s["stitch_valid"] = stitch_valid(pred)
    s["pattern_valid"] = not pred.validate()
    return s


def summarize(rows: list[dict], seconds: list[float]) -> dict:
    out = mean_stitch_scores(rows)
    for k in ("stitch_valid", "pattern_valid"):
        out[k] = float(np.mean([r[k] for r in rows])) if rows else float("nan")
    out["s_per_garment"] = float(np.mean(seconds)) if seconds else float("nan")
    return out


def garments_to_score(data_dir, edges: str = "true", roundtrip_dir=None, split: str | None = None,
                      limit: int | None = None, vae: str = "vae_tutorial", progress: bool = True):
    """``[(truth, input pattern), ...]``: the ground-truth patterns and what the predictors see."""
    from ..core.errors import ConfigError
    from ..learn.data import GCDDataset

    if edges not in ("true", "roundtrip"):
        raise ConfigError(f"unknown --edges {edges!r} (true or roundtrip)")
    ds = GCDDataset(data_dir, split=split)
    truths = [ds.load(sid) for sid in ds.ids[:limit]]
    if edges == "true":
        return [(t, t) for t in truths]
    if roundtrip_dir is not None:
        from ..pattern import load_pattern
        from ..pattern.folders import specs_by_id

        dec = specs_by_id(roundtrip_dir)
        missing = [t.name for t in truths if t.name not in dec]
        if missing:
            raise ConfigError(f"{len(missing)} garments are not in the round-trip folder (e.g. {missing[0]}); "
                              f"run python -m sewnb reconstruct on them", file=str(roundtrip_dir))
        return [(t, load_pattern(dec[t.name])) for t in truths]
    from ..implicit.evaluate import load_vae
    from ..implicit.roundtrip import DECODE_MESH, decode_garments
    from ..pattern import Pattern

    model, info = load_vae(vae)
    _, decoded, _ = decode_garments(model, info, truths, mesh_kw=DECODE_MESH, progress=progress)
    return [(t, Pattern(t.name, {n: d[n] for n in t.panel_order if n in d}, [])) for t, d in zip(truths, decoded)]


def evaluate_stitch(pairs, model=None, predict_cfg=None, heuristic: bool = True, progress: bool = True) -> dict:
    """``{"rows": [one summary per predictor], "per_garment": {...}}`` over ``(truth, input)`` pairs."""
    from tqdm.auto import tqdm

    from .heuristic import predict_stitches
    from .predict import predict

    methods = {}
    if model is not None:
        methods["model"] = lambda p: predict(p, model, predict_cfg)
    if heuristic:
        methods["heuristic"] = lambda p: predict_stitches(p, flatten=True)
    per = {m: [] for m in methods}
    secs = {m: [] for m in methods}
    for truth, inp in tqdm(pairs, desc="stitch", unit="garment", disable=not progress):
        bare = inp.copy()
        bare.stitches = []
        for m, fn in methods.items():
            t0 = time.perf_counter()
            pred = fn(bare)
            secs[m].append(time.perf_counter() - t0)
            per[m].append({"garment": truth.name, **score_prediction(pred, truth)})
    rows = [{"method": m, **summarize(per[m], secs[m])} for m in methods]
    return {"rows": rows, "per_garment": per}

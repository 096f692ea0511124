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


def without_stitches(pattern):
    """A copy of ``pattern`` with no stitches: what the predictors are given."""
    bare = pattern.copy()
    bare.stitches = []
    return bare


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
                      limit: int | None = None, vae: str = "vae_tutorial", progress: bool = True, only=None):
    """``[(truth, input pattern), ...]``: the ground-truth patterns and what the predictors see
    (the first ``limit`` garments of the split; of those whose id is in ``only``, when given). From a
    round-trip folder, the garments ``reconstruct`` decoded into an invalid pattern and did not
    write (its report's ``not_written``) are left out; any other missing garment is an error."""
    from ..core.errors import ConfigError
    from ..learn.data import GCDDataset

    if edges not in ("true", "roundtrip"):
        raise ConfigError(f"unknown --edges {edges!r} (true or roundtrip)")
    ds = GCDDataset(data_dir, split=split)
    ids = [i for i in ds.ids if only is None or i in only]
    truths = [ds.load(sid) for sid in ids[:limit]]
    if edges == "true":
        return [(t, t) for t in truths]
    if roundtrip_dir is not None:
        from ..implicit.roundtrip import not_written
        from ..pattern import load_pattern
        from ..pattern.folders import specs_by_id

        dec = specs_by_id(roundtrip_dir)
        refused = not_written(roundtrip_dir)  # decoded into an invalid garment: left out of the scores
        truths = [t for t in truths if t.name in dec or t.name not in refused]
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


def evaluate_stitch(pairs, model=None, predict_cfg=None, heuristic: bool = True, progress: bool = True,
                    write_dir=None) -> dict:
    """``{"rows": [one summary per predictor], "per_garment": {...}}`` over ``(truth, input)`` pairs.

    ``write_dir``: also write every prediction as a GCD-layout folder ``write_dir/<method>/`` and
    the ground-truth garments as ``write_dir/true/``, so ``python -m sewnb drape`` can compare how
    they drape (on true edges, the same panels sewn by each method)."""
    from pathlib import Path

    from tqdm.auto import tqdm

    from ..pattern import save_pattern
    from .heuristic import predict_stitches
    from .predict import predict

    methods = {}
    if model is not None:
        methods["model"] = lambda p: predict(p, model, predict_cfg)
    if heuristic:
        methods["heuristic"] = lambda p: predict_stitches(p, flatten=True)
    per = {m: [] for m in methods}
    secs = {m: [] for m in methods}
    def write(kind, pattern):
        if write_dir is not None:
            save_pattern(pattern, Path(write_dir) / kind / truth.name / f"{truth.name}_specification.json")

    for truth, inp in tqdm(pairs, desc="stitch", unit="garment", disable=not progress):
        bare = without_stitches(inp)
        write("true", truth)
        for m, fn in methods.items():
            t0 = time.perf_counter()
            pred = fn(bare)
            secs[m].append(time.perf_counter() - t0)
            per[m].append({"garment": truth.name, **score_prediction(pred, truth)})
            write(m, pred)
    rows = [{"method": m, **summarize(per[m], secs[m])} for m in methods]
    return {"rows": rows, "per_garment": per}


def tune_thresholds(model, pairs, n_points: int = 16, sew_grid=(0.3, 0.5, 0.7), pair_grid=(0.2, 0.3, 0.4, 0.5),
                    progress: bool = False) -> tuple[dict, list[dict]]:
    """The sew and pair thresholds with the best mean F1 over ``(truth, input)`` pairs (validation
    garments: never the test split). The model runs once per garment; each grid point only
    re-assembles the stitches. Returns ``(best {"sew_threshold", "pair_threshold"}, every grid row)``."""
    from tqdm.auto import tqdm

    from .predict import PredictConfig, stitch_probabilities, stitches_from_probabilities

    probs = []
    for truth, inp in tqdm(pairs, desc="thresholds", unit="garment", disable=not progress):
        bare = without_stitches(inp)
        probs.append((truth, bare, *stitch_probabilities(model, bare, n_points)))
    rows = []
    for s in sew_grid:
        for p in pair_grid:
            cfg = PredictConfig(n_points=n_points, sew_threshold=s, pair_threshold=p)
            f1 = [score_prediction(stitches_from_probabilities(b, es, sew, P, cfg), t)["f1"]
                  for t, b, es, sew, P in probs]
            rows.append({"sew_threshold": s, "pair_threshold": p, "f1": float(np.mean(f1)) if f1 else float("nan")})
    best = max(rows, key=lambda r: r["f1"])
    return {"sew_threshold": best["sew_threshold"], "pair_threshold": best["pair_threshold"]}, rows

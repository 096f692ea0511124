"""``python -m sewnb evaluate flow``: samples of the flow model against held-out test garments.

Three sources are scored in one run, each against the same reference (the first ``n`` test
garments of the folder, which the flow never saw):

* ``flow`` — ``n`` garments sampled by the model;
* ``round trip`` — the test garments themselves encoded into tokens and decoded again: the best
  the VAE decoder, the mesher and the stitching allow (the ceiling for every other row);
* ``random`` — tokens drawn from N(0, I) in standardised units (each channel at its training mean
  ± one standard deviation): what the learned flow adds over the token statistics alone.

Per source: the share of valid patterns (:func:`sewnb.flow.metrics.pattern_validity`), the
total-variation distance of the panel-count and garment-family distributions to the reference,
coverage (COV), minimum matching distance (MMD) and 1-nearest-neighbour accuracy (1-NNA, 50 % is
ideal) under the garment distance of :mod:`sewnb.flow.metrics`, and novelty: the share of
samples farther from every training garment than the median distance between a test garment and
its own round trip — closer than that, a sample is a copy of a training garment within what the
decoder can resolve. Families of decoded garments come from their nearest reference garment
(decoded panels have no names); the reference's own come from their GarmentCode panel names.
"""
from __future__ import annotations

import time

import numpy as np

from .metrics import family_by_nearest, garment_distance, generation_metrics, novelty, pattern_validity, total_variation


def _patterns(decoded: list[dict]) -> list:
    return [d["pattern"] for d in decoded if d["pattern"] is not None and d["pattern"].n_panels > 0]


def score(decoded: list[dict], reference, ref_families, train, novelty_threshold: float) -> dict:
    """The metrics of one source's decoded garments (see the module docstring)."""
    pats = _patterns(decoded)
    valid = [pattern_validity(d["pattern"])[0] if d["pattern"] is not None else False for d in decoded]
    row = {"garments": len(decoded), "valid_share": float(np.mean(valid)) if valid else 0.0,
           "mean_panels": float(np.mean([d["n_slots"] for d in decoded])) if decoded else 0.0}
    if not pats:
        return row
    row["panel_count_tv"] = total_variation([p.n_panels for p in pats], [p.n_panels for p in reference])
    fams = family_by_nearest(pats, reference, ref_families)
    row["family_tv"] = total_variation(fams, ref_families)
    row["families"] = sorted(set(fams))
    row.update({k: v for k, v in generation_metrics(pats, reference).items() if k in ("cov", "mmd", "one_nna")})
    row["novelty"], _ = novelty(pats, train, novelty_threshold)
    return row


def evaluate_flow(bundle, data_dir, n: int = 200, seed: int = 0, n_train: int = 1000, progress: bool = True) -> dict:
    """Every number of the evaluation (a dict of rows and settings); see the module docstring."""
    from ..garments.stats import garment_type
    from ..learn.data import GCDDataset
    from .decode import decode_tokens
    from .generate import random_tokens, sample_patterns, tokens_of_patterns

    test = GCDDataset(data_dir, split="test")
    reference = [test.load(sid) for sid in test.ids[:n]]
    ref_families = [garment_type(p.panel_order) for p in reference]
    train_ds = GCDDataset(data_dir, split="train")
    rng = np.random.default_rng(seed)
    pick = sorted(rng.choice(len(train_ds), size=min(n_train, len(train_ds)), replace=False))
    train = [train_ds[int(i)] for i in pick]
    thr = bundle.sampling.get("threshold", 0.0)

    t0 = time.perf_counter()
    roundtrip = decode_tokens(tokens_of_patterns(reference, bundle), bundle.vae, bundle.stats, bundle.layout, thr,
                              stitch=bundle.stitcher, names=[p.name for p in reference])
    t_rt = time.perf_counter() - t0
    own = [garment_distance(r, d["pattern"]) for r, d in zip(reference, roundtrip) if d["pattern"] is not None]
    threshold = float(np.median(own)) if own else 0.0

    t0 = time.perf_counter()
    flow = sample_patterns(bundle, n, seed)
    t_flow = time.perf_counter() - t0
    random = decode_tokens(random_tokens(bundle, n, seed).numpy(), bundle.vae, bundle.stats, bundle.layout, thr,
                           stitch=bundle.stitcher)

    rows = []
    for name, decoded in (("flow", flow), ("round trip", roundtrip), ("random", random)):
        rows.append({"source": name, **score(decoded, reference, ref_families, train, threshold)})
    t0 = time.perf_counter()
    sample_patterns(bundle, 16, seed + 1)
    t16 = time.perf_counter() - t0
    ref_row = {"source": "test set", "garments": len(reference), "valid_share": float(np.mean(
        [pattern_validity(p)[0] for p in reference])), "mean_panels": float(np.mean([p.n_panels for p in reference])),
        "families": sorted(set(ref_families))}
    return {"rows": rows + [ref_row], "novelty_threshold": threshold, "seconds_16": t16,
            "seconds_flow": t_flow, "seconds_roundtrip": t_rt, "n_train_for_novelty": len(train),
            "validity_vs_ceiling": rows[0]["valid_share"] / max(rows[1]["valid_share"], 1e-9)}

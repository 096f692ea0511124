"""Time to estimate one image: features + count + sampling, decoding, stitches (no drape).

    .venv/bin/python benchmarks/bench_estimate.py --data PAIRS [--checkpoint estimate_tutorial] [--n 12] [--json FILE]

The first ``n + 1`` pairs of the folder's test split are estimated one at a time with
:func:`sewnb.estimation.estimate.estimate_tokens` (the count head's most likely count, the
checkpoint's sampler), then decoded and sewn as :func:`sewnb.estimation.estimate.estimate_patterns`
does; the first is a warm-up. The table gives the median, the 90th percentile and the maximum per
part and in total, with the machine's load next to it. ``SEWNB_THREADS`` sets torch's threads.
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", required=True, help="pair folder (python -m sewnb pairs)")
    ap.add_argument("--checkpoint", default="estimate_tutorial")
    ap.add_argument("--stitch", default="stitch_tutorial")
    ap.add_argument("--n", type=int, default=12)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)

    import sewnb
    from sewnb.core.report import emit
    from sewnb.estimation.estimate import estimate_tokens, load_estimator
    from sewnb.estimation.pairs import load_pairs
    from sewnb.flow.decode import decode_tokens

    env = sewnb.setup(0, verbose=False)
    est = load_estimator(args.checkpoint, stitch=args.stitch)
    pairs = load_pairs(args.data, "test", args.n + 1)
    b = est.bundle
    parts = {"sampling": [], "decoding+stitches": [], "total": []}
    panels = []
    for k in range(len(pairs)):
        t0 = time.perf_counter()
        x = estimate_tokens(est, pairs.sheets[k: k + 1], 1, k)
        t1 = time.perf_counter()
        d, = decode_tokens(x.numpy(), b.vae, b.stats, b.layout, 0.0, stitch=b.stitcher)
        t2 = time.perf_counter()
        if k == 0:
            continue  # warm-up
        parts["sampling"].append(t1 - t0)
        parts["decoding+stitches"].append(t2 - t1)
        parts["total"].append(t2 - t0)
        panels.append(d["n_slots"])
    rows = [{"part": name, "images": len(s), "median_s": float(np.median(s)), "p90_s": float(np.percentile(s, 90)),
             "max_s": float(np.max(s))} for name, s in parts.items()]
    load = os.getloadavg()[0]
    emit(rows, f"one image estimated ({env.threads} threads, load {load:.2f}; {np.mean(panels):.1f} panels on average)",
         args.json, key="part", extra={"load": load, "threads": env.threads, "checkpoint": args.checkpoint,
                                       "mean_panels": float(np.mean(panels))})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Time to complete one garment: latent recovery + guided sampling + decoding + stitches (no drape).

    .venv/bin/python benchmarks/bench_complete.py [--checkpoint flow_tutorial] [--n 12] [--m 2] [--json FILE]

Garments are drawn by the generator (``sample_garment(default_rng([2040, i]))``, never trained
on); each keeps ``m`` panels (its first ones in panel order) and is completed once with
:func:`sewnb.completion.pipeline.complete_pattern` at its defaults. The wall time of each
completion is measured after one warm-up; the table gives the median, the 90th percentile and the
maximum per part (recovery, sampling + decoding + stitches) and in total, with the machine's load
next to it. ``SEWNB_THREADS`` sets torch's threads.
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--checkpoint", default="flow_tutorial")
    ap.add_argument("--n", type=int, default=12)
    ap.add_argument("--m", type=int, default=2)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)

    import sewnb
    from sewnb.completion.pipeline import complete, given_of_pattern
    from sewnb.core.report import emit
    from sewnb.flow.generate import load_flow
    from sewnb.garments import sample_garment

    env = sewnb.setup(0, verbose=False)
    bundle = load_flow(args.checkpoint)
    garments = []
    i = 0
    while len(garments) < args.n + 1:
        g = sample_garment(np.random.default_rng([2040, i]))[0]
        i += 1
        if g.n_panels > args.m:
            garments.append(g)
    parts = {"recovery": [], "sampling+decoding+stitches": [], "total": []}
    for k, g in enumerate(garments):
        keep = g.panel_order[: args.m]
        t0 = time.perf_counter()
        given, _, panels = given_of_pattern(bundle, g, keep)
        t1 = time.perf_counter()
        complete(bundle, given, keep, 1, k, originals={p.name: p for p in panels})
        t2 = time.perf_counter()
        if k == 0:
            continue  # warm-up
        parts["recovery"].append(t1 - t0)
        parts["sampling+decoding+stitches"].append(t2 - t1)
        parts["total"].append(t2 - t0)
    rows = [{"part": name, "garments": len(s), "median_s": float(np.median(s)), "p90_s": float(np.percentile(s, 90)),
             "max_s": float(np.max(s))} for name, s in parts.items()]
    load = os.getloadavg()[0]
    emit(rows, f"one completion, m = {args.m} given panels ({env.threads} threads, load {load:.2f})", args.json,
         key="part", extra={"load": load, "threads": env.threads, "m": args.m, "checkpoint": args.checkpoint})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

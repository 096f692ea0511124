"""Time to predict one garment's stitches with the stitch model, against the geometric baseline.

    .venv/bin/python benchmarks/bench_stitch.py [--checkpoint stitch_tutorial] [--n 40] [--json FILE]

Garments are drawn by the generator (``sample_garment(default_rng([2030, i]))``, never trained
on). Per garment and method the wall time of the whole prediction (edge sampling, the network
and assembly for the model; the cost terms, the body SDF and the matching for the baseline) is
measured after one warm-up garment; the table gives the median, the 90th percentile and the
maximum, with the machine's load next to it. ``SEWNB_THREADS`` sets torch's threads (2 by
default on the development machine).
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--checkpoint", default="stitch_tutorial")
    ap.add_argument("--n", type=int, default=40)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)

    import sewnb
    from sewnb.core.report import emit
    from sewnb.garments import sample_garment
    from sewnb.stitching import predict_stitches
    from sewnb.stitching.predict import load_stitch, predict

    env = sewnb.setup(0, verbose=False)
    model, pcfg, _ = load_stitch(args.checkpoint)
    garments = []
    for i in range(args.n + 1):
        g = sample_garment(np.random.default_rng([2030, i]))[0]
        g.stitches = []
        garments.append(g)
    methods = {"model": lambda p: predict(p, model, pcfg), "heuristic": lambda p: predict_stitches(p, flatten=True)}
    rows = []
    for name, fn in methods.items():
        fn(garments[0])  # warm-up
        secs = []
        for g in garments[1:]:
            t0 = time.perf_counter()
            fn(g)
            secs.append(time.perf_counter() - t0)
        s = np.array(secs)
        rows.append({"method": name, "garments": len(s), "median_s": float(np.median(s)),
                     "p90_s": float(np.percentile(s, 90)), "max_s": float(s.max())})
    edges = float(np.mean([sum(p.n_edges for p in g.panels.values()) for g in garments[1:]]))
    load = os.getloadavg()[0]
    emit(rows, f"stitch prediction time per garment ({edges:.0f} edges on average; {env.threads} threads, "
         f"load {load:.2f})", args.json, key="method", extra={"load": load, "threads": env.threads,
                                                               "mean_edges": edges})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

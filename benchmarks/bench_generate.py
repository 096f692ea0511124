"""Generate and check N garments: time, invalid patterns, self-intersecting panels, stitch
length-ratio violations, stitch-orientation and loop-direction problems.

    .venv/bin/python benchmarks/bench_generate.py --n 1000 --workers 2 [--json FILE]

Target: 1,000 garments in < 60 s on the 2-core machine, 0 invalid, 0 violations.
"""
from __future__ import annotations

import argparse
import os
import time
from multiprocessing import get_context


def check_one(job):
    import numpy as np

    from sewnb.garments import sample_garment
    from sewnb.garments.checks import garment_problems

    seed, i, random_bodies = job
    t = time.perf_counter()
    p, design, _ = sample_garment(np.random.default_rng([seed, i]), sample_bodies=random_bodies)
    t_gen = time.perf_counter() - t
    pr = garment_problems(p)
    return {"family": design["meta"]["family"], "gen_s": t_gen, "check_s": time.perf_counter() - t - t_gen,
            "panels": p.n_panels, "invalid": bool(pr["invalid"]),
            "self_intersecting": sum("crosses itself" in s for s in pr["invalid"]),
            "ratio": len(pr["ratio"]), "orientation": len(pr["orientation"]), "loop": len(pr["loop"])}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--random-bodies", action="store_true")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)

    from tqdm.auto import tqdm

    from sewnb.core.report import emit

    jobs = [(args.seed, i, args.random_bodies) for i in range(args.n)]
    t0 = time.perf_counter()
    if args.workers > 1:
        with get_context("spawn").Pool(args.workers) as pool:
            rows = list(tqdm(pool.imap(check_one, jobs, chunksize=25), total=args.n, desc="generate+check"))
    else:
        rows = [check_one(j) for j in tqdm(jobs, desc="generate+check")]
    wall = time.perf_counter() - t0
    fams = sorted({r["family"] for r in rows})
    table = []
    for f in fams + ["all"]:
        sel = [r for r in rows if f in ("all", r["family"])]
        table.append({"family": f, "garments": len(sel), "panels/garment": sum(r["panels"] for r in sel) / len(sel),
                      "gen ms": 1000 * sum(r["gen_s"] for r in sel) / len(sel),
                      "check ms": 1000 * sum(r["check_s"] for r in sel) / len(sel),
                      "invalid": sum(r["invalid"] for r in sel),
                      "self-intersecting panels": sum(r["self_intersecting"] for r in sel),
                      "ratio violations": sum(r["ratio"] for r in sel),
                      "orientation problems": sum(r["orientation"] for r in sel),
                      "loop-direction problems": sum(r["loop"] for r in sel)})
    emit(table, title=f"bench_generate: {args.n} garments, {args.workers} workers, wall {wall:.1f} s "
         f"({args.n / wall:.0f} garments/s)", json_path=args.json, key="family",
         extra={"wall_s": wall, "n": args.n, "workers": args.workers})
    bad = table[-1]
    return int(any(bad[k] for k in ("invalid", "ratio violations", "orientation problems", "loop-direction problems")))


if __name__ == "__main__":
    raise SystemExit(main())

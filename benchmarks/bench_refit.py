"""Time of one refit at tutorial resolution, both representations, on one garment and body.

    .venv/bin/python benchmarks/bench_refit.py [--spec FILE] [--body smaller] [--steps 10] [--resolution 4]
        [--json FILE]

Default garment: the first two-panel skirt of ``data_samples/patterns``. The target is made first
(two drapes and the transfer, timed apart); then each refit (latent, control points) runs its outer
loop with :class:`sewnb.refit.optimize.RefitConfig` at its defaults, and its result is draped cold
once. The table gives the seconds of the outer loop, per outer step, and of the cold drape, with
the machine's load next to it (the 1-minute load average before and after). ``SEWNB_THREADS`` sets
torch's threads.
"""
from __future__ import annotations

import argparse
import os
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--spec", default=None, help="GarmentCode spec (default: a two-panel skirt of data_samples)")
    ap.add_argument("--body", default="smaller", help="a target body of sewnb.refit.targets.BODIES")
    ap.add_argument("--steps", type=int, default=None)
    ap.add_argument("--resolution", type=float, default=None)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)

    from dataclasses import replace

    import sewnb
    from sewnb.core.report import emit
    from sewnb.implicit.evaluate import load_vae
    from sewnb.learn.data import GCDDataset
    from sewnb.pattern.gcio import load_valid_pattern
    from sewnb.refit.control import ControlPoints
    from sewnb.refit.latent import Latents
    from sewnb.refit.optimize import RefitConfig, drape_cold, refit
    from sewnb.refit.targets import make_target, target_body

    env = sewnb.setup(0, verbose=False)
    cfg = RefitConfig()
    if args.steps:
        cfg = replace(cfg, steps=args.steps)
    if args.resolution:
        cfg = replace(cfg, step=replace(cfg.step, resolution=args.resolution))
    res = cfg.step.resolution
    if args.spec:
        pattern = load_valid_pattern(args.spec)
    else:
        ds = GCDDataset(sewnb.data_dir() / "patterns")
        pattern = next(p for p in (ds.load(i) for i in ds.ids) if p.n_panels == 2)
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    target = make_target(pattern, target_body(args.body), res)
    t_target = time.perf_counter() - t0
    vae, info = load_vae("vae_tutorial")
    rows = []
    for make in (lambda: Latents(pattern, vae, info.config, res), lambda: ControlPoints(pattern, res)):
        t0 = time.perf_counter()
        rep = make()
        t_init = time.perf_counter() - t0
        r = refit(rep, target, cfg)
        t0 = time.perf_counter()
        drape_cold(pattern, r.meshes, target, cfg.step.drape_config())
        t_cold = time.perf_counter() - t0
        rows.append({"refit": rep.name, "garment": pattern.name, "panels": pattern.n_panels, "steps": cfg.steps,
                     "resolution_cm": res, "target_s": t_target, "init_s": t_init, "refit_s": r.seconds,
                     "per_step_s": r.seconds / cfg.steps, "cold_drape_s": t_cold,
                     "total_s": t_init + r.seconds + t_cold, "threads": env.threads,
                     "load_before": load0, "load_after": os.getloadavg()[0]})
    emit(rows, f"one refit ({args.body} body, {res:g} cm, {cfg.steps} steps)", args.json, key="refit")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

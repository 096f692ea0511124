"""Benchmark: body fit, 256x256 render time, drape time of a ~10-panel garment (2 cm).

    SEWNB_THREADS=1 .venv/bin/python benchmarks/bench_drape.py [--json FILE] [--garment SPEC]

Targets: render <= 0.5 s, typical 10-panel drape <= 20 s on the 2-core machine,
body surface within 2 cm of GarmentCode's mean_all on the torso.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import sewnb
from sewnb.core.config import shared_data_dir
from sewnb.core.report import emit
from sewnb.sim import body as B
from sewnb.sim import body_fit
from sewnb.sim.config import DrapeConfig
from sewnb.sim.drape import place_and_drape
from sewnb.sim.dsr import Thresholds, check
from sewnb.sim.panel_mesh import garment_mesh
from sewnb.sim.render import render


def ten_panel_spec():
    d = shared_data_dir()
    if d is None:
        return None
    from sewnb.pattern import load_pattern

    for spec in sorted((d / "gcd_samples").glob("*/*_specification.json")):
        if load_pattern(spec).n_panels == 10:
            return spec
    return None


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", default=None)
    ap.add_argument("--garment", default=None, help="a spec to drape (default: the first 10-panel GCD sample)")
    args = ap.parse_args(argv)
    sewnb.setup(0)
    rows = []
    body = B.Body()
    t = time.time()
    grid = body.grid(1.0)
    rows.append({"what": "body SDF grid 1 cm (cached after the first run)", "value": time.time() - t, "unit": "s"})
    obj = body_fit.mean_all_obj()
    if obj is not None:
        import trimesh

        m = trimesh.load(obj, process=False)
        m.apply_scale(100.0)
        s = body_fit.compare_to_mesh(body, m)
        rows.append({"what": "mean |sdf| of mean_all.obj surface, torso", "value": s["sdf_mean_torso"], "unit": "cm"})
        rows.append({"what": "mean |sdf| of mean_all.obj surface, all", "value": s["sdf_mean_all"], "unit": "cm"})
        apart = obj.parent / "mean_all_apart.obj"
        if apart.exists():  # the legs-apart pose (garments with pants) against GarmentCode's own
            ma = trimesh.load(apart, process=False, force="mesh")
            ma.apply_scale(100.0)
            best, err = body_fit.fit_leg_spread(ma)
            rows.append({"what": f"mean |sdf| of mean_all_apart.obj legs, Body.apart() ({B.APART_LEG_SPREAD} deg)",
                         "value": err[B.APART_LEG_SPREAD], "unit": "cm"})
            rows.append({"what": "  same, straight legs (0 deg)", "value": err[0.0], "unit": "cm"})
            rows.append({"what": "  best spread over 0-10 deg in 0.5 deg steps", "value": best, "unit": "deg"})
    bm = body.mesh(1.0)
    times = []
    for _ in range(5):
        t = time.time()
        render([bm], "front", 256)
        times.append(time.time() - t)
    rows.append({"what": "render 256x256 shaded (median of 5)", "value": float(np.median(times)), "unit": "s"})
    spec = args.garment or ten_panel_spec()
    if spec is not None:
        from sewnb.pattern import load_pattern

        p = load_pattern(spec)
        t = time.time()
        cfg = DrapeConfig()
        gm, res = place_and_drape(garment_mesh(p, 2.0), body, grid, cfg)
        total = time.time() - t
        row = check(gm, res, grid, Thresholds(resolution=2.0))
        rows.append({"what": f"drape {p.name} ({p.n_panels} panels, {gm.n_vertices} vertices, 2 cm)",
                     "value": total, "unit": "s"})
        rows.append({"what": f"  frames {res.frames}, failures: {','.join(row['failures']) or 'none'}",
                     "value": float(res.frames), "unit": "frames"})
    emit(rows, title="bench_drape", json_path=args.json, key="what")


if __name__ == "__main__":
    main()

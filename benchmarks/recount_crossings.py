"""Recount the body-crossing edges of saved drapes with more points per edge than the DSR check.

    SEWNB_THREADS=1 .venv/bin/python -m sewnb drape --data DIR --out OUT --json run.json
    .venv/bin/python benchmarks/recount_crossings.py --data DIR --out OUT --json run.json [--points 41]

``sewnb.sim.dsr.crossing_edges`` looks at 5 points of each edge (ends, quarter points, midpoint): 0.5 cm
apart on a 2 cm edge, but 2.5 cm apart on one stretched to 10 cm, and an option that pushes exactly
those points out of the body (``DrapeConfig.edge_contact``) could pass the check with the edge
still cutting through a limb between them. This reads each ``OUT/<name>/<name>_sim.ply`` (the
welded mesh the check saw), counts again with ``--points`` points, and prints per sample the two
counts and the sample's failures with ``body_penetration`` decided by the recount (threshold
``dsr.Thresholds().body_edges``), then the DSR both ways. The body is the one ``drape`` used
(``body.drape_body``: legs apart for pants, mean_all otherwise; ``--body`` as for ``drape``).
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def main(argv=None):
    import trimesh

    from sewnb.commands.drape import drape_specs
    from sewnb.core.report import emit
    from sewnb.pattern import load_pattern
    from sewnb.sim.body import drape_body, load_body
    from sewnb.sim.dsr import Thresholds, crossing_edges, sample_name

    ap = argparse.ArgumentParser()
    ap.add_argument("--data", required=True, help="the folder given to 'sewnb drape --data'")
    ap.add_argument("--out", required=True, help="the folder given to 'sewnb drape --out'")
    ap.add_argument("--json", required=True, help="the report of that run ('sewnb drape --json')")
    ap.add_argument("--points", type=int, default=41, help="points per edge (41: 0.25 cm apart on a 10 cm edge)")
    ap.add_argument("--body", default=None)
    ap.add_argument("--resolution", type=float, default=2.0, help="the run's triangle size, cm (for the threshold)")
    args = ap.parse_args(argv)

    rep = json.loads(Path(args.json).read_text())
    th = Thresholds(resolution=args.resolution)
    base = load_body(args.body)
    grids, rows = {}, []
    for spec in drape_specs(args.data):
        name = sample_name(spec)
        fails = rep.get(f"sample/{name}/failures")
        ply = Path(args.out) / name / f"{name}_sim.ply"
        if fails is None or not ply.exists():
            continue
        body = drape_body(list(load_pattern(spec).panels), base)
        key = "given" if body is base else "legs apart"
        if key not in grids:
            grids[key] = body.grid(1.0)
        grid = grids[key]
        m = trimesh.load(ply, process=False)
        v, f = np.asarray(m.vertices), np.asarray(m.faces)
        n5 = len(crossing_edges(v, f, grid, th.inside_tol))
        nd = len(crossing_edges(v, f, grid, th.inside_tol, points=args.points))
        kinds = [k for k in fails.split(",") if k not in ("-", "", "body_penetration")]
        if nd > th.body_edges:
            kinds.append("body_penetration")
        rows.append({"name": name, "body_edges": n5, f"body_edges_{args.points}": nd,
                     "failures": fails, "failures_recount": ",".join(kinds) or "-"})
    emit(rows, title=f"body-crossing edges at 5 and {args.points} points per edge: {args.out}")
    n = len(rows)
    ok5 = sum(r["failures"] == "-" for r in rows)
    okd = sum(r["failures_recount"] == "-" for r in rows)
    emit([{"check": "5 points (sewnb drape)", "samples": n, "succeeded": ok5, "dsr": ok5 / max(n, 1)},
          {"check": f"{args.points} points", "samples": n, "succeeded": okd, "dsr": okd / max(n, 1)}],
         title="draping success rate")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The geometric stitch baseline on a GCD-layout folder: precision, recall, F1, time, validity.

    .venv/bin/python benchmarks/bench_stitch_heuristic.py --data DIR [--limit N] [--json FILE]
        [--histogram] [--ablation] [--matching optimal|greedy]

For every ``*_specification.json`` under ``DIR`` (``pattern.folders.find_specs``) the stitches are
predicted from the placed panels alone (``sewnb.stitching.predict_stitches``, around the body of
the garment's ``<id>_body_measurements.yaml`` when present, else ``mean_all``) and compared with
the file's own stitches (``sewnb.stitching.metrics``: per garment, then averaged over garments).
The table has one row per cost (``--ablation`` adds the simpler costs the baseline is built
from); ``validate_fail`` counts predicted patterns that ``validate_pattern`` rejects.
``--histogram`` prints, for the true stitched pairs, their mean 3D distance and in-plane
distance (layer gap removed), next to the distance of each stitched edge's nearest
non-partner, which is why plain 3D proximity fails.

Example: ``python -m sewnb generate --n 100 --seed 7 --out /tmp/gen100`` then
``benchmarks/bench_stitch_heuristic.py --data /tmp/gen100``; real garments:
``--data ../shared/data/gcd_samples``.
"""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

BINS = (0, 1, 2, 5, 10, 15, 20, 30, 60, np.inf)


def ablations(base):
    """Named configurations, from 3D proximity alone up to the full baseline."""
    plain = replace(base, layers=False, w_gap=0.0, w_end=0.0, w_length=0.0, use_body=False)
    return [
        ("3d_distance", replace(plain, threshold=10.0)),
        ("3d+length", replace(plain, w_length=base.w_length, threshold=15.0)),
        ("layers", replace(plain, layers=True, w_gap=base.w_gap, threshold=base.threshold)),
        ("layers+end+length", replace(base, use_body=False)),
        ("full", base),
    ]


def load_body_for(spec: Path, pattern):
    """The body a garment was made for (its measurements YAML, or mean_all), legs apart for pants."""
    from sewnb.pattern.folders import spec_id
    from sewnb.sim.body import drape_body, load_body

    yaml = spec.with_name(f"{spec_id(spec)}_body_measurements.yaml")
    return drape_body(list(pattern.panels), load_body(yaml) if yaml.is_file() else None)


def histogram_rows(patterns) -> list[dict]:
    """True pairs' mean 3D and in-plane distances and each stitched edge's nearest non-partner."""
    from sewnb.stitching.edges import edge_set
    from sewnb.stitching.heuristic import DEFAULT, allowed_pairs, geometric_terms

    true3, truep, alt3, altp, own3, ownp = [], [], [], [], [], []
    for p in patterns:
        es = edge_set(p, DEFAULT.n_points)
        idx = es.index()
        t = geometric_terms(es, DEFAULT)
        ok = allowed_pairs(es)
        ok = ok | ok.T
        P = es.points
        d3 = np.stack([np.linalg.norm(P[:, None] - B[None], axis=-1).mean(-1) for B in (P[:, ::-1], P)], -1)
        inplane = np.minimum(t["inplane"], t["inplane"].transpose(1, 0, 2))
        partner = {}
        for st in p.stitches:
            a, b = idx[st.a], idx[st.b]
            o = int(st.right_wrong)
            true3.append(d3[a, b, o])
            truep.append(inplane[a, b, o])
            partner[a], partner[b] = (b, o), (a, o)
        for a, (b, o) in partner.items():
            m = ok[a].copy()
            m[b] = False
            if m.any():
                alt3.append(d3[a, m].min())
                altp.append(inplane[a, m].min())
                own3.append(d3[a, b, o])
                ownp.append(inplane[a, b, o])
    rows = []
    nearer = {"3D": float(np.mean(np.array(alt3) < np.array(own3))),
              "in-plane": float(np.mean(np.array(altp) < np.array(ownp)))}
    for name, vals in (("true pairs, 3D", true3), ("nearest other, 3D", alt3),
                       ("true pairs, in-plane", truep), ("nearest other, in-plane", altp)):
        h, _ = np.histogram(vals, BINS)
        row = {"distance (cm)": name}
        row.update({f"<{b:g}" if np.isfinite(b) else f">={BINS[-2]:g}": int(c) for b, c in zip(BINS[1:], h)})
        if name.startswith("nearest"):
            row["share_nearer_other"] = nearer[name.split(", ")[1]]
        rows.append(row)
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", required=True, help="GCD-layout folder of specs")
    ap.add_argument("--limit", type=int, default=None, help="first N specs only")
    ap.add_argument("--json", default=None, help="write the numbers as flat JSON")
    ap.add_argument("--histogram", action="store_true", help="print the distance histograms")
    ap.add_argument("--ablation", action="store_true", help="also score the simpler costs")
    ap.add_argument("--matching", default="optimal", choices=("greedy", "optimal"))
    args = ap.parse_args(argv)

    import sewnb
    from sewnb.core.report import emit
    from sewnb.pattern import load_pattern
    from sewnb.pattern.folders import find_specs
    from sewnb.pattern.validate import validate_pattern
    from sewnb.stitching.heuristic import DEFAULT, predict_stitches
    from sewnb.stitching.metrics import mean_stitch_scores, stitch_scores

    sewnb.setup(0)
    data = Path(args.data)
    if not data.exists():
        print(f"no such folder: {data}", file=sys.stderr)
        return 2
    specs = find_specs(data)[: args.limit]
    if not specs:
        print(f"no specification files under {data}", file=sys.stderr)
        return 2
    patterns = [load_pattern(s) for s in specs]
    bodies = [load_body_for(s, p) for s, p in zip(specs, patterns)]
    base = replace(DEFAULT, matching=args.matching)
    configs = ablations(base) if args.ablation else [("full", base)]

    rows = []
    for name, cfg in configs:
        scores, fails = [], 0
        t0 = time.perf_counter()
        for p, body in zip(patterns, bodies):
            q = predict_stitches(p, cfg, body=body)
            fails += bool(validate_pattern(q))
            scores.append(stitch_scores(q, p))
        dt = (time.perf_counter() - t0) / len(patterns)
        m = mean_stitch_scores(scores)
        rows.append({"cost": name, "garments": m["garments"], "precision": m["precision"], "recall": m["recall"],
                     "f1": m["f1"], "orientation": m["orientation"], "s_per_garment": dt,
                     "validate_fail": fails})
    extra = {"data": str(data), "matching": args.matching, "threshold": base.threshold}
    if args.histogram:
        hist = histogram_rows(patterns)
        emit(hist, title=f"distances of stitched pairs ({len(patterns)} garments, {data.name})", digits=2)
        print()
        for r in hist:
            extra.update({f"hist/{r['distance (cm)']}/{k}": v for k, v in r.items() if k != "distance (cm)"})
    emit(rows, title=f"geometric stitch baseline on {data} ({args.matching} matching)", json_path=args.json,
         key="cost", extra=extra)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``python -m sewnb pairs --data DIR --out OUT``: build the (image, pattern) pairs of estimation.

Every garment of ``--data`` is draped on the default body (in ``--workers`` processes; the drape
rows and meshes go to ``OUT/drapes`` and are reused by a later run with the same settings, so a
killed run resumes), each garment that passes the draping-success checks is rendered into a view
sheet, and ``OUT`` becomes a GCD-layout folder of pairs with the source folder's split
(:mod:`sewnb.estimation.pairs`). The table reports the set's draping success and what was left out.
"""
from __future__ import annotations


def register(sub):
    from ._common import add_json_option

    p = sub.add_parser("pairs", help="drape and render a folder of garments into (image, pattern) pairs")
    p.add_argument("--data", required=True, help="GCD-layout folder of garments (with a split file)")
    p.add_argument("--out", required=True, help="pair folder to write (and resume)")
    p.add_argument("--workers", type=int, default=1, help="parallel drape processes")
    p.add_argument("--split", default="all", help="drape only the garments of this split of --data (train | "
                                                  "validation | test | all); earlier runs' pairs stay")
    p.add_argument("--limit", type=int, default=None, help="only the first N garments (sorted)")
    p.add_argument("--size", type=int, default=128, help="pixels per view side (a multiple of 16)")
    p.add_argument("--resolution", type=float, default=2.0, help="drape triangle size, cm")
    p.add_argument("--max-frames", type=int, default=800, help="drape frame budget")
    p.add_argument("--keep-unsettled", action="store_true",
                   help="also keep garments whose only failure is not_static (still moving at the frame budget): "
                        "cheaper training pairs; test pairs should pass every check")
    add_json_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    import time
    from collections import Counter

    from ..core import config
    from ..core.errors import ConfigError
    from ..core.report import emit
    from ..estimation.pairs import render_pairs, rendered, write_split
    from ..sim.config import DrapeConfig
    from ..sim.dsr import summarize
    from .drape import check_drape_options, drape_all, drape_specs

    config.setup(0, verbose=False)
    check_drape_options(args)
    if args.size < 16 or args.size % 16:
        raise ConfigError(f"--size must be a positive multiple of 16, got {args.size}")
    from pathlib import Path

    out = Path(args.out)
    specs = drape_specs(args.data)
    if args.split != "all":
        from ..learn.data import GCDDataset
        from ..pattern.folders import spec_id

        splits = GCDDataset(args.data).splits
        if args.split not in splits:
            raise ConfigError(f"--split {args.split}: the folder's splits are {sorted(splits)}", file=str(args.data))
        ids = set(splits[args.split])
        specs = [s for s in specs if spec_id(s) in ids]
    specs = specs[: args.limit]
    cfg_kw = {"resolution": args.resolution, "max_frames": args.max_frames}
    t0 = time.time()
    rows = drape_all(specs, None, cfg_kw, out / "drapes", out / "drapes", args.workers)
    t_drape = time.time() - t0
    kept = render_pairs(rows, specs, out, None, DrapeConfig(**cfg_kw).pants_apart, args.size,
                        allow=("not_static",) if args.keep_unsettled else ())
    split = write_split(args.data, out, sorted(set(kept) | set(rendered(out))))
    s = summarize(rows)
    fails = Counter(k for r in rows for k in r.get("failures", []))
    unsettled = sum(1 for r in rows if r.get("failures") == ["not_static"])
    table = [{"item": "garments", "value": len(rows)}, {"item": "kept", "value": len(kept)},
             {"item": "draping success", "value": round(s["dsr"], 3)}]
    if args.keep_unsettled:
        table += [{"item": "kept although not static", "value": unsettled}]
    table += [{"item": f"failure: {k}", "value": v} for k, v in sorted(fails.items())]
    table += [{"item": f"pairs in {k}", "value": len(v)} for k, v in split.items()]
    table += [{"item": "drape wall time, s", "value": round(t_drape, 1)},
              {"item": "median drape, s", "value": round(s.get("seconds_median", float("nan")), 1)}]
    emit(table, f"pairs: {args.data} -> {out} ({args.workers} workers, {args.resolution} cm, "
                f"at most {args.max_frames} frames)", json_path=args.json, key="item")
    return 0

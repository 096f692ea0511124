"""``python -m sewnb stats DIR [DIR2]``: dataset statistics of a GCD-layout folder, side by side
with a second folder (e.g. real GCD specs) and the relative gap."""
from __future__ import annotations


def register(sub):
    from ._common import add_json_option

    p = sub.add_parser("stats", help="garment-type mix, panels/edges/stitches, edge types of GCD-layout folders")
    p.add_argument("dir", help="folder of <id>/<id>_specification.json (e.g. sewnb generate output)")
    p.add_argument("dir2", nargs="?", default=None, help="reference folder (e.g. shared/data/gcd_samples)")
    p.add_argument("--limit", type=int, default=None, help="read at most this many patterns per folder")
    p.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    add_json_option(p)
    p.set_defaults(func=run)


def _record(path):
    """``(record, None)`` of a sound spec, ``(None, error text)`` of one ``validate`` refuses."""
    from ..core.errors import PatternError
    from ..garments.stats import pattern_record
    from ..pattern.gcio import load_valid_pattern

    try:
        return pattern_record(load_valid_pattern(path)), None
    except PatternError as e:
        return None, str(e)


def folder_summary(folder, limit=None, workers=None) -> tuple[dict, list[str]]:
    """The statistics of the sound specs of ``folder`` and the errors of the others."""
    import os
    from multiprocessing import get_context

    from tqdm.auto import tqdm

    from ..core.errors import SewnbError
    from ..garments.stats import summarize
    from ..pattern.folders import specs_by_id

    paths = list(specs_by_id(folder).values())[:limit]
    if not paths:
        raise SewnbError("no *_specification.json found", file=folder)
    workers = workers or os.cpu_count() or 1
    bar = dict(total=len(paths), desc=f"stats {folder}", unit="pattern", leave=False)
    if workers > 1 and len(paths) > 50:
        with get_context("spawn").Pool(workers) as pool:
            results = list(tqdm(pool.imap(_record, paths, chunksize=32), **bar))
    else:
        results = [_record(p) for p in tqdm(paths, **bar)]
    records = [r for r, _ in results if r is not None]
    if not records:
        raise SewnbError(f"none of the {len(paths)} specs is valid (first: {results[0][1]})", file=folder)
    return summarize(records), [e for _, e in results if e is not None]


def run(args) -> int:
    from pathlib import Path

    from ..core.report import emit
    from ..garments.stats import CALIBRATED, compare_rows

    a, bad = folder_summary(args.dir, args.limit, args.workers)
    b = None
    if args.dir2:
        b, bad2 = folder_summary(args.dir2, args.limit, args.workers)
        bad += bad2
    names = (Path(args.dir).name or "dir", Path(args.dir2).name if args.dir2 else "")
    rows = compare_rows(a, b, names=("A:" + names[0], "B:" + names[1]))
    extra = {}
    if b is not None:
        gaps = {k: abs(r["rel_gap"]) for r in rows for k in [r["metric"]] if k in CALIBRATED}
        extra = {"calibrated_within_25pct": all(g <= 0.25 for g in gaps.values()),
                 "max_calibrated_gap": max(gaps.values())}
    emit(rows, title=f"dataset statistics: A={args.dir}" + (f" vs B={args.dir2}" if b else ""),
         json_path=args.json, key="metric", extra=extra)
    if extra:
        print(f"calibrated metrics ({', '.join(CALIBRATED)}): max |rel gap| = {extra['max_calibrated_gap']:.3f}"
              f" -> {'within' if extra['calibrated_within_25pct'] else 'OUTSIDE'} 25 %")
    for e in bad:  # counted out of the statistics, named here
        print(f"invalid, left out: {e}")
    return 1 if bad else 0

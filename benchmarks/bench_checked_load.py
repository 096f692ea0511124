"""The checked load against a plain parse: what ``validate``'s rules cost per spec, and where.

    SEWNB_THREADS=1 .venv/bin/python benchmarks/bench_checked_load.py [FOLDER ...] [--repeat N] [--json FILE]
        [--outcomes FILE] [--compare FILE]

Without folders it reads shared/data/gcd_samples (357 GCD specs). Rows: the plain parse
(``load_pattern``), the checked load (``load_valid_pattern``: parse, structure, geometry,
stitches) and the checks alone on the parsed patterns, split into structure, geometry (edge
lengths, extent, area, self-crossing) and stitches; each the best of ``--repeat`` passes.
``--outcomes FILE`` writes every file's outcome (its problems as kind and panel, none for a
valid spec); ``--compare FILE`` checks them against such a file, so a faster check
can be shown to give the same results.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from spec_folders import spec_files


def _best(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def outcomes(files) -> dict:
    """``{file name: [[kind, panel], ...]}``: the problems of the checked load, none for a valid spec."""
    from sewnb.core.errors import PatternError
    from sewnb.pattern.gcio import load_valid_pattern

    out = {}
    for f in files:
        try:
            load_valid_pattern(f)
            out[Path(f).name] = []
        except PatternError as e:
            out[Path(f).name] = [[p.kind, p.panel] for p in getattr(e, "problems", None) or [e]]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="*")
    ap.add_argument("--repeat", type=int, default=3, help="passes per step; the best is reported")
    ap.add_argument("--json", default=None)
    ap.add_argument("--outcomes", default=None, help="write every file's outcome to this JSON file")
    ap.add_argument("--compare", default=None, help="check the outcomes against this JSON file")
    args = ap.parse_args(argv)

    from sewnb.core.fileio import atomic_write_json
    from sewnb.core.report import emit
    from sewnb.pattern import load_pattern
    from sewnb.pattern import validate as V
    from sewnb.pattern.gcio import load_valid_pattern

    files = spec_files(args.folders)
    if files is None:
        return 2
    patterns = [load_pattern(f) for f in files]
    panels = [q for p in patterns for q in p.panels.values()]

    def checked():
        for f in files:
            load_valid_pattern(f)

    steps = {
        "parse (load_pattern)": lambda: [load_pattern(f) for f in files],
        "checked load (load_valid_pattern)": checked,
        "checks: structure": lambda: [V.panel_structure_problems(q) for q in panels],
        "checks: geometry": lambda: [V.pattern_geometry_problems(p.panels.values()) for p in patterns],
        "checks: stitches": lambda: [V.stitch_problems(p) for p in patterns],
    }
    rows = []
    for name, fn in steps.items():
        try:
            s = _best(fn, max(1, args.repeat))
        except V.PatternError:  # an invalid spec among the files: the checked load row is not a timing
            s = float("nan")
        rows.append({"step": name, "seconds": s, "per_spec_ms": 1e3 * s / len(files)})
    parse_ms, checked_ms = rows[0]["per_spec_ms"], rows[1]["per_spec_ms"]
    extra = {"specs": len(files), "panels": len(panels), "checked_over_parse": checked_ms / parse_ms}
    rc = 0
    if args.outcomes or args.compare:
        got = outcomes(files)
        extra["valid"] = sum(not o for o in got.values())
        if args.outcomes:
            atomic_write_json(args.outcomes, got)
        if args.compare:
            ref = json.loads(Path(args.compare).read_text())
            differ = sorted(k for k in set(ref) | set(got) if ref.get(k) != got.get(k))
            extra["outcomes_differing"] = len(differ)
            for k in differ[:10]:
                print(f"differs: {k}: {ref.get(k)} -> {got.get(k)}", file=sys.stderr)
            rc = 1 if differ else 0
    emit(rows, title=f"checked load on {len(files)} specs ({len(panels)} panels): "
         f"{checked_ms:.2f} ms per spec, {checked_ms / parse_ms:.1f}x the parse", json_path=args.json,
         key="step", extra=extra)
    if "outcomes_differing" in extra:
        print(f"{extra['valid']} of {len(files)} load as valid; outcomes differing from {args.compare}: "
              f"{extra['outcomes_differing']}")
    return rc


if __name__ == "__main__":
    sys.exit(main())

"""``python -m sewnb validate PATH...``: check GarmentCode spec files or GCD-layout folders.

Folders are searched recursively: every ``*_specification.json`` is checked, and any other
``*.json`` that parses as a spec (has a top-level ``pattern``). Prints each problem, then a
summary (files read, valid, problems by kind); exit code 0 when every file is valid, else 1.
"""
from __future__ import annotations

import sys
from collections import Counter


def register(sub):
    from ._common import add_json_option

    p = sub.add_parser("validate", help="validate GarmentCode spec files / GCD folders")
    p.add_argument("paths", nargs="+", metavar="PATH", help="spec JSON files or folders (searched recursively)")
    p.add_argument("--max-print", type=int, default=50, help="print at most this many problems (default 50)")
    add_json_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from tqdm import tqdm

    from ..core.report import emit
    from ..pattern.folders import find_specs
    from ..pattern.gcio import validate_file

    files = find_specs(*args.paths)
    if not files:
        from ..core.errors import ConfigError

        raise ConfigError("no GarmentCode spec files (*_specification.json, or *.json with a 'pattern') found",
                          file=", ".join(map(str, args.paths)))
    kinds, invalid, shown = Counter(), 0, 0
    for f in tqdm(files, desc="validate", unit="file", disable=len(files) < 20, file=sys.stderr):
        problems = validate_file(f)
        invalid += bool(problems)
        for pr in problems:
            kinds[pr.kind] += 1
            if shown < args.max_print:
                print(f"{pr.kind}: {pr}")
                shown += 1
    if shown < sum(kinds.values()):
        print(f"... {sum(kinds.values()) - shown} more problem(s) not printed")
    rows = [{"item": "files_read", "count": len(files)}, {"item": "valid", "count": len(files) - invalid},
            {"item": "invalid", "count": invalid}]
    rows += [{"item": f"problem:{k}", "count": n} for k, n in sorted(kinds.items())]
    emit(rows, title="sewnb validate", json_path=args.json, key="item")
    return 0 if invalid == 0 else 1

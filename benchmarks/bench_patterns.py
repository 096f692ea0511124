"""Read the real GarmentCode specs and time the pattern core: load, validate, write, sample.

    .venv/bin/python benchmarks/bench_patterns.py [FOLDER ...] [--json FILE]

Without folders it reads shared/data/gcd_samples (357 GCD specs). Target: loading
all of them in < 5 s on one core of the 2-core machine.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from spec_folders import spec_files


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="*")
    ap.add_argument("--samples", type=int, default=1024, help="boundary points per panel for the sampling timing")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)

    from tqdm import tqdm

    from sewnb.core.report import emit
    from sewnb.pattern import load_pattern, save_pattern

    files = spec_files(args.folders)
    if files is None:
        return 2

    t = time.perf_counter()
    patterns = [load_pattern(f) for f in tqdm(files, desc="load", unit="spec", file=sys.stderr)]
    t_load = time.perf_counter() - t
    n_panels = sum(p.n_panels for p in patterns)
    n_edges = sum(q.n_edges for p in patterns for q in p.panels.values())

    t = time.perf_counter()
    problems = sum(len(p.validate()) for p in tqdm(patterns, desc="validate", unit="spec", file=sys.stderr))
    t_validate = time.perf_counter() - t

    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        for i, p in enumerate(patterns):
            save_pattern(p, Path(tmp) / f"{i}_specification.json")
        t_save = time.perf_counter() - t

    t = time.perf_counter()
    for p in patterns:
        for q in p.panels.values():
            q.boundary_sample(args.samples, rng=0)
    t_sample = time.perf_counter() - t

    rows = [
        {"step": "load", "seconds": t_load, "per_spec_ms": 1e3 * t_load / len(files), "target_s": 5.0,
         "ok": t_load < 5.0},
        {"step": "validate", "seconds": t_validate, "per_spec_ms": 1e3 * t_validate / len(files)},
        {"step": "save", "seconds": t_save, "per_spec_ms": 1e3 * t_save / len(files)},
        {"step": f"boundary_sample({args.samples})", "seconds": t_sample, "per_spec_ms": 1e3 * t_sample / len(files)},
    ]
    extra = {"specs": len(files), "panels": n_panels, "edges": n_edges, "problems": problems}
    emit(rows, title=f"pattern core on {len(files)} specs ({n_panels} panels, {n_edges} edges, "
         f"{problems} problems)", json_path=args.json, key="step", extra=extra)
    return 0 if t_load < 5.0 and problems == 0 else 1


if __name__ == "__main__":
    sys.exit(main())

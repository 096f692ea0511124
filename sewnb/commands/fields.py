"""``python -m sewnb fields --data DIR --out NPZ``: exact SDF/UDF samples of every panel of a
GCD-layout folder, cached in one ``.npz`` (written atomically; rerunning with the same settings
and sources reuses it). Every ``--chunk`` patterns the samples so far are saved in a partial file
beside it (:func:`sewnb.implicit.fields.build_cache`), so a killed run, run again, resumes where it
stopped and ends with the uninterrupted run's cache; the partial files and any temporary file a
kill left are removed.

Every spec is read as ``validate`` checks it (:func:`sewnb.pattern.gcio.load_valid_patterns`): a
broken one is named (file, panel, edge) and left out of the cache, and the exit code is then 1."""
from __future__ import annotations


def register(sub):
    from ._common import add_json_option

    p = sub.add_parser("fields", help="build the per-dataset SDF/UDF sample cache (.npz)")
    p.add_argument("--data", required=True, help="folder with rand_*/rand_*_specification.json (or *.json)")
    p.add_argument("--out", default=None, help="output .npz (default: <cache>/fields_<folder>.npz)")
    p.add_argument("--n-query", type=int, default=4096, help="query points per panel")
    p.add_argument("--n-boundary", type=int, default=512, help="encoder boundary points per panel")
    p.add_argument("--mix", type=float, nargs=3, default=None, metavar=("UNIFORM", "BOUNDARY", "ENDPOINT"),
                   help="query mix fractions (default 0.25 0.5 0.25)")
    p.add_argument("--scale", type=float, default=None, help="global cm per normalized unit (default: per panel)")
    p.add_argument("--limit", type=int, default=None, help="only the first N patterns (sorted)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--chunk", type=int, default=25, help="patterns per partial file (what a killed run keeps)")
    add_json_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    import time
    from pathlib import Path

    import numpy as np

    from ..core import config
    from ..core.errors import ConfigError
    from ..core.report import emit
    from ..implicit.fields import QueryMix, build_cache
    from ..pattern.folders import find_specs
    from ..pattern.gcio import load_valid_patterns

    config.setup(args.seed, verbose=False)
    data = Path(args.data)
    if not data.is_dir():
        raise ConfigError(f"--data is not a folder: {data}", file=str(data))
    files = find_specs(data)[: args.limit] if args.limit else find_specs(data)
    if not files:
        raise ConfigError("no *_specification.json or *.json patterns found", file=str(data))
    if min(args.n_query, args.n_boundary, args.chunk) < 1:
        raise ConfigError("--n-query, --n-boundary and --chunk must be >= 1")
    mix = QueryMix(*args.mix) if args.mix else QueryMix()
    out = Path(args.out) if args.out else config.cache_dir() / f"fields_{data.name}.npz"
    _, bad = load_valid_patterns(files)
    for f, e in bad:
        print(f"invalid, left out: {f}: {e}")
    broken = {f for f, _ in bad}
    files = [f for f in files if Path(f) not in broken]
    if not files:
        raise ConfigError(f"every spec is broken ({len(bad)}); nothing to sample", file=str(data))
    started = time.time()
    for stale in out.parent.glob(f".{out.name}.*.tmp"):  # left by a killed run's atomic write
        if stale.stat().st_mtime < started - 1:
            stale.unlink(missing_ok=True)
    c = build_cache(files, out, n_boundary=args.n_boundary, n_query=args.n_query, mix=mix, seed=args.seed,
                    scale=args.scale, chunk=args.chunk)
    scale = c["frame"][:, 2]
    rows = [dict(patterns=len(files), panels=int(len(c["panel"])), n_query=int(c["query"].shape[1]),
                 inside_fraction=float((c["sdf"] < 0).mean()), scale_min_cm=float(scale.min()),
                 scale_median_cm=float(np.median(scale)), scale_max_cm=float(scale.max()),
                 max_endpoints=int(c["n_endpoints"].max()))]
    emit(rows, title=f"fields cache {out}", json_path=args.json)
    if bad:
        print(f"{len(bad)} invalid spec(s) left out")
    return 1 if bad else 0

"""``python -m sewnb encode --data DIR --out CACHE [--checkpoint vae_tutorial]``: encode every garment
of a GCD-layout folder into panel tokens for flow matching (:mod:`sewnb.flow.data`; resumable).
Broken specs are named and left out; the exit code is then 1."""
from __future__ import annotations


def register(sub) -> None:
    from ._common import add_json_option

    p = sub.add_parser("encode", help="encode a GCD-layout folder into panel tokens (the flow's training data)")
    p.add_argument("--data", required=True, help="GCD-layout folder (with its split file)")
    p.add_argument("--out", required=True, help="cache folder (chunks + manifest; resumes if present)")
    p.add_argument("--checkpoint", default="vae_tutorial", help="VAE checkpoint whose encoder is used")
    add_json_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    import time

    import numpy as np

    from ..core import config
    from ..core.report import emit
    from ..flow.data import build_token_cache, load_token_cache

    config.setup(0)
    t0 = time.perf_counter()
    build_token_cache(args.data, args.out, args.checkpoint)
    cache = load_token_cache(args.out)
    counts = np.array([len(t) for t in cache.tokens])
    rows = [{"split": s, "garments": int((cache.split == s).sum()),
             "panels": int(counts[cache.split == s].sum())} for s in ("train", "validation", "test")]
    emit(rows, title=f"token cache {args.out}: max {cache.max_panels} panels per garment, "
         f"{time.perf_counter() - t0:.0f} s", json_path=args.json, key="split")
    for sid, why in sorted(cache.skipped.items()):
        print(f"invalid, left out: {sid}: {why}")
    if cache.skipped:
        print(f"{len(cache.skipped)} invalid spec(s) left out of the token cache")
    return 1 if cache.skipped else 0

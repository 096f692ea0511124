"""``python -m sewnb sample --n N --seed S --out DIR [--checkpoint flow_tutorial]``: draw new garments
from the latent flow model and write them as GarmentCode JSON in GarmentCodeData's layout
(``DIR/<id>/<id>_specification.json``), with a table of what was drawn."""
from __future__ import annotations


def register(sub) -> None:
    from ._common import add_json_option

    p = sub.add_parser("sample", help="draw garments from the flow model; write GCD-layout specs")
    p.add_argument("--n", type=int, required=True, help="number of garments")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--checkpoint", default="flow_tutorial")
    p.add_argument("--steps", type=int, default=None, help="ODE steps (default: the checkpoint's)")
    p.add_argument("--method", default=None, help="euler | midpoint (default: the checkpoint's)")
    p.add_argument("--stitch", default="stitch_tutorial", help="stitch checkpoint, or 'heuristic' (geometric baseline)")
    add_json_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    import time
    from pathlib import Path

    import numpy as np

    from ..core import config
    from ..core.errors import ConfigError
    from ..core.fileio import atomic_write_json
    from ..core.report import emit
    from ..flow.generate import load_flow, sample_patterns
    from ..flow.metrics import pattern_validity
    from ..flow.path import METHODS
    from ..pattern import save_pattern

    if args.n < 1:
        raise ConfigError(f"--n must be at least 1, got {args.n}")
    if args.steps is not None and args.steps < 1:
        raise ConfigError(f"--steps must be at least 1, got {args.steps}")
    if args.method is not None and args.method not in METHODS:
        raise ConfigError(f"unknown --method {args.method!r} (use one of {METHODS})")
    config.setup(args.seed)
    bundle = load_flow(args.checkpoint, stitch=args.stitch)
    t0 = time.perf_counter()
    samples = sample_patterns(bundle, args.n, args.seed, args.steps, args.method)
    seconds = time.perf_counter() - t0
    out = Path(args.out)
    report, valid = [], 0
    for s in samples:
        p = s["pattern"]
        ok, reasons = pattern_validity(p) if p is not None else (False, ["no panel could be built"])
        valid += ok
        if p is not None:
            save_pattern(p, out / p.name / f"{p.name}_specification.json")
        report.append({"name": p.name if p is not None else None, "slots": s["n_slots"],
                       "panels": p.n_panels if p is not None else 0, "stitches": len(p.stitches) if p else 0,
                       "valid": bool(ok), "reasons": reasons, "failed_panels": s["failed"]})
    atomic_write_json(out / "sample_report.json", {"checkpoint": args.checkpoint, "seed": args.seed,
                                                   "n": args.n, "seconds": seconds, "garments": report})
    panels = np.array([r["panels"] for r in report])
    rows = [{"garments": args.n, "valid": valid, "valid_share": valid / max(1, args.n),
             "mean_panels": float(panels.mean()) if len(panels) else 0.0,
             "failed_panels": sum(len(r["failed_panels"]) for r in report), "seconds": seconds}]
    emit(rows, title=f"sewnb sample: {args.n} garments from {args.checkpoint} -> {out}", json_path=args.json)
    return 0

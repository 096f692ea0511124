"""``python -m sewnb complete --spec FILE --keep NAME[,NAME...] --out OUT``: keep some panels of a
GarmentCode pattern and let the guided flow complete the garment (paper §4.3).

``--mask PNG [--cm-per-px C]`` (repeatable) adds a drawn panel: its outline is taken from the
image (the largest region), its shape and size are guided, the flow places it. Without ``--spec``
the garment is completed from the masks alone. Each completion is written in GarmentCodeData's
layout, ``OUT/<name>/<name>_specification.json``, with stitches from the stitch model, and a table
says what was completed.
"""
from __future__ import annotations


def register(sub) -> None:
    from ._common import add_json_option

    p = sub.add_parser("complete", help="complete a sewing pattern from some of its panels (guided flow)")
    p.add_argument("--spec", default=None, help="GarmentCode spec JSON holding the given panels")
    p.add_argument("--keep", default=None, help="comma-separated names of the panels of --spec to keep")
    p.add_argument("--mask", action="append", default=[], metavar="PNG", help="a drawn panel as a binary image")
    p.add_argument("--cm-per-px", type=float, default=0.5, help="scale of the mask images (cm per pixel)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--n", type=int, default=1, help="completions to draw (different noise)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--keep-as", default="original", choices=("original", "decoded"),
                   help="write the kept panels as given (original) or as the flow decodes them")
    p.add_argument("--count", default="learned", help="panel-count rule: learned | residual | prior")
    p.add_argument("--checkpoint", default="flow_tutorial")
    p.add_argument("--stitch", default="stitch_tutorial", help="stitch checkpoint, or 'heuristic'")
    add_json_option(p)
    p.set_defaults(func=run)


def _masks(paths, cm_per_px):
    import matplotlib.image as mpimg

    from ..completion.recover import contour_of_mask
    from ..core.errors import PatternError

    out = []
    for path in paths:
        try:
            img = mpimg.imread(path)
        except (OSError, ValueError, SyntaxError) as e:
            raise PatternError(f"cannot read the mask image ({e})", file=path) from None
        out.append(contour_of_mask(img, cm_per_px, name=str(path)))
    return out


def run(args) -> int:
    import time
    from pathlib import Path

    from ..completion.guide import GuideConfig
    from ..completion.pipeline import complete_pattern
    from ..core import config
    from ..core.errors import ConfigError
    from ..core.fileio import atomic_write_json
    from ..core.report import emit
    from ..flow.generate import load_flow
    from ..flow.metrics import pattern_validity
    from ..pattern import save_pattern
    from ..pattern.gcio import load_valid_pattern

    if args.n < 1:
        raise ConfigError(f"--n must be at least 1, got {args.n}")
    if args.spec is None and not args.mask:
        raise ConfigError("give --spec with --keep, or one or more --mask images")
    if args.spec is not None and not args.keep:
        raise ConfigError("--spec needs --keep NAME[,NAME...]: the panels to keep")
    config.setup(args.seed)
    bundle = load_flow(args.checkpoint, stitch=args.stitch)
    guide = GuideConfig(count=args.count)
    contours = _masks(args.mask, args.cm_per_px)
    pattern = load_valid_pattern(args.spec) if args.spec is not None else None
    keep = [k.strip() for k in (args.keep or "").split(",") if k.strip()]
    t0 = time.perf_counter()
    results = complete_pattern(bundle, pattern, keep, contours, args.n, args.seed, args.keep_as, guide=guide)
    seconds = time.perf_counter() - t0
    out, rows, report = Path(args.out), [], []
    for c in results:
        p = c.pattern
        ok, reasons = pattern_validity(p) if p is not None else (False, ["no panel could be built"])
        if p is not None:
            save_pattern(p, out / p.name / f"{p.name}_specification.json")
        rows.append({"name": p.name if p is not None else None, "given": len(c.given), "slots": c.count,
                     "panels": p.n_panels if p is not None else 0, "stitches": len(p.stitches) if p is not None else 0,
                     "valid": bool(ok), "failed_panels": len(c.failed)})
        report.append({**rows[-1], "reasons": reasons, "failed": c.failed, "residual": c.residual})
    atomic_write_json(out / "complete_report.json", {"spec": args.spec, "keep": args.keep, "masks": args.mask,
                                                      "seed": args.seed, "seconds": seconds, "garments": report})
    emit(rows, f"sewnb complete: {len(results)} completion(s) in {seconds:.1f} s -> {out}", json_path=args.json,
         key="name")
    return 0

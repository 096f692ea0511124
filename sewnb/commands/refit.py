"""``python -m sewnb refit --spec FILE --body YAML --out OUT``: refit a sewing pattern to another
body (paper §4.2), and ``python -m sewnb evaluate refit``: the latent refit against the
control-point refit over garment × body pairs (:mod:`sewnb.refit.evaluate`).

``refit`` drapes the pattern on the default body, transfers that drape to the target body (a
GarmentCode measurements YAML, or a name of :data:`sewnb.refit.targets.BODIES`), refits the
pattern so that its drape on the target body matches, and writes the refitted pattern in
GarmentCodeData's layout (``OUT/<name>_<method>/<name>_<method>_specification.json``) with a 1:1
SVG next to it; a table gives the Chamfer distance to the target before and after, the seam-length
mismatch, the triangle quality and whether the result drapes.
"""
from __future__ import annotations

METHODS = ("latent", "control", "both")


def _add_refit_options(p) -> None:
    p.add_argument("--steps", type=int, default=None, help="outer steps (drapes) per refit (default: RefitConfig)")
    p.add_argument("--resolution", type=float, default=None, help="triangle size of the panel meshes, cm")
    p.add_argument("--checkpoint", default="vae_tutorial", help="the VAE of the latent refit")
    p.add_argument("--seed", type=int, default=0)


def register(sub) -> None:
    from ._common import add_json_option

    p = sub.add_parser("refit", help="refit a sewing pattern to another body (latent or control points)")
    p.add_argument("--spec", required=True, help="GarmentCode spec JSON")
    p.add_argument("--body", required=True,
                   help="target body: a GarmentCode measurements YAML, or one of larger | smaller | tall")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--method", default="latent", choices=METHODS)
    _add_refit_options(p)
    add_json_option(p)
    p.set_defaults(func=run_refit)


def _config(args):
    from dataclasses import replace

    from ..core.errors import ConfigError
    from ..refit.optimize import RefitConfig

    cfg = RefitConfig()
    if args.steps is not None:
        if args.steps < 1:
            raise ConfigError(f"--steps must be at least 1, got {args.steps}")
        cfg = replace(cfg, steps=args.steps)
    if args.resolution is not None:
        if not 1.0 <= args.resolution <= 10.0:
            raise ConfigError(f"--resolution must be between 1 and 10 cm, got {args.resolution}")
        cfg = replace(cfg, step=replace(cfg.step, resolution=args.resolution))
    return cfg


def _body(spec: str):
    from pathlib import Path

    from ..core.errors import ConfigError
    from ..refit.targets import BODIES, target_body
    from ..sim.body import Body, load_body

    if spec in BODIES:
        return target_body(spec), spec
    if not Path(spec).is_file():
        raise ConfigError(f"--body {spec!r} is neither a measurements YAML nor one of {sorted(BODIES)}")
    body = load_body(spec)
    if not isinstance(body, Body):
        raise ConfigError("--body must be a measurements YAML (the refit maps between parametric bodies)")
    return body, Path(spec).stem


def run_refit(args) -> int:
    from ..core import config
    from ..core.report import emit
    from ..implicit.evaluate import load_vae
    from ..pattern.gcio import load_valid_pattern
    from ..refit import evaluate as RE

    config.setup(args.seed)
    cfg = _config(args)
    body, body_name = _body(args.body)
    pattern = load_valid_pattern(args.spec)
    methods = {"latent": ("latent",), "control": ("control points",), "both": ("latent", "control points")}[args.method]
    vae, info = load_vae(args.checkpoint)
    pair = RE.evaluate_pair(pattern, body, body_name, vae, info.config, cfg, progress=True, methods=methods)
    paths = RE.export(pair, args.out)
    emit(pair.rows, f"refit of {pattern.name} to {body_name} ({cfg.steps} steps, {cfg.step.resolution:g} cm)",
         args.json, key="refit")
    for p in paths:
        print("wrote", p)
    return 0 if pair.patterns else 1


def _add_evaluate(p) -> None:
    from ._common import add_json_option

    p.add_argument("--data", default=None, help="GCD-layout folder (default: data_samples/patterns)")
    p.add_argument("--split", default="test", help="train | validation | test | all")
    p.add_argument("--per-family", type=int, default=3, help="garments per family (skirt, dress, top, pants)")
    p.add_argument("--max-panels", type=int, default=6, help="only garments with at most this many panels")
    p.add_argument("--bodies", default="smaller,larger", help="comma-separated target bodies")
    p.add_argument("--families", default=",".join(("skirt", "dress", "top", "pants")),
                   help="comma-separated garment families")
    p.add_argument("--workers", type=int, default=1, help="pairs refitted in parallel (processes)")
    p.add_argument("--out", default=None, help="write the refitted patterns (JSON + SVG) here")
    p.add_argument("--rows", default=None, help="also write every pair's rows as JSON to this file")
    _add_refit_options(p)
    add_json_option(p)


def evaluate_refit(args) -> int:
    from ..core import config
    from ..core.errors import ConfigError
    from ..core.fileio import atomic_write_json
    from ..core.report import emit
    from ..refit import evaluate as RE
    from ..refit.targets import BODIES
    from ._common import command_line

    config.setup(args.seed)
    cfg = _config(args)
    bodies = [b.strip() for b in args.bodies.split(",") if b.strip()]
    unknown = [b for b in bodies if b not in BODIES]
    if unknown or not bodies:
        raise ConfigError(f"unknown target bodies {unknown}; known: {sorted(BODIES)}")
    data = args.data or config.patterns_dir()
    families = tuple(f.strip() for f in args.families.split(",") if f.strip())
    if not families or set(families) - set(RE.FAMILIES):
        raise ConfigError(f"--families must name some of {RE.FAMILIES}, got {args.families!r}")
    rows, summary = RE.run(data, bodies, args.split, args.per_family, args.max_panels, cfg, args.out, args.checkpoint,
                           families=families, workers=max(1, args.workers))
    if not rows:
        raise ConfigError(f"no garment of the families {RE.FAMILIES} in {data} ({args.split} split)")
    extra = {"command": command_line(), "data": str(data), "split": args.split, "steps": cfg.steps,
             "resolution": cfg.step.resolution, "pairs": len(rows) // 2}
    emit(rows, "refit, per pair", None)
    emit(summary, f"refit: {len({(r['garment'], r['body']) for r in rows})} garment x body pairs, "
                  f"{cfg.steps} steps each", args.json, key="refit", extra=extra)
    if args.rows:
        atomic_write_json(args.rows, {"rows": rows, "summary": summary, **extra})
    return 0


SUBCOMMANDS = {"evaluate": {"refit": (_add_evaluate, evaluate_refit)}}

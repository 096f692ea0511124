"""``python -m sewnb estimate --images DIR --out OUT``: sewing patterns from images (paper 4.1).

Every view sheet (``*_views.png``, or any PNG given directly, in the layout of
:mod:`sewnb.estimation.pairs`) under ``--images`` gets ``--n-samples`` estimated patterns, written
as GarmentCode specs with their stitches, ``OUT/<image>_est[k]/<image>_est[k]_specification.json``.

This module also contributes ``train estimate``, ``train regressor`` and ``evaluate estimate``
(``SUBCOMMANDS``).
"""
from __future__ import annotations

from ._common import add_json_option, command_line


def register(sub):
    p = sub.add_parser("estimate", help="estimate sewing patterns from rendered view sheets (PNG)")
    p.add_argument("--images", required=True, help="a PNG view sheet, or a folder searched for *_views.png")
    p.add_argument("--out", required=True, help="folder for the estimated specs")
    p.add_argument("--checkpoint", default="estimate_tutorial", help="image flow (or regressor) checkpoint")
    p.add_argument("--stitch", default="stitch_tutorial", help="stitch checkpoint, or 'heuristic'")
    p.add_argument("--n-samples", type=int, default=1, help="estimates per image (the count drawn when > 1)")
    p.add_argument("--seed", type=int, default=0)
    add_json_option(p)
    p.set_defaults(func=run)


def _images(path):
    from pathlib import Path

    from ..core.errors import ConfigError
    from ..estimation.pairs import SHEET

    p = Path(path)
    if p.is_file():
        return [p]
    if not p.is_dir():
        raise ConfigError("no such image or folder", file=str(p))
    files = sorted(p.rglob(f"*{SHEET}"))
    if not files:
        raise ConfigError(f"no *{SHEET} view sheets found", file=str(p))
    return files


def run(args) -> int:
    import time
    from pathlib import Path

    import numpy as np

    from ..core import config
    from ..core.errors import ConfigError
    from ..core.report import emit
    from ..estimation.estimate import estimate_patterns, load_estimator
    from ..estimation.pairs import SHEET, read_sheet
    from ..pattern import save_pattern

    if args.n_samples < 1:
        raise ConfigError(f"--n-samples must be at least 1, got {args.n_samples}")
    config.setup(args.seed, verbose=False)
    files = _images(args.images)
    sheets = [read_sheet(f) for f in files]
    if len({s.shape for s in sheets}) > 1:
        raise ConfigError("the view sheets have different sizes; estimate them in separate runs",
                          file=str(args.images))
    est = load_estimator(args.checkpoint, stitch=args.stitch)
    size = est.info.config["encoder"]["image_size"]
    if sheets[0].shape[0] != 2 * size:
        raise ConfigError(f"{args.checkpoint!r} reads {size}-pixel views ({2 * size}-pixel sheets), got a "
                          f"{sheets[0].shape[0]}-pixel sheet", file=str(files[0]))
    names = [f.name[: -len(SHEET)] if f.name.endswith(SHEET) else f.stem for f in files]
    t0 = time.perf_counter()
    count = "argmax" if args.n_samples == 1 else "sample"
    res = estimate_patterns(est, np.stack(sheets), names, args.n_samples, args.seed, count)
    seconds = time.perf_counter() - t0
    rows, out = [], Path(args.out)
    for d in res:
        p = d["pattern"]
        if p is not None:
            save_pattern(p, out / p.name / f"{p.name}_specification.json")
        rows.append({"name": p.name if p is not None else "-", "slots": d["n_slots"],
                     "panels": p.n_panels if p is not None else 0, "stitches": len(p.stitches) if p is not None else 0,
                     "failed_panels": len(d["failed"])})
    emit(rows, f"sewnb estimate: {len(files)} image(s) x {args.n_samples} in {seconds:.1f} s -> {out}",
         json_path=args.json, key="name")
    return 0 if all(d["pattern"] is not None for d in res) else 1


def _add_train(p, what: str):
    from .train import _add_run_options

    _add_run_options(p, what, 20)
    p.add_argument("--pairs", required=True, action="append",
                   help="pair folder (python -m sewnb pairs); its train split is used (repeatable)")


def _train(args, regressor: bool) -> int:
    import time

    from ..core import config
    from ..estimation import train as est_train
    from ..learn import checkpoints
    from ..pattern.folders import fingerprint
    from .train import _run_dir

    env = config.setup(0)
    what = "regressor" if regressor else "estimate"
    cfg = est_train.preset_config(args.preset, args.steps, regressor=regressor)
    name = args.out or f"{what}_{args.preset}"
    print(f"train {what}/{args.preset} on the train pairs of {args.pairs} -> checkpoint {name!r}")
    fit = est_train.train_regressor if regressor else est_train.train_estimator
    t0 = time.time()
    model, cfg, metrics = fit(cfg, args.pairs, run_dir=_run_dir(name, args.no_resume))
    metrics.update(command=command_line(), pairs=[str(p) for p in args.pairs],
                   data_sha256=[fingerprint(p) for p in args.pairs],
                   threads=env.threads, versions=env.versions, device="cpu", weights="ema",
                   total_wall_s=round(time.time() - t0, 1))
    path = checkpoints.save(name, model, cfg, metrics)
    last = metrics["val"][-1] if metrics["val"] else {}
    print(f"saved {path} (train {metrics['train_wall_s']} s; last validation {last})")
    return 0


def _add_evaluate(p):
    p.add_argument("--data", required=True, help="pair folder (python -m sewnb pairs)")
    p.add_argument("--checkpoint", default="estimate_tutorial")
    p.add_argument("--baseline", default="regressor_tutorial", help="regressor checkpoint, or 'none'")
    p.add_argument("--stitch", default="stitch_tutorial", help="stitch checkpoint, or 'heuristic'")
    p.add_argument("--split", default="test", help="test | validation | train | all")
    p.add_argument("--limit", type=int, default=None, help="at most this many pairs")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--write", default=None, help="write every method's patterns as DIR/<method>/ (to drape them)")
    p.add_argument("--dsr", default=None, help="folder of 'drape --rows' results per method (DIR/<method>/): adds DSR")
    add_json_option(p)


def _evaluate(args) -> int:
    import os

    from ..core import config
    from ..core.report import emit
    from ..estimation.estimate import load_estimator
    from ..estimation.evaluate import evaluate_estimate

    config.setup(args.seed, verbose=False)
    est = load_estimator(args.checkpoint, stitch=args.stitch)
    reg = None if args.baseline == "none" else load_estimator(args.baseline, stitch=args.stitch)
    res = evaluate_estimate(est, reg, args.data, args.split, args.limit, args.seed, args.write)
    if args.dsr is not None:
        _add_dsr(res["rows"], args.dsr)
    load = os.getloadavg()[0]
    emit(res["rows"], f"estimation on {res['garments']} {args.split} pairs of {args.data} "
                      f"({res['dropped_too_many_panels']} left out: more panels than slots; load {load:.2f})",
         args.json, key="method", extra={"checkpoint": args.checkpoint, "baseline": args.baseline,
                                         "data": str(args.data), "split": args.split, "load": load,
                                         "command": command_line(), "per_garment": res["per_garment"]})
    return 0


def _add_dsr(table: list[dict], root) -> None:
    """Each method's DSR from the ``drape --rows ROOT/<method>`` rows, where that folder has rows."""
    from pathlib import Path

    from ..sim.dsr import summarize
    from .drape import read_rows

    for row in table:
        d = Path(root) / row["method"]
        if any(d.glob("*/*_drape.json")):
            s = summarize(read_rows(d))
            row.update(dsr=s["dsr"], dsr_n=s["samples"])


SUBCOMMANDS = {
    "train": {"estimate": (lambda p: _add_train(p, "estimate"), lambda a: _train(a, False)),
              "regressor": (lambda p: _add_train(p, "regressor"), lambda a: _train(a, True))},
    "evaluate": {"estimate": (_add_evaluate, _evaluate)},
}

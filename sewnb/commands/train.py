"""``python -m sewnb train <model> ...``: train a model with a documented preset and store the checkpoint.

``python -m sewnb train vae --preset tutorial --data DIR [--steps N] [--out NAME]`` trains the panel
VAE (Sec. 3.1) on the *train* split of a GCD-layout folder (sewnb-generated garments), then scores
it on the test split and writes ``data_samples/checkpoints/<NAME>/`` (state_dict, config, metrics
with wall time, machine and the command). Other command modules contribute their models through
``SUBCOMMANDS`` (:func:`._common.contributed`).
"""
from __future__ import annotations

from ._common import add_model_subcommands, command_line


def _version(pkg: str) -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(pkg)
    except PackageNotFoundError:
        return "absent"


def _add_run_options(p, model: str, minutes: int, extra: str = ""):
    """The options every ``train <model>`` has: preset, steps, checkpoint name, resume."""
    # no choices= here: listing the presets would import torch for every command's --help;
    # an unknown preset is a ConfigError from preset_config
    p.add_argument("--preset", default="tutorial",
                   help=f"tutorial (CPU, about {minutes} min) | {extra}paper (GPU scale)")
    p.add_argument("--steps", type=int, default=None, help="override the preset's number of steps")
    p.add_argument("--out", default=None, help=f"checkpoint name (default {model}_<preset>)")
    p.add_argument("--no-resume", action="store_true", help="ignore a resume state from an earlier, killed run")


def _run_dir(name: str, no_resume: bool):
    """Where the trainer keeps its resume state for checkpoint ``name`` (cleared by ``--no-resume``)."""
    import shutil

    from ..core import config

    run_dir = config.cache_dir() / "runs" / name
    if no_resume and run_dir.exists():
        shutil.rmtree(run_dir)
    return run_dir


def _add_vae(p):
    _add_run_options(p, "vae", 20, "grid (the grid decoder with heatmap endpoints, CPU, about 18 min) | ")
    p.add_argument("--data", required=True, help="GCD-layout folder of (generated) garments; its train split is used")
    p.add_argument("--eval-limit", type=int, default=400, help="test panels scored after training (0: skip)")


def train_vae_command(args) -> int:
    import time

    from ..core import config
    from ..implicit import evaluate as vae_eval
    from ..implicit import train as vae_train
    from ..learn import checkpoints

    env = config.setup(0)
    cfg = vae_train.preset_config(args.preset, args.steps)
    name = args.out or f"vae_{args.preset}"
    train_files = vae_train.split_files(args.data, "train")
    val_files = vae_train.split_files(args.data, "val")
    train_items = vae_train.load_items(train_files, progress=True)
    val_items = vae_train.load_items(val_files)[:64]
    print(f"train vae/{args.preset}: {len(train_items)} train panels from {len(train_files)} garments, "
          f"{len(val_items)} val panels -> checkpoint {name!r}")
    run_dir = _run_dir(name, args.no_resume)
    t0 = time.time()
    model, metrics = vae_train.train_vae(cfg, train_items, val_items, run_dir=run_dir)
    metrics["command"] = command_line()
    metrics["data"] = str(args.data)
    from ..pattern.folders import fingerprint
    from .generate import read_runs

    metrics["data_sha256"] = fingerprint(args.data)

    metrics["data_commands"] = [r["command"] for r in read_runs(args.data)]
    metrics["n_train_garments"] = len(train_files)
    metrics["threads"] = env.threads
    # the generator's output depends on these too: the same `generate` command in a rebuilt
    # environment wrote a different folder than the one vae_tutorial was trained on (benchmarks/RESULTS.md)
    metrics["versions"] = {**env.versions, "scipy": _version("scipy"), "shapely": _version("shapely")}
    metrics["device"] = "cpu"
    if args.eval_limit:
        test_items = vae_train.load_items(vae_train.split_files(args.data, "test"))[: args.eval_limit]
        rows = vae_eval.reconstruct(model, vae_eval.panel_dataset(test_items, cfg), progress=True)
        metrics.update(vae_eval.test_metrics(vae_eval.summarize(rows)))
        if "test" in metrics:
            print(" ".join(f"test {k}={v:.4g}" for k, v in metrics["test"].items() if isinstance(v, float)))
    metrics["total_wall_s"] = round(time.time() - t0, 1)
    path = checkpoints.save(name, model, cfg, metrics)
    print(f"saved {path} (train {metrics['train_wall_s']} s)")
    return 0


def _add_flow(p):
    _add_run_options(p, "flow", 15)
    p.add_argument("--tokens", required=True, help="token cache (python -m sewnb encode --data DIR --out CACHE)")


def train_flow_command(args) -> int:
    import time

    from ..core import config
    from ..flow import train as flow_train
    from ..flow.data import load_token_cache
    from ..learn import checkpoints

    env = config.setup(0)
    cfg = flow_train.preset_config(args.preset, args.steps)
    name = args.out or f"flow_{args.preset}"
    cache = load_token_cache(args.tokens)
    print(f"train flow/{args.preset}: {len(cache.select('train'))} train garments, at most {cache.max_panels} "
          f"panels each -> checkpoint {name!r}")
    run_dir = _run_dir(name, args.no_resume)
    t0 = time.time()
    _, ema, cfg, metrics = flow_train.train_flow(cfg, cache, run_dir=run_dir)
    metrics.update(command=command_line(), tokens=str(args.tokens), data=cache.manifest["data"],
                   data_sha256=cache.manifest["data_sha256"], threads=env.threads, versions=env.versions,
                   device="cpu", weights="ema", total_wall_s=round(time.time() - t0, 1))
    path = checkpoints.save(name, ema, cfg, metrics)
    print(f"saved {path} (train {metrics['train_wall_s']} s; the stored weights are the EMA's)")
    return 0


def _add_stitch(p):
    _add_run_options(p, "stitch", 15)
    p.add_argument("--data", required=True, help="GCD-layout folder with a split file; its train split is used")
    p.add_argument("--roundtrip", default=None,
                   help="'reconstruct' output of the same folder: its decoded garments add round-trip edges")
    p.add_argument("--extra", action="append", default=[], metavar="DIR",
                   help="another GCD-layout folder whose train split adds true edges (repeatable), e.g. garments "
                        "generated with --random-bodies")
    p.add_argument("--limit", type=int, default=None, help="at most this many training garments per folder")


def train_stitch_command(args) -> int:
    import time

    from ..core import config
    from ..learn import checkpoints
    from ..pattern.folders import fingerprint, specs_by_id
    from ..stitching import train as stitch_train
    from ..stitching.data import load_edge_garments
    from ..stitching.evaluate import garments_to_score, tune_thresholds

    env = config.setup(0)
    cfg = stitch_train.preset_config(args.preset, args.steps)
    name = args.out or f"stitch_{args.preset}"
    t0 = time.time()
    train = load_edge_garments(args.data, "train", args.roundtrip, limit=args.limit)
    for extra in args.extra:
        train += load_edge_garments(extra, "train", None, limit=args.limit)
    val = load_edge_garments(args.data, "validation", args.roundtrip, limit=64, progress=False)
    n_rt = sum(g.name.endswith("@roundtrip") for g in train)
    print(f"train stitch/{args.preset}: {len(train) - n_rt} true + {n_rt} round-trip garments ({len(args.extra)} "
          f"extra folder(s)), {len(val)} val "
          f"-> checkpoint {name!r}")
    run_dir = _run_dir(name, args.no_resume)
    model, cfg, metrics = stitch_train.train_stitch(cfg, train, val, run_dir=run_dir)
    pairs = garments_to_score(args.data, "true", split="validation", limit=64)
    if args.roundtrip:
        have = set(specs_by_id(args.roundtrip))
        pairs += garments_to_score(args.data, "roundtrip", args.roundtrip, split="validation", limit=64, only=have)
    best, grid = tune_thresholds(model, pairs, cfg["data"]["n_points"])
    cfg["predict"].update(best)
    metrics["thresholds"] = {"chosen": best, "grid": grid, "n_val_garments": len(pairs)}
    print(f"thresholds from {len(pairs)} validation garments: {best} (F1 {max(r['f1'] for r in grid):.3f})")
    metrics.update(command=command_line(), data=str(args.data), data_sha256=fingerprint(args.data),
                   extra={str(d): fingerprint(d) for d in args.extra}, roundtrip=args.roundtrip,
                   n_roundtrip_garments=n_rt, threads=env.threads,
                   versions=env.versions, device="cpu", total_wall_s=round(time.time() - t0, 1))
    path = checkpoints.save(name, model, cfg, metrics)
    print(f"saved {path} (train {metrics['train_wall_s']} s)")
    return 0


def _add_count(p):
    _add_run_options(p, "count", 2)
    p.add_argument("--data", required=True, help="GCD-layout folder of the flow's training garments (its train split)")
    p.add_argument("--flow", default="flow_tutorial", help="the flow checkpoint whose token statistics it uses")


def train_count_command(args) -> int:
    import time

    from ..completion import count as count_train
    from ..core import config
    from ..flow.generate import load_flow
    from ..learn import checkpoints
    from ..pattern.folders import fingerprint

    env = config.setup(0)
    cfg = count_train.preset_config(args.preset, args.steps)
    name = args.out or f"count_{args.preset}"
    bundle = load_flow(args.flow, stitch="heuristic")
    print(f"train count/{args.preset} on the train split of {args.data} -> checkpoint {name!r}")
    t0 = time.time()
    model, cfg, metrics = count_train.train_count(cfg, args.data, bundle, args.flow,
                                                  run_dir=_run_dir(name, args.no_resume))
    metrics.update(command=command_line(), data=str(args.data), data_sha256=fingerprint(args.data),
                   threads=env.threads, versions=env.versions, device="cpu", total_wall_s=round(time.time() - t0, 1))
    path = checkpoints.save(name, model, cfg, metrics)
    last = metrics["val"][-1] if metrics["val"] else {}
    print(f"saved {path} (train {metrics['train_wall_s']} s; last validation {last})")
    return 0


MODELS = {"vae": (_add_vae, train_vae_command), "flow": (_add_flow, train_flow_command),
          "stitch": (_add_stitch, train_stitch_command), "count": (_add_count, train_count_command)}


def register(sub):
    p = sub.add_parser("train", help="train a model (vae, flow, stitch, count) with a documented preset; "
                                     "writes a checkpoint")
    add_model_subcommands(p, MODELS, "train")

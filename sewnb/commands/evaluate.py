"""``python -m sewnb evaluate <model> ...``: score a stored checkpoint on any GCD-layout folder.

``python -m sewnb evaluate vae --data DIR [--checkpoint NAME] [--split test] [--json F]`` encodes,
decodes and meshes every panel and prints, overall and per panel family (torso, sleeve, cuff,
skirt, pant, wb, collar, hood, insert): mean IoU, Chamfer (cm), edge-count accuracy, median
endpoint error (cm) and the meshing + endpoint time per panel. ``--split auto`` (default) uses the
folder's test split when it declares splits, else every garment (e.g. real GCD samples).
"""
from __future__ import annotations

from ._common import add_json_option, add_model_subcommands, command_line


def resolve_split(data, split: str):
    """Spec files of ``split``; ``auto`` = test if the folder declares a split, else all."""
    from ..implicit.train import split_files
    from ..pattern.folders import find_split_file

    if split == "auto":
        split = "test" if find_split_file(data) is not None else "all"
    return split, split_files(data, split)


def _add_vae(p):
    p.add_argument("--data", required=True, help="GCD-layout folder")
    p.add_argument("--checkpoint", default="vae_tutorial")
    p.add_argument("--split", default="auto", help="auto | train | val | test | all")
    p.add_argument("--limit", type=int, default=None, help="at most this many panels")
    p.add_argument("--resolution", type=int, default=None, help="meshing grid resolution")
    p.add_argument("--batch", type=int, default=16, help="panels meshed per batch")
    p.add_argument("--update-metrics", action="store_true",
                   help="store the scores as the checkpoint's metrics.json 'test' block (test split of its "
                        "training data only; use after changing the mesher defaults)")
    add_json_option(p)


def evaluate_vae_command(args) -> int:
    from ..core import config
    from ..core.report import emit
    from ..implicit import evaluate as vae_eval
    from ..implicit import train as vae_train

    config.setup(0)
    model, info = vae_eval.load_vae(args.checkpoint)
    split, files = resolve_split(args.data, args.split)
    items = vae_train.load_items(files, progress=True)[: args.limit]
    mesh_kw = {"resolution": args.resolution} if args.resolution else None
    rows = vae_eval.reconstruct(model, vae_eval.panel_dataset(items, info.config), args.batch, mesh_kw)
    title = f"VAE {args.checkpoint} on {args.data} ({split} split: {len(files)} garments, {len(rows)} panels)"
    summary = vae_eval.summarize(rows)
    emit(summary, title, args.json, key="group",
         extra={"checkpoint": args.checkpoint, "data": str(args.data), "split": split})
    if args.update_metrics:
        _update_metrics(args, model, info, summary, split)
    return 0


def _update_metrics(args, model, info, summary, split) -> None:
    """Rewrite the checkpoint's test scores (and its manifest): only for the test split of the data
    it was trained on, with the whole split, so the stored numbers stay held-out numbers."""
    from pathlib import Path

    from ..core.errors import ConfigError
    from ..implicit import evaluate as vae_eval
    from ..learn import checkpoints

    trained_on = info.metrics.get("data")
    if split != "test" or args.limit is not None or trained_on is None \
            or Path(trained_on).resolve() != Path(args.data).resolve():
        raise ConfigError(f"--update-metrics needs the whole test split of the checkpoint's own data "
                          f"({trained_on}), got --data {args.data} --split {split} --limit {args.limit}")
    from ..pattern.folders import fingerprint

    now = fingerprint(args.data)
    if info.metrics.get("data_sha256", now) != now:
        raise ConfigError(f"{args.data} is not the data {args.checkpoint} was trained on: its spec files changed "
                          f"since training (sha256 {now[:12]} vs {info.metrics['data_sha256'][:12]}); "
                          f"retrain with the documented command instead of rescoring")
    metrics = dict(info.metrics)
    metrics["data_sha256"] = now  # checkpoints trained before fingerprints existed get the rescored data's
    metrics.update(vae_eval.test_metrics(summary))
    resolution = {"resolution": args.resolution} if args.resolution else {}
    metrics["test_mesher"] = {**vae_eval.mesh_settings(model), **resolution}
    metrics["test_command"] = command_line()
    checkpoints.save(args.checkpoint, model, info.config, metrics)
    print(f"updated the test block of {args.checkpoint}/metrics.json")


def _add_flow(p):
    p.add_argument("--data", required=True,
                   help="GCD-layout folder with a split file (its test garments are the reference)")
    p.add_argument("--checkpoint", default="flow_tutorial")
    p.add_argument("--stitch", default="stitch_tutorial", help="stitch checkpoint, or 'heuristic' (geometric baseline)")
    p.add_argument("--n", type=int, default=200, help="samples (and reference test garments)")
    p.add_argument("--seed", type=int, default=0)
    add_json_option(p)


def evaluate_flow_command(args) -> int:
    import os

    from ..core import config
    from ..core.report import emit
    from ..flow.evaluate import evaluate_flow
    from ..flow.generate import load_flow

    config.setup(args.seed)
    bundle = load_flow(args.checkpoint, stitch=args.stitch)
    res = evaluate_flow(bundle, args.data, args.n, args.seed)
    rows = [{k: v for k, v in r.items() if k != "families"} for r in res["rows"]]
    extra = {k: v for k, v in res.items() if k != "rows"}
    extra.update(checkpoint=args.checkpoint, data=str(args.data), load=os.getloadavg()[0],
                 families={r["source"]: r.get("families") for r in res["rows"]})
    emit(rows, f"flow {args.checkpoint}: {args.n} samples vs the test garments of {args.data}", args.json,
         key="source", extra=extra)
    print(f"validity / round-trip ceiling = {res['validity_vs_ceiling']:.3f}; novelty threshold "
          f"{res['novelty_threshold']:.3f}; sample + decode 16 garments: {res['seconds_16']:.1f} s "
          f"(load {os.getloadavg()[0]:.2f}); families drawn: {extra['families']['flow']}")
    return 0


def _add_stitch(p):
    p.add_argument("--data", required=True, help="GCD-layout folder (its test split when it declares one)")
    p.add_argument("--checkpoint", default="stitch_tutorial")
    p.add_argument("--edges", default="true", help="true | roundtrip (the panels after the VAE round trip)")
    p.add_argument("--roundtrip", default=None,
                   help="'reconstruct' output of --data holding the round-trip panels (else decoded here)")
    p.add_argument("--split", default="auto", help="auto | train | validation | test | all")
    p.add_argument("--limit", type=int, default=None, help="at most this many garments")
    p.add_argument("--no-heuristic", action="store_true", help="leave the geometric baseline out")
    p.add_argument("--write", default=None,
                   help="write the predictions (and the true garments) as GCD-layout folders DIR/<method>/, "
                        "to drape them with python -m sewnb drape")
    add_json_option(p)


def evaluate_stitch_command(args) -> int:
    import os

    from ..core import config
    from ..core.report import emit
    from ..pattern.folders import find_split_file
    from ..stitching.evaluate import evaluate_stitch, garments_to_score
    from ..stitching.predict import load_stitch

    config.setup(0)
    model, pcfg, _ = load_stitch(args.checkpoint)
    split = args.split
    if split == "auto":
        split = "test" if find_split_file(args.data) is not None else "all"
    pairs = garments_to_score(args.data, args.edges, args.roundtrip, None if split == "all" else split, args.limit)
    res = evaluate_stitch(pairs, model, pcfg, heuristic=not args.no_heuristic, write_dir=args.write)
    load = os.getloadavg()[0]
    emit(res["rows"], f"stitches of {len(pairs)} garments of {args.data} ({split} split, {args.edges} edges; "
         f"load {load:.2f})", args.json, key="method",
         extra={"checkpoint": args.checkpoint, "data": str(args.data), "edges": args.edges, "split": split,
                "load": load, "per_garment": {m: [{k: r[k] for k in ("garment", "precision", "recall", "f1")}
                                                 for r in rows] for m, rows in res["per_garment"].items()}})
    return 0


def _add_complete(p):
    p.add_argument("--data", required=True, help="GCD-layout folder with train and test splits (the flow's data)")
    p.add_argument("--checkpoint", default="flow_tutorial")
    p.add_argument("--stitch", default="stitch_tutorial", help="stitch checkpoint, or 'heuristic'")
    p.add_argument("--n", type=int, default=30, help="test garments (the first N of the test split)")
    p.add_argument("--m", default="1,2,3,4,6,8", help="numbers of given panels, comma-separated")
    p.add_argument("--n-train", type=int, default=1000, help="training garments the retrieval baseline searches")
    p.add_argument("--count", default="learned", help="panel-count rule of 'guided': learned | residual | prior")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--write", default=None, help="write every method's garments as GCD-layout folders DIR/<method>/")
    p.add_argument("--dsr", default=None,
                   help="folder of 'python -m sewnb drape --rows' results per method (DIR/<method>/): adds DSR")
    add_json_option(p)


def evaluate_complete_command(args) -> int:
    import os

    from ..completion.evaluate import evaluate_complete
    from ..completion.guide import GuideConfig
    from ..core import config
    from ..core.report import emit
    from ..flow.generate import load_flow

    config.setup(args.seed)
    bundle = load_flow(args.checkpoint, stitch=args.stitch)
    ms = tuple(int(m) for m in args.m.split(","))
    res = evaluate_complete(bundle, args.data, args.n, ms, args.seed, args.n_train, GuideConfig(count=args.count),
                            write=args.write, dsr_rows=args.dsr)
    load = os.getloadavg()[0]
    rows = [{"group": f"m={r['m']} {r['method']}", **{k: v for k, v in r.items() if k not in ("m", "method")}}
            for r in res["rows"]]
    emit(rows, f"completion on {args.n} test garments of {args.data} (m = {args.m}; load {load:.2f})", args.json,
         key="group", extra={"checkpoint": args.checkpoint, "data": str(args.data), "load": load,
                          "command": command_line(), **{f"settings/{k}": v for k, v in res["settings"].items()},
                          "records": res["records"]})
    return 0


MODELS = {"vae": (_add_vae, evaluate_vae_command), "flow": (_add_flow, evaluate_flow_command),
          "stitch": (_add_stitch, evaluate_stitch_command), "complete": (_add_complete, evaluate_complete_command)}


def register(sub):
    p = sub.add_parser("evaluate", help="evaluate a model (vae, flow, stitch) or an application (complete) "
                                        "on a GCD-layout folder")
    add_model_subcommands(p, MODELS, "evaluate")

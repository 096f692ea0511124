"""Panel VAE designs side by side: each trained for the same CPU time on the same data and threads.

    SEWNB_THREADS=1 .venv/bin/python benchmarks/compare_vae_decoders.py --data .cache/garments_600_seed1 \
        --minutes 20 --design mlp=tutorial: --design grid-heatmap=grid: \
        --design grid-udf=grid:model.endpoint=udf --design grid-points=grid:model.encoder=points
    .venv/bin/python benchmarks/compare_vae_decoders.py --report [--json OUT]

``--design NAME=PRESET:KEY=VALUE[,KEY=VALUE...]`` names a preset of :mod:`sewnb.implicit.train` and
overrides (``section.key``, values parsed as JSON), as ``compare_vae_configs.py --variant`` does. For
each design, a short probe run measures the CPU seconds per training step (process time: with
``SEWNB_THREADS=1`` it is the wall-clock of an idle machine, and a shared machine's load does not
change it), the number of steps is set so the run takes ``--minutes`` of it (the cosine schedule
then fits that length),
the model trains on the folder's train split, is stored as a checkpoint under
``SEWNB_CACHE/compare_vae/<NAME>`` (so ``tune_vae_mesher.py --root`` can choose its thresholds on
validation panels), and is scored with its design's mesher settings
(:func:`sewnb.implicit.evaluate.mesh_settings`) on the first ``--n-test`` panels of the **test**
split and on the first ``--n-gcd`` panels of the real GarmentCodeData samples (``--gcd``; never
trained on). Each design's row goes to ``benchmarks/results/vae_decoders/<NAME>.json``; run designs in
separate processes to use both cores, then ``--report`` prints the one table of every stored row.
``--score-only`` rescores stored checkpoints (after a mesher change) without training.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from compare_vae_configs import parse_variant, variant_config

import sewnb
from sewnb.core.config import cache_dir, shared_data_dir
from sewnb.core.fileio import atomic_write_json
from sewnb.core.report import emit
from sewnb.implicit import evaluate as vae_eval
from sewnb.implicit import train as vae_train
from sewnb.learn import checkpoints

RESULTS = Path(__file__).resolve().parent / "results" / "vae_decoders"
PROBE_STEPS = 12
COLUMNS = ("iou", "chamfer_cm", "edge_acc", "endpoint_med_cm", "ms_per_panel")


def parse_design(text: str) -> tuple[str, str, dict]:
    """``"grid-udf=grid:model.endpoint=udf"`` -> ``("grid-udf", "grid", {"model.endpoint": "udf"})``."""
    name, _, rest = text.partition("=")
    preset, _, over = rest.partition(":")
    return name, preset, parse_variant(f"{name}={over}")[1]


def cpu_seconds_per_step(preset: str, over: dict, items) -> float:
    """CPU seconds per training step of a design, from a :data:`PROBE_STEPS`-step run on ``items``
    (after one run that builds its field grids, so only training is timed)."""
    cfg = variant_config(preset, PROBE_STEPS, over)
    cfg["train"].update(val_every=0, ckpt_every=0)
    vae_train.train_vae({**cfg, "train": {**cfg["train"], "steps": 1}}, items, None, progress=False)
    t0 = time.process_time()
    vae_train.train_vae(cfg, items, None, progress=False)
    return (time.process_time() - t0) / PROBE_STEPS


def score(model, cfg, items) -> dict:
    s = vae_eval.summarize(vae_eval.reconstruct(model, vae_eval.panel_dataset(items, cfg), progress=False))[0]
    return {k: s[k] for k in COLUMNS} | {"n": s["n"]}


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", default=None, help="GCD-layout folder with train and test splits (sewnb-generated)")
    ap.add_argument("--gcd", default=None, help="real GarmentCodeData folder (default: the shared samples, if any)")
    ap.add_argument("--design", action="append", default=[], help="NAME=PRESET:KEY=VALUE,... (repeatable)")
    ap.add_argument("--minutes", type=float, default=20.0, help="training CPU minutes per design")
    ap.add_argument("--n-test", type=int, default=400)
    ap.add_argument("--n-gcd", type=int, default=400)
    ap.add_argument("--score-only", action="store_true", help="rescore the stored checkpoints, no training")
    ap.add_argument("--report", action="store_true", help="print the table of every stored design row")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    if not args.report:
        run(args)
    rows = [json.loads(p.read_text()) for p in sorted(RESULTS.glob("*.json"))]
    table = [{"design": r["design"], "preset": r["preset"], "overrides": r["overrides"], "params": r["params"],
              "steps": r["steps"], "cpu_s": r["cpu_s"], "wall_s": r["wall_s"],
              **{f"test {k}": r["test"][k] for k in COLUMNS}, **{f"gcd {k}": r["gcd"].get(k) for k in COLUMNS}}
             for r in rows]
    emit(table, "panel VAE designs, equal training CPU time; test = sewnb test split, gcd = real samples",
         args.json, key="design")
    return 0


def run(args) -> None:
    sewnb.setup(0)
    if not args.data:
        raise SystemExit("--data is needed to train or score")
    gcd = Path(args.gcd) if args.gcd else (shared_data_dir() / "gcd_samples" if shared_data_dir() else None)
    train_items = vae_train.load_items(vae_train.split_files(args.data, "train"))
    val_items = vae_train.load_items(vae_train.split_files(args.data, "val"))[:64]
    test_items = vae_train.load_items(vae_train.split_files(args.data, "test"))[: args.n_test]
    gcd_items = vae_train.load_items(vae_train.split_files(gcd, "all"))[: args.n_gcd] if gcd and gcd.is_dir() else []
    root = cache_dir() / "compare_vae"
    for name, preset, over in map(parse_design, args.design):
        if args.score_only:
            model, info = vae_eval.load_vae(name, root=root)
            cfg, met = info.config, info.metrics
        else:
            per_step = cpu_seconds_per_step(preset, over, train_items[:256])
            steps = max(PROBE_STEPS, int(args.minutes * 60 / per_step))
            cfg = variant_config(preset, steps, over)
            print(f"{name}: {per_step:.2f} CPU s per step -> {steps} steps", flush=True)
            t0 = time.process_time()
            model, met = vae_train.train_vae(cfg, train_items, val_items, progress=False)
            met["cpu_s"] = round(time.process_time() - t0, 1)
            checkpoints.save(name, model, cfg, met, root=root)
            model.mesh = {}
        row = {"design": name, "preset": preset, "overrides": json.dumps(over), "params": met["n_params"],
               "steps": cfg["train"]["steps"], "cpu_s": met.get("cpu_s"), "wall_s": met["train_wall_s"],
               "mesher": vae_eval.mesh_settings(model),
               "test": score(model, cfg, test_items), "gcd": score(model, cfg, gcd_items) if gcd_items else {},
               "date": time.strftime("%Y-%m-%d %H:%M"), "load": Path("/proc/loadavg").read_text().split()[:3]}
        print(row, flush=True)
        RESULTS.mkdir(parents=True, exist_ok=True)
        atomic_write_json(RESULTS / f"{name}.json", row)


if __name__ == "__main__":
    raise SystemExit(main())

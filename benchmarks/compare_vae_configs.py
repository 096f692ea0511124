"""Train variants of a VAE preset side by side and score them on validation panels only.

    SEWNB_THREADS=1 .venv/bin/python benchmarks/compare_vae_configs.py --data .cache/garments_600_seed1 \
        --steps 1000 --variant base= --variant nf5=model.n_freq=5 \
        --variant wide=model.dec_hidden=256,sampling.n_query=512

Each ``--variant NAME=KEY=VALUE[,KEY=VALUE...]`` overrides keys of the preset (``section.key``; the
value is parsed as JSON, else kept as a string); ``NAME=`` is the preset itself. Every variant trains
for ``--steps`` on the folder's train split (same seed, same data order), then its decoder is meshed
with :data:`sewnb.implicit.evaluate.MESH_DEFAULTS` on the first ``--n`` panels of the **validation** split
(never test, never real GCD). Prints val loss, IoU, Chamfer, edge-count accuracy, endpoint error and
the training wall time per variant; run variants in separate processes to use both cores.
"""
from __future__ import annotations

import argparse
import json
import time

import sewnb
from sewnb.core.report import emit
from sewnb.implicit import evaluate as vae_eval
from sewnb.implicit import train as vae_train


def parse_variant(text: str) -> tuple[str, dict]:
    """``"nf5=model.n_freq=5,train.lr=0.001"`` -> ``("nf5", {"model.n_freq": 5, "train.lr": 0.001})``."""
    name, _, rest = text.partition("=")
    over = {}
    for item in filter(None, rest.split(",")):
        key, _, value = item.partition("=")
        try:
            over[key] = json.loads(value)
        except json.JSONDecodeError:
            over[key] = value
    return name, over


def variant_config(preset: str, steps: int, over: dict) -> dict:
    cfg = vae_train.preset_config(preset, steps)
    for key, value in over.items():
        section, _, name = key.partition(".")
        known = cfg.get(section, {}).keys() | vae_train.OPTIONAL.get(section, {}).keys()
        if name not in known:
            raise SystemExit(f"unknown config key {key!r} (sections: {sorted(cfg)})")
        cfg[section][name] = value
    return cfg


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", required=True, help="GCD-layout folder with train and validation splits")
    ap.add_argument("--preset", default="tutorial")
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--variant", action="append", default=None, help="NAME=KEY=VALUE[,KEY=VALUE...] (repeatable)")
    ap.add_argument("--n", type=int, default=64, help="validation panels scored")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    sewnb.setup(0)
    train_items = vae_train.load_items(vae_train.split_files(args.data, "train"))
    val_items = vae_train.load_items(vae_train.split_files(args.data, "val"))[: args.n]
    rows = []
    for name, over in map(parse_variant, args.variant or ["base="]):
        cfg = variant_config(args.preset, args.steps, over)
        t0 = time.time()
        model, met = vae_train.train_vae(cfg, train_items, val_items, progress=False)
        wall = time.time() - t0
        s = vae_eval.summarize(vae_eval.reconstruct(model, vae_eval.panel_dataset(val_items, cfg, seed=1),
                                                    progress=False))[0]
        rows.append({"variant": name, "overrides": json.dumps(over), "params": met["n_params"],
                     "train_s": round(wall), "val_loss": met["val"][-1]["val_loss"], "iou": s["iou"],
                     "chamfer_cm": s["chamfer_cm"], "edge_acc": s["edge_acc"],
                     "edge_acc_sharp": s["edge_acc_sharp"], "edge_acc_smooth": s["edge_acc_smooth"],
                     "endpoint_med_cm": s["endpoint_med_cm"], "length_ratio_med": s["length_ratio_med"],
                     "rippled_share": s["rippled_share"]})
        print(rows[-1], flush=True)
    emit(rows, f"{args.preset} variants, {args.steps} steps, "
               f"scored on {len(val_items)} validation panels of {args.data}",
         args.json, key="variant")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Choose the endpoint thresholds of the mesher for a *learned* field, on validation panels only.

    SEWNB_THREADS=1 .venv/bin/python benchmarks/tune_vae_mesher.py --data .cache/garments_600_seed1 \
        [--checkpoint vae_tutorial] [--root DIR] [--n 64] [--grid '{"eps": [0.05, 0.06], "ridge_tol": [null, 0.01]}']

A learned d_p has rounded minima (min d_p > 0), so the exact-field defaults of
:func:`sewnb.implicit.meshing.extract_meshes` (``eps = 0.03``, ``converge_tol = eps / 4``) find few endpoints.
This script meshes the first ``--n`` panels of the folder's **validation** split (never the test
split, never real GCD) for every combination of the grid and prints IoU, edge-count accuracy, the
fraction of panels with too many / too few edges and the median endpoint error. The chosen row
becomes the design's defaults in :mod:`sewnb.implicit.evaluate` (``MESH_DEFAULTS`` for the MLP decoder,
``GRID_MESH_DEFAULTS`` for the grid decoder; the grid starts from :func:`~sewnb.implicit.evaluate.mesh_settings`).
``--root``: a checkpoint folder other than the store (``compare_vae_decoders.py`` keeps its runs there).
"""
from __future__ import annotations

import argparse
import itertools
import json

import numpy as np

import sewnb
from sewnb.core.report import emit
from sewnb.implicit import evaluate as vae_eval
from sewnb.implicit import train as vae_train

DEFAULT_GRID = {"n_descent": [3, 6], "converge_tol": [0.03, 0.04, 0.05], "ridge_tol": [None, 0.005, 0.01]}


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", required=True, help="GCD-layout folder with a validation split (sewnb-generated)")
    ap.add_argument("--checkpoint", default="vae_tutorial")
    ap.add_argument("--root", default=None, help="folder holding the checkpoint (default: the checkpoint store)")
    ap.add_argument("--n", type=int, default=64, help="validation panels")
    ap.add_argument("--grid", default=None, help="JSON dict: mesher keyword -> list of values")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    sewnb.setup(0)
    model, info = vae_eval.load_vae(args.checkpoint, root=args.root)
    items = vae_train.load_items(vae_train.split_files(args.data, "val"))[: args.n]
    ds = vae_eval.panel_dataset(items, info.config, seed=1)
    grid = json.loads(args.grid) if args.grid else DEFAULT_GRID
    rows = []
    for values in itertools.product(*grid.values()):
        kw = {**vae_eval.mesh_settings(model), **dict(zip(grid, values))}
        res = vae_eval.reconstruct(model, ds, mesh_kw=kw, progress=False)
        s = vae_eval.summarize(res)[0]
        diff = np.array([r["n_edges_pred"] - r["n_edges_true"] for r in res])
        rows.append({**{k: str(v) for k, v in zip(grid, values)}, "iou": s["iou"], "edge_acc": s["edge_acc"],
                     "edge_acc_sharp": s["edge_acc_sharp"], "edge_acc_smooth": s["edge_acc_smooth"],
                     "too_many": float(np.mean(diff > 0)), "too_few": float(np.mean(diff < 0)),
                     "endpoint_med_cm": s["endpoint_med_cm"], "ms_per_panel": s["ms_per_panel"]})
        print(rows[-1], flush=True)
    emit(rows, f"mesher thresholds for {args.checkpoint} on {len(ds)} validation panels of {args.data} "
         f"(base: {vae_eval.mesh_settings(model)})", args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

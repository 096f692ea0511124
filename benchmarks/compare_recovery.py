"""Latent recovery objectives side by side: the paper's contour term alone against sewnb's (contour
term + the outline's own signed distance around it), from the mean latent and from the encoder's.

    .venv/bin/python benchmarks/compare_recovery.py --data .cache/flow_garments [--garments 6] [--json FILE]

The panels of the first ``--garments`` test garments are recovered with
:func:`sewnb.completion.recover.recover_latents` (corners not used, so the objectives differ only
in the signed-distance term) and decoded; the table gives the mean IoU of the decoded outline
against the given one (cm, exact polygons), the share with the true edge count, and the time per
panel, next to the VAE encoder's own latents of the same panels.
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", required=True, help="GCD-layout folder with a test split")
    ap.add_argument("--garments", type=int, default=6)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)

    import sewnb
    from sewnb.completion.evaluate import _decode_one_each, latent_ious
    from sewnb.completion.pipeline import mean_latent
    from sewnb.completion.recover import RecoverConfig, contour_of_panel, recover_latents
    from sewnb.core.report import emit
    from sewnb.flow.generate import _vae_config, load_flow
    from sewnb.implicit.evaluate import encode_panels
    from sewnb.learn.data import GCDDataset

    env = sewnb.setup(0, verbose=False)
    bundle = load_flow(stitch="heuristic")
    test = GCDDataset(args.data, split="test")
    panels = [p.panels[n] for p in (test.load(i) for i in test.ids[: args.garments]) for n in p.panel_order]
    contours = [contour_of_panel(p) for p in panels]
    z_enc, frames = encode_panels(bundle.vae, panels, _vae_config(bundle))
    true_edges = np.array([p.n_edges for p in panels])
    variants = {
        "contour term only, from the mean (the paper's)": (RecoverConfig(steps=args.steps, n_query=0), None),
        "contour + outline SDF, from the mean (sewnb)": (RecoverConfig(steps=args.steps), None),
        "contour + outline SDF, from the encoder's z": (RecoverConfig(steps=args.steps), z_enc),
    }
    rows = []
    for name, (cfg, z0) in variants.items():
        t0 = time.perf_counter()
        rec = recover_latents(bundle.vae, contours, mean_latent(bundle) if z0 is None else z0, None, cfg)
        sec = (time.perf_counter() - t0) / len(panels)
        iou = latent_ious(bundle.vae, rec.z, rec.frames, panels)
        edges = np.array([m.n_edges if m is not None else -1 for m in _decode_one_each(bundle.vae, rec.z)])
        rows.append({"latent": name, "panels": len(panels), "iou": float(np.mean(iou)),
                     "edge_count_acc": float(np.mean(edges == true_edges)), "s_per_panel": sec})
    iou = latent_ious(bundle.vae, z_enc, frames, panels)
    edges = np.array([m.n_edges if m is not None else -1 for m in _decode_one_each(bundle.vae, z_enc)])
    rows.append({"latent": "VAE encoder", "panels": len(panels), "iou": float(np.mean(iou)),
                 "edge_count_acc": float(np.mean(edges == true_edges)), "s_per_panel": float("nan")})
    load = os.getloadavg()[0]
    emit(rows, f"latent recovery, {args.steps} Adam steps ({env.threads} threads, load {load:.2f})", args.json,
         key="latent", extra={"load": load, "threads": env.threads, "steps": args.steps})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

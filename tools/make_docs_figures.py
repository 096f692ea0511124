"""Write the README's figures under docs/: the pipeline and a gallery of garments drawn by the flow.

    .venv/bin/python tools/make_docs_figures.py [--n 4] [--seed 3] [--out docs]

- ``docs/pipeline.png``: the paper's Fig. 2 data flow (:func:`sewnb.widgets.tour.draw_pipeline`);
- ``docs/gallery.png``: the first ``--n`` garments sampled by the shipped ``flow_tutorial`` checkpoint
  (stitches by ``stitch_tutorial``) that decode to valid, stitched patterns, each as its flat pattern
  and its panels placed in 3D.

Uses the shipped checkpoints only (no GarmentCodeData); about 10 s on 2 CPU cores. Draped renders
are left out: a sampled garment takes 1-3 minutes to drape on this CPU (notebook 07 drapes one).
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def pipeline(out: Path) -> None:
    from sewnb.widgets.tour import draw_pipeline

    fig, ax = plt.subplots(figsize=(11, 4.2))
    draw_pipeline(ax)
    fig.savefig(out / "pipeline.png", dpi=90, bbox_inches="tight")
    plt.close(fig)


def samples(n: int, seed: int) -> list:
    from sewnb.flow.generate import load_flow, sample_patterns

    bundle = load_flow()
    got = []
    s = seed
    while len(got) < n and s < seed + 20:  # draw until n garments decode to valid patterns
        for d in sample_patterns(bundle, n, seed=s):
            p = d["pattern"]
            if p is not None and p.stitches and not d["failed"] and _valid(p) and len(got) < n:
                got.append(p)
        s += 1
    return got


def _valid(pattern) -> bool:
    try:
        return not pattern.validate()
    except Exception:  # noqa: BLE001 -- a pattern that cannot be checked is left out of the gallery
        return False


def gallery(patterns, out: Path) -> None:
    from sewnb.pattern.export import plot_pattern_2d, plot_pattern_3d

    n = len(patterns)
    fig = plt.figure(figsize=(3.2 * n, 6.4))
    for i, p in enumerate(patterns):
        ax = fig.add_subplot(2, n, i + 1)
        plot_pattern_2d(p, ax=ax, edge_numbers=False, stitches=True)
        ax.set_title(f"{p.name}: {len(p.panels)} panels", fontsize=9)
        ax.tick_params(labelsize=6)
        ax.set_xlabel("")
        ax3 = fig.add_subplot(2, n, n + i + 1, projection="3d")
        plot_pattern_3d(p, ax=ax3, stitches=True)
        ax3.set_title("placed in 3D", fontsize=9)
        ax3.set_axis_off()
    fig.suptitle("Garments sampled by the shipped flow (flat pattern, stitches in colour; placement in 3D)")
    fig.savefig(out / "gallery.png", dpi=80, bbox_inches="tight")
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=4, help="garments in the gallery")
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--out", default="docs")
    args = ap.parse_args(argv)
    import sewnb

    sewnb.setup(seed=0, verbose=False)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t = time.time()
    pipeline(out)
    patterns = samples(args.n, args.seed)
    gallery(patterns, out)
    print(f"{len(patterns)} garments; done in {time.time() - t:.1f} s -> {out}/pipeline.png, {out}/gallery.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

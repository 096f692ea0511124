"""Meshing + endpoint extraction time per panel (paper §3.1 Inference; target <= 50 ms at the
default grid), with the exact field and with a decoder of the tutorial VAE's size.

    SEWNB_THREADS=1 .venv/bin/python benchmarks/bench_meshing.py [--json FILE]
    SEWNB_THREADS=1 .venv/bin/python benchmarks/bench_meshing.py --recovery   # all real GCD panels

The MLP rows use the tutorial preset's FiLM decoder with random weights, added to a circle SDF
so the zero level is one closed loop of realistic length (timing does not depend on training);
with ``--checkpoint NAME`` a trained VAE from ``sewnb.learn.checkpoints`` decodes the encoder's latents of
the first real GCD panels (random ones if shared/data is absent).
``--recovery`` meshes every panel of ``shared/data/gcd_samples`` with the exact field and counts
vertices recovered by UDF descent + DBSCAN (within 1e-4 normalized units) and the loop IoU, then
converts each mesh to a GarmentCode panel (``mesh_to_panel``): panel IoU in cm, edge-count
accuracy and self-intersections — the ceiling a learned field can reach with this mesher.
"""
from __future__ import annotations

import argparse
import time

import numpy as np
import torch

import sewnb
from sewnb.core.report import emit
from sewnb.implicit import fields as F
from sewnb.implicit import meshing as M
from sewnb.implicit.evaluate import MESH_DEFAULTS, mesh_settings


def mlp_field(batch: int, checkpoint: str | None):
    """``(field, name, mesher settings)``: a checkpoint's field on real panels' latents (with the
    settings ``evaluate vae`` uses for its design), or a tutorial-size MLP around a circle."""
    from sewnb.implicit.train import preset_config
    from sewnb.models.vae import PanelVAE

    if checkpoint:
        from sewnb.implicit import evaluate as vae_eval
        from sewnb.implicit import train as vae_train

        vae, info = vae_eval.load_vae(checkpoint)
        files = spec_files()
        if not files:
            return vae.field_fn(torch.randn(batch, vae.z_dim) * 0.5), "vae checkpoint, random latents", \
                mesh_settings(vae)
        items = []
        for f in files:  # the encoder's latents of the first `batch` real GCD panels (never trained on)
            items += vae_train.load_items([f])
            if len(items) >= batch:
                break
        z = vae_eval.encode(vae, vae_eval.panel_dataset(items[:batch], info.config))
        return vae.field_fn(z), "vae checkpoint, GCD panels' latents", mesh_settings(vae)
    vae = PanelVAE(preset_config("tutorial")["model"]).eval()
    z = torch.randn(batch, vae.z_dim)
    fn = vae.field_fn(z)

    def field(x, rows=None):
        c = x.norm(dim=-1) - 0.6
        return torch.stack([c, (x - 0.6).norm(dim=-1)], -1) + 0.01 * fn(x, rows)
    field.accepts_rows = True
    return field, "tutorial-size MLP", MESH_DEFAULTS


def spec_files() -> list:
    root = sewnb.core.config.shared_data_dir()
    if root is None or not (root / "gcd_samples").is_dir():
        return []
    return sorted((root / "gcd_samples").glob("*/*_specification.json"))


def demo_panels(n: int):
    from sewnb.pattern import load_pattern

    out = []
    for f in spec_files():
        out += list(load_pattern(f).panels.values())
        if len(out) >= n:
            return out[:n], "GCD panels"
    return [F.demo_panel(f"p{i}") for i in range(n)], "demo panel"


def time_it(fn, repeats: int = 5) -> tuple[float, float]:
    """Best wall and process-CPU seconds of ``fn`` (CPU time is what counts on a shared machine)."""
    fn()  # warm-up (imports, caches)
    wall = cpu = np.inf
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        fn()
        wall, cpu = min(wall, time.perf_counter() - t), min(cpu, time.process_time() - c)
    return wall, cpu


def speed_rows(resolutions, batches, checkpoint):
    rows = []
    for res in resolutions:
        for b in batches:
            panels, what = demo_panels(b)
            exact = F.ExactField(panels)
            t, c = time_it(lambda: M.extract_meshes(exact, b, resolution=res))
            rows.append(dict(field=f"exact ({what})", resolution=res, batch=b, ms_per_panel=1000 * t / b,
                             cpu_ms_per_panel=1000 * c / b))
            field, name, settings = mlp_field(b, checkpoint)
            t, c = time_it(lambda: M.extract_meshes(field, b, resolution=res))
            rows.append(dict(field=name, resolution=res, batch=b, ms_per_panel=1000 * t / b,
                             cpu_ms_per_panel=1000 * c / b))
            # the thresholds `evaluate vae` uses for this field (vae_eval.mesh_settings)
            kw = {**settings, "resolution": res}
            t, c = time_it(lambda: M.extract_meshes(field, b, **kw))
            rows.append(dict(field=f"{name}, vae_eval.mesh_settings", resolution=res, batch=b,
                             ms_per_panel=1000 * t / b, cpu_ms_per_panel=1000 * c / b))
    return rows


def recovery_rows(resolution: int, every: int = 1):
    from shapely.geometry import Polygon
    from tqdm.auto import tqdm

    from sewnb.pattern import load_pattern

    files = spec_files()[::every]
    if not files:
        raise SystemExit("shared/data is absent: --recovery needs gcd_samples")
    n_panels = n_vert = n_ok = n_bad_panels = n_same_edges = n_selfx = 0
    ious, panel_ious, t_mesh = [], [], 0.0
    for f in tqdm(files, desc="recovery", unit="pattern"):
        pat = load_pattern(f)
        panels = [pat.panels[n] for n in pat.panel_order]
        field = F.ExactField(panels)
        t = time.perf_counter()
        meshes = M.extract_meshes(field, len(panels), resolution=resolution, cluster_eps=1e-3)
        t_mesh += time.perf_counter() - t
        for j, m in enumerate(meshes):
            ends = field.endpoints[j]
            err = np.linalg.norm(ends[:, None] - m.centres[None], axis=-1).min(1) if m.n_edges else np.ones(len(ends))
            ok = int((err < 1e-4).sum()) if m.n_edges == len(ends) else 0
            n_vert += len(ends)
            n_ok += ok
            n_bad_panels += ok < len(ends)
            A, B = Polygon(field.polygons[j]).buffer(0), Polygon(m.boundary()).buffer(0)
            ious.append(A.intersection(B).area / A.union(B).area)
            true = panels[j]
            rec = M.mesh_to_panel(m, field.frames[j], true.name, ccw=true.is_ccw)
            n_same_edges += rec.n_edges == true.n_edges
            n_selfx += rec.self_intersects()
            A, B = Polygon(true.polygon(0.5)).buffer(0), Polygon(rec.polygon(0.5)).buffer(0)
            panel_ious.append(A.intersection(B).area / A.union(B).area)
        n_panels += len(panels)
    return [dict(patterns=len(files), panels=n_panels, vertices=n_vert, recovered=n_ok,
                 panels_with_miss=n_bad_panels, loop_iou_min=float(np.min(ious)),
                 loop_iou_mean=float(np.mean(ious)), panel_iou_mean=float(np.mean(panel_ious)),
                 panel_iou_min=float(np.min(panel_ious)), edge_count_acc=n_same_edges / n_panels,
                 self_intersecting=n_selfx, resolution=resolution,
                 ms_per_panel_exact=1000 * t_mesh / n_panels)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolution", type=int, nargs="+", default=[64, M.DEFAULT_RESOLUTION])
    ap.add_argument("--batch", type=int, nargs="+", default=[1, 16])
    ap.add_argument("--checkpoint", default=None, help="a VAE checkpoint name in data_samples/checkpoints")
    ap.add_argument("--recovery", action="store_true", help="vertex recovery on every real GCD panel")
    ap.add_argument("--every", type=int, default=1, help="with --recovery: every N-th pattern only")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    env = sewnb.setup(0)
    if args.recovery:
        emit(recovery_rows(args.resolution[-1], args.every),
             title="DBSCAN endpoint recovery and decoded panels, exact fields, GCD panels",
             json_path=args.json)
        return
    emit(speed_rows(args.resolution, args.batch, args.checkpoint),
         title=f"meshing + endpoints, ms per panel ({env.threads} thread(s))", json_path=args.json)


if __name__ == "__main__":
    main()

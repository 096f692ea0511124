"""Encode -> decode -> mesh every panel with a trained VAE, and score it against the original.

Used by ``python -m sewnb evaluate vae`` and ``python -m sewnb reconstruct``. For each panel:
the encoder sees ``n_boundary`` boundary points (fixed seed), ``z = mu``, the decoder field is
meshed by :func:`sewnb.implicit.meshing.extract_meshes` (grid, zero-level projection, UDF endpoints,
DBSCAN), and the meshed loop is mapped back to cm with the panel's frame. Metrics
(:mod:`sewnb.pattern.metrics`, all in cm): IoU with the true outline, symmetric boundary Chamfer,
edge count (number of detected endpoints vs the panel's edges; also split by whether the panel
has a vertex the outline runs smoothly through), Hungarian endpoint error, the decoded/true
outline length (ripples), and the meshing + endpoint time per panel.
"""
from __future__ import annotations

import time

import numpy as np
import torch

from ..pattern import metrics as M

# endpoint thresholds for *learned* fields (their d_p cone tips are rounded), chosen for the shipped
# checkpoint on 64 panels of the generated validation split (never test, never real GCD) by
# ``benchmarks/tune_vae_mesher.py --data .cache/garments_600_seed1 --n 64``; the scores of the
# alternatives (looser convergence, ridge merge) are in benchmarks/RESULTS.md, "Meshing".
MESH_DEFAULTS = dict(resolution=128, eps=0.05, converge_tol=0.03, cluster_eps=0.04, n_descent=6, ridge_tol=None)
# the same for the grid decoder with a heatmap endpoint channel: its peaks have different heights, so the
# endpoints are the local minima of d_p = sigma sqrt(-2 ln h) below converge_tol (h > 0.49 at sigma 0.025),
# at least minima_radius apart (sewnb.implicit.endpoints.grid_minima); chosen the same way for vae_grid
# (``tune_vae_mesher.py --checkpoint vae_grid --n 128``; benchmarks/RESULTS.md, "Panel VAE designs")
GRID_MESH_DEFAULTS = dict(MESH_DEFAULTS, endpoint_mode="minima", converge_tol=0.03, minima_radius=0.04)


def mesh_settings(model) -> dict:
    """The mesher thresholds for ``model``: its design's defaults (:data:`GRID_MESH_DEFAULTS` for a
    heatmap endpoint channel, else :data:`MESH_DEFAULTS`), then the ``mesh`` section of its checkpoint
    config (``model.mesh``, set by :func:`load_vae`), if any."""
    base = GRID_MESH_DEFAULTS if model.cfg.endpoint == "heatmap" else MESH_DEFAULTS
    return {**base, **(getattr(model, "mesh", None) or {})}

# a vertex where the outline turns by less than this (degrees) is "smooth": a collinear split or a
# tangent-continuous curve, invisible to an encoder of uniform boundary positions (Sec. 3.1). The
# edge-count accuracy is also reported separately for panels with and without such a vertex.
SMOOTH_TURN_DEG = 5.0
# a decoded outline this much longer than the true one is counted as rippled (``rippled_share``)
RIPPLED_LENGTH_RATIO = 1.2


def encode(model, dataset, idx=None, batch_size: int = 64) -> torch.Tensor:
    """Latent means (P, D) of the dataset's panels (deterministic encoder input)."""
    idx = np.arange(len(dataset)) if idx is None else np.asarray(idx)
    out = []
    with torch.no_grad():
        for i in range(0, len(idx), batch_size):
            mu, _ = model.encode(dataset.boundary_batch(idx[i:i + batch_size]))
            out.append(mu)
    return torch.cat(out) if out else torch.zeros(0, model.z_dim)


def encode_panels(model, panels, config: dict, seed: int = 0, batch_size: int = 256):
    """Posterior means ``(P, z_dim)`` and normalisation frames ``(P, 3)`` ``[cx, cy, scale]`` of a list
    of :class:`sewnb.pattern.Panel`, from the encoder input the checkpoint was trained with (its
    ``config``: boundary points per panel, per-edge share, outline densification, d_p column)."""
    from ..models.vae import VAEConfig
    from . import fields
    from .train import OPTIONAL, encoder_grid, encoder_input

    s = config["sampling"]
    per_edge = s.get("per_edge", OPTIONAL["sampling"]["per_edge"])
    m = VAEConfig.from_dict(config["model"])
    trunc = config["loss"]["udf_trunc"] if m.enc_udf else None
    frames, inputs = [], []
    for i, panel in enumerate(panels):
        frame, poly, ends = fields.panel_outline(panel)
        loop = fields.densify(poly, s.get("max_segment", 0.01))
        if m.encoder == "grid":
            inputs.append(encoder_grid(loop, ends, m.enc_grid, config["loss"]["udf_trunc"]))
        else:
            inputs.append(encoder_input(loop, ends, s["n_boundary"], np.random.default_rng([seed, 0, i]), per_edge,
                                        trunc))
        frames.append(frame.as_array())
    z = []
    model.eval()
    with torch.no_grad():
        for a in range(0, len(inputs), batch_size):
            mu, _ = model.encode(torch.as_tensor(np.stack(inputs[a:a + batch_size]), dtype=torch.float32))
            z.append(mu)
    z = torch.cat(z).numpy() if z else np.zeros((0, model.z_dim), np.float32)
    return z, np.asarray(frames, np.float64).reshape(-1, 3)


def decode_meshes(model, z: torch.Tensor, mesh_kw: dict | None = None):
    """Meshes of latents ``z`` (B, D) and the wall time in seconds (fields + meshing + endpoints)."""
    from .meshing import extract_meshes

    kw = {**mesh_settings(model), **(mesh_kw or {})}
    t0 = time.perf_counter()
    meshes = extract_meshes(model.field_fn(z), len(z), **kw)
    return meshes, time.perf_counter() - t0


def smooth_vertices(panel) -> int:
    """How many of the panel's vertices the outline turns through by less than :data:`SMOOTH_TURN_DEG`."""
    return int(np.sum(panel.turning_angles() < SMOOTH_TURN_DEG))


def score_panel(mesh, frame, panel) -> dict:
    """Metrics of one decoded mesh against the true :class:`Panel` (cm)."""
    true_poly = panel.polygon(spacing=0.5)
    true_ends = panel.endpoints()
    row = dict(n_edges_true=int(panel.n_edges), n_edges_pred=int(mesh.n_edges), empty=bool(len(mesh.loop) < 3),
               n_smooth=smooth_vertices(panel))
    if row["empty"]:
        return {**row, "iou": 0.0, **dict.fromkeys(("chamfer_cm", "endpoint_cm", "length_ratio"), float("nan"))}
    loop = frame.to_cm(mesh.boundary())
    return {**row, "iou": M.polygon_iou(loop, true_poly), "chamfer_cm": M.boundary_chamfer(loop, true_poly),
            "length_ratio": M.length_ratio(loop, true_poly),
            "endpoint_cm": M.endpoint_error(frame.to_cm(mesh.endpoints), true_ends)}


def _one_by_one(model, z, mesh_kw):
    """Mesh panels one at a time; a panel whose meshing raises gets ``None`` and its error text."""
    meshes, errors, total = [], [], 0.0
    for k in range(len(z)):
        try:
            (m,), sec = decode_meshes(model, z[k:k + 1], mesh_kw)
            meshes.append(m)
            errors.append(None)
            total += sec
        except Exception as e:  # noqa: BLE001 -- reported per panel, counted as empty
            meshes.append(None)
            errors.append(f"{type(e).__name__}: {e}")
    return meshes, total, errors


def _failed(panel) -> dict:
    return dict(n_edges_true=int(panel.n_edges), n_edges_pred=0, empty=True, n_smooth=smooth_vertices(panel),
                iou=0.0, chamfer_cm=float("nan"), endpoint_cm=float("nan"), length_ratio=float("nan"))


def reconstruct(model, dataset, batch_size: int = 16, mesh_kw: dict | None = None, progress: bool = True,
                keep_meshes: bool = False):
    """Per-panel result rows (and meshes if ``keep_meshes``) for every panel of a
    :class:`sewnb.implicit.train.PanelFieldDataset`."""
    from tqdm.auto import tqdm

    model.eval()
    rows, meshes = [], []
    bar = tqdm(total=len(dataset), desc="reconstruct", unit="panel", disable=not progress, leave=False)
    for i in range(0, len(dataset), batch_size):
        idx = np.arange(i, min(i + batch_size, len(dataset)))
        z = encode(model, dataset, idx)
        with torch.enable_grad():
            try:
                ms, sec = decode_meshes(model, z, mesh_kw)
                errors = [None] * len(idx)
            except Exception:  # a mesher failure on one panel must not abort a whole evaluation
                ms, sec, errors = _one_by_one(model, z, mesh_kw)
        for j, m, err in zip(idx, ms, errors):
            pat, name = dataset.names[j]
            score = (score_panel(m, dataset.frames[j], dataset.panels[j]) if m is not None
                     else _failed(dataset.panels[j]))
            rows.append(dict(pattern=pat, panel=name, family=M.panel_family(name), **score,
                             seconds=sec / len(idx), error=err))
            if keep_meshes:
                meshes.append(m)
        bar.update(len(idx))
    bar.close()
    return (rows, meshes) if keep_meshes else rows


def summarize(rows: list[dict]) -> list[dict]:
    """One row overall and one per panel family: n, mean IoU, mean Chamfer (cm), edge-count
    accuracy (all panels; ``edge_acc_sharp`` over panels whose every vertex turns by at least
    :data:`SMOOTH_TURN_DEG`, ``edge_acc_smooth`` over the others, ``smooth_share`` of them; nan
    where a group has none), the median decoded/true outline length and the share of panels above
    :data:`RIPPLED_LENGTH_RATIO`, median endpoint error (cm), ms per panel."""
    def acc(rs):
        return M.edge_count_accuracy([r["n_edges_pred"] for r in rs], [r["n_edges_true"] for r in rs])

    def agg(name, rs):
        ch = np.array([r["chamfer_cm"] for r in rs], float)
        ep = np.array([r["endpoint_cm"] for r in rs], float)
        smooth = [r for r in rs if r["n_smooth"]]
        lr = np.array([r.get("length_ratio", np.nan) for r in rs], float)
        return {"group": name, "n": len(rs), "iou": float(np.mean([r["iou"] for r in rs])),
                "iou_min": float(np.min([r["iou"] for r in rs])),
                "chamfer_cm": float(np.nanmean(ch)) if np.isfinite(ch).any() else float("nan"),
                "edge_acc": acc(rs),
                "edge_acc_sharp": acc([r for r in rs if not r["n_smooth"]]), "edge_acc_smooth": acc(smooth),
                "smooth_share": len(smooth) / len(rs),
                "length_ratio_med": float(np.nanmedian(lr)) if np.isfinite(lr).any() else float("nan"),
                "rippled_share": float(np.mean(lr > RIPPLED_LENGTH_RATIO)),
                "endpoint_med_cm": float(np.nanmedian(ep)) if np.isfinite(ep).any() else float("nan"),
                "empty": int(sum(r["empty"] for r in rs)),
                "mesh_errors": int(sum(r.get("error") is not None for r in rs)),
                "ms_per_panel": 1000 * float(np.mean([r["seconds"] for r in rs]))}

    if not rows:
        return []
    out = [agg("all", rows)]
    for fam in sorted({r["family"] for r in rows}):
        out.append(agg(fam, [r for r in rows if r["family"] == fam]))
    return out


def decoder_ceiling(model, dataset, idx, steps: int = 300, lr: float = 1e-2) -> list[dict]:
    """Encoder or decoder? For panels ``idx``, optimise z directly (the decoder frozen) on the
    panel's own queries with the L1 terms of Eq. 3-4, starting from the encoder's mu, then mesh both.

    If the optimised z meshes much better than mu, the encoder is the bottleneck (amortisation gap);
    if not, no z makes this decoder draw the panel (capacity / training). Rows: pattern, panel,
    family, ``loss_mu``, ``loss_opt`` (best over the steps), ``iou_mu``, ``iou_opt``, edge counts.
    """
    model.eval()
    frozen = [(p, p.requires_grad) for p in model.parameters()]
    for p, _ in frozen:
        p.requires_grad_(False)
    rows = []
    try:
        for i in np.atleast_1d(idx):
            b = dataset[int(i)]
            q, sdf, udf = b["query"][None], b["sdf"], b["udf"]
            z0 = encode(model, dataset, [int(i)])

            def loss_of(z):
                out = model.decode(q, z)[0]
                return (out[:, 0] - sdf).abs().mean() + (out[:, 1] - udf).abs().mean()

            z = z0.clone().requires_grad_(True)
            opt = torch.optim.Adam([z], lr=lr)
            best, z_best = float(loss_of(z0).detach()), z0.clone()
            loss_mu = best
            for _ in range(steps):
                loss = loss_of(z)
                if float(loss.detach()) < best:
                    best, z_best = float(loss.detach()), z.detach().clone()
                opt.zero_grad()
                loss.backward()
                opt.step()
            pat, name = dataset.names[int(i)]
            row = dict(pattern=pat, panel=name, family=M.panel_family(name), loss_mu=loss_mu, loss_opt=best)
            with torch.enable_grad():
                (m_mu, m_opt), _ = decode_meshes(model, torch.cat([z0, z_best]))
            for tag, m in (("mu", m_mu), ("opt", m_opt)):
                sc = score_panel(m, dataset.frames[int(i)], dataset.panels[int(i)])
                row.update({f"iou_{tag}": sc["iou"], f"edges_{tag}": sc["n_edges_pred"]})
            row["edges_true"] = int(dataset.panels[int(i)].n_edges)
            rows.append(row)
    finally:
        for p, flag in frozen:  # as the caller had them
            p.requires_grad_(flag)
    return rows


def test_metrics(summary: list[dict]) -> dict:
    """The ``test`` (overall) and ``test_families`` blocks of a checkpoint's metrics.json from
    :func:`summarize` rows."""
    if not summary:
        return {}
    strip = lambda r: {k: v for k, v in r.items() if k != "group"}  # noqa: E731
    return {"test": strip(summary[0]), "test_families": {r["group"]: strip(r) for r in summary[1:]}}


def load_vae(name: str = "vae_tutorial", root=None):
    """``(model, info)`` of a stored VAE checkpoint (verified by :func:`sewnb.learn.checkpoints.load`)."""
    from ..learn import checkpoints
    from ..models.vae import build_vae

    model, info = checkpoints.load(name, build_vae, root=root)
    model.mesh = dict(info.config.get("mesh") or {})
    return model, info


def panel_dataset(items, config: dict, seed: int = 0):
    """Deterministic (validation-style) dataset of panel items with a checkpoint's sampling config."""
    from .train import PanelFieldDataset

    return PanelFieldDataset.from_config(items, config, seed=seed, fixed=True)

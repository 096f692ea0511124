"""The grid-decoder panel VAE: exact field grids, bicubic reads, the heatmap endpoint channel, the conv
encoder, its loss and a short fit, and that every stage's entry points take it like the MLP."""
import numpy as np
import pytest
import torch
from test_vae import items, rect_panel

import sewnb
from sewnb.core.errors import ConfigError
from sewnb.implicit import evaluate as vae_eval
from sewnb.implicit import fields
from sewnb.implicit import train as vae_train
from sewnb.implicit.meshing import extract_meshes
from sewnb.models import build_vae
from sewnb.models.vae import GridDecoder, PanelVAE, VAEConfig, read_grid

GRID_TINY = dict(z_dim=8, grid=32, grid_channels=[32, 16, 8, 8], enc_grid=32, enc_grid_channels=[8, 16])


@pytest.fixture(autouse=True)
def _setup(tmp_path, monkeypatch):
    monkeypatch.setenv("SEWNB_CACHE", str(tmp_path / "cache"))
    sewnb.setup(0, verbose=False)


def grid_config(steps=60, **model):
    cfg = vae_train.preset_config("grid", steps=steps)
    cfg["model"] = {**cfg["model"], **GRID_TINY, **model}
    cfg["train"].update(batch_size=4, warmup=0, lr=3e-3, val_every=0, ckpt_every=0, log_every=10)
    cfg["sampling"].update(n_query=256)
    return cfg


def test_field_grid_is_the_exact_field_at_the_lattice_nodes():
    _, poly, ends = fields.panel_outline(rect_panel("p", 40, 25, 0.2))
    o = vae_train.Outline(poly)
    g = fields.field_grid(o, ends, 16, truncate=0.3)
    pts = fields.lattice_points(16)
    assert g.shape == (2, 16, 16) and g.dtype == np.float32
    np.testing.assert_allclose(g[0].ravel(), fields.sdf(pts, o.loop), atol=1e-6)
    np.testing.assert_allclose(g[1].ravel(), fields.udf(pts, ends, 0.3), atol=1e-6)
    # node (i, j) is (x_j, y_i): row 0 is y = -1, column 0 is x = -1
    assert np.allclose(pts[1], [-1 + 2 / 15, -1]) and np.allclose(pts[16], [-1, -1 + 2 / 15])


def test_bicubic_read_of_the_exact_grid_is_close_to_the_exact_field():
    """What the grid decoder can at best reach: the exact 64^2 field read between its nodes."""
    _, poly, ends = fields.panel_outline(rect_panel("p", 40, 25, 0.2))
    o = vae_train.Outline(poly)
    g = torch.as_tensor(fields.field_grid(o, ends, 64))[None]
    q = np.random.default_rng(0).uniform(-0.95, 0.95, (500, 2))
    got = read_grid(g, torch.as_tensor(q, dtype=torch.float32)[None])[0].numpy()
    err = np.abs(got[:, 0] - o.sdf(q))
    assert np.median(err) < 2e-3 and err.max() < 2 / 63  # at most one cell, far less on average


def test_field_grids_are_cached_and_recomputed_when_the_cache_is_broken():
    ds_items = items(3)
    outlines, ends = [], []
    for _, _, p in ds_items:
        _, poly, e = fields.panel_outline(p)
        outlines.append(vae_train.Outline(poly))
        ends.append(e)
    a = vae_train.field_grids(outlines, ends, 16, 0.3)
    files = list((sewnb.core.config.cache_dir() / "vae_grids").glob("*.npy"))
    assert a.shape == (3, 2, 16, 16) and len(files) == 1
    np.testing.assert_array_equal(vae_train.field_grids(outlines, ends, 16, 0.3), a)
    files[0].write_bytes(b"not an array")
    np.testing.assert_array_equal(vae_train.field_grids(outlines, ends, 16, 0.3), a)


def test_heatmap_channel_gives_back_the_endpoint_distance():
    """d_p = sigma sqrt(-2 ln h): a logit of h = exp(-d^2 / 2 sigma^2) reads back as d."""
    dec = GridDecoder(VAEConfig.from_dict(dict(decoder="grid", endpoint="heatmap", heat_sigma=0.03, **GRID_TINY)))
    d = torch.linspace(0.0, 0.09, 10)
    h = torch.exp(-d ** 2 / (2 * 0.03 ** 2)).clamp(max=1 - 1e-6)
    raw = torch.stack([torch.zeros_like(d), torch.log(h / (1 - h))], -1)
    np.testing.assert_allclose(dec.fields(raw)[:, 1].numpy(), d.numpy(), atol=2e-3)


def test_config_checks_and_the_shipped_mlp_config_is_unchanged():
    assert "decoder" not in VAEConfig().to_dict()  # the MLP checkpoint's config.json has no grid keys
    cfg = VAEConfig.from_dict(dict(decoder="grid", encoder="grid", **GRID_TINY))
    assert VAEConfig.from_dict(cfg.to_dict()) == cfg
    for bad in (dict(decoder="voxels"), dict(endpoint="heatmap"), dict(decoder="grid", grid=36)):
        with pytest.raises(ConfigError):
            VAEConfig.from_dict({**GRID_TINY, **bad})


def test_grid_field_fn_reads_rows_and_is_differentiable_in_x_and_z():
    model = PanelVAE(VAEConfig.from_dict(dict(decoder="grid", encoder="grid", endpoint="heatmap", **GRID_TINY))).eval()
    z = torch.randn(3, 8, requires_grad=True)
    fn = model.field_fn(z)
    x = (torch.rand(3, 7, 2) * 2 - 1).requires_grad_(True)
    v = fn(x)
    assert v.shape == (3, 7, 2) and (v[..., 1] >= 0).all()
    v.sum().backward()
    assert x.grad.abs().sum() > 0 and z.grad.abs().sum() > 0
    rows = torch.tensor([2, 0])
    np.testing.assert_allclose(fn(x.detach()[rows], rows).detach(), fn(x.detach())[[2, 0]].detach(), atol=1e-6)
    np.testing.assert_allclose(model.decode(x.detach(), z.detach()).detach(), v.detach(), atol=1e-6)
    with pytest.raises(ConfigError):
        model.encode(torch.zeros(2, 64, 2))  # boundary points into a grid encoder


@pytest.mark.parametrize("design", [dict(encoder="grid", endpoint="heatmap"), dict(encoder="points", endpoint="udf")])
def test_short_grid_training_learns_the_outline(design):
    torch.manual_seed(0)
    extra = dict(enc_channels=[16, 32], enc_k=8) if design["encoder"] == "points" else {}
    cfg = grid_config(steps=120, **design, **extra)
    model, metrics = vae_train.train_vae(cfg, items(8), items(2), progress=False)
    assert metrics["steps"] == 120 and np.isfinite(metrics["final_loss"])
    torch.manual_seed(0)
    fresh = build_vae(cfg).eval()
    ds = vae_eval.panel_dataset(items(2), cfg, seed=1)
    batch = torch.utils.data.default_collate([ds[i] for i in range(2)])
    with torch.no_grad():
        l_fresh = vae_train.vae_loss(fresh, batch, cfg["loss"])[1]["sdf_l1"]
        l_trained = vae_train.vae_loss(model, batch, cfg["loss"])[1]["sdf_l1"]
    assert l_trained < 0.5 * l_fresh
    # the whole inference path takes it: encode true panels, mesh the decoded field
    panels = [p for _, _, p in items(2)]
    z, frames = vae_eval.encode_panels(model, panels, cfg)
    assert z.shape == (2, 8) and frames.shape == (2, 3)
    meshes = extract_meshes(model.field_fn(torch.as_tensor(z)), 2, **vae_eval.mesh_settings(model))
    assert all(len(m.loop) > 8 for m in meshes)


def test_grid_minima_finds_each_peak_once_with_sub_cell_accuracy():
    from sewnb.implicit.endpoints import grid_minima

    r = 65
    t = np.linspace(-1, 1, r)
    yy, xx = np.meshgrid(t, t, indexing="ij")
    ends = np.array([[0.301, -0.207], [-0.52, 0.44], [0.35, -0.12]])  # the last two 0.09 apart
    depth = np.array([0.0, 0.04, 0.01])  # heatmap peaks of different heights: minima at different depths
    dp = np.min([np.sqrt((xx - x) ** 2 + (yy - y) ** 2 + d ** 2) for (x, y), d in zip(ends, depth)], axis=0)
    found = grid_minima(dp, tol=0.045, radius=2)
    assert len(found) == 3
    err = np.linalg.norm(found[:, None] - ends[None], axis=-1).min(0)
    assert err.max() < 0.5 * 2 / (r - 1)
    assert len(grid_minima(dp, tol=0.03, radius=2)) == 2  # the shallowest minimum is above tol
    assert len(grid_minima(np.full((9, 9), 0.01), tol=0.045, radius=1)) == 1  # a plateau is one minimum


def test_minima_endpoint_mode_meshes_an_exact_field_with_the_right_edge_count():
    from sewnb.implicit.fields import ExactField

    panel = rect_panel("p", 40, 25, 0.2)
    meshes = extract_meshes(ExactField([panel]), 1, resolution=96, endpoint_mode="minima", converge_tol=0.03)
    assert meshes[0].n_edges == panel.n_edges
    with pytest.raises(ConfigError):
        extract_meshes(ExactField([panel]), 1, resolution=32, endpoint_mode="peaks")


def test_mesher_settings_follow_the_design_and_the_checkpoint(tmp_path):
    from sewnb.learn import checkpoints

    heat = grid_config(steps=1)
    model = build_vae(heat)
    assert vae_eval.mesh_settings(model)["endpoint_mode"] == "minima"
    assert vae_eval.mesh_settings(build_vae(grid_config(steps=1, endpoint="udf"))) == vae_eval.MESH_DEFAULTS
    checkpoints.save("g", model, {**heat, "mesh": {"converge_tol": 0.033}}, {}, root=tmp_path)
    loaded, _ = vae_eval.load_vae("g", root=tmp_path)
    assert vae_eval.mesh_settings(loaded) == {**vae_eval.GRID_MESH_DEFAULTS, "converge_tol": 0.033}


def test_shipped_grid_checkpoint_is_the_documented_run_and_decodes_the_sample_panels():
    from sewnb.core.config import patterns_dir

    model, info = vae_eval.load_vae("vae_grid")
    assert info.config == vae_train.preset_config("grid", steps=vae_train.SHIPPED_GRID_STEPS)
    command = info.metrics["command"]
    assert "--preset grid" in command and f"--steps {vae_train.SHIPPED_GRID_STEPS}" in command
    test_items = vae_train.load_items(vae_train.split_files(patterns_dir(), "test"))
    rows = vae_eval.reconstruct(model, vae_eval.panel_dataset(test_items, info.config), progress=False)
    s = vae_eval.summarize(rows)[0]
    assert s["n"] == len(test_items) >= 20
    assert s["iou"] > 0.93 and s["edge_acc"] >= 0.8 and s["endpoint_med_cm"] < 0.5  # 0.968 / 1.0 / 0.12 when shipped

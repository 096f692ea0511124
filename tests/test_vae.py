"""Panel VAE training: exact fast SDF, fresh per-epoch samples, Eq. 3-4 loss, a short fit, checkpoints,
the train/evaluate/reconstruct commands, and the shipped checkpoint's eikonal residual."""
import json

import numpy as np
import pytest
import torch

import sewnb
from sewnb.implicit import evaluate as vae_eval
from sewnb.implicit import fields
from sewnb.implicit import train as vae_train
from sewnb.learn import checkpoints
from sewnb.models import build_vae
from sewnb.pattern import Edge, Panel, Pattern, Stitch, save_pattern


@pytest.fixture(autouse=True)
def _setup():
    """Seeds, threads and flush-denormal (Softplus(beta=100) is ~10x slower on denormals)."""
    sewnb.setup(0, verbose=False)


TINY = dict(z_dim=8, enc_channels=[16, 32], enc_k=8, dec_hidden=48, dec_layers=3, n_freq=4)


def rect_panel(name, w, h, bulge=0.0):
    v = np.array([[0, 0], [w, 0], [w, h], [0, h]], float)
    kinds = [("line", ()), ("quadratic", ((0.5, bulge),)) if bulge else ("line", ()), ("line", ()),
             ("circle", (0.75 * h, False, True))]
    return Panel(name, v, [Edge(i, (i + 1) % 4, k, p) for i, (k, p) in enumerate(kinds)])


def tiny_config(steps=40):
    cfg = vae_train.preset_config("tutorial", steps=steps)
    cfg["model"] = {**cfg["model"], **TINY}
    cfg["train"].update(batch_size=4, warmup=0, lr=3e-3, val_every=0, ckpt_every=0, log_every=5)
    cfg["sampling"].update(n_boundary=64, n_query=256)
    cfg["loss"]["n_eik"] = 64
    return cfg


def items(n=6):
    rng = np.random.default_rng(0)
    return [("g", f"p{i}", rect_panel(f"p{i}", *rng.uniform(10, 60, 2), bulge=0.1 * (i % 2))) for i in range(n)]


def test_outline_sdf_equals_fields_sdf_on_random_and_curved_outlines():
    rng = np.random.default_rng(1)
    for _ in range(4):
        n = rng.integers(3, 10)
        ang = np.sort(rng.uniform(0, 2 * np.pi, n))
        r = rng.uniform(0.2, 0.9, n)
        poly = np.stack([r * np.cos(ang), r * np.sin(ang) * rng.uniform(0.1, 1.0)], 1)
        q = rng.uniform(-1, 1, (2000, 2))
        assert np.abs(vae_train.outline_sdf(q, poly) - fields.sdf(q, poly)).max() < 1e-12
    _, poly, _ = fields.panel_outline(rect_panel("c", 30, 20, 0.2))
    q = rng.uniform(-1, 1, (2000, 2))
    assert np.abs(vae_train.Outline(poly).sdf(q) - fields.sdf(q, poly)).max() < 1e-12


def test_dataset_draws_fresh_deterministic_samples_per_epoch():
    ds = vae_train.PanelFieldDataset(items(3), tiny_config()["sampling"], udf_trunc=0.3, seed=0)
    a = ds[1]
    assert a["query"].shape == (256, 2) and a["boundary"].shape == (64, 2) and a["sdf"].shape == (256,)
    assert float(a["udf"].max()) <= 0.3 + 1e-6
    assert torch.equal(ds[1]["query"], a["query"])  # same (seed, epoch, index): same samples
    ds.set_epoch(1)
    assert not torch.allclose(ds[1]["query"], a["query"])  # fresh samples next epoch
    # targets are the exact fields of the panel's outline
    s = ds.samples(1, epoch=1)
    o = ds.outlines[1]
    assert np.allclose(s["sdf"], fields.sdf(s["query"], o.loop))
    assert np.allclose(s["udf"], np.minimum(fields.udf(s["query"], ds.endpoints[1]), 0.3))
    # boundary points lie on the outline
    assert np.abs(o.distance(s["boundary"].astype(float))).max() < 1e-6  # float32 positions
    fixed = vae_train.PanelFieldDataset(items(3), tiny_config()["sampling"], 0.3, fixed=True)
    q0 = fixed[0]["query"]
    fixed.set_epoch(5)
    assert torch.equal(fixed[0]["query"], q0)


def test_sample_pool_reuses_epochs_modulo_its_size():
    sampling = {**tiny_config()["sampling"], "pool": 2}
    ds = vae_train.PanelFieldDataset(items(2), sampling, udf_trunc=0.3, seed=0)
    fresh = vae_train.PanelFieldDataset(items(2), tiny_config()["sampling"], udf_trunc=0.3, seed=0)
    q = []
    for e in range(4):
        ds.set_epoch(e)
        q.append(ds[0]["query"])
    assert torch.equal(q[0], q[2]) and torch.equal(q[1], q[3]) and not torch.equal(q[0], q[1])
    fresh.set_epoch(1)
    assert torch.equal(fresh[0]["query"], q[1])  # the pool holds exactly the samples of its epochs


def square_with_split(split: bool):
    """A 40 cm square; ``split`` adds a vertex in the middle of its bottom edge (the same outline)."""
    v = np.array([[0, 0], [20, 0], [40, 0], [40, 40], [0, 40]], float)[[0, 1, 2, 3, 4] if split else [0, 2, 3, 4]]
    return Panel("sq", v, [Edge(i, (i + 1) % len(v), "line", ()) for i in range(len(v))])


def test_encoder_udf_input_shows_a_vertex_that_positions_hide():
    cfg = tiny_config()
    assert "enc_udf" not in cfg["model"]  # off: the shipped checkpoint's config is unchanged
    cfg["model"]["enc_udf"] = True
    assert build_vae(cfg).cfg.to_dict()["enc_udf"] is True
    sets = [vae_train.PanelFieldDataset.from_config([("g", "sq", square_with_split(k))], cfg, fixed=True)
            for k in (False, True)]
    a, b = (ds.boundary_batch([0])[0].numpy().astype(float) for ds in sets)
    assert a.shape == (64, 3)
    assert np.abs(a[:, :2] - b[:, :2]).max() < 1e-6  # the same points on the same outline
    for ds, pts in zip(sets, (a, b)):  # third column: the truncated d_p at each point
        assert np.allclose(pts[:, 2], np.minimum(fields.udf(pts[:, :2], ds.endpoints[0]), 0.3), atol=1e-6)
    x, y = sets[1].endpoints[0].T
    mid = np.argmin(np.abs(x) + np.abs(y + 1))  # the split vertex, bottom middle of the square
    near = np.linalg.norm(b[:, :2] - sets[1].endpoints[0][mid], axis=1) < 0.1
    assert near.any() and (b[near, 2] < 0.1).all() and (a[near, 2] > 0.2).all()
    model = build_vae(cfg)
    assert model.encode(torch.as_tensor(b[None], dtype=torch.float32))[0].shape == (1, TINY["z_dim"])
    with pytest.raises(sewnb.core.errors.ConfigError, match="3 numbers per boundary point"):
        model.encode(torch.as_tensor(b[None, :, :2], dtype=torch.float32))


def test_loss_terms_and_eikonal_of_an_exact_sdf():
    torch.manual_seed(0)
    cfg = tiny_config()
    model = build_vae(cfg)
    ds = vae_train.PanelFieldDataset(items(4), cfg["sampling"], 0.3)
    batch = torch.utils.data.default_collate([ds[i] for i in range(4)])
    loss, logs = vae_train.vae_loss(model, batch, cfg["loss"])
    assert torch.isfinite(loss) and set(logs) >= {"sdf_l1", "udf_l1", "kl", "eik_sdf", "eik_udf"}
    expected = logs["sdf_l1"] + logs["udf_l1"] + cfg["loss"]["lambda_kl"] * logs["kl"] \
        + cfg["loss"]["lambda_grad"] * (logs["eik_sdf"] + logs["eik_udf"])
    assert float(loss) == pytest.approx(expected, rel=1e-5)
    # the eikonal residual of an exact distance (|x| - 0.5) is 0; of 2(|x| - 0.5) it is 1
    x = torch.rand(1, 50, 2).add(0.1).requires_grad_(True)
    assert float(vae_train._eikonal(x.norm(dim=-1) - 0.5, x)) == pytest.approx(0.0, abs=1e-10)
    assert float(vae_train._eikonal(2 * x.norm(dim=-1), x)) == pytest.approx(1.0, abs=1e-5)


def test_short_training_reduces_the_loss():
    torch.manual_seed(0)
    cfg = tiny_config(steps=80)
    model, metrics = vae_train.train_vae(cfg, items(8), items(2), progress=False)
    first = metrics["val"][-1]
    assert metrics["steps"] == 80 and metrics["n_train_panels"] == 8
    assert np.isfinite(metrics["final_loss"])
    # an untrained model of the same config is much worse on the same validation samples
    torch.manual_seed(0)
    fresh = build_vae(cfg).eval()
    ds = vae_eval.panel_dataset(items(2), cfg, seed=1)
    batch = torch.utils.data.default_collate([ds[i] for i in range(2)])
    with torch.no_grad():
        l_fresh = vae_train.vae_loss(fresh, batch, {**cfg["loss"], "lambda_grad": 0})[0]
        l_trained = vae_train.vae_loss(model, batch, {**cfg["loss"], "lambda_grad": 0})[0]
    assert float(l_trained) < 0.5 * float(l_fresh)
    assert first["val_loss"] < 0.2


def test_frequency_annealing_opens_the_octaves_during_training(monkeypatch):
    cfg = tiny_config(steps=10)
    cfg["loss"]["freq_anneal"] = 0.5  # octaves open over the first 5 steps
    model = build_vae(cfg)
    seen = []
    real = vae_train.vae_loss
    monkeypatch.setattr(vae_train, "vae_loss", lambda m, b, c: (seen.append(m.decoder.freq_alpha), real(m, b, c))[1])
    vae_train.train_vae(cfg, items(4), None, progress=False, model=model)
    assert seen[0] == 0.0 and seen[-1] == model.decoder.n_freq
    assert np.allclose(seen[:6], np.linspace(0, 4, 6)) and all(a == 4 for a in seen[5:])
    assert model.decoder.freq_alpha is None  # inference sees every octave


def test_split_files_is_deterministic_and_disjoint(tmp_path):
    for i in range(30):
        pat = Pattern(f"g{i:02d}", {"a": rect_panel("a", 20, 30)}, [])
        save_pattern(pat, tmp_path / f"g{i:02d}" / f"g{i:02d}_specification.json")
    tr, va, te = (vae_train.split_files(tmp_path, s) for s in ("train", "val", "test"))
    assert len(tr) + len(va) + len(te) == 30 and not set(tr) & set(te) and not set(va) & set(te)
    assert vae_train.split_files(tmp_path, "test") == te
    (tmp_path / "sewnb_split.json").write_text(json.dumps({"train": ["g00", "g01"], "test": ["g02"]}))
    assert [f.parent.name for f in vae_train.split_files(tmp_path, "test")] == ["g02"]


def test_presets_and_checkpoint_roundtrip(tmp_path):
    tut, paper = vae_train.preset_config("tutorial"), vae_train.preset_config("paper")
    assert paper["model"]["dec_hidden"] > tut["model"]["dec_hidden"] and paper["train"]["steps"] > tut["train"]["steps"]
    assert vae_train.preset_config("tutorial", steps=7)["train"]["steps"] == 7
    with pytest.raises(sewnb.ConfigError):
        vae_train.preset_config("huge")
    cfg = tiny_config()
    model = build_vae(cfg)
    checkpoints.save("v", model, cfg, {"x": 1}, root=tmp_path)
    back, info = checkpoints.load("v", build_vae, root=tmp_path)
    x = torch.rand(1, 10, 2)
    z = torch.randn(1, 8)
    assert torch.allclose(back.decode(x, z), model.eval().decode(x, z))


def _write_dataset(root, n=12):
    rng = np.random.default_rng(3)
    for i in range(n):
        a = rect_panel("left_ftorso", *rng.uniform(20, 50, 2))
        b = rect_panel("right_ftorso", *rng.uniform(20, 50, 2), bulge=0.1)
        b.translation = np.array([-20.0, 100.0, 30.0])
        pat = Pattern(f"g{i:02d}", {"left_ftorso": a, "right_ftorso": b},
                      [Stitch(("left_ftorso", 0), ("right_ftorso", 2))])
        save_pattern(pat, root / f"g{i:02d}" / f"g{i:02d}_specification.json")


def test_train_evaluate_reconstruct_commands(tmp_path, monkeypatch):
    from sewnb.cli import main
    from sewnb.pattern import load_pattern

    monkeypatch.setenv("SEWNB_DATA", str(tmp_path / "ds"))
    monkeypatch.setenv("SEWNB_CACHE", str(tmp_path / "cache"))
    monkeypatch.setitem(vae_train.PRESETS, "tiny", {k: v for k, v in tiny_config(3).items() if k != "preset"})
    data = tmp_path / "garments"
    _write_dataset(data)
    assert main(["train", "vae", "--preset", "tiny", "--data", str(data), "--steps", "3", "--out", "v",
                 "--eval-limit", "4"]) == 0
    info = checkpoints.read_info("v")
    assert info.metrics["steps"] == 3 and "test" in info.metrics and "command" in info.metrics
    assert {"numpy", "scipy", "torch", "python"} <= set(info.metrics["versions"])
    assert info.config["preset"] == "tiny"
    out_json = tmp_path / "ev.json"
    assert main(["evaluate", "vae", "--data", str(data), "--checkpoint", "v", "--split", "all", "--limit", "4",
                 "--resolution", "48", "--json", str(out_json)]) == 0
    ev = json.loads(out_json.read_text())
    assert ev["all/n"] == 4 and 0.0 <= ev["all/iou"] <= 1.0 and "torso/iou" in ev
    # the stored test scores can be recomputed (whole test split of its own data only)
    assert main(["evaluate", "vae", "--data", str(data), "--checkpoint", "v", "--split", "all",
                 "--update-metrics"]) == 2
    assert main(["evaluate", "vae", "--data", str(data), "--checkpoint", "v", "--split", "test",
                 "--resolution", "48", "--update-metrics"]) == 0
    updated = checkpoints.read_info("v").metrics  # re-hashed: read_info verifies the manifest
    assert updated["test"]["n"] == len(vae_train.load_items(vae_train.split_files(data, "test")))
    assert updated["test_mesher"]["resolution"] == 48 and updated["steps"] == 3
    assert updated["data_sha256"] == info.metrics["data_sha256"]
    # a folder regenerated with different garments since training is refused for rescoring
    spec = data / "g00" / "g00_specification.json"
    spec.write_text(spec.read_text() + " ")
    assert main(["evaluate", "vae", "--data", str(data), "--checkpoint", "v", "--split", "test",
                 "--resolution", "48", "--update-metrics"]) == 2
    out = tmp_path / "rec"
    assert main(["reconstruct", "--data", str(data), "--out", str(out), "--checkpoint", "v", "--limit", "2"]) == 0
    rep = json.loads((out / "reconstruct_report.json").read_text())
    assert rep["n_garments"] == 2 and rep["n_panels"] == 4
    pat = load_pattern(out / "g00" / "g00_specification.json")
    assert pat.panel_order == ["left_ftorso", "right_ftorso"] and len(pat.stitches) == 1
    assert np.allclose(pat.panels["right_ftorso"].translation, [-20.0, 100.0, 30.0])


def test_rebuild_drops_stitches_that_would_share_a_decoded_edge():
    """A decoded panel that merged two stitched edges into one keeps neither stitch (and says so):
    the written spec must validate (an edge may be in one stitch only)."""
    from sewnb.implicit.roundtrip import rebuild
    from sewnb.pattern.validate import validate_pattern

    a, b = rect_panel("a", 40, 30), rect_panel("b", 40, 30)
    pat = Pattern("g", {"a": a, "b": b}, [Stitch(("a", 0), ("b", 0)), Stitch(("a", 1), ("b", 1)),
                                          Stitch(("a", 2), ("b", 2))])
    tri = Panel("a", np.array([[0, 0], [40, 30], [0, 30]], float), [Edge(i, (i + 1) % 3, "line", ()) for i in range(3)])
    out, dropped = rebuild(pat, {"a": tri})
    assert dropped == [{"a": ["a", 0], "b": ["b", 0]}, {"a": ["a", 1], "b": ["b", 1]}]
    assert [(s.a, s.b) for s in out.stitches] == [(("a", 1), ("b", 2))]
    assert validate_pattern(out) == []


def test_decoder_ceiling_finds_a_better_latent_than_a_broken_encoder():
    """With the encoder re-initialised, mu is meaningless; optimising z alone must mesh much better."""
    torch.manual_seed(0)
    cfg = tiny_config(steps=80)
    model, _ = vae_train.train_vae(cfg, items(8), None, progress=False)
    torch.manual_seed(1)
    model.encoder = build_vae(cfg).encoder  # untrained: its latents are noise to this decoder
    ds = vae_eval.panel_dataset(items(8)[:2], cfg, seed=1)
    rows = vae_eval.decoder_ceiling(model, ds, [0, 1], steps=150, lr=5e-2)
    assert [r["panel"] for r in rows] == ["p0", "p1"]
    for r in rows:
        assert r["loss_opt"] < r["loss_mu"], r
    # an 80-step decoder uses z only a little (loss 0.137 -> 0.127), but the shape it draws follows z
    assert np.mean([r["iou_opt"] for r in rows]) > np.mean([r["iou_mu"] for r in rows]) + 0.2, rows
    assert all(p.requires_grad for p in model.parameters())  # the decoder is unfrozen again
    model.decoder.out.weight.requires_grad_(False)  # a caller's own freezing survives the call
    vae_eval.decoder_ceiling(model, ds, [0], steps=1)
    assert not model.decoder.out.weight.requires_grad and model.decoder.out.bias.requires_grad


def test_shipped_checkpoint_has_a_small_eikonal_residual():
    """The trained decoder's d_c is a distance field near the boundary: |grad d_c| ~ 1."""
    if not checkpoints.exists("vae_tutorial"):
        pytest.skip("data_samples/checkpoints/vae_tutorial is not there yet "
                    "(python -m sewnb train vae --preset tutorial)")
    model, info = vae_eval.load_vae("vae_tutorial")
    ds = vae_eval.panel_dataset(items(4), info.config)
    z = vae_eval.encode(model, ds)
    s = [ds.samples(i) for i in range(4)]
    x = torch.tensor(np.stack([v["query"] for v in s]), dtype=torch.float32)
    near = torch.tensor(np.stack([np.abs(v["sdf"]) < 0.1 for v in s]))
    x.requires_grad_(True)
    dc = model.decode(x, z)[..., 0]
    g = torch.autograd.grad(dc.sum(), x)[0].norm(dim=-1)
    res = (g[near] - 1).abs()
    assert float(res.median()) < 0.1


def test_summary_splits_edge_count_accuracy_by_smooth_vertices():
    def row(fam, true, pred, smooth):
        return dict(family=fam, n_edges_true=true, n_edges_pred=pred, n_smooth=smooth, empty=False, iou=0.9,
                    chamfer_cm=0.5, endpoint_cm=0.5, seconds=0.01)
    rows = [row("skirt", 4, 4, 0), row("skirt", 4, 5, 0), row("skirt", 5, 4, 1), row("wb", 4, 4, 2)]
    s = {r["group"]: r for r in vae_eval.summarize(rows)}
    assert s["all"]["edge_acc"] == 0.5 and s["all"]["smooth_share"] == 0.5
    assert s["all"]["edge_acc_sharp"] == 0.5 and s["all"]["edge_acc_smooth"] == 0.5
    assert s["skirt"]["edge_acc_smooth"] == 0.0 and np.isnan(s["wb"]["edge_acc_sharp"])


def test_smooth_vertices_counts_a_collinear_split():
    # a square with its bottom edge split at the middle: one vertex the outline runs straight through
    p = Panel("sq", [[0, 0], [25, 0], [50, 0], [50, 50], [0, 50]], [Edge(i, (i + 1) % 5) for i in range(5)])
    assert vae_eval.smooth_vertices(p) == 1

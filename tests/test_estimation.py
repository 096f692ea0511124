"""Estimation from images (paper 4.1): the conditional DiT, the pluggable encoder, the sheet format,
the losses and the scores, on small sizes."""
from __future__ import annotations

import numpy as np
import pytest
import torch
from torch import nn

from sewnb.core.errors import ConfigError
from sewnb.estimation import evaluate as EV
from sewnb.estimation import pairs as P
from sewnb.estimation.train import flow_loss, match_slots, regressor_loss
from sewnb.models.dit import DiT, DiTConfig
from sewnb.models.image_encoder import ImageEncoder, ImageEncoderConfig
from sewnb.models.image_flow import Conditioned, ImageFlow
from sewnb.models.regressor import PatternRegressor, RegressorConfig


def _dit(patch=6, ctx=5, D=7):
    torch.manual_seed(0)
    m = DiT(DiTConfig(token_dim=D, width=16, depth=2, heads=2, patch_dim=patch, context_dim=ctx))
    for p in m.parameters():  # leave adaLN-Zero: random weights everywhere, so every branch is live
        nn.init.normal_(p, std=0.3)
    return m.eval()


def test_dit_image_patches_do_not_break_padding_or_slot_equivariance():
    m = _dit()
    x, t = torch.randn(2, 5, 7), torch.rand(2)
    patches, ctx = torch.randn(2, 4, 6), torch.randn(2, 3, 5)
    mask = torch.tensor([[1, 1, 1, 0, 0], [1, 1, 1, 1, 0]], dtype=torch.bool)
    out = m(x, t, mask=mask, patches=patches, context=ctx)
    x2 = x.clone()
    x2[~mask] = torch.randn(int((~mask).sum()), 7) * 10  # padding content must not matter
    assert torch.allclose(m(x2, t, mask=mask, patches=patches, context=ctx)[mask], out[mask], atol=1e-5)
    assert torch.all(out[~mask] == 0)
    perm = torch.tensor([2, 0, 1, 3, 4])  # permute the real slots of garment 0 only
    xp = x.clone()
    xp[0] = x[0, perm]
    outp = m(xp, t, mask=mask, patches=patches, context=ctx)
    assert torch.allclose(outp[0], out[0, perm], atol=1e-5)
    # the image changes the velocity (both routes are live)
    assert not torch.allclose(m(x, t, mask=mask, patches=patches + 1, context=ctx), out, atol=1e-4)
    assert not torch.allclose(m(x, t, mask=mask, patches=patches, context=ctx + 1), out, atol=1e-4)


def test_dit_cross_attention_starts_switched_off_and_refuses_unknown_inputs():
    fresh = DiT(DiTConfig(token_dim=7, width=16, depth=2, heads=2, context_dim=5))
    for b in fresh.blocks:
        b.adaLN_modulation[-1].weight.data.normal_()  # open the self-attention gates
    x, t = torch.randn(1, 3, 7), torch.rand(1)
    a = fresh.blocks[0](fresh.x_embedder(x), fresh.t_embedder(t), None, torch.randn(1, 2, 5))
    b = fresh.blocks[0](fresh.x_embedder(x), fresh.t_embedder(t), None, torch.randn(1, 2, 5) * 9)
    assert torch.allclose(a, b)  # zero output projection: the context has no effect at step 0
    plain = DiT(DiTConfig(token_dim=7, width=16, depth=1, heads=2))
    with pytest.raises(ConfigError):
        plain(x, t, patches=torch.randn(1, 2, 4))
    with pytest.raises(ConfigError):
        plain(x, t, context=torch.randn(1, 2, 4))


def test_image_encoder_shapes_and_input_check():
    enc = ImageEncoder(ImageEncoderConfig(image_size=32, width=8, global_tokens=3, global_dim=6))
    patches, glob = enc(torch.rand(2, 12, 32, 32))
    assert patches.shape == (2, 4, 8) and glob.shape == (2, 3, 6)
    with pytest.raises(ConfigError):
        enc(torch.rand(2, 3, 32, 32))
    with pytest.raises(ConfigError):
        ImageEncoderConfig(image_size=30)


class BlockMeans(nn.Module):
    """A second, trivial encoder: 8x8-pixel block means as patch tokens, their mean as one global token."""

    patch_dim = 12
    global_dim = 12

    def forward(self, images):
        B, C, H, W = images.shape
        blocks = images.reshape(B, C, H // 8, 8, W // 8, 8).mean((3, 5)).flatten(2).transpose(1, 2)
        return blocks, blocks.mean(1, keepdim=True)


def test_any_encoder_with_the_interface_plugs_into_the_flow_and_the_regressor():
    from sewnb.flow.path import sample

    enc = BlockMeans()
    dit = DiT(DiTConfig(token_dim=7, width=16, depth=1, heads=2, patch_dim=12, context_dim=12))
    flow = ImageFlow(enc, dit, max_panels=4)
    images = torch.rand(3, 12, 16, 16)
    feats = flow.features(images)
    assert flow.count_logits(feats).shape == (3, 5)
    x = sample(Conditioned(flow, feats), (3, 4, 7), steps=2, mask=torch.ones(3, 4, dtype=torch.bool))
    assert x.shape == (3, 4, 7) and torch.isfinite(x).all()
    reg = PatternRegressor(RegressorConfig(token_dim=7, max_panels=4, width=16, depth=1, heads=2), enc)
    tokens, logits = reg(images)
    assert tokens.shape == (3, 4, 6) and logits.shape == (3, 4)

    class Wrong(BlockMeans):
        def forward(self, images):
            p, g = super().forward(images)
            return p[..., :5], g

    with pytest.raises(ConfigError):
        ImageFlow(Wrong(), dit, 4).features(images)


def _batch(G=4, N=5, D=7, s=16, seed=0):
    g = torch.Generator().manual_seed(seed)
    x1 = torch.randn(G, N, D, generator=g)
    mask = torch.arange(N)[None] < torch.tensor([2, 3, 4, 5])[:G, None]
    x1[..., -1] = torch.where(mask, 1.0, -1.0)
    sheets = (torch.rand(G, 2 * s, 2 * s, 3, generator=g) * 255).to(torch.uint8)
    return {"sheet": sheets, "x1": x1, "mask": mask}


def test_regressor_loss_is_invariant_to_the_order_of_the_true_panels_and_learns():
    torch.manual_seed(0)
    enc = ImageEncoder(ImageEncoderConfig(image_size=16, width=8, global_tokens=2, global_dim=8))
    reg = PatternRegressor(RegressorConfig(token_dim=7, max_panels=5, width=16, depth=1, heads=2), enc)
    b = _batch()
    loss, _ = regressor_loss(reg, b)
    perm = b["x1"].clone()
    perm[3, :5] = b["x1"][3, [4, 2, 0, 1, 3]]  # garment 3 has five real panels: reorder them
    loss_p, _ = regressor_loss(reg, {**b, "x1": perm})
    assert torch.allclose(loss, loss_p, atol=1e-6)
    opt = torch.optim.Adam(reg.parameters(), lr=3e-3)
    for _ in range(60):
        opt.zero_grad()
        regressor_loss(reg, b)[0].backward()
        opt.step()
    assert regressor_loss(reg, b)[0] < 0.5 * loss


def test_match_slots_finds_the_permutation():
    target = torch.randn(1, 4, 3)
    pred = target[:, [2, 0, 3, 1]] + 0.01
    (r, c), = match_slots(pred, target, torch.ones(1, 4, dtype=torch.bool))
    assert list(c[np.argsort(r)]) == [2, 0, 3, 1]


def test_flow_loss_trains_the_velocity_and_the_count_head():
    torch.manual_seed(0)
    enc = ImageEncoder(ImageEncoderConfig(image_size=16, width=8, global_tokens=2, global_dim=8))
    flow = ImageFlow(enc, DiT(DiTConfig(token_dim=7, width=16, depth=1, heads=2, patch_dim=8, context_dim=8)), 5)
    b = _batch()
    g = torch.Generator().manual_seed(1)
    first, logs = flow_loss(flow, b, generator=torch.Generator().manual_seed(1))
    assert {"flow", "count_ce"} <= set(logs)
    opt = torch.optim.Adam(flow.parameters(), lr=3e-3)
    for _ in range(80):
        opt.zero_grad()
        flow_loss(flow, b, generator=g)[0].backward()
        opt.step()
    last, logs2 = flow_loss(flow, b, generator=torch.Generator().manual_seed(1))
    assert last < first and logs2["count_ce"] < 0.5 * logs["count_ce"]


def test_sheet_layout_round_trip_and_bad_images(tmp_path):
    views = [np.full((16, 16, 3), k / 4.0) for k in range(4)]
    sheet = np.concatenate([np.concatenate(views[:2], 1), np.concatenate(views[2:], 1)], 0)
    ch = P.sheet_channels(sheet)
    assert ch.shape == (12, 16, 16)
    for k in range(4):
        assert np.allclose(ch[3 * k: 3 * k + 3], k / 4.0)
    with pytest.raises(ConfigError):
        P.sheet_channels(np.zeros((16, 32, 3)))
    bad = tmp_path / "x_views.png"
    bad.write_bytes(b"not a png")
    with pytest.raises(ConfigError, match="x_views.png"):
        P.read_sheet(bad)
    from sewnb.sim.render import save_image

    save_image(sheet, tmp_path / "ok_views.png")
    assert np.abs(P.read_sheet(tmp_path / "ok_views.png") / 255.0 - sheet).max() < 1 / 255 + 1e-6


def test_load_pairs_reads_splits_and_refuses_other_folders(tmp_path):
    with pytest.raises(ConfigError, match="sewnb pairs"):
        P.load_pairs(tmp_path)
    from sewnb.core.fileio import atomic_write_json
    from sewnb.sim.render import save_image

    for n in ("a", "b", "c"):
        (tmp_path / n).mkdir()
        save_image(np.zeros((32, 32, 3)), P.sheet_path(tmp_path, n))
    atomic_write_json(tmp_path / "sewnb_split.json", {"train": ["a", "b"], "test": ["c", "gone"]})
    ps = P.load_pairs(tmp_path, "test")
    assert ps.names == ["c"] and ps.channels().shape == (1, 12, 16, 16)
    assert len(P.load_pairs(tmp_path)) == 3
    with pytest.raises(ConfigError, match="unknown split"):
        P.load_pairs(tmp_path, "validation")


def _garment():
    from sewnb.garments import sample_garment

    return sample_garment(np.random.default_rng([2026, 3]))[0]


def test_scores_of_a_garment_against_itself_and_with_a_panel_missing():
    from sewnb.pattern import Pattern

    true = _garment()
    s = EV.score_garment(true, true)
    assert s["iou"] > 0.999 and s["trans_cm"] < 1e-9 and s["rot"] < 1e-9 and s["panel_ok"]
    assert s["edge_ok"] == s["edge_n"] == true.n_panels and s["f1"] == 1.0
    drop = true.panel_order[0]
    fewer = Pattern("fewer", {k: v for k, v in true.panels.items() if k != drop},
                    [st for st in true.stitches if drop not in (st.a[0], st.b[0])])
    s2 = EV.score_garment(fewer, true)
    assert not s2["panel_ok"] and s2["iou"] == pytest.approx((true.n_panels - 1) / true.n_panels, abs=1e-3)
    assert s2["precision"] == 1.0 and s2["recall"] < 1.0
    # renamed panels: the scores do not depend on the predicted panels' names or order
    order = true.panel_order[::-1]
    names = {n: f"p{i}" for i, n in enumerate(order)}
    from sewnb.pattern import Stitch

    shuffled = Pattern("shuffled", {names[n]: true.panels[n] for n in order},
                       [Stitch((names[st.a[0]], st.a[1]), (names[st.b[0]], st.b[1]), st.right_wrong)
                        for st in true.stitches])
    s3 = EV.score_garment(shuffled, true)
    assert s3["iou"] > 0.999 and s3["f1"] == 1.0
    empty = EV.score_garment(None, true)
    assert empty["failed"] and empty["iou"] == 0.0 and not empty["panel_ok"]
    assert EV.summarize([s, s2, empty])["garments"] == 3


def test_rotation_distance_is_sign_invariant():
    q = np.array([0.9, 0.1, -0.3, 0.2])
    q /= np.linalg.norm(q)
    assert EV.rotation_distance(q, -q) == pytest.approx(0.0)
    assert EV.rotation_distance(q, q * np.array([1, -1, 1, 1])) > 0.1


def test_shifted_moves_each_image_by_at_most_the_shift():
    from sewnb.estimation.data import shifted

    img = torch.zeros(5, 12, 16, 16)
    img[:, :, 8, 8] = 1.0
    assert torch.equal(shifted(img, 0), img)
    out = shifted(img, 2, torch.Generator().manual_seed(0))
    assert out.shape == img.shape
    for b in range(5):
        y, x = (out[b, 0] == 1).nonzero()[0].tolist()
        assert abs(y - 8) <= 2 and abs(x - 8) <= 2
        assert torch.equal(out[b, 0], out[b, 11])  # every channel moves alike


def _cli(args):
    import contextlib
    import io

    from sewnb.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(args)
    assert "Traceback" not in err.getvalue()
    return rc, out.getvalue(), err.getvalue()


def test_commands_refuse_bad_input_by_name(tmp_path):
    rc, _, err = _cli(["estimate", "--images", str(tmp_path / "nowhere"), "--out", str(tmp_path / "o")])
    assert rc == 2 and "nowhere" in err
    rc, _, err = _cli(["estimate", "--images", str(tmp_path), "--out", str(tmp_path / "o")])
    assert rc == 2 and "_views.png" in err
    bad = tmp_path / "bad_views.png"
    bad.write_bytes(b"\x89PNG broken")
    rc, _, err = _cli(["estimate", "--images", str(bad), "--out", str(tmp_path / "o")])
    assert rc == 2 and "bad_views.png" in err
    rc, _, err = _cli(["pairs", "--data", str(tmp_path), "--out", str(tmp_path / "p"), "--size", "100"])
    assert rc == 2 and "multiple of 16" in err
    rc, _, err = _cli(["evaluate", "estimate", "--data", str(tmp_path), "--checkpoint", "no_such_checkpoint"])
    assert rc == 2 and "no_such_checkpoint" in err


SHIPPED = (P.Path(__file__).resolve().parents[1] / "data_samples")


@pytest.mark.skipif(not (SHIPPED / "checkpoints" / "estimate_tutorial" / "model.pt").is_file(),
                    reason="the estimate_tutorial checkpoint is not built (python -m sewnb train estimate)")
def test_estimate_command_writes_specs_that_load_and_validate(tmp_path):
    from sewnb.pattern import load_pattern

    sheet = sorted((SHIPPED / "pairs").glob(f"*/*{P.SHEET}"))[0]
    rc, out, _ = _cli(["estimate", "--images", str(sheet), "--out", str(tmp_path), "--stitch", "heuristic"])
    assert rc == 0, out
    specs = sorted(tmp_path.glob("*/*_specification.json"))
    assert len(specs) == 1
    p = load_pattern(specs[0])
    assert p.n_panels >= 1
    for st in p.stitches:  # every stitch sews two edges that exist
        for name, e in (st.a, st.b):
            assert name in p.panels and 0 <= e < p.panels[name].n_edges


def test_an_image_dit_from_unconditional_weights_starts_as_the_unconditional_model():
    torch.manual_seed(0)
    plain = DiT(DiTConfig(token_dim=7, width=16, depth=2, heads=2))
    for p in plain.parameters():
        nn.init.normal_(p, std=0.3)
    image = DiT(DiTConfig(token_dim=7, width=16, depth=2, heads=2, patch_dim=6, context_dim=5))
    missing, unexpected = image.load_state_dict(plain.state_dict(), strict=False)
    assert not unexpected and all(("patch" in k) or ("cross" in k) or ("norm_c" in k) for k in missing)
    x, t = torch.randn(2, 4, 7), torch.rand(2)
    mask = torch.tensor([[1, 1, 1, 0], [1, 1, 1, 1]], dtype=torch.bool)
    ref = plain(x, t, mask=mask)
    out = image(x, t, mask=mask, patches=torch.randn(2, 9, 6), context=torch.randn(2, 3, 5))
    assert torch.allclose(out, ref, atol=1e-5)  # zero gate, zero cross-attention output
    image.blocks[0].patch_gate.data.fill_(0.5)
    assert not torch.allclose(image(x, t, mask=mask, patches=torch.randn(2, 9, 6), context=torch.randn(2, 3, 5)),
                              ref, atol=1e-4)

"""Pattern completion: masks to outlines, latent recovery, guided sampling, the pipeline, the
evaluation's matching and retrieval, and the complete command."""
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from sewnb.completion import evaluate as CE
from sewnb.completion.guide import Given, GuideConfig, candidate_counts, guided_sample
from sewnb.completion.recover import RecoverConfig, contour_of_mask, recover_latents
from sewnb.core.errors import CheckpointError, ConfigError, PatternError
from sewnb.learn import checkpoints

needs_flow = pytest.mark.skipif(not checkpoints.exists("flow_tutorial"),
                                reason="data_samples has no flow_tutorial checkpoint (python -m sewnb train flow)")


def _rect(w, h, x0=0.0, y0=0.0):
    return np.array([[x0, y0], [x0 + w, y0], [x0 + w, y0 + h], [x0, y0 + h]], float)


# ------------------------------------------------------------------------------------------ masks
def test_a_mask_becomes_its_outline_in_cm_with_y_up():
    mask = np.zeros((60, 80), bool)
    mask[10:30, 20:70] = True  # rows 10..29 from the top, columns 20..69: 50 x 20 pixels
    c = contour_of_mask(mask, cm_per_px=0.5)
    from shapely.geometry import Polygon

    area = Polygon(c).area
    assert area == pytest.approx(25.0 * 10.0, rel=0.03)
    assert c[:, 1].min() == pytest.approx((60 - 30) * 0.5, abs=0.5)  # the region sits in the upper half
    assert c[:, 0].min() == pytest.approx(20 * 0.5, abs=0.5)


def test_an_rgb_mask_reads_like_a_grey_one_and_the_largest_region_wins():
    mask = np.zeros((40, 40, 3), np.uint8)
    mask[2:6, 2:6] = 255
    mask[10:35, 10:30] = 255
    c = contour_of_mask(mask, 1.0)
    assert np.ptp(c[:, 0]) == pytest.approx(20, abs=1.1) and np.ptp(c[:, 1]) == pytest.approx(25, abs=1.1)


@pytest.mark.parametrize("mask", [np.zeros((20, 20)), np.pad(np.ones((2, 2)), 9)])
def test_an_empty_or_tiny_mask_is_refused_by_name(mask):
    with pytest.raises(PatternError, match="mask") as e:
        contour_of_mask(mask, 0.5, name="drawn.png")
    assert "drawn.png" in str(e.value)


# ------------------------------------------------------------------------------------------ guide
class _Still(torch.nn.Module):
    """A velocity field that is zero everywhere: samples stay at their noise unless guided."""

    def forward(self, x, t, mask=None, cond=None):
        return torch.zeros_like(x)


def test_guidance_pulls_the_known_channels_of_the_given_slots_and_nothing_else():
    D, N = 6, 5
    target = torch.tensor([[1.0, -2.0, 0.5, 3.0, 0.0, 1.0]])
    w = torch.tensor([[1.0, 1.0, 1.0, 0.0, 0.0, 0.0]])
    given = Given(target, w)
    x0 = torch.randn(1, N, D, generator=torch.Generator().manual_seed(0))
    cfg = GuideConfig(steps=10, guide_steps=2, guide_lr=0.5)
    x, res = guided_sample(_Still(), given, [4], N, cfg, x0=x0)
    free, _ = guided_sample(_Still(), given, [4], N, cfg, x0=x0, guide=False)
    assert torch.allclose(x[0, 0, :3], target[0, :3], atol=1e-6)  # known channels reach the target
    assert torch.allclose(x[0, 0, 3:5], x0[0, 0, 3:5])               # unknown ones are never pushed
    assert torch.allclose(x[0, 1:4, :-1], free[0, 1:4, :-1])         # nor the free slots
    assert torch.allclose(free[0, 0, :3], x0[0, 0, :3])              # unguided: the noise stays
    assert x[0, :4, -1].eq(1).all() and x[0, 4:, -1].eq(-1).all()    # exist marks the 4 real slots
    assert res.shape == (1,) and float(res[0]) > 0


def test_the_guided_counts_must_leave_room_for_a_completed_panel():
    given = Given(torch.zeros(2, 4), torch.ones(2, 4))
    with pytest.raises(ConfigError, match="panel count"):
        guided_sample(_Still(), given, [2], 6)
    with pytest.raises(ConfigError, match="panel count"):
        guided_sample(_Still(), given, [7], 6)


def test_candidate_counts_lie_above_m_and_follow_the_histogram():
    hist = {"2": 10, "4": 30, "6": 5, "9": 1}
    rng = np.random.default_rng(0)
    assert candidate_counts(hist, 3, 12, "residual", 2, rng).tolist() == [4, 6]
    draws = [int(candidate_counts(hist, 3, 12, "prior", 1, rng)[0]) for _ in range(200)]
    assert set(draws) <= {4, 6, 9} and draws.count(4) > draws.count(6) > 0
    with pytest.raises(ConfigError, match="count rule"):
        candidate_counts(hist, 1, 12, "largest", 1, rng)


# ------------------------------------------------------------------------------------------ count
def test_the_count_model_ignores_the_order_of_the_given_panels_and_the_padding():
    from sewnb.models.count import CountConfig, CountModel

    torch.manual_seed(0)
    model = CountModel(CountConfig(token_dim=6, max_panels=8, width=16, depth=1)).eval()
    x, known = torch.randn(1, 8, 6), torch.ones(1, 8, 6)
    mask = torch.arange(8)[None] < 3
    a = model(x, known, mask)
    perm = torch.tensor([2, 0, 1, 3, 4, 5, 6, 7])
    junk = x.clone()
    junk[:, 3:] = 100.0  # what the padding slots hold must not matter
    assert torch.allclose(model(x[:, perm], known, mask), a, atol=1e-5)
    assert torch.allclose(model(junk, known, mask), a, atol=1e-5)
    p = model.count_distribution(x, known, mask, above=torch.tensor([3]))
    assert torch.allclose(p.sum(), torch.tensor(1.0)) and p[0, :3].eq(0).all()


def test_count_training_draws_subsets_below_the_panel_count_and_learns(tmp_path):
    from sewnb.completion import count as CC
    from sewnb.flow.tokens import TokenLayout, TokenStats
    from sewnb.learn.data import GCDDataset
    from sewnb.learn.trainer import TrainConfig, Trainer
    from sewnb.models.count import build_count_model

    ds = GCDDataset("data_samples/patterns")
    layout = TokenLayout(32)
    raw = CC.garment_tokens([ds.load(i) for i in ds.ids], layout)
    stats = TokenStats.fit(np.concatenate(raw))
    data = CC.SubsetDataset(raw, stats, layout, 40, drawn_share=0.5)
    for i in range(len(data)):
        it = data[i]
        m, n = int(it["mask"].sum()), int(it["target"]) + 1
        assert 1 <= m < n and n == len(data.garments[i])
        assert it["known"][:m, layout.slice("z")].eq(0).all()  # z is never read
    model = build_count_model({"token_dim": layout.dim - 1, "max_panels": 40, "width": 32, "depth": 1})
    batch = data.fixed()
    with torch.no_grad():
        before, _ = CC.count_loss(model, batch)
    Trainer(model, CC.count_loss, data, TrainConfig(steps=60, batch_size=16, lr=3e-3), progress=False).fit()
    with torch.no_grad():
        after, _ = CC.count_loss(model, batch)
    assert float(after) < 0.8 * float(before)


# --------------------------------------------------------------------------- shipped checkpoints
@pytest.fixture(scope="module")
def bundle():
    from sewnb.flow.generate import load_flow

    return load_flow("flow_tutorial")


@pytest.fixture(scope="module")
def garment():
    from sewnb.learn.data import GCDDataset

    ds = GCDDataset("data_samples/patterns")
    return next(p for p in (ds.load(i) for i in ds.ids) if 4 <= p.n_panels <= 10)


@needs_flow
@pytest.mark.skipif(not checkpoints.exists("count_tutorial"), reason="no count_tutorial checkpoint "
                    "(python -m sewnb train count --data DIR)")
def test_the_shipped_count_model_belongs_to_the_flow_and_answers_above_m(bundle, garment):
    from sewnb.completion.count import count_distribution, load_count
    from sewnb.completion.pipeline import given_of_pattern

    given, _, _ = given_of_pattern(bundle, garment, garment.panel_order[:2], RecoverConfig(steps=2))
    model, info = load_count("count_tutorial")
    p = count_distribution(model, info, bundle, given, 2)
    assert p.shape == (bundle.max_panels,) and np.isclose(p.sum(), 1.0) and p[:2].sum() == 0
    info.config["flow"]["sha256"] = "0" * 64
    with pytest.raises(CheckpointError, match="retrain it"):
        count_distribution(model, info, bundle, given, 2)
    load_count.cache_clear()  # the edited config must not be reused


@needs_flow
def test_recovery_from_the_mean_latent_follows_the_given_outline(bundle, garment):
    from sewnb.completion.pipeline import mean_latent

    panel = garment.panels[garment.panel_order[0]]
    contour = panel.polygon(spacing=0.5)
    cfg = RecoverConfig(steps=60)
    rec = recover_latents(bundle.vae, [contour], mean_latent(bundle), [panel.endpoints()], cfg)
    start = CE.latent_ious(bundle.vae, mean_latent(bundle)[None], rec.frames, [panel])[0]
    after = CE.latent_ious(bundle.vae, rec.z, rec.frames, [panel])[0]
    assert rec.loss[-1] < 0.5 * rec.loss[0]
    assert after > max(0.7, start + 0.1), (start, after)


@needs_flow
@pytest.mark.parametrize("bad", [np.zeros((2, 2)), np.array([[0, 0], [1, np.nan], [2, 0]]), np.zeros((5, 2))])
def test_recovery_refuses_a_contour_that_is_not_a_panel(bundle, bad):
    from sewnb.completion.pipeline import mean_latent

    with pytest.raises(PatternError, match="given panel 1"):
        recover_latents(bundle.vae, [_rect(30, 50), bad], mean_latent(bundle), config=RecoverConfig(steps=1))


@needs_flow
def test_guided_sampling_does_not_depend_on_the_order_of_the_given_panels(bundle):
    """The DiT has no positional encoding: permuting the given panels, and the noise of their slots
    with them, permutes the result."""
    D, N = bundle.layout.dim, bundle.max_panels
    g = torch.Generator().manual_seed(3)
    x = torch.randn(3, D, generator=g)
    w = torch.ones(3, D)
    x0 = torch.randn(1, N, D, generator=g)
    perm = [2, 0, 1]
    cfg = GuideConfig(steps=6)
    a, _ = guided_sample(bundle.model, Given(x, w), [7], N, cfg, x0=x0)
    x0p = x0.clone()
    x0p[0, :3] = x0[0, perm]
    b, _ = guided_sample(bundle.model, Given(x[perm], w[perm]), [7], N, cfg, x0=x0p)
    assert torch.allclose(b[0, :3], a[0, perm], atol=1e-4)
    assert torch.allclose(b[0, 3:], a[0, 3:], atol=1e-4)


@needs_flow
def test_complete_pattern_keeps_the_given_panels_and_sews_the_rest(bundle, garment):
    from sewnb.completion.pipeline import complete_pattern
    from sewnb.stitching.evaluate import stitch_valid

    keep = garment.panel_order[:2]
    cfg = GuideConfig(steps=10, max_candidates=3)
    c, = complete_pattern(bundle, garment, keep, n=1, seed=1, recover=RecoverConfig(steps=20), guide=cfg)
    p = c.pattern
    assert set(keep) <= set(p.panels) and c.count > 2
    assert {n for n in p.panels if n not in keep} == {f"added_{i:02d}" for i in range(p.n_panels - 2)}
    for k in keep:  # keep="original": the user's panels are written as given (an edge may be split in two)
        assert CE.outline_iou(p.panels[k], garment.panels[k]) > 0.999
        np.testing.assert_allclose(p.panels[k].translation, garment.panels[k].translation)
    assert stitch_valid(p)
    d, = complete_pattern(bundle, garment, keep, n=1, seed=1, keep="decoded", recover=RecoverConfig(steps=20),
                          guide=cfg)
    decoded = d.pattern.panels[keep[0]]  # the same draw; the given panel as its slot decodes
    assert d.count == c.count and CE.outline_iou(decoded, garment.panels[keep[0]]) > 0.6
    with pytest.raises(PatternError, match="no panel 'sleeve_x'"):
        complete_pattern(bundle, garment, ["sleeve_x"])
    with pytest.raises(ConfigError, match="at least one given panel"):
        complete_pattern(bundle, garment, [])


# ------------------------------------------------------------------------------------ evaluation
def test_missing_iou_counts_a_missing_or_an_extra_panel_as_zero(garment):
    panels = [garment.panels[n] for n in garment.panel_order]
    assert CE.missing_iou(panels, panels) == pytest.approx(1.0, abs=1e-9)
    assert CE.missing_iou(panels[:-1], panels) == pytest.approx((len(panels) - 1) / len(panels), abs=1e-9)
    assert CE.missing_iou(panels + panels[:1], panels) == pytest.approx(len(panels) / (len(panels) + 1), abs=1e-9)
    assert CE.missing_iou([], panels) == 0.0 and CE.missing_iou([], []) == 1.0


def test_cases_keep_m_below_the_panel_count_and_are_reproducible(garment):
    cs = CE.cases([garment], (1, 3, garment.n_panels), seed=4)
    assert [m for _, m, _ in cs] == [1, 3]
    assert [k for _, _, k in cs] == [k for _, _, k in CE.cases([garment], (1, 3, garment.n_panels), seed=4)]
    assert all(len(set(k)) == m and set(k) <= set(garment.panel_order) for _, m, k in cs)


def test_retrieval_finds_the_garment_the_given_panels_come_from():
    from sewnb.learn.data import GCDDataset

    ds = GCDDataset("data_samples/patterns")
    pats = [ds.load(i) for i in ds.ids[:12]]
    target = next(p for p in pats if p.n_panels >= 4)
    given = [target.panels[n] for n in target.panel_order[:2]]
    src, rest = CE.Retrieval(pats).complete(given)
    assert src.name == target.name
    assert sorted(p.name for p in rest) == sorted(target.panel_order[2:])


# ---------------------------------------------------------------------------------------- command
@needs_flow
@pytest.mark.slow
def test_the_complete_command_writes_a_spec_from_a_drawn_mask(tmp_path):
    import matplotlib.image as mpimg

    from sewnb.cli import main
    from sewnb.pattern import load_pattern

    mask = np.zeros((120, 100), np.uint8)
    mask[10:110, 15:85] = 255  # a 35 x 50 cm panel at 0.5 cm per pixel
    png = tmp_path / "front.png"
    mpimg.imsave(png, mask, cmap="gray")
    out = tmp_path / "out"
    assert main(["complete", "--mask", str(png), "--out", str(out), "--count", "prior"]) == 0
    report = json.loads((out / "complete_report.json").read_text())
    g, = report["garments"]
    p = load_pattern(out / g["name"] / f"{g['name']}_specification.json")
    assert "drawn_00" in p.panels and p.n_panels == g["panels"] >= 2
    assert main(["complete", "--out", str(out)]) == 2  # nothing given: a clear error, exit 2


@needs_flow
def test_the_complete_command_names_a_bad_mask_file_and_a_missing_panel(tmp_path, capsys):
    from sewnb.cli import main

    bad = tmp_path / "drawn.png"
    bad.write_bytes(b"not a png at all")
    assert main(["complete", "--mask", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "drawn.png" in capsys.readouterr().err
    spec = sorted(Path("data_samples/patterns").glob("*/*_specification.json"))[0]
    assert main(["complete", "--spec", str(spec), "--keep", "no_such_panel", "--out", str(tmp_path / "o")]) == 2
    assert "no_such_panel" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()  # nothing half-written

"""The shipped flow checkpoint end to end: sampling, decoding, the sample command, the widget."""
import json

import numpy as np
import pytest

from sewnb.learn import checkpoints

pytestmark = pytest.mark.skipif(not checkpoints.exists("flow_tutorial"),
                                reason="data_samples has no flow_tutorial checkpoint (python -m sewnb train flow)")


@pytest.fixture(scope="module")
def bundle():
    from sewnb.flow.generate import load_flow

    return load_flow("flow_tutorial")


def test_sampling_is_a_pure_function_of_the_seed(bundle):
    from sewnb.flow.generate import sample_tokens

    a, b = sample_tokens(bundle, 3, seed=5, steps=4), sample_tokens(bundle, 3, seed=5, steps=4)
    c = sample_tokens(bundle, 3, seed=6, steps=4)
    assert a.shape == (3, bundle.max_panels, bundle.layout.dim)
    assert np.array_equal(a.numpy(), b.numpy()) and not np.allclose(a.numpy(), c.numpy())


def test_panel_counts_follow_the_training_distribution_and_fix_the_slots(bundle):
    from sewnb.flow.generate import panel_counts, sample_tokens

    hist = {int(k): v for k, v in bundle.info.config["tokens"]["panel_counts"].items()}
    ks = panel_counts(bundle, 4000, seed=0)
    assert set(ks) <= set(hist)
    mean_train = sum(k * v for k, v in hist.items()) / sum(hist.values())
    assert abs(ks.mean() - mean_train) < 0.3
    x = sample_tokens(bundle, 3, seed=2, steps=2, counts=[2, 5, 7]).numpy()
    assert ((x[..., -1] > 0).sum(1) == [2, 5, 7]).all()
    assert np.all(x[0, 2:, :-1] == 0) and np.all(x[0, 2:, -1] == -1)


def test_a_mismatched_vae_is_refused(bundle, tmp_path, monkeypatch):
    from sewnb.core.errors import CheckpointError
    from sewnb.flow import generate as FG
    from sewnb.learn.checkpoints import CheckpointInfo

    info = bundle.info
    cfg = json.loads(json.dumps(info.config))
    cfg["tokens"]["vae_sha256"] = "0" * 64
    root = tmp_path / "ckpt"
    checkpoints.save("flow_x", bundle.model, cfg, info.metrics, root=root)
    assert isinstance(checkpoints.read_info("flow_x", root), CheckpointInfo)
    with pytest.raises(CheckpointError, match="other"):
        FG.load_flow("flow_x", root=root)


def test_the_sample_command_writes_specs_that_validate_accepts(tmp_path):
    from sewnb.cli import main
    from sewnb.pattern import load_pattern
    from sewnb.pattern.folders import find_specs

    out = tmp_path / "samples"
    assert main(["sample", "--n", "2", "--seed", "1", "--steps", "8", "--out", str(out),
                 "--json", str(tmp_path / "s.json")]) == 0
    report = json.loads((out / "sample_report.json").read_text())
    specs = find_specs(out)
    assert len(report["garments"]) == 2 and len(specs) == sum(g["panels"] > 0 for g in report["garments"])
    for f, g in zip(specs, [g for g in report["garments"] if g["panels"] > 0]):
        p = load_pattern(f)  # GarmentCode JSON that sewnb's reader (which validates) loads
        assert p.n_panels == g["panels"] and len(p.stitches) == g["stitches"]
        used = [side for s in p.stitches for side in (s.a, s.b)]
        assert len(used) == len(set(used))  # no edge in two stitches
    rc = main(["validate", str(out)])
    assert rc == (0 if all(g["valid"] for g in report["garments"] if g["panels"]) else 1)


def test_the_trajectory_widget_redraws_and_publishes(bundle):
    from sewnb.widgets.flow import flow_widget

    w, ctl = flow_widget(bundle, steps=4, seed=2)
    seed_box, step, out = w.children
    n0 = ctl.n_updates
    step.value = 0
    assert ctl.state["step"] == 0 and ctl.state["t"] == 0.0 and ctl.n_updates == n0 + 1
    seed_box.value = 9
    assert ctl.state["seed"] == 9 and ctl.n_updates == n0 + 2
    assert ctl.output is out  # every redraw displays the figure in this Output widget

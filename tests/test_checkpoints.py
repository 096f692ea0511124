"""The checkpoint store: round trip, sha256 manifest, config and shape mismatches."""
import json

import pytest
import torch

from sewnb.core.errors import CheckpointError
from sewnb.learn import checkpoints


def build(cfg):
    return torch.nn.Sequential(torch.nn.Linear(cfg["d_in"], cfg["hidden"]), torch.nn.ReLU(),
                               torch.nn.Linear(cfg["hidden"], 1))


CFG = {"d_in": 3, "hidden": 8}


def test_round_trip_and_manifest(tmp_path):
    torch.manual_seed(0)
    m = build(CFG)
    d = checkpoints.save("net", m, CFG, {"val_loss": 0.5}, root=tmp_path)
    assert sorted(p.name for p in d.iterdir()) == ["MANIFEST.sha256", "config.json", "metrics.json", "model.pt"]
    m2, info = checkpoints.load("net", build, root=tmp_path)
    x = torch.randn(5, 3)
    assert torch.equal(m(x), m2(x))
    assert info.metrics == {"val_loss": 0.5} and info.config == CFG
    assert set(info.sha256) == {"model.pt", "config.json", "metrics.json"}
    state = torch.load(d / "model.pt", weights_only=True)   # plain state_dict
    assert set(state) == set(m.state_dict())


def test_tampered_file_is_detected(tmp_path):
    d = checkpoints.save("net", build(CFG), CFG, {"a": 1}, root=tmp_path)
    (d / "metrics.json").write_text(json.dumps({"a": 2}))
    with pytest.raises(CheckpointError, match="sha256 mismatch") as e:
        checkpoints.load("net", build, root=tmp_path)
    assert "metrics.json" in str(e.value)


def test_config_and_shape_mismatch(tmp_path):
    checkpoints.save("net", build(CFG), CFG, {}, root=tmp_path)
    with pytest.raises(CheckpointError, match="config mismatch: hidden: 8 vs 16"):
        checkpoints.load("net", build, root=tmp_path, expect_config={"hidden": 16})
    with pytest.raises(CheckpointError, match=r"checkpoint \(8, 3\) vs model \(4, 3\)"):
        checkpoints.load("net", lambda c: build({**c, "hidden": 4}), root=tmp_path)


def test_missing_checkpoint(tmp_path):
    with pytest.raises(CheckpointError, match="incomplete or missing"):
        checkpoints.load("nothing", build, root=tmp_path)


def test_load_or_train_trains_once(tmp_path):
    calls = []

    def train(model):
        calls.append(1)
        with torch.no_grad():
            model[0].weight.fill_(0.25)
        return {"steps": 3}

    m, info = checkpoints.load_or_train("net", build, train, CFG, root=tmp_path)
    assert info.trained and calls == [1]
    m2, info2 = checkpoints.load_or_train("net", build, train, CFG, root=tmp_path)
    assert not info2.trained and calls == [1]
    assert torch.all(m2[0].weight == 0.25) and info2.metrics == {"steps": 3}
    with pytest.raises(CheckpointError, match="config mismatch"):
        checkpoints.load_or_train("net", build, train, {**CFG, "hidden": 5}, root=tmp_path)


def _resign(d):
    """Rewrite the manifest after a deliberate change (a corrupt file that still matches it)."""
    lines = [f"{checkpoints._sha256(d / f)}  {f}" for f in checkpoints.FILES]
    (d / checkpoints.MANIFEST).write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize("damage, where", [
    (lambda d: (d / "model.pt").write_bytes(b"not a torch file"), "model.pt"),
    (lambda d: torch.save({"w": [1, 2]}, d / "model.pt"), "model.pt"),  # not tensors
    (lambda d: (d / "config.json").write_text(json.dumps({"d_in": "abc", "hidden": 8})), "config.json"),
    (lambda d: (d / "config.json").write_text("[1, 2]"), "config.json"),
])
def test_broken_checkpoints_raise_checkpoint_errors(tmp_path, damage, where):
    d = checkpoints.save("net", build(CFG), CFG, {}, root=tmp_path)
    damage(d)
    _resign(d)
    with pytest.raises(CheckpointError) as e:
        checkpoints.load("net", build, root=tmp_path)
    assert where in str(e.value)


def test_a_malformed_manifest_line_is_a_checkpoint_error(tmp_path):
    d = checkpoints.save("net", build(CFG), CFG, {}, root=tmp_path)
    (d / checkpoints.MANIFEST).write_text("garbage\n")
    with pytest.raises(CheckpointError, match="manifest line 1"):
        checkpoints.load("net", build, root=tmp_path)

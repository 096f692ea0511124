"""The shared trainer: determinism, DDP equivalence (torchrun, gloo), kill/resume and the EMA of the weights."""
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from sewnb.core.errors import CheckpointError, ConfigError
from sewnb.learn.trainer import TrainConfig, Trainer

WORKER = Path(__file__).parent / "helpers" / "train_worker.py"


def _env():
    env = dict(os.environ, SEWNB_THREADS="1", OMP_NUM_THREADS="1")
    env.pop("WORLD_SIZE", None)
    return env


def run_worker(tmp_path, name, *extra, nproc=1, check=True):
    out = tmp_path / f"{name}.json"
    run_dir = tmp_path / f"run_{name}"
    if nproc == 1:
        cmd = [sys.executable, str(WORKER), str(out), str(run_dir), *extra]
    else:
        cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", f"--nproc_per_node={nproc}",
               str(WORKER), str(out), str(run_dir), *extra]
    r = subprocess.run(cmd, env=_env(), capture_output=True, text=True, timeout=240)
    if nproc > 1 and r.returncode != 0 and "terminate called without an active exception" in r.stderr:
        # a rank can abort in a C++ thread (SIGABRT) while torchrun tears the gloo group down (rare, seen
        # in a fresh-clone CI run): one fresh re-run, which must pass
        shutil.rmtree(run_dir, ignore_errors=True)
        out.unlink(missing_ok=True)
        r = subprocess.run(cmd, env=_env(), capture_output=True, text=True, timeout=240)
    if check:
        assert r.returncode == 0, r.stderr[-3000:]
    return (json.loads(out.read_text()) if out.exists() else None), r, run_dir


def test_loss_decreases_and_is_deterministic(tmp_path):
    a, _, _ = run_worker(tmp_path, "a")
    b, _, _ = run_worker(tmp_path, "b")
    assert a["loss"] == b["loss"]                      # bitwise deterministic given the seed
    assert np.mean(a["loss"][-5:]) < 0.2 * np.mean(a["loss"][:5])
    assert [v["step"] for v in a["val"]] == [10, 20, 30, 40]


def test_ddp_two_processes_match_single_process(tmp_path):
    single, _, _ = run_worker(tmp_path, "single")
    ddp, _, _ = run_worker(tmp_path, "ddp", nproc=2)
    assert ddp["world"] == 2 and single["world"] == 1
    np.testing.assert_allclose(ddp["loss"], single["loss"], rtol=1e-4, atol=1e-6)
    for p, q in zip(ddp["params"], single["params"]):
        np.testing.assert_allclose(p, q, rtol=1e-4, atol=1e-5)


def test_killed_run_resumes_to_same_end(tmp_path):
    full, _, _ = run_worker(tmp_path, "full")
    killed, r, run_dir = run_worker(tmp_path, "killed", "--kill-at", "17", check=False)
    assert r.returncode != 0 and killed is None        # really killed (SIGKILL) mid-run
    state = torch.load(run_dir / "last.pt", weights_only=True)   # tensors and plain values only
    assert state["step"] == 15                           # last checkpoint before the kill
    resumed, _, _ = run_worker(tmp_path, "killed")       # same run_dir: resumes
    np.testing.assert_allclose(resumed["loss"], full["loss"], rtol=1e-6, atol=1e-8)
    for p, q in zip(resumed["params"], full["params"]):
        np.testing.assert_allclose(p, q, rtol=1e-6, atol=1e-7)


class _Tiny(torch.utils.data.Dataset):
    def __len__(self):
        return 8

    def __getitem__(self, i):
        return torch.tensor([float(i)])


def _loss(model, batch):
    return model(batch).pow(2).mean(), {}


def test_resume_with_other_config_is_an_error(tmp_path):
    model = torch.nn.Linear(1, 1)
    Trainer(model, _loss, _Tiny(), TrainConfig(steps=2, batch_size=4), run_dir=tmp_path, progress=False).fit()
    with pytest.raises(CheckpointError, match="another training config"):
        Trainer(model, _loss, _Tiny(), TrainConfig(steps=2, batch_size=4, lr=0.5), run_dir=tmp_path,
                progress=False).fit()


def test_bad_configs_raise():
    with pytest.raises(ConfigError):
        Trainer(torch.nn.Linear(1, 1), _loss, _Tiny(), TrainConfig(batch_size=16), progress=False)
    with pytest.raises(ConfigError):
        TrainConfig(lr_schedule="linear").lr_at(3)
    with pytest.raises(ConfigError, match="non-finite"):
        Trainer(torch.nn.Linear(1, 1), lambda m, b: (m(b).sum() * float("nan"), {}), _Tiny(),
                TrainConfig(steps=1, batch_size=4), progress=False).fit()


def test_lr_schedule_warmup_then_cosine():
    cfg = TrainConfig(steps=100, lr=1.0, warmup=10)
    assert cfg.lr_at(0) == pytest.approx(0.1) and cfg.lr_at(9) == pytest.approx(1.0)
    assert cfg.lr_at(10) == pytest.approx(1.0) and cfg.lr_at(55) == pytest.approx(0.5)
    assert cfg.lr_at(100) == pytest.approx(0.0, abs=1e-12)


# -- EMA -----------------------------------------------------------------------------------------
class _Net(torch.nn.Module):
    """A tiny model with a float buffer (averaged by the EMA) and an integer one (copied)."""

    def __init__(self):
        super().__init__()
        self.lin = torch.nn.Linear(1, 2)
        self.register_buffer("seen", torch.zeros(()))
        self.register_buffer("calls", torch.zeros((), dtype=torch.long))

    def forward(self, x):
        if self.training:
            self.seen += x.mean().detach()
            self.calls += 1
        return self.lin(x)


def _noisy_loss(model, batch):
    """A loss that draws from torch's RNG, so a resume must restore the RNG state to match."""
    out = model(batch)
    return (out - 0.1 * torch.randn_like(out)).pow(2).mean(), {}


def _net():
    torch.manual_seed(3)
    return _Net()


def _run(run_dir, ema_decay=0.0, steps=12, callbacks=(), **kw):
    model = _net()
    cfg = TrainConfig(steps=steps, batch_size=4, lr=0.05, lr_schedule="constant", log_every=1, ckpt_every=5,
                      ema_decay=ema_decay, seed=1, **kw)
    tr = Trainer(model, _noisy_loss, _Tiny(), cfg, run_dir=run_dir, callbacks=callbacks, progress=False)
    return tr, tr.fit()


def test_ema_off_leaves_training_as_it_was(tmp_path):
    off, h_off = _run(tmp_path / "off")
    on, h_on = _run(tmp_path / "on", ema_decay=0.9)
    assert h_off["loss"] == h_on["loss"]                 # the EMA only watches: the live run is the same
    for k, v in off.module.state_dict().items():
        assert torch.equal(v, on.module.state_dict()[k])
    assert off.ema is None
    sd = off.ema_state_dict()                            # EMA off: the model's own weights
    assert sd.keys() == off.module.state_dict().keys()
    assert all(torch.equal(sd[k], v) for k, v in off.module.state_dict().items())
    state = torch.load(tmp_path / "off" / "last.pt", weights_only=True)
    assert set(state) == {"step", "model", "opt", "cfg", "history", "rng"}
    assert "ema" in torch.load(tmp_path / "on" / "last.pt", weights_only=True)
    assert not torch.equal(on.ema_state_dict()["lin.weight"], on.module.lin.weight.detach())


def test_ema_equals_a_hand_computed_average(tmp_path):
    d = 0.8
    seen = []                                            # the live weights after every optimiser step
    record = lambda tr, step: seen.append({k: v.detach().clone() for k, v in tr.module.state_dict().items()})
    init = _net().state_dict()
    tr, _ = _run(tmp_path, ema_decay=d, steps=4, callbacks=[record])
    assert len(seen) == 4
    ema = tr.ema_state_dict()
    for k, v0 in init.items():
        if not v0.is_floating_point():
            assert torch.equal(ema[k], seen[-1][k])      # integer buffers are copied
            continue
        want = v0.double()
        for live in seen:
            want = d * want + (1 - d) * live[k].double()
        torch.testing.assert_close(ema[k].double(), want, rtol=1e-6, atol=1e-7)
        assert not torch.allclose(ema[k], seen[-1][k])   # an average, not the last weights
    assert int(ema["calls"]) == 4 and float(ema["seen"]) != 0.0


class _Killed(Exception):
    pass


def test_resume_with_ema_reproduces_the_uninterrupted_run(tmp_path):
    full, h_full = _run(tmp_path / "full", ema_decay=0.9)

    def kill(tr, step):
        if step == 8:
            raise _Killed
    with pytest.raises(_Killed):
        _run(tmp_path / "killed", ema_decay=0.9, callbacks=[kill])
    assert torch.load(tmp_path / "killed" / "last.pt", weights_only=True)["step"] == 5
    resumed, h_res = _run(tmp_path / "killed", ema_decay=0.9)
    assert h_res["loss"] == h_full["loss"]
    for k, v in full.ema_state_dict().items():
        assert torch.equal(resumed.ema_state_dict()[k], v), k    # bit-identical
    for k, v in full.module.state_dict().items():
        assert torch.equal(resumed.module.state_dict()[k], v), k


def test_validate_ema_reads_the_average_and_restores_the_live_weights(tmp_path):
    weight_sum = lambda m: {"w": m.lin.weight.detach().sum()}   # a tensor metric: stored as a float
    cfg = TrainConfig(steps=6, batch_size=4, lr=0.05, lr_schedule="constant", ema_decay=0.9, validate_ema=True)
    tr = Trainer(_net(), _noisy_loss, _Tiny(), cfg, val_fn=weight_sum, run_dir=tmp_path, progress=False)
    hist = tr.fit()
    assert isinstance(hist["val"][-1]["w"], float)
    assert hist["val"][-1]["w"] == pytest.approx(float(tr.ema_state_dict()["lin.weight"].sum()), abs=1e-6)
    assert hist["val"][-1]["w"] != pytest.approx(float(tr.module.lin.weight.detach().sum()), abs=1e-4)
    live = Trainer(_net(), _noisy_loss, _Tiny(), TrainConfig(steps=6, batch_size=4, lr=0.05, lr_schedule="constant",
                                                             ema_decay=0.9), val_fn=weight_sum, progress=False)
    assert live.fit()["val"][-1]["w"] == pytest.approx(float(live.module.lin.weight.detach().sum()), abs=1e-6)
    for k, v in live.module.state_dict().items():         # validating on the EMA did not disturb training
        assert torch.equal(tr.module.state_dict()[k], v), k
    with pytest.raises(ConfigError, match="validate_ema"):
        Trainer(_net(), _noisy_loss, _Tiny(), TrainConfig(batch_size=4, validate_ema=True), progress=False)
    with pytest.raises(ConfigError, match="ema_decay"):
        Trainer(_net(), _noisy_loss, _Tiny(), TrainConfig(batch_size=4, ema_decay=1.0), progress=False)


def test_resume_state_from_before_the_ema_keys_still_resumes(tmp_path):
    """A last.pt whose config lacks ``ema_decay``/``validate_ema`` reads them as their defaults."""
    _run(tmp_path, steps=5)
    state = torch.load(tmp_path / "last.pt", weights_only=True)
    for k in ("ema_decay", "validate_ema"):
        del state["cfg"][k]
    torch.save(state, tmp_path / "last.pt")
    tr, hist = _run(tmp_path, steps=5)
    assert tr.step == 5 and len(hist["loss"]) == 5
    with pytest.raises(CheckpointError, match="ema_decay"):
        _run(tmp_path, steps=5, ema_decay=0.5)

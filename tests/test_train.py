"""The shared trainer: determinism, DDP equivalence (torchrun, gloo) and kill/resume."""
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
        # a rank aborted in a C++ thread (SIGABRT) while torchrun tore the gloo group down: seen once in
        # a fresh-clone CI run (session 16), never in 4 local repeats; one fresh re-run, which must pass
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
    state = torch.load(run_dir / "last.pt", weights_only=False)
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

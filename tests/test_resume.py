"""Killed commands resume to the result of an uninterrupted run.

Each test starts a command in a subprocess, waits until its first resume file (a trainer state, a
drape row) appears or until it is well under way, kills it with SIGKILL, runs the same command
again and compares the result with an uninterrupted run's: the same final weights (sha256) and
metrics, the same rows, the same cache. No temporary file is left behind. ``generate``'s own
test is in ``tests/test_reliability.py``.
"""
import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
CHECKPOINTS = REPO / "data_samples" / "checkpoints"


def _env(root: Path, **extra) -> dict:
    """An environment whose checkpoints and caches live under ``root`` (the shipped checkpoints a
    command reads are linked in)."""
    ck = root / "data" / "checkpoints"
    ck.mkdir(parents=True, exist_ok=True)
    for name in ("flow_tutorial", "vae_tutorial", "stitch_tutorial"):
        if (CHECKPOINTS / name).is_dir() and not (ck / name).exists():
            (ck / name).symlink_to(CHECKPOINTS / name)
    return {**os.environ, "SEWNB_DATA": str(root / "data"), "SEWNB_CACHE": str(root / "cache"),
            "SEWNB_THREADS": "1", "PYTHONUNBUFFERED": "1", **extra}


def _command(args):
    return [sys.executable, "-m", "sewnb", *args]


def _run(args, env, timeout=240) -> subprocess.CompletedProcess:
    r = subprocess.run(_command(args), env=env, cwd=REPO, capture_output=True, text=True, timeout=timeout)
    assert "Traceback" not in r.stderr, r.stderr[-3000:]
    return r


def _kill_when(args, env, ready, timeout=240) -> None:
    """Start the command, SIGKILL it as soon as ``ready()`` is true; fails if it ends first."""
    p = subprocess.Popen(_command(args), env=env, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.time()
    try:
        while not ready():
            assert p.poll() is None, "the command ended before it could be killed"
            assert time.time() - t0 < timeout, "the command did not reach the point to kill it at"
            time.sleep(0.05)
        p.send_signal(signal.SIGKILL)
        p.wait(30)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait(30)


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _no_tmp(*roots):
    left = [str(f) for r in roots for f in Path(r).rglob("*.tmp")]
    assert not left, f"temporary files left: {left}"


@pytest.fixture(scope="module")
def garments(tmp_path_factory):
    """170 generated garments (a train split of 136, more than one count-model batch)."""
    from sewnb.commands.generate import generate

    out = tmp_path_factory.mktemp("garments")
    generate(out, 170, seed=3, workers=1, progress=False)
    return out


def _kill_and_resume_train(tmp_path, model: str, args: list[str], steps: int, every: int):
    """Run ``train <model>`` whole, and killed after its first resume state then run again; the
    two checkpoints must hold the same weights and validation numbers."""
    args = ["train", model, *args, "--steps", str(steps), "--out", "run"]
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    env_whole, env_killed = (_env(r, SEWNB_CKPT_EVERY=str(every)) for r in (whole, killed))
    r = _run(args, env_whole)
    assert r.returncode == 0, r.stderr[-2000:]
    state = killed / "cache" / "runs" / "run" / "last.pt"
    _kill_when(args, env_killed, state.is_file)
    assert not (killed / "data" / "checkpoints" / "run" / "model.pt").exists()  # killed before the end
    r = _run(args, env_killed)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "resuming at step" in r.stderr and f"of {steps}" in r.stderr
    a, b = (root / "data" / "checkpoints" / "run" for root in (whole, killed))
    ma, mb = (json.loads((d / "metrics.json").read_text()) for d in (a, b))
    assert ma["val"] == mb["val"] and ma["final_loss"] == mb["final_loss"]
    assert _sha(a / "model.pt") == _sha(b / "model.pt")
    _no_tmp(killed)


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_a_killed_train_stitch_resumes_to_the_weights_of_an_uninterrupted_run(tmp_path, garments):
    """``train stitch`` with its state written every 10 of 30 steps: killed after the first state,
    run again, it says it resumes and ends with the uninterrupted run's weights and metrics."""
    _kill_and_resume_train(tmp_path, "stitch", ["--data", str(garments), "--limit", "40"], 30, 10)


@pytest.mark.skipif(not (CHECKPOINTS / "flow_tutorial").is_dir(), reason="needs the shipped flow_tutorial")
@pytest.mark.slow
@pytest.mark.timeout(300)
def test_a_killed_train_count_resumes_to_the_weights_of_an_uninterrupted_run(tmp_path, garments):
    """``train count``, state every 20 of 60 steps, as for the stitch model."""
    _kill_and_resume_train(tmp_path, "count", ["--data", str(garments)], 60, 20)


@pytest.mark.timeout(300)
def test_a_killed_drape_resumes_from_its_rows(tmp_path, garments):
    """``drape --rows``: killed after its first row, run again, it drapes only the rest, and its
    rows equal an uninterrupted run's (timings aside)."""
    import shutil

    data = tmp_path / "in"
    for d in sorted(p for p in garments.iterdir() if p.is_dir())[:4]:
        shutil.copytree(d, data / d.name)
    opts = ["--data", str(data), "--resolution", "6", "--max-frames", "3", "--quiet", "--workers", "1"]
    env = _env(tmp_path / "root")
    _run(["drape", *opts, "--rows", str(tmp_path / "rows_whole"), "--json", str(tmp_path / "whole.json")], env)
    rows = tmp_path / "rows_killed"
    _kill_when(["drape", *opts, "--rows", str(rows)], env, lambda: any(rows.glob("*/*_drape.json")))
    n_before = len(list(rows.glob("*/*_drape.json")))
    assert 1 <= n_before < 4
    r = _run(["drape", *opts, "--rows", str(rows), "--json", str(tmp_path / "killed.json")], env)
    assert r.returncode == 0 and f"resuming: {n_before} of 4 samples" in r.stdout, r.stdout[-2000:]

    def untimed(row_dir):
        out = {}
        for f in sorted(Path(row_dir).glob("*/*_drape.json")):
            row = json.loads(f.read_text())["row"]
            out[row["name"]] = {k: v for k, v in row.items() if "second" not in k and "wall" not in k}
        return out

    assert untimed(rows) == untimed(tmp_path / "rows_whole")
    _no_tmp(rows)


@pytest.mark.timeout(300)
def test_a_killed_fields_run_resumes_to_the_cache_of_an_uninterrupted_run(tmp_path):
    """``fields --chunk 3``: killed once its first partial files are written, run again, it says it
    resumes part-way, writes the uninterrupted run's arrays, and leaves neither partial files nor
    temporary files (also not the one a run killed while writing the cache left)."""
    import numpy as np

    from sewnb.implicit.fields import load_cache, parts_dir

    data = REPO / "data_samples" / "patterns"
    n_specs = len(list(data.glob("*/*_specification.json")))
    env = _env(tmp_path / "root")
    opts = ["fields", "--data", str(data), "--n-query", "1024", "--n-boundary", "64", "--chunk", "3"]
    r = _run([*opts, "--out", str(tmp_path / "whole.npz")], env)
    assert r.returncode == 0 and not parts_dir(tmp_path / "whole.npz").exists(), r.stderr[-2000:]
    out = tmp_path / "killed" / "fields.npz"
    out.parent.mkdir()
    parts = parts_dir(out)
    _kill_when([*opts, "--out", str(out)], env, lambda: len(list(parts.glob("part_*.npz"))) >= 2)
    assert not out.exists()
    kept = len(list(parts.glob("part_*.npz")))
    assert 2 <= kept < n_specs / 3
    stale = out.parent / f".{out.name}.abc123.tmp"  # what a kill during the final write leaves
    stale.write_bytes(b"half")
    os.utime(stale, (1, 1))
    r = _run([*opts, "--out", str(out)], env)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "fields: resuming at pattern" in r.stderr and f"of {n_specs}" in r.stderr, r.stderr[-2000:]
    done = int(r.stderr.split("resuming at pattern ")[1].split()[0])
    assert 3 * 2 <= done < n_specs
    a, b = load_cache(tmp_path / "whole.npz"), load_cache(out)
    assert sorted(a) == sorted(b) and all(np.array_equal(a[k], b[k]) for k in a)
    assert not parts.exists()
    _no_tmp(out.parent)

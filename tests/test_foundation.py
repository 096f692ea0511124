"""setup(), run modes, paths, atomic writes, report tables and the CLI."""
import json
import subprocess
import sys

import numpy as np
import pytest
import torch

import sewnb
from sewnb.core import config
from sewnb.core.errors import ConfigError, PatternError
from sewnb.core.fileio import atomic_open, atomic_write_json
from sewnb.core.report import emit, flatten, format_table


def test_setup_seeds_everything_and_reports(monkeypatch, capsys):
    monkeypatch.setenv("SEWNB_THREADS", "1")
    env = sewnb.setup(seed=3)
    a = (np.random.rand(), torch.rand(1).item())
    sewnb.setup(seed=3, verbose=False)
    assert (np.random.rand(), torch.rand(1).item()) == a
    assert env.threads == 1 and torch.get_num_threads() == 1
    out = capsys.readouterr().out
    assert "seed=3" in out and "torch" in out and f"mode={env.mode}" in out


@pytest.mark.parametrize("ci,mode,expected",
                         [("1", "", "quick"), ("", "", "full"), ("1", "full", "full"), ("", "quick", "quick")])
def test_run_mode(monkeypatch, ci, mode, expected):
    monkeypatch.setenv("CI", ci)
    monkeypatch.setenv("SEWNB_MODE", mode)
    assert config.run_mode() == expected
    assert config.by_mode(quick=1, full=2) == (1 if expected == "quick" else 2)


def test_bad_mode_is_an_error(monkeypatch):
    monkeypatch.setenv("SEWNB_MODE", "fast")
    with pytest.raises(ConfigError, match="SEWNB_MODE"):
        config.run_mode()


def test_error_names_file_panel_edge():
    e = PatternError("unknown curvature type 'spline'", file="a.json", panel="left_ftorso", edge=3)
    assert str(e) == "file a.json, panel 'left_ftorso', edge 3: unknown curvature type 'spline'"
    assert isinstance(e, sewnb.SewnbError)


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "x.json"
    atomic_write_json(target, {"a": 1})
    with pytest.raises(RuntimeError):
        with atomic_open(target) as f:
            f.write("partial")
            raise RuntimeError("boom")
    assert json.loads(target.read_text()) == {"a": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["x.json"]


def test_atomic_writes_get_the_umask_mode(tmp_path):
    import os
    import stat

    old = os.umask(0o022)
    try:
        atomic_write_json(tmp_path / "a.json", {})
        os.umask(0o077)
        atomic_write_json(tmp_path / "b.json", {})
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "a.json").stat().st_mode) == 0o644
    assert stat.S_IMODE((tmp_path / "b.json").stat().st_mode) == 0o600


def test_table_and_flat_json(tmp_path, capsys):
    rows = [{"family": "torso", "iou": 0.95123, "n": 12}, {"family": "cuff", "iou": 0.8, "n": 3}]
    text = format_table(rows, title="T")
    lines = text.splitlines()
    assert lines[0] == "T" and lines[1].split() == ["family", "iou", "n"] and "0.951" in lines[3]
    assert flatten(rows, key="family") == {"torso/iou": 0.95123, "torso/n": 12, "cuff/iou": 0.8, "cuff/n": 3}
    emit(rows, json_path=tmp_path / "r.json", key="family", extra={"overall/iou": 0.9})
    assert json.loads((tmp_path / "r.json").read_text())["overall/iou"] == 0.9


def test_cli_help_for_every_command(capsys):
    from sewnb.cli import build_parser, main

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert "info" in sub.choices and "tutorial" in sub.choices
    for name in sub.choices:
        with pytest.raises(SystemExit) as e:
            main([name, "--help"])
        assert e.value.code == 0
        assert capsys.readouterr().out.startswith(f"usage: python -m sewnb {name}"), name
    # and once for real through the interpreter
    r = subprocess.run([sys.executable, "-m", "sewnb", "--help"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "info" in r.stdout

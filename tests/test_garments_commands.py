"""``python -m sewnb generate`` (determinism across worker counts, resume, split file) and
``python -m sewnb stats`` (numbers, JSON, comparison with real GCD)."""
import json

import pytest

from sewnb.cli import main
from sewnb.commands.generate import generate
from sewnb.core import config
from sewnb.garments.stats import garment_type
from sewnb.learn.data import GCDDataset


def _files(root):
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def test_generate_deterministic_resumable(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    ca = generate(a, 12, seed=3, workers=1, progress=False)
    generate(b, 12, seed=3, workers=2, progress=False)
    assert ca["written"] == 12 and ca["invalid"] == 0
    assert _files(a) == _files(b)  # the same bytes whatever the worker count
    again = generate(a, 14, seed=3, workers=1, progress=False)
    assert again["skipped"] == 12 and again["written"] == 2
    ds = GCDDataset(a)
    assert len(ds) == 14 and sum(len(GCDDataset(a, s)) for s in ("train", "validation", "test")) == 14
    sid = ds.ids[0]
    assert ds.design(sid)["meta"]["family"] in ("dress", "top", "skirt", "pants", "jumpsuit")
    assert ds.body(sid)["height"] == pytest.approx(171.99)
    from sewnb.commands.generate import read_runs

    assert [r["command"] for r in read_runs(a)] == ["python -m sewnb generate --n 12 --seed 3 --out <this folder>",
                                                     "python -m sewnb generate --n 14 --seed 3 --out <this folder>"]


def test_stats_command_json(tmp_path, capsys):
    generate(tmp_path / "g", 20, seed=0, workers=1, progress=False)
    ref = config.shared_data_dir()
    args = ["stats", str(tmp_path / "g"), "--workers", "1", "--json", str(tmp_path / "s.json")]
    if ref is not None:
        args.insert(2, str(ref / "gcd_samples"))
        args += ["--limit", "60"]
    assert main(args) == 0
    out = json.loads((tmp_path / "s.json").read_text())
    assert out["patterns/A:g"] == 20
    assert 1 <= out["edges/panel median/A:g"] <= 10
    assert sum(out[f"edges {k} %/A:g"] for k in ("line", "quadratic", "cubic", "circle")) == pytest.approx(100)
    if ref is not None:
        assert "rel_gap" in capsys.readouterr().out and "max_calibrated_gap" in out


def test_garment_type_from_names():
    assert garment_type(["left_ftorso", "skirt_front"]) == "dress"
    assert garment_type(["left_ftorso", "pant_f_l"]) == "jumpsuit"
    assert garment_type(["left_ftorso", "left_sleeve_f", "sl_left_cuff_skirt_f"]) == "top"
    assert garment_type(["skirt_panel_0", "wb_front"]) == "skirt"
    assert garment_type(["pant_f_l", "pant_l_cuff_skirt_f"]) == "pants"

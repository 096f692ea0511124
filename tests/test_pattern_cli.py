"""``python -m sewnb validate``: summary table, --json, exit codes, folder search."""
import json
import shutil

import pytest

from sewnb.cli import main
from sewnb.core.config import shared_data_dir
from sewnb.pattern import pattern_to_dict, save_pattern
from sewnb.pattern.examples import example_pattern


def test_validate_folder_with_valid_and_broken_specs(tmp_path, capsys):
    save_pattern(example_pattern(), tmp_path / "a" / "rand_A" / "rand_A_specification.json")
    d = pattern_to_dict(example_pattern())
    d["pattern"]["panels"]["front"]["edges"][1]["curvature"] = {"type": "nurbs", "params": []}
    d["pattern"]["stitches"][0][1]["edge"] = 11
    (tmp_path / "a" / "b").mkdir(parents=True)
    (tmp_path / "a" / "b" / "garment.json").write_text(json.dumps(d))           # a spec without the suffix
    (tmp_path / "a" / "b" / "split.json").write_text(json.dumps({"train": []}))  # not a spec: skipped
    (tmp_path / "a" / "c_specification.json").write_text("{nope")
    out = tmp_path / "report.json"
    rc = main(["validate", str(tmp_path / "a"), "--json", str(out)])
    text = capsys.readouterr().out
    assert rc == 1
    assert "unknown_curvature: file" in text and "garment.json, panel 'front', edge 1" in text
    assert "malformed_json" in text
    r = json.loads(out.read_text())
    assert r["files_read/count"] == 3 and r["valid/count"] == 1 and r["invalid/count"] == 2
    assert r["problem:unknown_curvature/count"] == 1 and r["problem:malformed_json/count"] == 1
    assert r["problem:missing_stitch_edge/count"] == 1


def test_validate_valid_file_exits_0_and_missing_path_is_an_error(tmp_path, capsys):
    f = save_pattern(example_pattern(), tmp_path / "x_specification.json")
    assert main(["validate", str(f)]) == 0
    assert "valid" in capsys.readouterr().out
    assert main(["validate", str(tmp_path / "missing.json")]) == 2
    assert "missing.json" in capsys.readouterr().err


@pytest.mark.realdata
@pytest.mark.skipif(shared_data_dir() is None, reason="real GarmentCode data (../shared/data) is absent")
def test_validate_real_gcd_layout(tmp_path, capsys):
    src = sorted((shared_data_dir() / "gcd_samples").iterdir())[:15]
    for folder in src:  # the real layout: rand_X/rand_X_specification.json (+ siblings)
        shutil.copytree(folder, tmp_path / "data" / folder.name)
    out = tmp_path / "r.json"
    assert main(["validate", str(tmp_path / "data"), "--json", str(out)]) == 0
    r = json.loads(out.read_text())
    assert r["files_read/count"] == 15 and r["valid/count"] == 15 and r["invalid/count"] == 0

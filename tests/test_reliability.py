"""Commands meet broken input: each bad spec is named and skipped, the others go on, the exit code
says some failed, and a command given nothing to read says so (no traceback, nothing written
that fails validation)."""
import json

from sewnb.pattern import pattern_to_dict, save_pattern, validate_file
from sewnb.pattern.examples import example_pattern


def _folder(root):
    """Four garments: one sound, and a stitch to a missing edge, to a missing panel, a flat panel."""
    good = example_pattern()
    save_pattern(good, root / "good" / "good_specification.json")
    broken = {"bad_edge": ("edge", 99), "bad_panel": ("panel", "ghost")}
    for name, (key, value) in broken.items():
        d = pattern_to_dict(good)
        d["pattern"]["stitches"][0][0][key] = value
        (root / name).mkdir(parents=True)
        (root / name / f"{name}_specification.json").write_text(json.dumps(d))
    d = pattern_to_dict(good)
    d["pattern"]["panels"]["strap"]["vertices"] = [[0, 0], [4, 0], [8, 0], [2, 0]]
    (root / "flat").mkdir()
    (root / "flat" / "flat_specification.json").write_text(json.dumps(d))


def test_reconstruct_skips_and_names_bad_specs(tmp_path, capsys):
    import sewnb
    from sewnb.cli import main

    sewnb.setup(0, verbose=False)
    data, out = tmp_path / "in", tmp_path / "out"
    _folder(data)
    assert main(["reconstruct", "--data", str(data), "--out", str(out), "--resolution", "48"]) == 1
    rep = json.loads((out / "reconstruct_report.json").read_text())
    assert {b["file"].split("/")[-2] for b in rep["bad_files"]} == {"bad_edge", "bad_panel", "flat"}
    assert rep["n_garments"] == 1
    written = list(out.glob("*/*_specification.json"))
    assert [p.parent.name for p in written] == ["good"]
    assert all(validate_file(p) == [] for p in written)
    assert "3 invalid spec(s) skipped" in capsys.readouterr().out


def test_commands_given_nothing_to_read_fail(tmp_path, capsys):
    from sewnb.cli import main

    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["validate", str(empty)]) == 2
    assert "no GarmentCode spec files" in capsys.readouterr().err
    assert main(["reconstruct", "--data", str(empty), "--out", str(tmp_path / "o")]) == 2
    assert "no GarmentCode spec files" in capsys.readouterr().err


def test_drape_says_why_a_spec_was_not_built(tmp_path, capsys):
    from sewnb.cli import main

    data = tmp_path / "in"
    _folder(data)
    for name in ("good", "flat", "bad_panel"):
        import shutil

        shutil.rmtree(data / name)
    assert main(["drape", "--data", str(data), "--quiet", "--resolution", "4", "--max-frames", "5"]) == 0
    out = capsys.readouterr().out
    assert "not built: bad_edge" in out and "99" in out


def test_render_refuses_a_garbage_mesh(tmp_path, capsys):
    from sewnb.cli import main

    for name, text in (("junk.ply", "ply\nformat nonsense\n"), ("empty.obj", "# nothing\n")):
        f = tmp_path / name
        f.write_text(text)
        assert main(["render", str(f), "--out", str(tmp_path / "x.png"), "--size", "16"]) == 2
        assert str(f) in capsys.readouterr().err


def test_a_killed_generate_keeps_its_split_and_resumes_to_the_same_folder(tmp_path, monkeypatch):
    import os

    import pytest

    from sewnb.commands import generate as G

    real = G.make_one

    def dies_at_the_third(job):
        if job[2] == 2:
            raise KeyboardInterrupt
        return real(job)

    monkeypatch.setattr(G, "make_one", dies_at_the_third)
    out = tmp_path / "killed"
    with pytest.raises(KeyboardInterrupt):
        G.generate(out, 5, seed=5, workers=1, progress=False)
    split_killed = json.loads((out / G.SPLIT_FILE).read_text())
    stale = out / "sewnb_5_000002" / ".sewnb_5_000002_specification.json.x.tmp"
    stale.parent.mkdir(exist_ok=True)
    stale.write_text("half")
    os.utime(stale, (1, 1))
    monkeypatch.setattr(G, "make_one", real)
    G.generate(out, 5, seed=5, workers=1, progress=False)
    G.generate(tmp_path / "whole", 5, seed=5, workers=1, progress=False)
    whole = json.loads((tmp_path / "whole" / G.SPLIT_FILE).read_text())
    assert split_killed == whole == json.loads((out / G.SPLIT_FILE).read_text())
    assert not list(out.rglob("*.tmp"))
    for f in (tmp_path / "whole").rglob("*_specification.json"):
        assert (out / f.relative_to(tmp_path / "whole")).read_text() == f.read_text()


def test_drape_refuses_a_huge_edge_at_once(tmp_path, capsys):
    import time

    from sewnb.cli import main

    d = pattern_to_dict(example_pattern())
    strap = d["pattern"]["panels"]["strap"]
    strap["vertices"][1] = [8e6, 0.0]
    strap["edges"][0]["curvature"] = {"type": "quadratic", "params": [[0.5, 0.3]]}
    (tmp_path / "in" / "huge").mkdir(parents=True)
    (tmp_path / "in" / "huge" / "huge_specification.json").write_text(json.dumps(d))
    t0 = time.time()
    assert main(["drape", "--data", str(tmp_path / "in"), "--quiet", "--max-frames", "5"]) == 0
    assert time.time() - t0 < 60
    out = capsys.readouterr().out
    assert "not built: huge" in out and "implausibly large" in out


def test_stats_leaves_out_and_names_invalid_specs(tmp_path, capsys):
    from sewnb.cli import main

    data = tmp_path / "in"
    _folder(data)
    assert main(["stats", str(data), "--workers", "1"]) == 1
    out = capsys.readouterr().out
    assert out.count("invalid, left out:") == 3 and "names edge 99" in out and "zero area" in out


def test_datasets_read_through_the_checked_path_with_the_same_numbers(tmp_path):
    import pytest

    from sewnb.core.errors import PatternError
    from sewnb.learn.data import GCDDataset
    from sewnb.pattern import load_pattern

    samples = GCDDataset("data_samples/patterns")
    for sid in samples.ids:  # sound data: the checked load is the plain load
        assert pattern_to_dict(samples.load(sid)) == pattern_to_dict(load_pattern(samples.path(sid)))
    _folder(tmp_path)
    ds = GCDDataset(tmp_path)
    with pytest.raises(PatternError, match="99") as e:
        ds.load("bad_edge")
    assert "bad_edge_specification.json" in str(e.value) and e.value.panel
    good, bad = ds.load_valid()
    assert [p.name for p in good] == ["good"] and set(bad) == {"bad_edge", "bad_panel", "flat"}
    assert GCDDataset(tmp_path, check=False).load("bad_edge").stitches  # unchecked: loads as it is


def test_fields_names_and_leaves_out_bad_specs(tmp_path, capsys):
    import numpy as np

    from sewnb.cli import main
    from sewnb.implicit.fields import load_cache

    data = tmp_path / "in"
    _folder(data)
    opts = ["--n-query", "64", "--n-boundary", "32"]
    assert main(["fields", "--data", str(data), "--out", str(tmp_path / "all.npz"), *opts]) == 1
    out = capsys.readouterr().out
    assert out.count("invalid, left out:") == 3 and "3 invalid spec(s) left out" in out
    good = tmp_path / "good_only"
    (good / "good").mkdir(parents=True)
    (good / "good" / "good_specification.json").write_text((data / "good" / "good_specification.json").read_text())
    assert main(["fields", "--data", str(good), "--out", str(tmp_path / "good.npz"), *opts]) == 0
    a, b = load_cache(tmp_path / "all.npz"), load_cache(tmp_path / "good.npz")
    for k in ("query", "sdf", "udf", "boundary", "panel"):
        assert np.array_equal(a[k], b[k])


def test_train_vae_refuses_a_broken_training_spec(tmp_path, capsys, monkeypatch):
    from sewnb.cli import main

    monkeypatch.setenv("SEWNB_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("SEWNB_DATA", str(tmp_path / "sd"))
    data = tmp_path / "in"
    _folder(data)
    (data / "sewnb_split.json").write_text(json.dumps(
        {"train": ["good", "bad_edge"], "validation": ["flat"], "test": ["bad_panel"]}))
    assert main(["train", "vae", "--data", str(data), "--steps", "2", "--out", "x"]) == 2
    err = capsys.readouterr().err
    assert "bad_edge_specification.json" in err and "99" in err
    assert not (tmp_path / "sd").exists()


def test_encode_names_and_leaves_out_bad_specs(tmp_path, capsys):
    import numpy as np

    from sewnb.cli import main
    from sewnb.flow.data import load_token_cache

    data = tmp_path / "in"
    _folder(data)
    assert main(["encode", "--data", str(data), "--out", str(tmp_path / "tok")]) == 1
    assert capsys.readouterr().out.count("invalid, left out:") == 3
    cache = load_token_cache(tmp_path / "tok")
    assert cache.ids == ["good"] and set(cache.skipped) == {"bad_edge", "bad_panel", "flat"}
    import shutil

    for name in ("bad_edge", "bad_panel", "flat"):
        shutil.rmtree(data / name)
    assert main(["encode", "--data", str(data), "--out", str(tmp_path / "tok_good")]) == 0
    assert np.array_equal(load_token_cache(tmp_path / "tok_good").tokens[0], cache.tokens[0])


def test_render_refuses_a_broken_spec(tmp_path, capsys):
    from sewnb.cli import main

    _folder(tmp_path)
    f = tmp_path / "bad_edge" / "bad_edge_specification.json"
    assert main(["render", str(f), "--out", str(tmp_path / "x.png"), "--size", "16"]) == 2
    assert "99" in capsys.readouterr().err and not list(tmp_path.glob("x*.png"))


def test_a_nan_outside_the_numbers_is_a_named_problem(tmp_path):
    import pytest

    from sewnb.core.errors import PatternError
    from sewnb.pattern.gcio import load_valid_pattern

    d = pattern_to_dict(example_pattern())
    d["pattern"]["panels"]["strap"]["label"] = float("nan")  # json writes NaN; the writer could not
    f = tmp_path / "nan_specification.json"
    f.write_text(json.dumps(d))
    (problem,) = validate_file(f)
    assert problem.kind == "bad_number" and problem.panel == "strap" and "label" in problem.message
    with pytest.raises(PatternError, match="label"):
        load_valid_pattern(f)

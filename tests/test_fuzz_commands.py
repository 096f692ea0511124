"""Fuzzing whole commands: mutated specs, garbage meshes and bad arguments through ``sewnb.cli.main``.

The specs come from the mutators of ``tests/test_fuzz.py`` (seeded, from the example, the generator
and the shipped samples), written to a temporary folder and given to ``validate``, ``stats``,
``fields``, ``encode`` and ``reconstruct``; garbage and sound meshes go to ``render``, broken and
sound specs to ``drape``, bad arguments to ``sample`` and ``complete``. Allowed: exit code 0, 1 or 2
and no traceback on stderr; every spec a command writes passes ``validate``. Each test has a
time bound (pytest-timeout). ``SEWNB_FUZZ_COMMAND_CASES`` sets the size of the folder given to
``validate`` and ``stats`` (80 by default).
"""
import contextlib
import io
import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from test_fuzz import _seeds, mutate

from sewnb.pattern import pattern_to_dict, save_pattern, validate_file
from sewnb.pattern.examples import example_pattern

SAMPLES = sorted(Path("data_samples/patterns").glob("*/*_specification.json"))
CASES = int(os.environ.get("SEWNB_FUZZ_COMMAND_CASES", "80"))  # specs per folder given to validate and stats
HAS_FLOW = Path("data_samples/checkpoints/flow_tutorial/model.pt").is_file()


def run_cli(args: list[str]) -> tuple[int, str, str]:
    """``(exit code, stdout, stderr)`` of one command; an exception escaping ``main`` (a traceback a
    user would see) fails the test, and so does a traceback printed on stderr."""
    from sewnb.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(args)
        except SystemExit as e:  # argparse refusing an argument
            rc = e.code if isinstance(e.code, int) else 2
    assert rc in (0, 1, 2), f"{args}: exit code {rc}\n{err.getvalue()[-2000:]}"
    assert "Traceback" not in err.getvalue(), f"{args}:\n{err.getvalue()[-4000:]}"
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def seeds():
    return _seeds() + [json.loads(p.read_text()) for p in SAMPLES[:3]]


def mutated_folder(root: Path, seeds, n: int, seed: int) -> list[Path]:
    """``n`` mutated specs in GCD layout (``root/case_k/case_k_specification.json``)."""
    rng = np.random.default_rng(seed)
    files = []
    for k in range(n):
        f = root / f"case_{k:03d}" / f"case_{k:03d}_specification.json"
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(mutate(seeds[k % len(seeds)], rng))
        files.append(f)
    return files


def assert_written_specs_valid(folder: Path):
    """Every spec written under ``folder`` passes ``validate``: no stitch to a missing edge or panel,
    no broken number, no decoded panel whose boundary crosses itself."""
    written = list(folder.rglob("*_specification.json"))
    bad = {str(f): pr for f in written if (pr := validate_file(f))}
    assert not bad, f"invalid output specs: {bad}"
    return written


@pytest.mark.timeout(120)
def test_validate_stats_and_reconstruct_on_mutated_folders(tmp_path, seeds):
    files = mutated_folder(tmp_path / "in", seeds, CASES, 20261225)
    invalid = sum(bool(validate_file(f)) for f in files)
    assert 0 < invalid < len(files)  # the folder holds both sound and broken specs
    rc, out, _ = run_cli(["validate", str(tmp_path / "in")])
    assert rc == 1
    rc, out, _ = run_cli(["stats", str(tmp_path / "in"), "--workers", "1"])
    assert rc == 1 and out.count("invalid, left out:") == invalid
    for f in files[:3]:  # one spec at a time too
        run_cli(["validate", str(f)])
    rc, out, _ = run_cli(["fields", "--data", str(tmp_path / "in"), "--out", str(tmp_path / "fields.npz"),
                          "--n-query", "32", "--n-boundary", "16"])
    assert rc == 1 and out.count("invalid, left out:") == invalid
    rc, out, _ = run_cli(["encode", "--data", str(tmp_path / "in"), "--out", str(tmp_path / "tokens")])
    assert rc == 1 and out.count("invalid, left out:") == invalid
    # reconstruct decodes with the shipped VAE: a few garments, among them broken ones
    few = tmp_path / "few"
    picked = [f for f in files if not validate_file(f)][:10] + [f for f in files if validate_file(f)][:4]
    for f in picked:
        shutil.copytree(f.parent, few / f.parent.name)
    rc, out, _ = run_cli(["reconstruct", "--data", str(few), "--out", str(tmp_path / "rec"),
                          "--resolution", "32", "--limit", "14"])
    assert rc == 1 and "4 invalid spec(s) skipped" in out
    assert 0 < len(assert_written_specs_valid(tmp_path / "rec")) <= 10


@pytest.mark.timeout(120)
def test_reconstruct_straightens_crossing_curves_and_never_writes_a_garment_it_cannot_make_valid(
        tmp_path, monkeypatch):
    """Two copies of the example decoded with the shipped VAE, the fit of their strap replaced: in the
    first a cubic swings across the opposite side (untangling makes it straight: written, valid),
    in the second the corners themselves cross (a bow-tie of lines: not written, named with its
    input file, panel and edge, exit code 1)."""
    from sewnb.implicit import meshing
    from sewnb.pattern import Edge, Panel

    fit, calls = meshing.mesh_to_panel, []

    def refit(mesh, frame, name, **kw):
        panel = fit(mesh, frame, name, **kw)
        place = dict(translation=panel.translation, rotation=panel.rotation, label=panel.label)
        square = np.array([[0, 0], [40, 0], [40, 50], [0, 50.0]])
        if name != "strap":
            return Panel(name, square, [Edge(i, (i + 1) % 4) for i in range(4)], **place)
        calls.append(name)
        if len(calls) == 1:  # edge 1 bulges 48 cm to the left, across edge 3
            verts = np.array([[0, 0], [4, 0], [4, 30], [0, 30.0]])
            edges = [Edge(0, 1), Edge(1, 2, "cubic", ((0.3, 1.6), (0.7, 1.6))), Edge(2, 3), Edge(3, 0)]
        else:  # edges 0 and 2 cross: no curve to straighten
            verts = np.array([[0, 0], [4, 30], [4, 0], [0, 30.0]])
            edges = [Edge(i, (i + 1) % 4) for i in range(4)]
        return Panel(name, verts, edges, **place)

    monkeypatch.setattr(meshing, "mesh_to_panel", refit)
    data = tmp_path / "in"
    for name in ("a_curly", "b_crossed"):
        p = example_pattern()
        p.name = name
        save_pattern(p, data / name / f"{name}_specification.json")
    rc, out, _ = run_cli(["reconstruct", "--data", str(data), "--out", str(tmp_path / "rec"), "--resolution", "32"])
    crossed = data / "b_crossed" / "b_crossed_specification.json"
    assert rc == 1 and len(calls) == 2
    assert f"not written: file {crossed}, panel 'strap', edge 0: decoded garment not written: panel boundary " \
           f"crosses itself at edge 0" in out, out
    assert "reconstructed 1 garments" in out and "1 garment(s) not written" in out and "1 curves straightened" in out
    (written,) = assert_written_specs_valid(tmp_path / "rec")
    assert written.parent.name == "a_curly" and not (tmp_path / "rec" / "b_crossed").exists()
    rep = json.loads((tmp_path / "rec" / "reconstruct_report.json").read_text())
    assert rep["n_garments"] == 1 and rep["n_straightened"] == 1
    assert [(r["file"], r["panel"], r["edge"], r["kind"]) for r in rep["not_written"]] == [
        (str(crossed), "strap", 0, "self_intersection")]


@pytest.mark.timeout(60)
def test_render_on_garbage_and_sound_meshes(tmp_path):
    rng = np.random.default_rng(7)
    cube = ("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
            "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
            "0 1 0\n0.3 1 0\n0 1.3 0\n0 0 0\n3 0 1 2\n")
    cases = {
        "random.ply": rng.bytes(300), "random.obj": rng.bytes(300), "random.stl": rng.bytes(84),
        "cut.ply": cube[:120].encode(), "no_faces.obj": b"v 0 0 0\nv 1 0 0\nv 0 1 0\n",
        "bad_index.obj": b"v 0 0 0\nv 1 0 0\nf 1 2 9\n", "nan.obj": b"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        "empty.ply": b"", "text.stl": b"solid x\nendsolid x\n", "unknown.xyz": b"1 2 3\n",
    }
    for name, data in cases.items():
        f = tmp_path / name
        f.write_bytes(data)
        rc, _, _ = run_cli(["render", str(f), "--out", str(tmp_path / f"{f.stem}.png"), "--size", "16",
                            "--views", "front"])
        if rc == 2:
            assert not list(tmp_path.glob(f"{f.stem}_*.png"))
    for name, text in (("tri.ply", cube), ("tri.obj", "v 0 1 0\nv 0.3 1 0\nv 0 1.3 0\nf 1 2 3\n")):
        f = tmp_path / name
        f.write_text(text)
        rc, out, _ = run_cli(["render", str(f), "--out", str(tmp_path / f"ok_{f.stem}.png"), "--size", "16"])
        assert rc == 0 and (tmp_path / f"ok_{f.stem}_front.png").is_file()
    for args in (["--size", "0"], ["--size", "-5"], ["--views", "sideways"], ["--mode", "x"]):
        run_cli(["render", "--out", str(tmp_path / "body.png"), *args])


@pytest.mark.timeout(90)
def test_drape_refuses_broken_specs_before_meshing_and_drapes_sound_ones(tmp_path, seeds):
    import time

    from sewnb.pattern import load_pattern

    files = mutated_folder(tmp_path / "pool", seeds, 80, 77)

    def refused_before_meshing(f):  # what drape refuses before meshing: unreadable, or numbers out of range
        try:
            load_pattern(f)
        except Exception:  # noqa: BLE001 -- any refusal by the reader
            return True
        return any(p.kind in ("out_of_range", "bad_number") for p in validate_file(f))

    broken = [f for f in files if refused_before_meshing(f)][:12]
    assert len(broken) >= 6
    data = tmp_path / "in"
    for f in broken:
        shutil.copytree(f.parent, data / f.parent.name)
    t0 = time.perf_counter()
    rc, out, _ = run_cli(["drape", "--data", str(data), "--quiet", "--resolution", "6", "--max-frames", "3"])
    assert rc == 0 and out.count("not built:") == len(broken)
    assert time.perf_counter() - t0 < 30
    sound = tmp_path / "sound"
    p = example_pattern()
    save_pattern(p, sound / p.name / f"{p.name}_specification.json")
    rc, out, _ = run_cli(["drape", "--data", str(sound), "--quiet", "--resolution", "6", "--max-frames", "3",
                          "--out", str(tmp_path / "draped")])
    assert rc == 0 and "not built" not in out
    assert list((tmp_path / "draped").rglob("*.ply")) or list((tmp_path / "draped").rglob("*.obj"))
    for args in (["--resolution", "0"], ["--resolution", "-2"], ["--max-frames", "-1"], ["--set", "nosuch=1"],
                 ["--set", "resolution=abc"], ["--limit", "0"]):
        run_cli(["drape", "--data", str(sound), "--quiet", *args])
    run_cli(["drape", "--data", str(tmp_path / "missing"), "--quiet"])


@pytest.mark.skipif(not HAS_FLOW, reason="needs the shipped flow_tutorial checkpoint")
@pytest.mark.timeout(90)
def test_sample_refuses_bad_arguments_and_writes_nothing(tmp_path):
    for args in (["--n", "-1"], ["--n", "0"], ["--n", "abc"], ["--checkpoint", "no_such_checkpoint"],
                 ["--checkpoint", "../../etc"], ["--steps", "0"], ["--steps", "-3"], ["--method", "bogus"],
                 ["--stitch", "no_such_stitch"]):
        out = tmp_path / "o"
        rc, _, err = run_cli(["sample", "--n", "1", "--out", str(out), *args])
        assert rc == 2, (args, err[-500:])
        assert not out.exists()


@pytest.mark.skipif(not HAS_FLOW, reason="needs the shipped flow_tutorial checkpoint")
@pytest.mark.timeout(90)
def test_complete_refuses_bad_inputs_and_writes_nothing(tmp_path, seeds):
    spec = SAMPLES[0]
    keep = next(iter(json.loads(spec.read_text())["pattern"]["panels"]))
    broken = tmp_path / "broken_specification.json"
    d = pattern_to_dict(example_pattern())
    d["pattern"]["stitches"][0][0]["edge"] = 99
    broken.write_text(json.dumps(d))
    deep = tmp_path / "deep_specification.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    cases = [
        ["--spec", str(broken), "--keep", "strap"],  # a stitch to a missing edge
        ["--spec", str(deep), "--keep", "x"],
        ["--spec", str(tmp_path / "missing.json"), "--keep", "x"],
        ["--spec", str(spec)],  # no --keep
        ["--mask", str(tmp_path / "missing.png")],
        ["--spec", str(spec), "--keep", keep, "--count", "bogus"],
        ["--spec", str(spec), "--keep", keep, "--checkpoint", "no_such_checkpoint"],
    ]
    for args in cases:
        out = tmp_path / "o"
        rc, _, err = run_cli(["complete", "--out", str(out), *args])
        assert rc == 2, (args, err[-500:])
        assert not out.exists(), args

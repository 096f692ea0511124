"""The notebooks' exercises: every reference solution passes its own check, every planted mistake
fails with its hint, generic slips (a shape, a factor, one wrong entry) fail too, no hint shows an
expected value, and every notebook (00-10) holds at least two exercises, each with its check cell."""
from __future__ import annotations

import json
import re

import numpy as np
import pytest

from sewnb import exercises as E
from sewnb.widgets.tour import notebooks_dir

IDS = E.ids()
NOTEBOOKS = ["00_tour", "01_sewing_patterns", "02_sdf_udf_samples", "03_panel_vae", "04_meshing_and_edges",
             "05_latent_flow", "06_stitch_prediction", "07_draping", "08_image_estimation", "09_pattern_completion",
             "10_refitting"]


def _values(ref) -> list[float]:
    if isinstance(ref, (tuple, list)) and not E._numeric_list(ref):
        return [v for r in ref for v in _values(r)]
    return [float(v) for v in E.as_array(ref, "reference").ravel()]


def _assert_no_leak(message: str, ref) -> None:
    for r in _values(ref):
        if float(r).is_integer():
            if abs(r) > 3:
                assert not re.search(rf"(?<![\d.]){int(r)}(?![\d.])", message), f"{message!r} shows {int(r)}"
            continue
        if abs(r) < 0.01:
            continue
        for text in {f"{r:.2f}", f"{r:.3f}", f"{r:.3g}", f"{r:.4g}", repr(r)}:
            assert text not in message, f"{message!r} shows the expected value {text}"


def _perturbed(ref):
    """Generic wrong answers made from the reference: a factor, one entry off, a wrong shape."""
    if isinstance(ref, (tuple, list)):
        yield (ref[0] + 1, *ref[1:]) if isinstance(ref[0], (int, np.integer)) else tuple(
            [next(_perturbed(ref[0]))[1], *ref[1:]])
        yield tuple(ref[:-1])
        return
    a = E.as_array(ref, "reference")
    if a.ndim == 0:
        yield ("factor", 1.1 * float(a) if float(a) else 0.5)
        yield ("a list", [float(a), float(a)])
        return
    yield ("factor", 1.1 * a)
    b = a.copy()
    b.flat[-1] += 0.25 + 0.1 * abs(b.flat[-1])
    yield ("one entry", b)
    yield ("transposed", a.T if a.ndim == 2 and a.shape[0] != a.shape[1] else a.ravel()[:-1])
    yield ("text", "about right")


def _wrong_answers(ref):
    for w in _perturbed(ref):
        yield w[1] if isinstance(w, tuple) and len(w) == 2 and isinstance(w[0], str) else w


@pytest.mark.parametrize("eid", IDS)
def test_reference_passes_and_unanswered_is_not_an_error(eid, capsys, monkeypatch):
    monkeypatch.delenv(E.ENV_FLAG, raising=False)
    ref = E.solution(eid)
    assert E.evaluate(eid, ref).ok is True
    assert E.evaluate(eid, None).ok is None
    E.check(eid, None)                       # a student's untouched cell prints, it does not raise
    assert "not answered yet" in capsys.readouterr().out
    assert E.fill(eid, None) is None
    assert E.task(eid) and "\n" not in E.task(eid)


@pytest.mark.parametrize("eid", IDS)
def test_planted_mistakes_fail_with_their_hint(eid):
    ex = E.get(eid)
    ref = E.solution(eid)
    assert ex.mistakes, f"{eid} has no planted mistake"
    for m in ex.mistakes:
        wrong = m.answer(**E.given(eid))
        v = E.evaluate(eid, wrong)
        assert v.ok is False, f"{eid}: the mistake {m.hint!r} passes the check"
        assert m.hint[1:] in v.message
        _assert_no_leak(v.message, ref)


@pytest.mark.parametrize("eid", IDS)
def test_generic_wrong_answers_fail_without_showing_the_answer(eid):
    ref = E.solution(eid)
    for wrong in _wrong_answers(ref):
        v = E.evaluate(eid, wrong)
        assert v.ok is False, f"{eid}: {wrong!r} passes"
        assert len(v.message) > len(f"Exercise {eid}: not yet. ")
        _assert_no_leak(v.message, ref)


def test_the_flag_fills_in_and_makes_check_strict(monkeypatch, capsys):
    monkeypatch.setenv(E.ENV_FLAG, "1")
    for eid in IDS:
        E.check(eid, E.fill(eid, None))
    assert capsys.readouterr().out.count("right.") == len(IDS)
    with pytest.raises(AssertionError):
        E.check(IDS[0], None)


def test_given_is_a_fresh_copy():
    g = E.given("02.1")
    g["points"][:] = 0
    assert E.given("02.1")["points"].any()


def test_generic_hints_name_the_slip():
    assert "sign" in E.evaluate("02.2", -E.solution("02.2")).message
    assert "same factor" in E.evaluate("05.2", 3 * E.solution("05.2")).message
    assert "an array of shape (5, 3)" in E.evaluate("05.2", E.solution("05.2")[:2]).message
    assert "too many" in E.evaluate("01.3", (E.solution("01.3")[0] + 2, E.solution("01.3")[1])).message


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_every_notebook_has_exercises_with_check_cells(name):
    nb = json.loads((notebooks_dir() / f"{name}.ipynb").read_text())
    cells = ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "code"]
    number = name[:2]
    found = sorted({m for c in cells for m in re.findall(r'exercises\.fill\("(\d\d\.\d)"', c)})
    assert len(found) >= 2, f"{name} has {len(found)} exercises"
    assert found == E.ids(number), f"{name}: exercises {found}, registered {E.ids(number)}"
    for eid in found:
        fill = next(i for i, c in enumerate(cells) if f'exercises.fill("{eid}"' in c)
        assert any(f'exercises.check("{eid}"' in c for c in cells[fill + 1:fill + 2]), (
            f"{name}: the cell after exercise {eid} must check it")
        assert "None" in cells[fill], f"{name}: exercise {eid} must start unanswered (answer = None)"

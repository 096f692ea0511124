"""Exercises with self-checks for the notebooks: a task, the data it is about, a checker and a
reference solution per exercise id (``"02.1"``: notebook 02, exercise 1).

In a notebook::

    from sewnb import exercises
    g = exercises.given("02.1")            # the data of the exercise (fresh copies)
    answer = None                          # your code here
    answer = exercises.fill("02.1", answer)

and in the next cell ``exercises.check("02.1", answer)``, which prints *right*, *not answered
yet* or a hint naming what is wrong (a shape, a sign, a constant factor, a known slip) without
showing the expected values. With ``SEWNB_SOLUTIONS=1`` in the environment (``make
test-notebooks`` sets it) :func:`fill` returns the reference solution and :func:`check` raises on
anything but *right*, so running the notebooks tests the checkers. One module per notebook
(``ex00`` ... ``ex10``) registers its exercises with :func:`register`.
"""
from __future__ import annotations

import copy
import os

from .base import (
    REGISTRY,
    Exercise,
    Hint,
    Mistake,
    Verdict,
    _numeric_list,
    as_array,
    close_to,
    count,
    parts,
    register,
    same,
)

__all__ = ["ENV_FLAG", "REGISTRY", "Exercise", "Hint", "Mistake", "Verdict", "as_array", "check", "close_to",
           "count", "evaluate", "fill", "get", "given", "ids", "parts", "register", "same", "solution",
           "solutions_on", "task", "_numeric_list"]

ENV_FLAG = "SEWNB_SOLUTIONS"


def _load() -> None:
    if not REGISTRY:
        from . import ex00, ex01, ex02, ex03, ex04, ex05, ex06, ex07, ex08, ex09, ex10  # noqa: F401  (they register)


def get(exercise_id: str) -> Exercise:
    _load()
    if exercise_id not in REGISTRY:
        raise KeyError(f"no exercise {exercise_id!r}; the exercises are {ids()}")
    return REGISTRY[exercise_id]


def ids(notebook: str | None = None) -> list[str]:
    """Every exercise id (of one notebook, ``"02"``, when given), in order."""
    _load()
    out = sorted(REGISTRY, key=lambda k: tuple(int(p) for p in k.split(".")))
    return [k for k in out if notebook is None or k.split(".")[0] == notebook]


def task(exercise_id: str) -> str:
    return get(exercise_id).task


def given(exercise_id: str) -> dict:
    """The exercise's data (a fresh copy every call, so editing it in place changes nothing)."""
    ex = get(exercise_id)
    if ex._given is None:
        ex._given = ex.given()
    return copy.deepcopy(ex._given)


def solution(exercise_id: str, **inputs):
    """The reference answer for the exercise's own data, or for ``inputs`` where given."""
    return get(exercise_id).solution(**{**given(exercise_id), **inputs})


def solutions_on() -> bool:
    return os.environ.get(ENV_FLAG, "").strip().lower() in ("1", "true", "yes", "on")


def fill(exercise_id: str, answer):
    """``answer`` unchanged; the reference solution instead when ``SEWNB_SOLUTIONS=1``."""
    return solution(exercise_id) if solutions_on() else answer


def _unanswered(answer) -> bool:
    return answer is None or answer is Ellipsis


def evaluate(exercise_id: str, answer) -> Verdict:
    """The verdict on an answer, without printing: ``ok`` True, False, or None (not answered)."""
    ex = get(exercise_id)
    if _unanswered(answer):
        return Verdict(None, f"Exercise {exercise_id}: not answered yet. Replace `None` with your "
                             "answer and run both cells again.")
    g = given(exercise_id)
    ref = ex.solution(**g)
    try:
        ex.check(answer, ref)
    except Hint as h:
        hint = str(h)
        for m in ex.mistakes:
            if same(answer, m.answer(**given(exercise_id))) and not same(m.answer(**g), ref):
                hint = m.hint
                break
        return Verdict(False, f"Exercise {exercise_id}: not yet. {hint[:1].upper()}{hint[1:]}")
    return Verdict(True, f"Exercise {exercise_id}: right." + (f" {ex.note}" if ex.note else ""))


def check(exercise_id: str, answer) -> None:
    """Print the verdict. With ``SEWNB_SOLUTIONS=1`` anything but *right* raises AssertionError."""
    v = evaluate(exercise_id, answer)
    print(("✓ " if v.ok else "· " if v.ok is None else "✗ ") + v.message)
    if solutions_on() and not v.ok:
        raise AssertionError(v.message)

"""The pieces every exercise module uses: the exercise record, its registry, and checkers that
compare an answer with the reference and raise a :class:`Hint` naming what is wrong."""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np


class Hint(Exception):
    """A wrong answer: the message says what is wrong, never what is right."""


@dataclass(frozen=True)
class Mistake:
    """A known slip: ``answer(**given)`` is the answer it produces, ``hint`` what to look at."""

    hint: str
    answer: Callable[..., Any]


@dataclass(frozen=True)
class Verdict:
    ok: bool | None  # None: not answered yet
    message: str


@dataclass
class Exercise:
    id: str
    task: str                                # one line, shown in the notebook
    given: Callable[[], dict]                # the data of the exercise (deterministic)
    solution: Callable[..., Any]             # the reference: solution(**given) -> answer
    check: Callable[[Any, Any], None]        # check(answer, reference) raises Hint
    mistakes: tuple = ()                     # Mistake(...), tried when the check fails
    note: str = ""                           # printed with "right": what to take away
    _given: dict | None = field(default=None, repr=False)


REGISTRY: dict[str, Exercise] = {}


def register(ex: Exercise) -> Exercise:
    REGISTRY[ex.id] = ex
    return ex


def as_array(answer, name: str) -> np.ndarray:
    """A number, list, numpy array or torch tensor as a float array; a Hint if it is none of them."""
    if hasattr(answer, "detach"):
        answer = answer.detach().cpu().numpy()
    try:
        a = np.asarray(answer, dtype=np.float64)
    except (TypeError, ValueError):
        raise Hint(f"{name} should be a number or an array of numbers, not {type(answer).__name__}.") from None
    return a


def same(a, b, rtol: float = 1e-6, atol: float = 1e-9) -> bool:
    """Equal within tolerance: numbers and arrays by value and shape, tuples and lists part by part."""
    if isinstance(a, (tuple, list)) and isinstance(b, (tuple, list)) and not _numeric_list(b):
        return len(a) == len(b) and all(same(x, y, rtol, atol) for x, y in zip(a, b))
    try:
        x, y = as_array(a, "answer"), as_array(b, "answer")
    except Hint:
        return False
    return x.shape == y.shape and bool(np.allclose(x, y, rtol=rtol, atol=atol))


def _numeric_list(b) -> bool:
    return all(isinstance(v, (int, float, np.number)) for v in b)


def _shape_text(shape) -> str:
    return "a single number" if shape == () else f"an array of shape {tuple(shape)}"


def close_to(name: str, rtol: float = 1e-6, atol: float = 1e-8) -> Callable[[Any, Any], None]:
    """A checker for a number or an array: shape, finiteness, value; on a miss it names a sign
    error, a constant factor or the entries that are off (by index), never the expected values."""

    def check(answer, ref) -> None:
        if isinstance(answer, (tuple, list)) and len(answer) and not _numeric_list(answer) and np.ndim(ref) == 0:
            raise Hint(f"{name} should be {_shape_text(())}, not a {type(answer).__name__} of {len(answer)}.")
        a, r = as_array(answer, name), as_array(ref, name)
        if a.shape != r.shape:
            if a.size == r.size and a.size > 1:
                raise Hint(f"{name} should be {_shape_text(r.shape)}; yours is {_shape_text(a.shape)} "
                           "(the right number of values, arranged differently: a transpose or a reshape?).")
            raise Hint(f"{name} should be {_shape_text(r.shape)}; yours is {_shape_text(a.shape)}.")
        if not np.isfinite(a).all():
            raise Hint(f"{name} contains NaN or infinite values.")
        tol = atol + rtol * np.abs(r)
        ok = np.abs(a - r) <= tol
        if ok.all():
            return
        if np.allclose(a, -r, rtol=rtol, atol=atol):
            raise Hint(f"{name} has the right size but the wrong sign.")
        if np.allclose(np.abs(a), np.abs(r), rtol=rtol, atol=atol):
            raise Hint(f"{name} has the right magnitudes, but some signs are wrong.")
        nz = np.abs(r) > 1e-9
        if nz.any() and np.allclose(a[~nz], 0, atol=atol):
            k = a[nz] / r[nz]
            if np.allclose(k, k.flat[0], rtol=1e-6) and abs(k.flat[0]) > 1e-12:
                what, verb = (f"{name} is", "is") if a.size == 1 else (f"every value of {name} is", "are")
                raise Hint(f"{what} off by the same factor: a missing or extra constant "
                           f"(yours {verb} too {'large' if abs(k.flat[0]) > 1 else 'small'}).")
        if a.size > 1 and ok.any():
            bad = [str(i) for i in np.argwhere(~ok).tolist()] if a.ndim > 1 else [str(i) for i in np.flatnonzero(~ok)]
            where = ", ".join(bad[:6]) + (" ..." if len(bad) > 6 else "")
            raise Hint(f"{int(ok.sum())} of {a.size} values of {name} are right; wrong at index {where}.")
        err = float(np.abs(a - r).max() / max(np.abs(r).max(), 1e-12))
        raise Hint(f"{name} is not right yet (off by about {err:.0%} of its size).")

    return check


def count(name: str) -> Callable[[Any, Any], None]:
    """A checker for a whole number: type, then too many or too few."""

    def check(answer, ref) -> None:
        if isinstance(answer, (bool, np.bool_)) or not isinstance(answer, (int, np.integer)) and not (
                isinstance(answer, (float, np.floating)) and float(answer).is_integer()):
            raise Hint(f"{name} should be a whole number, not {answer!r}.")
        if int(answer) != int(ref):
            raise Hint(f"{name}: too {'many' if int(answer) > int(ref) else 'few'}.")

    return check


def parts(*named: tuple[str, Callable[[Any, Any], None]]) -> Callable[[Any, Any], None]:
    """A checker for a tuple answer ``(a, b, ...)``: the length, then each part by its own checker."""
    names = ", ".join(n for n, _ in named)

    def check(answer, ref) -> None:
        if not isinstance(answer, (tuple, list)) or len(answer) != len(named):
            raise Hint(f"the answer should be a tuple of {len(named)}: ({names}).")
        for a, r, (_, chk) in zip(answer, ref, named):
            chk(a, r)

    return check

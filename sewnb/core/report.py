"""Readable tables for evaluation and benchmark commands, and the same numbers as flat JSON.

Every ``python -m sewnb evaluate ...`` / benchmark prints :func:`format_table` and, with
``--json FILE``, writes :func:`flatten` of the same numbers (one key per figure).
"""
from __future__ import annotations

import math
from numbers import Number

from .fileio import atomic_write_json

KEY_PREFIX = "SEWNB-KEY"  # the lines `make tutorial` collects from executed notebooks


def _fmt(v, digits: int) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return f"{v:,}" if abs(v) >= 10_000 else str(v)
    if isinstance(v, Number):
        if math.isnan(v):
            return "nan"
        if v != 0 and (abs(v) >= 1e5 or abs(v) < 10 ** -digits):
            return f"{v:.{digits}g}"
        return f"{v:.{digits}f}"
    return str(v)


def format_table(rows: list[dict], title: str | None = None, digits: int = 3) -> str:
    """Rows (dicts sharing keys) as an aligned text table; numbers right-aligned."""
    if not rows:
        return (title + "\n" if title else "") + "(no rows)"
    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    cells = [[_fmt(r.get(c, ""), digits) for c in cols] for r in rows]
    width = [max(len(c), *(len(row[i]) for row in cells)) for i, c in enumerate(cols)]
    numeric = [all(isinstance(r.get(c), Number) or r.get(c) is None for r in rows) for c in cols]

    def line(vals):
        return "  ".join(v.rjust(w) if num else v.ljust(w) for v, w, num in zip(vals, width, numeric))

    out = [title] if title else []
    out += [line(cols), "  ".join("-" * w for w in width)] + [line(row) for row in cells]
    return "\n".join(out)


def flatten(rows: list[dict], key: str | None = None, prefix: str = "") -> dict:
    """Flat ``{"<row key>/<column>": value}`` dict; ``key`` names the column identifying a row."""
    flat = {}
    for i, r in enumerate(rows):
        rid = str(r[key]) if key else str(i)
        for c, v in r.items():
            if c == key:
                continue
            flat[f"{prefix}{rid}/{c}"] = v
    return flat


def emit(rows: list[dict], title: str | None = None, json_path=None, key: str | None = None,
         extra: dict | None = None, digits: int = 3) -> str:
    """Print the table; when ``json_path`` is given also write the flat JSON atomically."""
    text = format_table(rows, title, digits)
    print(text)
    if json_path:
        flat = flatten(rows, key)
        if extra:
            flat.update(extra)
        atomic_write_json(json_path, flat)
    return text


def key(name: str, value, fmt: str = "{:.4g}"):
    """Record a number a notebook has just asserted, for ``make tutorial``'s summary.

    The line ``SEWNB-KEY name = value`` goes to the file named by ``SEWNB_KEY_LOG`` (the tutorial
    runner sets it for each notebook) and nowhere else, so the rendered page does not show it."""
    import os

    shown = fmt.format(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else str(value)
    log = os.environ.get("SEWNB_KEY_LOG")
    if log:
        with open(log, "a", encoding="utf-8") as f:
            f.write(f"{KEY_PREFIX} {name} = {shown}\n")
    return value

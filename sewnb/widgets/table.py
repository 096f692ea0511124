"""Small tables in a notebook: rows of numbers shown as an HTML table (plain text where HTML is not
shown), formatted as :func:`sewnb.core.report.format_table` formats them."""
from __future__ import annotations

import html
from numbers import Number

from ..core.report import _fmt, format_table


class Table:
    """Rows (dicts sharing keys) that a notebook displays; ``rows`` keeps the numbers."""

    def __init__(self, rows: list[dict], title: str | None = None, digits: int = 3):
        self.rows, self.title, self.digits = list(rows), title, digits

    def columns(self) -> list[str]:
        cols: list[str] = []
        for r in self.rows:
            cols += [k for k in r if k not in cols]
        return cols

    def _repr_html_(self) -> str:
        cols = self.columns()
        right = {c: all(isinstance(r.get(c), Number) or r.get(c) is None for r in self.rows) for c in cols}

        def cell(tag, c, text):
            align = "right" if right[c] else "left"
            return f'<{tag} style="text-align:{align}">{html.escape(text)}</{tag}>'

        head = "".join(cell("th", c, c) for c in cols)
        body = "".join("<tr>" + "".join(cell("td", c, _fmt(r.get(c, ""), self.digits)) for c in cols) + "</tr>"
                       for r in self.rows)
        caption = f"<caption>{html.escape(self.title)}</caption>" if self.title else ""
        return f'<table class="sewnb-table">{caption}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'

    def __repr__(self) -> str:
        return format_table(self.rows, self.title, self.digits)


def show(rows, title: str | None = None, digits: int = 3) -> None:
    """Display ``rows`` (a list of dicts, or one dict shown as name/value rows) as a table
    (returns nothing, so a cell that ends with it shows no ``Out[]``)."""
    from IPython.display import display

    if isinstance(rows, dict):
        rows = [{"": k, "value": v} for k, v in rows.items()]
    display(Table(rows, title, digits))

"""Write a notebook from a compact list of cells (used to author notebooks; output-stripped, python3 kernel).

    from tools.nbtools import write_notebook, md, code
    write_notebook("notebooks/00_tour.ipynb", [md("# Title"), code("import sewnb")])
"""
from __future__ import annotations

import textwrap

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook


def md(text: str):
    return new_markdown_cell(textwrap.dedent(text).strip("\n"))


def code(text: str):
    return new_code_cell(textwrap.dedent(text).strip("\n"))


def write_notebook(path, cells) -> None:
    nb = new_notebook(cells=cells)
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.metadata["language_info"] = {"name": "python"}
    for c in nb.cells:  # stable, content-free ids keep diffs small
        c.pop("id", None)
    nb.nbformat_minor = 4
    nbformat.write(nb, path)

"""Notebook hygiene, checked before any notebook runs: names, map, stripped outputs, kernel, imports."""
import ast
import importlib.util
import json
import re

import pytest

from sewnb.widgets.tour import NOTEBOOKS, notebooks_dir

FILES = sorted(notebooks_dir().glob("*.ipynb"))
NAME_RE = re.compile(r"^(\d\d)_[a-z0-9]+(_[a-z0-9]+)*\.ipynb$")


def load(path):
    return json.loads(path.read_text())


def code_cells(nb):
    return [c for c in nb["cells"] if c["cell_type"] == "code"]


def test_map_numbers_are_contiguous_and_unique():
    assert [e.number for e in NOTEBOOKS] == list(range(len(NOTEBOOKS)))
    assert len({e.slug for e in NOTEBOOKS}) == len(NOTEBOOKS)


def test_every_notebook_file_is_named_and_in_the_map():
    assert FILES, "notebooks/ has no notebooks"
    names = {e.filename for e in NOTEBOOKS}
    for f in FILES:
        assert NAME_RE.match(f.name), f"{f.name}: name must be NN_slug.ipynb"
        assert f.name in names, f"{f.name} is not in sewnb.widgets.tour.NOTEBOOKS"


def test_notebook_numbers_are_unique_and_the_tour_exists():
    numbers = [int(f.name[:2]) for f in FILES]
    assert len(numbers) == len(set(numbers)), "two notebooks share a number"
    assert 0 in numbers, "00_tour.ipynb is missing"


@pytest.mark.parametrize("path", FILES, ids=[f.name for f in FILES])
def test_stripped_and_python3_kernel(path):
    nb = load(path)
    assert nb["metadata"].get("kernelspec", {}).get("name") == "python3", f"{path.name}: kernelspec must be python3"
    for i, c in enumerate(code_cells(nb)):
        assert not c.get("outputs"), f"{path.name}: code cell {i} has stored outputs (strip them)"
        assert c.get("execution_count") is None, f"{path.name}: code cell {i} has an execution count"


@pytest.mark.parametrize("path", FILES, ids=[f.name for f in FILES])
def test_first_cell_is_setup_and_no_relative_data_paths(path):
    cells = code_cells(load(path))
    assert cells and "sewnb.setup(" in "".join(cells[0]["source"]), (
        f"{path.name}: first code cell must call sewnb.setup")
    for i, c in enumerate(cells):
        src = "".join(c["source"])
        assert "../" not in src, f"{path.name}: cell {i} uses a ../ path (ask sewnb for paths)"


@pytest.mark.parametrize("path", FILES, ids=[f.name for f in FILES])
def test_every_import_resolves(path):
    for i, c in enumerate(code_cells(load(path))):
        src = "\n".join(l for l in "".join(c["source"]).splitlines() if not l.lstrip().startswith(("%", "!")))
        for node in ast.walk(ast.parse(src)):
            mods = []
            if isinstance(node, ast.Import):
                mods = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                mods = [node.module]
            for m in mods:
                assert importlib.util.find_spec(m) is not None, (
                    f"{path.name}: cell {i} imports {m}, which is not installed")


def markdown_cells(nb):
    return ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown"]


TITLE_RE = re.compile(r"^# \d\d · .+")
MAX_MARKDOWN = 1_500   # characters: a cell a student reads in one go


@pytest.mark.parametrize("path", FILES, ids=[f.name for f in FILES])
def test_title_and_aim_come_first(path):
    first = load(path)["cells"][0]
    src = "".join(first["source"])
    assert first["cell_type"] == "markdown" and TITLE_RE.match(src), (
        f"{path.name}: the first cell must be the title, '# {path.name[:2]} · ...'")
    assert "**Aim.**" in src, f"{path.name}: the title cell states the aim ('**Aim.** ...')"


@pytest.mark.parametrize("path", FILES, ids=[f.name for f in FILES])
def test_markdown_cells_are_short(path):
    long = [(len(s), s[:60]) for s in markdown_cells(load(path)) if len(s) > MAX_MARKDOWN]
    assert not long, f"{path.name}: markdown cells over {MAX_MARKDOWN} characters (split them): {long}"


def theory_cells(nb) -> list[str]:
    """The markdown cells from '## Theory' up to the next '## ' heading."""
    out, inside = [], False
    for s in markdown_cells(nb):
        for line in s.splitlines():
            if line.startswith("## "):
                inside = line.startswith("## Theory")
                break
        if inside:
            out.append(s)
    return out


@pytest.mark.parametrize("path", FILES, ids=[f.name for f in FILES])
def test_theory_cells_start_with_their_equation(path):
    cells = theory_cells(load(path))
    assert cells, f"{path.name}: no '## Theory' section"
    for s in cells:
        if "$$" not in s:
            continue
        paragraphs = [p.strip() for p in s.split("\n\n") if p.strip() and not p.lstrip().startswith("#")]
        assert paragraphs[0].startswith("$$"), (
            f"{path.name}: a theory cell with a display equation puts it first: {s[:80]!r}")


@pytest.mark.parametrize("path", FILES, ids=[f.name for f in FILES])
def test_numbers_are_not_printed_as_raw_dicts_or_text_tables(path):
    for i, c in enumerate(code_cells(load(path))):
        src = "".join(c["source"])
        for bad in ("print({", "print(format_table", "print(json.dumps"):
            assert bad not in src, (
                f"{path.name}: code cell {i} uses {bad}...): show numbers with sewnb.widgets.table.show")


@pytest.mark.parametrize("path", FILES, ids=[f.name for f in FILES])
def test_a_cell_ending_in_sewnb_key_shows_no_out(path):
    for i, c in enumerate(code_cells(load(path))):
        last = "".join(c["source"]).rstrip().splitlines()[-1:] or [""]
        if last[0].lstrip().startswith("sewnb.key("):
            assert last[0].rstrip().endswith(";"), (
                f"{path.name}: code cell {i} ends in sewnb.key(...) without ';' (its value would show as Out[])")

"""The tutorial's HTML pages without a network: equations typeset, widgets shown, pages not too tall.

A small notebook (markdown with inline and display math, a widget with a slider and a plot in
its output) goes through ``python -m sewnb tutorial``; its page opens in headless Chromium with
every host unresolvable (``helpers/chromium_page.py``). Pages that ``make tutorial`` built in
``build/notebooks/`` get the same checks and a full-page screenshot in ``build/screenshots/``.
"""
import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent / "helpers"))
from chromium_page import chromium, probe, screenshot, web_references  # noqa: E402

from sewnb.cli import main  # noqa: E402
from sewnb.commands.tutorial import WIDGET_VIEW  # noqa: E402
from tools.nbtools import code, md, write_notebook  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
BUILT = sorted((ROOT / "build" / "notebooks").glob("[0-9][0-9]_*.html"))
MAX_HEIGHT = 12_000
needs_chromium = pytest.mark.skipif(chromium() is None, reason="no Chromium on PATH (apt-get install chromium)")


def check_page(page: Path) -> dict:
    assert not web_references(page), (
        f"{page.name} loads from the web (built by an older make tutorial? run it again): {web_references(page)[:3]}")
    r = probe(page)
    assert r["mathjax"], f"{page.name}: MathJax did not finish offline"
    assert r["math_errors"] == 0, f"{page.name}: {r['math_errors']} formulas failed to typeset"
    raw = [t for t in r["markdown"] if "$" in t]
    assert not raw, f"{page.name}: raw $ left in the page text: {raw[0][:200]!r}"
    assert r["height"] <= MAX_HEIGHT, f"{page.name} is {r['height']} px tall (at most {MAX_HEIGHT})"
    return r


def page_notebook(nb: Path) -> None:
    write_notebook(nb, [
        code("import sewnb\nsewnb.key('answer', 42.0);"),
        md("# A page\n\nThe loss $\\mathcal L = \\lVert u - (x_1 - x_0) \\rVert^2$, and\n\n"
           "$$d_c(\\mathbf x) = \\pm \\min_{\\mathbf y \\in \\mathcal C} \\lVert \\mathbf x - \\mathbf y \\rVert$$"),
        code("%matplotlib inline\nimport ipywidgets as W, matplotlib.pyplot as plt\n"
             "from IPython.display import display\nout = W.Output()\n"
             "s = W.FloatSlider(value=1.0, description='a')\n"
             "fig, ax = plt.subplots(figsize=(3, 2)); ax.plot([0, 1], [0, 1]); plt.close(fig)\n"
             "with out:\n    display(fig)\nW.VBox([s, out])"),
    ])


def test_a_tutorial_page_needs_nothing_from_the_web(tmp_path):
    """Without a browser: the page names no web address, MathJax lies beside it, the widget is a
    still picture with its slider's value and its image, and the keys stay off the page."""
    page_notebook(tmp_path / "00_page.ipynb")
    out = tmp_path / "out"
    assert main(["tutorial", str(tmp_path / "00_page.ipynb"), "--out", str(out)]) == 0
    html = (out / "00_page.html").read_text()
    assert not web_references(out / "00_page.html")
    assert (out / "_static" / "mathjax" / "MathJax.js").is_file() and "_static/mathjax/MathJax.js" in html
    assert 'class="sewnb-widget"' in html and 'type="range"' in html and "data:image/png;base64," in html
    assert WIDGET_VIEW not in html and "SEWNB-KEY" not in html


@needs_chromium
def test_a_tutorial_page_shows_math_and_widgets_offline(tmp_path):
    nb = tmp_path / "00_page.ipynb"
    page_notebook(nb)
    out = tmp_path / "out"
    assert main(["tutorial", str(nb), "--out", str(out)]) == 0
    page = out / "00_page.html"
    r = check_page(page)
    assert r["formulas"] >= 2, r
    assert r["widgets"] == 1 and r["widget_images"] == 1, r
    assert "SEWNB-KEY" not in page.read_text()
    png = screenshot(page, tmp_path / "page.png", r["height"])
    assert png.stat().st_size > 5_000


@needs_chromium
@pytest.mark.skipif(not BUILT, reason="no pages in build/notebooks (run make tutorial first)")
@pytest.mark.parametrize("page", BUILT, ids=[p.name for p in BUILT])
def test_built_pages_offline(page):
    r = check_page(page)
    assert "SEWNB-KEY" not in page.read_text(), f"{page.name} shows SEWNB-KEY lines"
    executed = page.with_suffix(".ipynb")
    if executed.is_file():  # no stray Out[]: a cell's value shows only when it is a widget
        nb = json.loads(executed.read_text())
        stray = [i for i, c in enumerate(nb["cells"]) for o in c.get("outputs", [])
                 if o["output_type"] == "execute_result" and WIDGET_VIEW not in o["data"]]
        assert not stray, f"{executed.name}: cells {stray} show an Out[] value"
    screenshot(page, ROOT / "build" / "screenshots" / (page.stem + ".png"), r["height"])

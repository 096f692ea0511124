"""Every notebook's widgets, driven through a live kernel as a front-end drives them.

For each notebook in ``notebooks/`` (found by name, so a new notebook is covered when it lands) a
real kernel runs the code cells up to the last one that builds a widget; each widget displayed on
the way gets one control changed by a comm ``update`` (see ``helpers/live_kernel.py``), and the
kernel must publish a new image in reply. The time from the change to the redraw is reported at
the end of the run and written to ``build/widgets_live.json``.
"""
import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent / "helpers"))
from live_kernel import drive_notebook, widget_cells  # noqa: E402

from sewnb.widgets.tour import notebooks_dir  # noqa: E402

NOTEBOOKS = sorted(notebooks_dir().glob("[0-9][0-9]_*.ipynb"))
REPORT = Path(__file__).resolve().parents[1] / "build" / "widgets_live.json"
TIMES: dict = {}


@pytest.fixture(scope="module", autouse=True)
def _report(request):
    yield
    if not TIMES:
        return
    REPORT.parent.mkdir(parents=True, exist_ok=True)
    REPORT.write_text(json.dumps(TIMES, indent=1))
    tr = request.config.pluginmanager.get_plugin("terminalreporter")
    cap = request.config.pluginmanager.get_plugin("capturemanager")
    if tr is None or cap is None:
        return
    with cap.global_and_fixture_disabled():
        tr.write_line("")
        tr.write_line(f"live widgets: control -> new image (seconds), also in {REPORT.relative_to(REPORT.parents[1])}")
        for nb, runs in TIMES.items():
            for r in runs:
                tr.write_line(f"  {nb} cell {r['cell']}: {r['control']} {r['change']}: "
                              f"{r['new_images']} new image(s) in {r['seconds']:.2f} s")


@pytest.mark.slow
@pytest.mark.timeout(900)
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_widgets_redraw_in_a_live_kernel(path):
    import nbformat

    assert widget_cells(nbformat.read(path, as_version=4)), f"{path.name} has no cell that shows a widget"
    runs = drive_notebook(path, env={"SEWNB_MODE": "quick", "SEWNB_SOLUTIONS": "1"})
    assert runs, f"{path.name}: no cell displayed an interactive widget"
    TIMES[path.name] = [{k: v for k, v in vars(r).items()} for r in runs]
    for r in runs:
        assert r.control, f"{path.name} cell {r.cell}: the widget has no control a front-end can change"
        assert r.new_images >= 1, (
            f"{path.name} cell {r.cell}: {r.control} ({r.change}) published no new image; "
            "the widget must redraw into its Output")

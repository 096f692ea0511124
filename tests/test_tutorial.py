"""`python -m sewnb tutorial`: executes notebooks, writes ipynb + HTML, collects key numbers, reports failures."""
import json

from sewnb.cli import main
from tools.nbtools import code, write_notebook


def test_tutorial_runs_collects_keys_and_reports_failures(tmp_path):
    good, bad = tmp_path / "00_good.ipynb", tmp_path / "01_bad.ipynb"
    write_notebook(good, [code("import sewnb, os\n"
                               "sewnb.key('answer', 42.0)\n"
                               "sewnb.key('mode', os.environ['SEWNB_MODE'])")])
    write_notebook(bad, [code("assert 1 + 1 == 3, 'arithmetic'")])
    out = tmp_path / "out"
    rc = main(["tutorial", str(good), str(bad), "--out", str(out), "--json", str(tmp_path / "s.json")])
    assert rc == 1
    flat = json.loads((tmp_path / "s.json").read_text())
    assert flat["00_good.ipynb/status"] == "ok" and flat["00_good.ipynb/key numbers"] == "answer=42; mode=quick"
    assert flat["01_bad.ipynb/status"] == "FAILED" and "arithmetic" in flat["01_bad.ipynb/error"]
    assert (out / "00_good.html").stat().st_size > 1000 and (out / "01_bad.ipynb").is_file()
    executed = json.loads((out / "00_good.ipynb").read_text())  # the keys reach the summary, not the page
    assert "SEWNB-KEY" not in json.dumps(executed["cells"][0]["outputs"])
    assert "SEWNB-KEY" not in (out / "00_good.html").read_text()

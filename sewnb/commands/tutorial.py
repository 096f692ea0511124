"""``python -m sewnb tutorial``: execute every notebook headlessly, write .ipynb + HTML, summarise.

This is what ``make tutorial`` runs. Each notebook runs in a fresh ``python3`` kernel with
``SEWNB_MODE`` set; the numbers it asserted (recorded by :func:`sewnb.key` into the log that
``SEWNB_KEY_LOG`` names, so the pages do not show them) and its wall time go into a one-screen
summary table.

The HTML pages open without a network: MathJax comes from the ``jupyter-server-mathjax`` package
(copied next to the pages; its STIX web fonts load from there), no
require.js or widget manager is loaded, and every widget is shown as a still snapshot of its
final state (its controls and the image its output last showed).
"""
from __future__ import annotations

import html
import os
import re
import shutil
import tempfile
import time
from pathlib import Path

from ._common import add_json_option

KEY_RE = re.compile(r"^SEWNB-KEY (.+?) = (.+)$", re.M)
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
WIDGET_STATE = "application/vnd.jupyter.widget-state+json"
MATHJAX_DIR = "_static/mathjax"  # relative to the pages

# The lab template, without the scripts it would fetch from the web.
OFFLINE_TEMPLATE = """{%- extends 'lab/index.html.j2' -%}
{%- block html_head_js_requirejs -%}{%- endblock html_head_js_requirejs -%}
{% block jupyter_widgets %}{% endblock jupyter_widgets %}
{%- block html_head_js_mermaidjs -%}{%- endblock html_head_js_mermaidjs -%}
{%- block html_head_js_mathjax -%}
<script type="text/x-mathjax-config">
MathJax.Hub.Config({
  TeX: {extensions: ["AMSmath.js", "AMSsymbols.js", "noErrors.js", "noUndefined.js"]},
  tex2jax: {inlineMath: [["$", "$"], ["\\\\(", "\\\\)"]], displayMath: [["$$", "$$"], ["\\\\[", "\\\\]"]],
            processEscapes: true, processEnvironments: true},
  "HTML-CSS": {availableFonts: [], preferredFont: null, webFont: "STIX-Web", imageFont: null},
  messageStyle: "none", showMathMenu: false
});
MathJax.Hub.Register.StartupHook("End", function () { document.body.setAttribute("data-mathjax", "done"); });
</script>
<script src="{{ resources.sewnb_mathjax }}/MathJax.js?config=TeX-AMS-MML_HTMLorMML-full"></script>
{%- endblock html_head_js_mathjax -%}
"""


def register(sub):
    p = sub.add_parser("tutorial", help="execute the notebooks headlessly into build/notebooks (ipynb + HTML)")
    p.add_argument("notebooks", nargs="*", help="notebook files (default: every notebook in notebooks/)")
    p.add_argument("--mode", choices=["quick", "full"], default="quick",
                   help="quick: a few training steps, then the shipped checkpoints; full: retrain everything")
    p.add_argument("--out", default="build/notebooks", help="output folder (default build/notebooks)")
    p.add_argument("--timeout", type=int, default=900,
                   help="per-cell timeout in seconds (a cell past it fails the notebook)")
    add_json_option(p)
    p.set_defaults(func=run)


# ----------------------------------------------------------------------------- offline HTML
def copy_mathjax(out_dir: Path) -> Path:
    """MathJax 2 from the ``jupyter-server-mathjax`` package, copied to ``out_dir/_static/mathjax``."""
    import jupyter_server_mathjax

    src = Path(jupyter_server_mathjax.__file__).parent / "static"
    dst = out_dir / MATHJAX_DIR
    if not (dst / "MathJax.js").is_file():
        shutil.copytree(src, dst, dirs_exist_ok=True)
    return dst


def _output_html(o: dict) -> str:
    data = o.get("data", {})
    if o.get("output_type") == "stream":
        return f"<pre>{html.escape(o.get('text', ''))}</pre>"
    for mime in ("image/png", "image/jpeg"):
        if mime in data:
            return f'<img src="data:{mime};base64,{data[mime].strip()}" style="max-width:100%">'
    if "image/svg+xml" in data:
        return data["image/svg+xml"]
    if "text/html" in data:
        return data["text/html"] if isinstance(data["text/html"], str) else "".join(data["text/html"])
    if "text/plain" in data:
        return f"<pre>{html.escape(str(data['text/plain']))}</pre>"
    return ""


def widget_snapshot(state: dict, model_id: str) -> str:
    """A still picture of a widget: its layout, its controls' values and its outputs, as HTML."""
    model = state.get(model_id, {})
    s, name = model.get("state", {}), model.get("model_name", "")
    desc = html.escape(str(s.get("description", "")))
    label = f'<span class="sewnb-w-label">{desc}</span> ' if desc else ""

    def kids():
        return "".join(widget_snapshot(state, k.removeprefix("IPY_MODEL_")) for k in s.get("children", []))

    flex = "display:flex;align-items:flex-start;gap:6px"
    if name in ("VBoxModel", "BoxModel", "GridBoxModel"):
        return f'<div style="{flex};flex-direction:column">{kids()}</div>'
    if name == "HBoxModel":
        return f'<div style="{flex};flex-direction:row;flex-wrap:wrap">{kids()}</div>'
    if name == "OutputModel":
        return "".join(_output_html(o) for o in s.get("outputs", []))
    if name in ("FloatSliderModel", "IntSliderModel", "FloatLogSliderModel"):
        v = s.get("value")
        return (f'<div>{label}<input type="range" disabled min="{s.get("min")}" max="{s.get("max")}" '
                f'step="{s.get("step")}" value="{v}"> {html.escape(str(v))}</div>')
    if name in ("DropdownModel", "SelectModel", "RadioButtonsModel", "ToggleButtonsModel", "SelectionSliderModel"):
        labels, i = s.get("_options_labels", []), s.get("index")
        shown = html.escape(str(labels[i])) if i is not None and 0 <= i < len(labels) else ""
        return f'<div>{label}<select disabled><option selected>{shown}</option></select></div>'
    if name in ("CheckboxModel", "ToggleButtonModel"):
        checked = " checked" if s.get("value") else ""
        return f'<div><input type="checkbox" disabled{checked}> {desc}</div>'
    if name == "ButtonModel":
        return f"<div><button disabled>{desc}</button></div>"
    if name in ("HTMLModel", "HTMLMathModel"):
        return f"<div>{label}{s.get('value', '')}</div>"
    if name in ("LabelModel", "TextModel", "IntTextModel", "FloatTextModel", "BoundedIntTextModel",
                "BoundedFloatTextModel", "TextareaModel"):
        return f"<div>{label}{html.escape(str(s.get('value', '')))}</div>"
    if name in ("FloatProgressModel", "IntProgressModel"):
        return f'<div>{label}<progress value="{s.get("value")}" max="{s.get("max")}"></progress></div>'
    return ""


def offline_copy(nb):
    """A copy of an executed notebook for the HTML page: every widget view becomes its snapshot."""
    import copy

    nb = copy.deepcopy(nb)
    state = nb.metadata.get("widgets", {}).get(WIDGET_STATE, {}).get("state", {})
    for cell in nb.cells:
        for o in cell.get("outputs", []):
            data = o.get("data", {})
            if WIDGET_VIEW in data:
                snap = widget_snapshot(state, data[WIDGET_VIEW]["model_id"])
                note = ('<div class="sewnb-w-note" style="color:#666;font-size:85%">A still picture of the '
                        "widget: run the notebook to move its controls.</div>")
                o["data"] = {"text/html": f'<div class="sewnb-widget">{snap}{note}</div>'} if snap else {}
    nb.metadata.pop("widgets", None)
    return nb


def html_exporter():
    from jinja2 import DictLoader
    from nbconvert import HTMLExporter

    return HTMLExporter(extra_loaders=[DictLoader({"sewnb_offline.html.j2": OFFLINE_TEMPLATE})],
                        template_file="sewnb_offline.html.j2")


def write_html(nb, path: Path) -> None:
    from ..core.fileio import atomic_write_text

    copy_mathjax(path.parent)
    body, _ = html_exporter().from_notebook_node(offline_copy(nb), resources={"sewnb_mathjax": MATHJAX_DIR})
    atomic_write_text(path, body)


# ----------------------------------------------------------------------------- running
def execute_notebook(path: Path, out_dir: Path, mode: str, timeout: int) -> dict:
    """Run one notebook; write the executed copy and its HTML; return a summary row."""
    import nbformat
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError, CellTimeoutError, DeadKernelError

    from ..core.fileio import atomic_write_text

    nb = nbformat.read(path, as_version=4)
    fd, log = tempfile.mkstemp(prefix="sewnb-keys-", suffix=".txt")
    os.close(fd)
    os.environ["SEWNB_MODE"] = mode  # inherited by the kernel
    os.environ["SEWNB_KEY_LOG"] = log
    client = NotebookClient(nb, timeout=timeout, kernel_name="python3",
                            resources={"metadata": {"path": str(path.parent)}})
    t0 = time.perf_counter()
    error = ""
    try:
        client.execute()
    except CellExecutionError as e:
        error = str(e).strip().splitlines()[-1][:120] if str(e).strip() else "cell failed"
    except (CellTimeoutError, DeadKernelError) as e:  # a hung or crashed kernel fails this notebook only
        error = f"{type(e).__name__}: {str(e).strip()[:100]}"
    finally:
        os.environ.pop("SEWNB_KEY_LOG", None)
    seconds = time.perf_counter() - t0
    keys = KEY_RE.findall(Path(log).read_text(encoding="utf-8"))
    os.unlink(log)
    out_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out_dir / path.name, nbformat.writes(nb))
    write_html(nb, out_dir / (path.stem + ".html"))
    return {"notebook": path.name, "status": "FAILED" if error else "ok", "seconds": round(seconds, 1),
            "key numbers": "; ".join(f"{k}={v}" for k, v in keys) or "-", "error": error}


def run(args) -> int:
    from ..core.report import emit
    from ..widgets.tour import notebooks_dir

    paths = [Path(p) for p in args.notebooks] or sorted(notebooks_dir().glob("[0-9][0-9]_*.ipynb"))
    out = Path(args.out)
    rows = []
    for p in paths:
        print(f"running {p.name} ({args.mode} mode) ...", flush=True)
        rows.append(execute_notebook(p, out, args.mode, args.timeout))
    failed = [r for r in rows if r["status"] != "ok"]
    table_rows = [{k: v for k, v in r.items() if k != "error" or failed} for r in rows]
    emit(table_rows, title=f"sewnb tutorial ({args.mode} mode): {len(rows) - len(failed)}/{len(rows)} notebooks ok,"
         f" outputs in {out}/", json_path=args.json, key="notebook")
    return 1 if failed else 0

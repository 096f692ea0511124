"""``python -m sewnb tutorial``: execute every notebook headlessly, write .ipynb + HTML, summarise.

This is what ``make tutorial`` runs. Each notebook runs in a fresh ``python3`` kernel with
``SEWNB_MODE`` set; the numbers it asserted (lines printed by :func:`sewnb.key`) and its
wall time go into a one-screen summary table.
"""
from __future__ import annotations

import os
import re
import time
from pathlib import Path

from ._common import add_json_option

KEY_RE = re.compile(r"^SEWNB-KEY (.+?) = (.+)$", re.M)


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


def execute_notebook(path: Path, out_dir: Path, mode: str, timeout: int) -> dict:
    """Run one notebook; write the executed copy and its HTML; return a summary row."""
    import nbformat
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError, CellTimeoutError, DeadKernelError
    from nbconvert import HTMLExporter

    from ..core.fileio import atomic_write_text

    nb = nbformat.read(path, as_version=4)
    os.environ["SEWNB_MODE"] = mode  # inherited by the kernel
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
    seconds = time.perf_counter() - t0
    out_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out_dir / path.name, nbformat.writes(nb))
    html, _ = HTMLExporter().from_notebook_node(nb)
    atomic_write_text(out_dir / (path.stem + ".html"), html)
    keys = []
    for cell in nb.cells:
        for o in cell.get("outputs", []):
            if o.get("output_type") == "stream":
                keys += KEY_RE.findall(o.get("text", ""))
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

"""Does GarmentCode's own reader (pygarment 2.0.2) agree with specs written by sewnb?

Run with sewnb's venv; pygarment lives in a separate venv outside the repo (sewnb never
imports it)::

    python3 -m venv /tmp/pyg
    /tmp/pyg/bin/pip install --no-deps pygarment==2.0.2
    /tmp/pyg/bin/pip install "numpy<2" scipy svgpathtools svgwrite pyyaml
    .venv/bin/python benchmarks/check_pygarment.py --pyg-python /tmp/pyg/bin/python [SPEC_OR_DIR ...]

Without paths it checks the real specs in shared/data (gcd_samples + garmentcode_assets).
Each spec is read by sewnb and written by ``save_pattern``; then pygarment's
``pattern.core.BasicPattern`` loads the written file in a subprocess, and we compare

- every vertex's ``BasicPattern._point_in_3D`` with sewnb's ``Panel.to_world`` (tol 1e-4 cm);
- that no edge loop was re-normalised (edges stay ``[i, (i+1) % n]`` in the same order, no
  normalisation warning printed, vertices unchanged);
- every edge's curve, built as GarmentCode's simulator mesher builds it (:func:`sim_curve`,
  svgpathtools), against sewnb's ``curve_points`` at the same parameter (tol 1e-4 cm); this
  checks the sign conventions and the SVG arc radius scaling independently of sewnb.

It also counts panels whose Euler angles read differently as Rx·Ry·Rz (``ambiguous_rotations``,
informational: docs/ARCHITECTURE.md §3 asks writers to avoid them).

Exit code 0 when all agree. ``--json FILE`` writes the numbers.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

T_CHECK = [0.0, 0.25, 0.5, 0.75, 1.0]
TOL_CM = 1e-4


# ---------------------------------------------------------------------- pygarment side
def _c_to_xy(z):
    return [z.real, z.imag]


def sim_curve(edge, vertices):
    """The svgpathtools curve of an edge exactly as GarmentCode's simulator mesher builds it
    (``meshgen/boxmeshgen.py`` ``Edge.init_curve`` in pygarment 2.0.2: no y-flip, sweep = right).

    That module cannot be imported from the wheel (it imports ``pygarment.pattern`` and igl,
    CGAL, pyrender), so its few lines are restated here on top of pygarment's own
    ``pattern.utils.rel_to_abs_2d`` and svgpathtools. (``BasicPattern._edge_as_curve`` is
    an SVG drawing helper: it flips y and calls a method only ``VisPattern`` defines.)
    """
    import svgpathtools as svgpath
    from pattern import utils as pat_utils

    start, end = vertices[edge["endpoints"][0]], vertices[edge["endpoints"][1]]
    cv = edge.get("curvature")
    if cv is None:
        return svgpath.Line(*pat_utils.list_to_c([start, end]))
    if isinstance(cv, list) or cv["type"] == "quadratic":
        cp = pat_utils.rel_to_abs_2d(start, end, cv if isinstance(cv, list) else cv["params"][0])
        return svgpath.QuadraticBezier(*pat_utils.list_to_c([start, cp, end]))
    if cv["type"] == "circle":
        radius, large_arc, right = cv["params"]
        return svgpath.Arc(pat_utils.list_to_c(start), radius + 1j * radius, rotation=0,
                           large_arc=large_arc, sweep=right, end=pat_utils.list_to_c(end))
    cps = [pat_utils.rel_to_abs_2d(start, end, p) for p in cv["params"]]
    return svgpath.CubicBezier(*pat_utils.list_to_c([start, *cps, end]))


def worker(folder: str) -> int:
    """Runs under pygarment's interpreter: no sewnb import here."""
    import numpy as np
    from pattern.core import BasicPattern

    results = {}
    for spec in sorted(Path(folder).glob("*_specification.json")):
        log = io.StringIO()
        with contextlib.redirect_stdout(log):
            bp = BasicPattern(str(spec))
        raw = json.loads(spec.read_text())
        out = {"renormalised": "normaliz" in log.getvalue().lower(), "panels": {}}
        for name, panel in bp.pattern["panels"].items():
            verts = np.array(panel["vertices"], dtype=float)
            world = [np.asarray(bp._point_in_3D(v, panel["rotation"], panel["translation"])).ravel().tolist()
                     for v in verts]  # np.matrix inside: flatten
            same_loop = [e["endpoints"] for e in panel["edges"]] == \
                [e["endpoints"] for e in raw["pattern"]["panels"][name]["edges"]]
            same_verts = np.allclose(verts, np.array(raw["pattern"]["panels"][name]["vertices"]), atol=0)
            curves = [[_c_to_xy(sim_curve(e, verts).point(tt)) for tt in T_CHECK] for e in panel["edges"]]
            out["panels"][name] = {"world": world, "same_loop": bool(same_loop),
                                   "same_vertices": bool(same_verts), "curves": curves}
        results[spec.name] = out
    (Path(folder) / "pygarment_results.json").write_text(json.dumps(results))
    return 0


# ---------------------------------------------------------------------- sewnb side
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("paths", nargs="*")
    ap.add_argument("--pyg-python", default="/tmp/pyg/bin/python")
    ap.add_argument("--json", default=None)
    ap.add_argument("--worker", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        return worker(args.worker)

    import numpy as np
    from scipy.spatial.transform import Rotation

    from sewnb.core.config import shared_data_dir
    from sewnb.core.report import emit
    from sewnb.pattern import load_pattern, save_pattern
    from sewnb.pattern.folders import find_specs
    from sewnb.pattern.geometry import curve_points

    paths = args.paths
    if not paths:
        shared = shared_data_dir()
        if shared is None:
            print("no paths given and shared/data is absent", file=sys.stderr)
            return 2
        paths = [str(shared / "gcd_samples"), str(shared / "garmentcode_assets")]
    if not Path(args.pyg_python).exists():
        print(f"pygarment interpreter {args.pyg_python} not found (see the module docstring)", file=sys.stderr)
        return 2
    specs = find_specs(*paths)
    with tempfile.TemporaryDirectory(prefix="sewnb_pyg_") as tmp:
        patterns = {}
        for i, f in enumerate(specs):
            p = load_pattern(f)
            fname = f"{i:04d}_{p.name}_specification.json"
            save_pattern(p, Path(tmp) / fname)
            patterns[fname] = (f, p)
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        subprocess.run([args.pyg_python, os.path.abspath(__file__), "--worker", tmp], check=True, env=env,
                       cwd=tmp)
        results = json.loads((Path(tmp) / "pygarment_results.json").read_text())

    n_vert = n_edge = bad_files = renorm = loop_changed = ambiguous = 0
    worst_vert = worst_curve = 0.0
    for fname, (src, p) in patterns.items():
        r = results[fname]
        ok = not r["renormalised"]
        renorm += r["renormalised"]
        for name, panel in p.panels.items():
            q = r["panels"][name]
            # docs/ARCHITECTURE.md §3: R = Rz·Ry·Rx (extrinsic 'xyz'); a rotation that differs under the other
            # reading (Rx·Ry·Rz, intrinsic 'XYZ') is ambiguous between GarmentCode's conventions
            intrinsic = Rotation.from_euler("XYZ", panel.rotation, degrees=True).as_matrix()
            ambiguous += not np.allclose(panel.rotation_matrix(), intrinsic, atol=1e-9)
            world = panel.to_world(panel.endpoints())
            dv = float(np.abs(world - np.array(q["world"])).max())
            worst_vert = max(worst_vert, dv)
            n_vert += len(world)
            loop_ok = q["same_loop"] and q["same_vertices"]
            loop_changed += not loop_ok
            for i, e in enumerate(panel.edges):
                s, t = panel.edge_ends(i)
                ours = curve_points(e.kind, e.params_array(), s, t, T_CHECK)
                dc = float(np.abs(ours - np.array(q["curves"][i])).max())
                worst_curve = max(worst_curve, dc)
                n_edge += 1
                ok &= dc <= TOL_CM
            ok &= dv <= TOL_CM and loop_ok
        if not ok:
            bad_files += 1
            print(f"disagreement: {src}", file=sys.stderr)
    rows = [{"specs": len(patterns), "vertices": n_vert, "edges": n_edge,
             "max_vertex_err_cm": worst_vert, "max_curve_err_cm": worst_curve,
             "renormalised_files": renorm, "changed_loops": loop_changed, "disagreeing_files": bad_files,
             "ambiguous_rotations": ambiguous}]
    emit(rows, title="pygarment 2.0.2 BasicPattern vs sewnb (specs written by sewnb)", json_path=args.json,
         digits=6)
    return 0 if bad_files == 0 else 1


if __name__ == "__main__":
    sys.exit(main())

"""``python -m sewnb drape --data DIR``: drape every pattern of a GCD-layout folder in parallel,
write the draped meshes and the draping-success report (per failure kind).

With ``--out``, each finished sample's report row is also written (atomically) next to its mesh,
as ``<name>/<name>_drape.json`` with the full drape configuration and body it was draped with; a
later run with the same configuration, body, drape code and ``--out`` reuses those rows instead of draping
again (``--no-resume``: drape everything), so a killed run of hundreds of garments goes on where
it stopped, and two processes can share a folder's samples. ``--rows DIR`` keeps those rows in a
folder of their own (without ``--out``, no meshes are written): small files that can be kept with
the repository (``benchmarks/results/``), so that a later run resumes a run of hours, or pairs
its own run with them (``benchmarks/bench_dsr.py --baseline``), without draping them again."""
from __future__ import annotations

MIN_RESOLUTION_CM = 0.25  # the finest triangle size the command accepts


def register(sub):
    import argparse

    from ._common import add_json_option

    p = sub.add_parser("drape", help="drape a folder of GarmentCode specs; report the draping success rate")
    p.add_argument("--data", required=True, help="folder with rand_*/rand_*_specification.json (or *.json)")
    p.add_argument("--out", default=None, help="write <name>/<name>_sim.ply meshes here")
    p.add_argument("--rows", default=None,
                   help="save (and resume from) each sample's report row here instead of in --out; "
                        "without --out, no meshes are written")
    p.add_argument("--workers", type=int, default=1, help="parallel processes")
    p.add_argument("--limit", type=int, default=None, help="only the first N patterns (sorted)")
    p.add_argument("--resolution", type=float, default=2.0, help="triangle size, cm")
    p.add_argument("--max-frames", type=int, default=None)
    p.add_argument("--prewrap", action=argparse.BooleanOptionalAction, default=None,
                   help="wrap the flat panels around the body before draping (default: DrapeConfig.prewrap)")
    p.add_argument("--weld-distance", type=float, default=None,
                   help="cm: weld stitched pairs closer than this (0: seams stay constraints; default: DrapeConfig)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a DrapeConfig field (repeatable), e.g. --set dt=0.01 --set friction=0.3")
    p.add_argument("--body", default=None, help="mean_all (default), a measurements YAML or an OBJ body")
    p.add_argument("--quiet", action="store_true", help="print only the summary")
    p.add_argument("--no-resume", action="store_true",
                   help="with --out or --rows: drape every sample again, ignoring the rows earlier runs left there")
    add_json_option(p)
    p.set_defaults(func=run)


def drape_specs(data) -> list:
    """The spec files ``--data`` names (:func:`sewnb.pattern.folders.find_specs`); none is an error."""
    from ..core.errors import ConfigError
    from ..pattern.folders import find_specs

    specs = find_specs(data)
    if not specs:
        raise ConfigError("no GarmentCode spec files (*_specification.json, or *.json with a 'pattern') found",
                          file=str(data))
    return specs


def _work(job):
    import os

    os.environ.setdefault("SEWNB_THREADS", "1")
    import torch

    torch.set_num_threads(1)
    from ..sim.body import load_body
    from ..sim.config import DrapeConfig
    from ..sim.dsr import drape_file

    path, body_spec, cfg_kw, out, rows, run_key = job
    row = drape_file(path, load_body(body_spec), DrapeConfig(**cfg_kw), out)
    if rows is not None:
        import json

        from ..core.fileio import atomic_write_json

        # numpy scalars as plain numbers; the row as it will be read back
        row = json.loads(json.dumps(row, default=lambda o: o.item() if hasattr(o, "item") else str(o)))
        atomic_write_json(_row_path(rows, row["name"]), {"run": run_key, "row": row})
    return row


def _row_path(out, name: str):
    from pathlib import Path

    return Path(out) / name / f"{name}_drape.json"


# what a drape's outcome depends on: the sim modules it runs (not the renderer, the energy or the body fit)
_CODE = ("sdf_grid.py", "mesh_body.py", "body.py", "panel_mesh.py", "placement.py", "prewrap.py", "config.py",
         "elastic.py", "weld.py", "cloth.py", "drape.py", "dsr.py", "../core/unionfind.py")


def _run_key(body_spec, cfg_kw) -> dict:
    """What a saved row was draped with: every DrapeConfig field, the body argument, and a sha256 of
    the drape code's sources (a row from other code is not reused); as JSON reads it back (tuples
    become lists), so it compares equal to a stored one."""
    import hashlib
    import json
    from dataclasses import asdict
    from pathlib import Path

    from ..sim.config import DrapeConfig

    root = Path(__file__).resolve().parents[1] / "sim"
    code = hashlib.sha256(b"".join((root / f).read_bytes() for f in _CODE)).hexdigest()
    key = {"body": body_spec or "mean_all", "config": asdict(DrapeConfig(**cfg_kw)), "code": code}
    return json.loads(json.dumps(key))


def saved_row(out, spec, run_key: dict) -> dict | None:
    """The row an earlier run with the same ``run_key`` (:func:`_run_key`) wrote for ``spec``, if any."""
    import json

    from ..sim.dsr import sample_name

    f = _row_path(out, sample_name(spec))
    try:
        saved = json.loads(f.read_text())
    except (OSError, ValueError):
        return None
    return saved.get("row") if isinstance(saved, dict) and saved.get("run") == run_key else None


def table_row(r: dict) -> dict:
    """A sample's row as the ``drape`` table prints it (``failures`` joined by commas, ``-`` for none)."""
    return {"name": r["name"], "panels": r.get("panels", -1), "vertices": r.get("vertices", 0),
            "frames": r.get("frames", 0), "seconds": r.get("seconds", 0.0),
            "body_edges": r.get("body_edges", -1), "self_edges": r.get("self_edges", -1),
            "self_edges_start": r.get("self_edges_start", -1),
            "seam_gap": round(float(r.get("seam_gap_max", float("nan"))), 3),
            "seam_gap_closed": round(float(r.get("seam_gap_closed", float("nan"))), 3),
            "drop_cm": r.get("drop_cm", float("nan")), "contact": r.get("contact", float("nan")),
            "failures": ",".join(r.get("failures", [])) or "-"}


_PER_SAMPLE = ("failures", "seconds", "drop_cm", "contact", "body_edges", "self_edges", "self_edges_start",
               "seam_gap", "seam_gap_closed", "frames")


def flat_rows(rows) -> dict:
    """The per-sample part of ``drape --json``: ``sample/<name>/<key>`` for the table's columns and
    the body-crossing edges per region (what ``benchmarks/bench_dsr.py`` reads)."""
    from ..sim.dsr import REGIONS

    out = {}
    for r in rows:
        t = table_row(r)
        out.update({f"sample/{r['name']}/{k}": t[k] for k in _PER_SAMPLE})
        out.update({f"sample/{r['name']}/body_edges_{g}": r[f"body_edges_{g}"]
                    for g in REGIONS if f"body_edges_{g}" in r})
    return out


def read_rows(rows_dir) -> list[dict]:
    """The rows a ``drape --rows`` (or ``--out``) folder holds, sorted by name, whatever they were
    draped with; a file that is not such a row, or a folder with none, is a ConfigError naming it."""
    import json
    from pathlib import Path

    from ..core.errors import ConfigError

    files = sorted(Path(rows_dir).glob("*/*_drape.json"))
    if not files:
        raise ConfigError("no <name>/<name>_drape.json rows found", file=str(rows_dir))
    rows = []
    for f in files:
        try:
            rows.append(json.loads(f.read_text())["row"])
        except (ValueError, KeyError, TypeError) as e:
            raise ConfigError(f"not a drape row ({type(e).__name__}: {e})", file=str(f)) from e
    return rows


def drape_all(specs, body_spec, cfg_kw: dict, out=None, rows_dir=None, workers: int = 1, resume: bool = True,
              desc: str = "drape") -> list[dict]:
    """Drape every spec of ``specs`` (in ``workers`` processes) with ``DrapeConfig(**cfg_kw)`` on the
    body ``body_spec``; returns one row per spec, in order. Rows an earlier run with the same
    configuration left in ``rows_dir`` are reused (``resume``); meshes go to ``out`` when given."""
    import multiprocessing as mp

    from tqdm.auto import tqdm

    run_key = _run_key(body_spec, cfg_kw)  # once: it reads the drape code's sources
    done = {}
    if rows_dir is not None and resume:
        done = {i: r for i, s in enumerate(specs) if (r := saved_row(rows_dir, s, run_key)) is not None}
        if done:
            print(f"resuming: {len(done)} of {len(specs)} samples were draped with this configuration in {rows_dir}")
    jobs = [(str(s), body_spec, cfg_kw, out, rows_dir, run_key) for i, s in enumerate(specs) if i not in done]
    if jobs:  # build and cache the SDF grids once, before the workers: the body and the one pants get
        from ..sim.body import drape_body, load_body
        from ..sim.config import DrapeConfig

        body = load_body(body_spec)
        body.grid(1.0)
        drape_body(["pant"], body, DrapeConfig(**cfg_kw).pants_apart).grid(1.0)
    if workers > 1 and len(jobs) > 1:
        with mp.get_context("spawn").Pool(workers) as pool:
            new = list(tqdm(pool.imap(_work, jobs), total=len(jobs), desc=desc))
    else:
        new = [_work(j) for j in tqdm(jobs, desc=desc)]
    it = iter(new)
    return [done[i] if i in done else next(it) for i in range(len(specs))]


def check_drape_options(args) -> None:
    """``--resolution``, ``--limit``, ``--max-frames`` and ``--workers`` as ``drape`` and ``pairs`` accept them."""
    from ..core.errors import ConfigError

    if not MIN_RESOLUTION_CM <= args.resolution < float("inf"):  # a finer grid meshes for hours
        raise ConfigError(f"--resolution must be at least {MIN_RESOLUTION_CM} cm, got {args.resolution}")
    for name in ("limit", "max_frames", "workers"):
        if getattr(args, name) is not None and getattr(args, name) < 1:
            raise ConfigError(f"--{name.replace('_', '-')} must be at least 1, got {getattr(args, name)}")


def run(args) -> int:
    from ..core import config
    from ..core.errors import ConfigError
    from ..core.report import emit
    from ..sim.body import load_body
    from ..sim.dsr import summarize

    config.setup(0, verbose=False)
    check_drape_options(args)
    specs = drape_specs(args.data)[: args.limit]
    load_body(args.body)  # a body that cannot be read fails here, before any work
    cfg_kw = {"resolution": args.resolution}
    if args.max_frames:
        cfg_kw["max_frames"] = args.max_frames
    from dataclasses import fields
    from fractions import Fraction

    from ..sim.config import DrapeConfig

    types = {f.name: f.type for f in fields(DrapeConfig)}
    for kv in args.set:
        k, _, v = kv.partition("=")
        if k not in types:
            raise ConfigError(f"--set: unknown DrapeConfig field {k!r}; known: {sorted(types)}")
        try:
            cfg_kw[k] = (v.lower() in ("1", "true", "yes")) if types[k] in (bool, "bool") else (
                int(v) if types[k] in (int, "int") else float(Fraction(v)))
        except ValueError as e:
            raise ConfigError(f"--set {kv}: {e}") from e
    if args.prewrap is not None:
        cfg_kw["prewrap"] = args.prewrap
    if args.weld_distance is not None:
        cfg_kw["weld_distance"] = args.weld_distance
    rows_dir = args.rows if args.rows is not None else args.out
    rows = drape_all(specs, args.body, cfg_kw, args.out, rows_dir, args.workers, resume=not args.no_resume)
    table = [table_row(r) for r in rows]
    s = summarize(rows)
    if not args.quiet:
        emit(table, title=f"drape: {args.data}")
    emit([{"metric": k, "value": v} for k, v in s.items()], title="draping success rate (DSR)",
         json_path=args.json, key="metric", extra=flat_rows(rows))
    unbuilt = [r for r in rows if "build" in r.get("failures", [])]
    for r in unbuilt:  # a spec that could not be read or triangulated: say why, here
        print(f"not built: {r['name']}: {r.get('error', '?')}")
    return 0

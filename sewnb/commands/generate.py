"""``python -m sewnb generate --n N --seed S --out DIR [--workers K]``: a GCD-layout dataset of
generated garments (spec JSON + design and body YAML per id, plus ``sewnb_split.json``).

Deterministic per (seed, index) whatever the worker count; resumable (ids whose spec exists
are skipped); every file written atomically; garments are validated as they are made.
"""
from __future__ import annotations

SPLIT_FILE = "sewnb_split.json"
SPLIT = (("train", 0.8), ("validation", 0.1), ("test", 0.1))


def register(sub):
    from ._common import add_json_option

    p = sub.add_parser("generate", help="generate garments in GarmentCodeData layout")
    p.add_argument("--n", type=int, required=True, help="number of garments")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    p.add_argument("--family", default=None, choices=("dress", "top", "skirt", "pants", "jumpsuit"),
                   help="only this family (default: GCD's mix)")
    p.add_argument("--random-bodies", action="store_true", help="sample a body per garment (default mean_all)")
    p.add_argument("--start", type=int, default=0, help="first index (ids are <prefix>_<seed>_<index>)")
    add_json_option(p)
    p.set_defaults(func=run)


def garment_id(seed: int, index: int) -> str:
    return f"sewnb_{seed}_{index:06d}"


def split_of(seed: int, index: int) -> str:
    """train / validation / test (80/10/10), a pure function of (seed, index)."""
    import numpy as np

    u = np.random.default_rng([seed, index, 1]).random()
    acc = 0.0
    for name, frac in SPLIT:
        acc += frac
        if u < acc:
            return name
    return SPLIT[-1][0]


def make_one(job) -> tuple[str, str, int]:
    """Generate and write garment ``index``; returns ``(id, status, n_problems)``."""
    from pathlib import Path

    import numpy as np

    from ..garments.assemble import generate_garment, resolve_design
    from ..garments.body_measurements import mean_body, sample_body, save_body
    from ..garments.design import sample_design, save_design
    from ..pattern import save_pattern

    out, seed, index, family, random_bodies = job
    sid = garment_id(seed, index)
    folder = Path(out) / sid
    spec = folder / f"{sid}_specification.json"
    if spec.is_file():
        return sid, "skipped", 0
    rng = np.random.default_rng([seed, index])
    design = resolve_design(sample_design(rng, family))
    body = sample_body(rng) if random_bodies else mean_body()
    pattern = generate_garment(design["meta"]["family"], design, body, name=sid)
    problems = pattern.validate()
    save_design(design, folder / f"{sid}_design_params.yaml")
    save_body(body, folder / f"{sid}_body_measurements.yaml")
    save_pattern(pattern, spec)  # last: its presence marks the garment complete
    return sid, "written", len(problems)


def generate(out, n: int, seed: int = 0, workers: int | None = None, family: str | None = None,
             random_bodies: bool = False, start: int = 0, progress: bool = True) -> dict:
    """Write garments ``start .. start+n-1`` and the split file; returns counts."""
    import os
    import time
    from multiprocessing import get_context
    from pathlib import Path

    from tqdm.auto import tqdm

    from ..core.fileio import atomic_write_json

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.time()
    for stale in out.rglob(".*.tmp"):  # left by a killed run's atomic writes
        if stale.stat().st_mtime < started:
            stale.unlink(missing_ok=True)
    # the split first: it depends only on (seed, index), so a killed run leaves the same split file
    # an uninterrupted one writes, and no garment of a resumed run can land in another split
    split_path = out / SPLIT_FILE
    split = {name: [] for name, _ in SPLIT}
    if split_path.is_file():  # keep ids of earlier runs in the same folder
        from ..pattern.folders import read_split

        for k, v in read_split(split_path).items():
            split[k] = list(v)
    known = {s for v in split.values() for s in v}
    for i in range(start, start + n):
        if (sid := garment_id(seed, i)) not in known:
            split[split_of(seed, i)].append(sid)
    atomic_write_json(split_path, {k: sorted(v) for k, v in split.items()})
    jobs = [(str(out), seed, i, family, random_bodies) for i in range(start, start + n)]
    workers = max(1, min(workers or os.cpu_count() or 1, n))
    bar = dict(total=n, desc="generate", unit="garment", disable=not progress)
    if workers > 1:
        with get_context("spawn").Pool(workers) as pool:
            results = list(tqdm(pool.imap(make_one, jobs, chunksize=max(1, min(64, n // (4 * workers) or 1))), **bar))
    else:
        results = [make_one(j) for j in tqdm(jobs, **bar)]
    _record_run(out, dict(n=n, seed=seed, family=family, random_bodies=random_bodies, start=start))
    return {"written": sum(r[1] == "written" for r in results), "skipped": sum(r[1] == "skipped" for r in results),
            "invalid": sum(r[2] > 0 for r in results), **{f"split {k}": len(v) for k, v in split.items()}}


RUNS_FILE = "sewnb_generate.json"


def _record_run(out, params: dict) -> None:
    """Append this run's arguments (and the command line that reproduces it; the output path is
    left as ``<this folder>`` so the file does not depend on where the folder lives) to
    ``OUT/sewnb_generate.json``, so a checkpoint trained on the folder can record how its data was
    made."""
    from ..core.fileio import atomic_write_json

    runs = read_runs(out)
    cmd = f"python -m sewnb generate --n {params['n']} --seed {params['seed']} --out <this folder>"
    cmd += "".join([f" --family {params['family']}" if params["family"] else "",
                    " --random-bodies" if params["random_bodies"] else "",
                    f" --start {params['start']}" if params["start"] else ""])
    if not any(r.get("command") == cmd for r in runs):
        runs.append({**params, "command": cmd})
    atomic_write_json(out / RUNS_FILE, {"runs": runs})


def read_runs(folder) -> list[dict]:
    """The generate runs recorded in a data folder (empty for real GCD folders)."""
    import json
    from pathlib import Path

    path = Path(folder) / RUNS_FILE
    return json.loads(path.read_text())["runs"] if path.is_file() else []


def run(args) -> int:
    import time

    from ..core.errors import ConfigError
    from ..core.report import emit

    if args.n < 1:
        raise ConfigError(f"--n must be at least 1, got {args.n}")
    t0 = time.perf_counter()
    counts = generate(args.out, args.n, args.seed, args.workers, args.family, args.random_bodies, args.start)
    counts["seconds"] = time.perf_counter() - t0
    emit([{"item": k, "value": v} for k, v in counts.items()], title=f"generate → {args.out}",
         json_path=args.json, key="item")
    return 1 if counts["invalid"] else 0

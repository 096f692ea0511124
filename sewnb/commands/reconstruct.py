"""``python -m sewnb reconstruct --data DIR --out OUT [--checkpoint NAME]``: VAE round trip of garments.

Every panel of every garment is encoded, decoded and meshed (:mod:`sewnb.implicit.evaluate`), converted back
to a GarmentCode panel (edges fitted to line / Bézier / arc, :func:`sewnb.implicit.meshing.mesh_to_panel`)
with the original name, placement, label and loop direction, and written as a GCD-layout spec
``OUT/<garment>/<garment>_specification.json`` so any tool can compare it with the original.
Stitches are carried over: each stitched original edge maps to the decoded edge of the same panel
whose midpoint is nearest (cm); panels that fail to decode keep their original outline and are
listed in ``OUT/reconstruct_report.json``, with the stitches that could not be mapped one-to-one
(a decoded panel with too few edges; see :func:`sewnb.implicit.roundtrip.rebuild`).

Every written spec passes ``validate``. A fitted curve that makes a decoded outline cross itself is
made straight (:func:`sewnb.implicit.meshing.untangle`; counted as ``straightened``); a garment
that is still invalid after that (corners that cross, :func:`sewnb.implicit.roundtrip.written_problems`)
is not written: it is named with its input file, panel and edge in the report's ``not_written``
and in the summary, and the exit code is 1.

Every spec is read and checked as ``validate`` checks it (:func:`sewnb.pattern.gcio.load_valid_pattern`):
an invalid one (a stitch to a missing edge or panel, a degenerate or self-crossing panel) is
skipped, named in the report's ``bad_files`` and counted, the others go on, and the exit code is 1.
Garments are processed in chunks of ``--chunk`` and each spec is written atomically, so a killed run
resumes where it stopped: garments whose spec is already in ``OUT`` are skipped (the report covers the
garments of this run). The input's split file is copied, so ``OUT`` keeps the input's splits (the
stitch model trains on the round-trip edges of the train split and is scored on those of the test split).
"""
from __future__ import annotations


def register(sub):
    from ._common import add_json_option

    p = sub.add_parser("reconstruct", help="encode + decode + mesh every panel; write GCD-layout specs")
    p.add_argument("--data", required=True, help="GCD-layout folder")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--checkpoint", default="vae_tutorial")
    p.add_argument("--split", default="all", help="all | train | val | test | auto")
    p.add_argument("--limit", type=int, default=None, help="at most this many garments")
    p.add_argument("--batch", type=int, default=16, help="panels meshed per batch")
    p.add_argument("--chunk", type=int, default=25, help="garments decoded and written per chunk")
    p.add_argument("--resolution", type=int, default=None, help="meshing grid resolution (default: the evaluation's)")
    add_json_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    import shutil
    from pathlib import Path

    from tqdm.auto import tqdm

    from ..core import config
    from ..core.errors import ConfigError, PatternError
    from ..core.fileio import atomic_write_json
    from ..core.report import emit
    from ..implicit import evaluate as vae_eval
    from ..implicit.roundtrip import decode_garments, rebuild, written_problems
    from ..pattern import save_pattern
    from ..pattern.folders import find_split_file, spec_id
    from ..pattern.gcio import load_valid_pattern
    from .evaluate import resolve_split

    config.setup(0)
    model, info = vae_eval.load_vae(args.checkpoint)
    split, files = resolve_split(args.data, args.split)
    files = files[: args.limit]
    if not files:
        raise ConfigError(f"no GarmentCode spec files in the {split} split", file=str(args.data))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    split_file = find_split_file(args.data)
    if split_file is not None and not (out / split_file.name).is_file():
        shutil.copyfile(split_file, out / split_file.name)
    todo = [f for f in files if not (out / spec_id(f) / f"{spec_id(f)}_specification.json").is_file()]
    mesh_kw = {"resolution": args.resolution} if args.resolution else None
    rows, failed, dropped, bad, not_written, n_written, n_panels, n_stitches = [], [], [], [], [], 0, 0, 0
    for c in tqdm(range(0, len(todo), max(1, args.chunk)), desc="reconstruct", unit="chunk"):
        patterns = []
        for f in todo[c: c + max(1, args.chunk)]:
            try:  # a broken spec is reported and skipped; the others go on
                patterns.append(load_valid_pattern(f))
            except PatternError as e:
                bad.append({"file": str(f), "error": str(e)})
                print(f"skipped: {e}")
        if not patterns:
            continue
        r, decoded, f = decode_garments(model, info, patterns, args.batch, mesh_kw)
        rows += r
        failed += f
        for pat, panels in zip(patterns, decoded):
            rebuilt, lost = rebuild(pat, panels)
            spec = out / pat.name / f"{pat.name}_specification.json"
            problems = written_problems(rebuilt, spec)
            if problems:  # still invalid after untangling: named and counted, never written
                first = problems[0]
                e = PatternError(f"decoded garment not written: {first.message}"
                                 + (f" (and {len(problems) - 1} more problem(s))" if len(problems) > 1 else ""),
                                 file=pat.meta.get("source", pat.name), panel=first.panel, edge=first.edge,
                                 kind=first.kind)
                not_written.append({"file": e.file, "pattern": pat.name, "panel": e.panel, "edge": e.edge,
                                    "kind": e.kind, "error": str(e)})
                print(f"not written: {e}")
                continue
            save_pattern(rebuilt, spec)
            dropped += [{"pattern": pat.name, **d} for d in lost]
            n_written += 1
            n_panels += pat.n_panels
            n_stitches += len(pat.stitches)
    n_straight = sum(r.get("straightened", 0) for r in rows)
    atomic_write_json(out / "reconstruct_report.json", {"checkpoint": args.checkpoint, "data": str(args.data),
                                                        "split": split, "n_garments": n_written,
                                                        "n_skipped": len(files) - len(todo),
                                                        "n_panels": n_panels, "n_straightened": n_straight,
                                                        "failed": failed, "bad_files": bad,
                                                        "not_written": not_written, "dropped_stitches": dropped})
    summary = vae_eval.summarize(rows) if rows else []
    emit(summary, f"reconstructed {n_written} garments ({n_panels} panels, {len(failed)} failed, "
         f"{n_straight} curves straightened, {len(dropped)} of {n_stitches} stitches dropped; "
         f"{len(files) - len(todo)} already there; {len(bad)} invalid spec(s) skipped; "
         f"{len(not_written)} garment(s) not written, invalid after decoding) -> {out}", args.json, key="group")
    return 1 if bad or not_written else 0

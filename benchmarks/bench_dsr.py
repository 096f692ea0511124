"""Draping success rate per garment family, from a ``python -m sewnb drape --json`` result.

    SEWNB_THREADS=1 .venv/bin/python -m sewnb drape --data DIR --json dsr.json
    .venv/bin/python benchmarks/bench_dsr.py --data DIR --json dsr.json [--json part2.json] [--out family.json]

The family of a sample is ``design.meta.family`` of its ``*_design_params.yaml`` (sewnb's
generator) or, for GarmentCodeData samples (specification only), guessed from panel names:
pants panels -> ``pants`` (``jumpsuit`` with a bodice), a bodice (``*torso``) with a skirt ->
``dress``, a bodice alone -> ``top``, otherwise ``skirt``. Prints samples, successes and the
count of each failure kind per family (a sample may fail several ways), each body-penetration
failure under the body region holding most of its crossing edges (``pen_<region>``, by
``sewnb.sim.dsr.main_region`` as ``sewnb.sim.dsr.summarize`` files them), and the median seconds per
garment. Later ``--json`` files override earlier ones sample by sample (a re-run of some samples
replaces their rows). Reports that have ``self_edges_start`` (the cloth's self-crossings after the
pre-wrap, before the first frame) also get the DSR per bin of it.

``--json`` and ``--baseline`` also take a ``drape --rows`` folder (``benchmarks/results/`` keeps
measured runs that way). ``--baseline F`` (repeatable like ``--json``) compares the run with another
one of the same samples, garment by garment: per family, how many succeed in both, only in the run
(gained) or only in the baseline (lost), and the two-sided exact McNemar p-value (a sign test on the
gained and lost). A drape is chaotic: a 1e-6 change of gravity flipped 4 of 60 GCD garments (2 each
way; benchmarks/RESULTS.md, "Drape"), so a change is evidence only where its gains and losses are lopsided, not where
the totals differ by a few.
"""
from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from sewnb.core.report import emit
from sewnb.sim.dsr import KINDS, REGIONS, main_region


def family_of(spec: Path) -> str:
    dp = next(iter(spec.parent.glob("*_design_params.yaml")), None)
    if dp is not None:
        import yaml

        try:
            fam = (yaml.safe_load(dp.read_text()) or {}).get("design", {}).get("meta", {}).get("family")
            if fam:
                return str(fam)
        except yaml.YAMLError:
            pass
    names = [n.lower() for n in json.loads(spec.read_text()).get("pattern", {}).get("panels", {})]
    pants = any("pant" in n for n in names)
    torso = any("torso" in n for n in names)
    skirt = any("skirt" in n for n in names)
    if pants:
        return "jumpsuit" if torso else "pants"
    if torso:
        return "dress" if skirt else "top"
    return "skirt"


def read_reports(paths) -> dict:
    """The flat results of ``drape --json`` files, or of ``drape --rows`` folders (the per-sample rows,
    as a run in progress or one kept in ``benchmarks/results/`` holds them), later ones overriding
    earlier ones."""
    from sewnb.commands.drape import flat_rows, read_rows

    res = {}
    for j in paths:
        res.update(flat_rows(read_rows(j)) if Path(j).is_dir() else json.loads(Path(j).read_text()))
    return res


def outcomes(res: dict) -> dict[str, bool]:
    """Sample name -> succeeded."""
    return {k.split("/")[1]: v in ("-", "") for k, v in res.items()
            if k.startswith("sample/") and k.endswith("/failures")}


def paired(run: dict, base: dict, fam: dict) -> list[dict]:
    """Per family (and ``all``) over the samples in both runs: succeeded in both, gained (only in
    ``run``), lost (only in ``base``), and the exact two-sided McNemar p-value of gained vs lost."""
    from scipy.stats import binomtest

    common = sorted(set(run) & set(base))
    table = []
    for f in [*sorted({fam.get(n, "?") for n in common}), "all"]:
        names = [n for n in common if f == "all" or fam.get(n, "?") == f]
        gained = sum(run[n] and not base[n] for n in names)
        lost = sum(base[n] and not run[n] for n in names)
        p = binomtest(gained, gained + lost).pvalue if gained + lost else 1.0
        table.append({"family": f, "samples": len(names), "both": sum(run[n] and base[n] for n in names),
                      "gained": gained, "lost": lost, "mcnemar_p": float(p)})
    return table


START_BINS = (0, 1, 51, 151)  # self-crossing edges where the drape started: 0, 1-50, 51-150, > 150


def by_start_crossings(res: dict) -> list[dict]:
    """Samples and successes per bin of :data:`START_BINS` of ``self_edges_start`` (the cloth's
    self-crossings after the pre-wrap, before the first frame); empty for reports without it."""
    ok = outcomes(res)
    start = {n: float(res[f"sample/{n}/self_edges_start"]) for n in ok if f"sample/{n}/self_edges_start" in res}
    table = []
    for i, lo in enumerate(START_BINS):
        hi = START_BINS[i + 1] if i + 1 < len(START_BINS) else None
        names = [n for n, v in start.items() if v >= lo and (hi is None or v < hi)]
        label = f">= {lo}" if hi is None else (f"{lo}" if hi == lo + 1 else f"{lo}-{hi - 1}")
        n_ok = sum(ok[n] for n in names)
        table.append({"start_crossings": label, "samples": len(names), "succeeded": n_ok,
                      "dsr": n_ok / len(names) if names else float("nan")})
    return table if start else []


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", required=True, help="the folder given to 'sewnb drape --data'")
    ap.add_argument("--json", required=True, action="append",
                    help="the file given to 'sewnb drape --json', or a '--rows' folder "
                         "(repeatable: a run split in parts)")
    ap.add_argument("--out", default=None, help="also write the per-family numbers as flat JSON")
    ap.add_argument("--baseline", action="append", default=None,
                    help="a 'sewnb drape --json' file or '--rows' folder of another run of the same samples "
                         "(repeatable): print the garments gained and lost against it")
    args = ap.parse_args(argv)
    from sewnb.commands.drape import drape_specs

    res = read_reports(args.json)
    fam = {}
    for s in drape_specs(args.data):
        name = s.parent.name if s.name.endswith("_specification.json") else s.stem
        fam[name] = family_of(s)
    pen = [f"pen_{g}" for g in REGIONS]
    rows = defaultdict(lambda: {"samples": 0, "succeeded": 0, **{k: 0 for k in KINDS}, **{k: 0 for k in pen}})
    secs = defaultdict(list)
    for key, val in res.items():
        if not (key.startswith("sample/") and key.endswith("/failures")):
            continue
        name = key.split("/")[1]
        f = fam.get(name, "?")
        r = rows[f]
        r["samples"] += 1
        kinds = [] if val in ("-", "") else str(val).split(",")
        r["succeeded"] += not kinds
        for k in kinds:
            r[k] += 1
        if "body_penetration" in kinds:
            r[f"pen_{main_region(res, f'sample/{name}/body_edges_')}"] += 1
        if f"sample/{name}/seconds" in res:
            secs[f].append(float(res[f"sample/{name}/seconds"]))
    table = []
    for f in sorted(rows):
        r = rows[f]
        table.append({"family": f, **r, "dsr": r["succeeded"] / max(r["samples"], 1),
                      "seconds_median": float(np.median(secs[f])) if secs[f] else float("nan")})
    tot = {k: sum(r[k] for r in rows.values()) for k in ["samples", "succeeded", *KINDS, *pen]}
    every = [t for v in secs.values() for t in v]
    table.append({"family": "all", **tot, "dsr": tot["succeeded"] / max(tot["samples"], 1),
                  "seconds_median": float(np.median(every)) if every else float("nan")})
    emit(table, title=f"DSR per family: {args.data}", json_path=args.out, key="family")
    start = by_start_crossings(res)
    if start:
        emit(start, title="DSR by the cloth's self-crossing edges at the start (after the pre-wrap)",
             key="start_crossings")
    if args.baseline:
        emit(paired(outcomes(res), outcomes(read_reports(args.baseline)), fam),
             title=f"paired with {', '.join(args.baseline)}", key="family")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

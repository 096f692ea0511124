"""``python -m sewnb evaluate refit``: latent against control-point refits over garment × body pairs.

For every pair: the target (:func:`sewnb.refit.targets.make_target`), the unrefitted pattern's drape
on the target body (Chamfer *before*), then each refit with the same loss and budget
(:func:`sewnb.refit.optimize.refit`) and the cold drape of its result (Chamfer *after*, draping
success). Reported per refit:

* ``chamfer_before`` / ``chamfer_after`` (cm, :func:`sewnb.refit.loss.chamfer_cm`) and the
  reduction ``1 − after / before``;
* ``seam_mismatch``: the largest relative change of a stitch's length ratio in the refitted
  pattern's meshes (:func:`sewnb.refit.loss.seam_mismatch`);
* ``quality``: the mean triangle quality ``q = 4√3·A/(l1²+l2²+l3²)`` over all triangles of the
  refitted panel meshes (2D rest shape) as each representation makes them — the latent refit's the
  traced zero level of the final latents triangulated afresh (:mod:`sewnb.refit.latent`), the
  control-point refit's the starting triangulation carried by its control points
  (:mod:`sewnb.refit.control`); ``quality_remeshed`` is the written refitted pattern triangulated
  afresh by the drape's mesher (the same mesher for both);
* ``draped``: the cold drape passes every test of :func:`sewnb.sim.dsr.check`;
* ``seconds``: the outer loop's wall time.

The garments are the first ``per_family`` of each family in the chosen split whose drape at
tutorial resolution settles (sleeved garments do not at 4 cm: their sleeves need the 2 cm mesh).
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..core.errors import SewnbError
from . import loss as L
from .optimize import RefitConfig, drape_cold, mesh_quality, refit, remeshed_quality, scores

FAMILIES = ("skirt", "dress", "top", "pants")


def family(pattern) -> str | None:
    """The garment family from GarmentCode panel names, or None for sleeved garments (see the
    module docstring) and jumpsuits."""
    names = list(pattern.panels)
    pants = any(n.startswith("pant") for n in names)
    torso = any("torso" in n for n in names)
    skirt = any("skirt" in n for n in names)
    if any("sleeve" in n for n in names) or (pants and torso):
        return None
    return "pants" if pants else "dress" if torso and skirt else "top" if torso else "skirt" if skirt else None


def select_garments(data, split: str = "test", per_family: int = 3, max_panels: int = 6) -> list:
    """``(family, pattern)`` of the first garments of each family in a GCD-layout folder's split."""
    from ..learn.data import GCDDataset

    ds = GCDDataset(data, split=split)
    chosen = {f: [] for f in FAMILIES}
    for gid in ds.ids:
        p = ds.load(gid)
        f = family(p)
        if f and p.n_panels <= max_panels and len(chosen[f]) < per_family:
            chosen[f].append(p)
        if all(len(v) >= per_family for v in chosen.values()):
            break
    return [(f, p) for f in FAMILIES for p in chosen[f]]


@dataclass
class PairResult:
    rows: list      # one row per refit
    patterns: dict  # refit name -> refitted Pattern
    target: object
    results: dict   # refit name -> RefitResult


def evaluate_pair(pattern, body, body_name: str, vae, vae_config, cfg: RefitConfig, progress: bool = False,
                  methods=("latent", "control points")) -> PairResult:
    """The refits (``methods``) of one garment on one target body."""
    from .control import ControlPoints
    from .latent import Latents
    from .targets import make_target

    res = cfg.step.resolution
    target = make_target(pattern, body, res)
    dc = cfg.step.drape_config()
    gm_b, r_b = target.baseline
    before = scores(gm_b, r_b, target)
    ratio0, _ = L.source_ratios(pattern)
    base = {"garment": pattern.name, "body": body_name, "panels": pattern.n_panels,
            "chamfer_before": before["chamfer_cm"], "baseline_draped": before["draped"],
            "source_draped": bool(target.source[1].static)}
    rows, patterns, results = [], {}, {}
    makers = {"latent": lambda: Latents(pattern, vae, vae_config, res),
              "control points": lambda: ControlPoints(pattern, res)}
    for make in (makers[m] for m in methods):
        row = dict(base)
        try:
            rep = make()
            row["refit"] = rep.name
            r = refit(rep, target, cfg, progress=progress)
            gm, dr = drape_cold(pattern, r.meshes, target, dc)
            r.gm, r.drape = gm, dr
            after = scores(gm, dr, target)
            chains = {(n, i): c for n, m in r.meshes.items() for i, c in enumerate(m.chains)}
            lengths = np.array([[_len(r.meshes[a[0]], chains[a]), _len(r.meshes[b[0]], chains[b])]
                                for a, b in (st.sides for st in pattern.stitches)]).reshape(-1, 2)
            remeshed = remeshed_quality(r.pattern, res)
            row.update(chamfer_after=after["chamfer_cm"],
                       reduction=1.0 - after["chamfer_cm"] / max(before["chamfer_cm"], 1e-9),
                       seam_mismatch=float(L.seam_mismatch(lengths, ratio0).max(initial=0.0)),
                       quality=mesh_quality(r.meshes), quality_remeshed=remeshed, draped=after["draped"],
                       failures=after["failures"], best_step=r.best, seconds=r.seconds)
            patterns[rep.name], results[rep.name] = r.pattern, r
        except SewnbError as e:
            row.update(refit=row.get("refit", "?"), draped=False, failures=f"error: {str(e)[:120]}")
        rows.append(row)
    return PairResult(rows, patterns, target, results)


def _len(mesh, chain) -> float:
    p = mesh.vertices[chain]
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def summarize(rows: list[dict]) -> list[dict]:
    """One row per refit: means over the pairs (each names its denominator)."""
    out = []
    for name in sorted({r["refit"] for r in rows}):
        rs = [r for r in rows if r["refit"] == name]
        ok = [r for r in rs if "chamfer_after" in r]
        mean = lambda k: float(np.mean([r[k] for r in ok])) if ok else float("nan")  # noqa: E731
        out.append({"refit": name, "pairs": len(rs), "refitted": len(ok),
                    "chamfer_before": mean("chamfer_before"), "chamfer_after": mean("chamfer_after"),
                    "reduction": 1.0 - mean("chamfer_after") / mean("chamfer_before") if ok else float("nan"),
                    "reduction_per_pair": mean("reduction"),
                    "seam_mismatch_max": max((r["seam_mismatch"] for r in ok), default=float("nan")),
                    "quality": mean("quality"),
                    "quality_remeshed": float(np.nanmean([r["quality_remeshed"] for r in ok])) if ok else float("nan"),
                    "draped": sum(bool(r["draped"]) for r in rs), "seconds_mean": mean("seconds"),
                    "seconds_max": max((r["seconds"] for r in ok), default=float("nan"))})
    return out


def export(pair: PairResult, out_dir) -> list:
    """Write every refitted pattern as GarmentCode JSON and a 1:1 SVG under
    ``out_dir/<garment>_<body>_<refit>/``; returns the spec paths."""
    from pathlib import Path

    from ..pattern import save_pattern
    from ..pattern.export import to_svg

    paths = []
    for name, p in pair.patterns.items():
        tag = f"{pair.target.pattern.name}_{pair.rows[0]['body']}_{name.replace(' ', '_')}"
        d = Path(out_dir) / tag
        d.mkdir(parents=True, exist_ok=True)
        q = p.copy()
        q.name = tag
        paths.append(save_pattern(q, d / f"{tag}_specification.json"))
        to_svg(q, d / f"{tag}_pattern.svg")
    return paths


def _pair_rows(job):
    """One pair in a worker process: ``(rows, exported paths)``."""
    from ..core import config
    from ..implicit.evaluate import load_vae
    from .targets import target_body

    fam, p, b, cfg, checkpoint, out_dir = job
    config.setup(0, verbose=False)
    vae, info = load_vae(checkpoint)
    t0 = time.perf_counter()
    pr = evaluate_pair(p, target_body(b), b, vae, info.config, cfg, progress=False)
    for r in pr.rows:
        r["family"] = fam
        r["pair_seconds"] = time.perf_counter() - t0
    return pr.rows, ([str(x) for x in export(pr, out_dir)] if out_dir is not None else [])


def run(data, bodies, split="test", per_family=3, max_panels=6, cfg: RefitConfig | None = None, out_dir=None,
        checkpoint="vae_tutorial", progress=True, families=FAMILIES, workers: int = 1) -> tuple[list, list]:
    """All pairs (``workers`` processes, one pair each at a time): ``(rows, summary)``."""
    from tqdm.auto import tqdm

    cfg = cfg or RefitConfig()
    garments = [(f, p) for f, p in select_garments(data, split, per_family, max_panels) if f in families]
    jobs = [(f, p, b, cfg, checkpoint, out_dir) for f, p in garments for b in bodies]
    rows = []
    if workers <= 1:
        for job in tqdm(jobs, desc="refit pairs", disable=not progress):
            rows += _pair_rows(job)[0]
    else:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as ex:
            for r, _ in tqdm(ex.map(_pair_rows, jobs), total=len(jobs), desc="refit pairs", disable=not progress):
                rows += r
    return rows, summarize(rows)

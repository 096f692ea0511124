"""Draping success rate (DSR): GarmentCodeData's failure kinds, scaled to the mesh resolution.

GarmentCodeData (docs/ARCHITECTURE.md §5) fails a sample when loading/stitching/triangulation fails,
the run crashes, it is not static after its frame budget (static: < 1.5 % of vertices move more
than 0.03 cm per frame), more than 35 cloth edges cross the body, or more than 300 cloth edges
pierce non-adjacent cloth triangles - counts at its ~1 cm triangulation. Both counts are of edges
cut by a curve (where the cloth meets the body surface, or another sheet of cloth): a curve of length
L cuts about ``L / h`` edges of a mesh of resolution h, so the thresholds here are ``35 (1 cm / h)``
and ``300 (1 cm / h)``, not ``(1 cm / h)^2`` (the counts are lengths, not areas: 17.5 body edges at
2 cm; ``test_crossing_counts_scale_with_one_over_the_resolution`` measures the law). As in
GarmentCodeData's ray test, an edge crosses the body when it runs from outside to inside or through
it; an edge wholly inside is not counted (the edges around it are). A
point counts as inside the body below ``max(0.1, h^2 / 40)`` cm (the sag of an
h-cm chord on a 5 cm limb). sewnb adds ``seams_open`` (a seam gap above 1 cm after the solve: the drape welds
stitched vertex pairs only once they are within ``DrapeConfig.weld_distance``, every other seam
stays a stiff constraint, so an open seam is a failure, not a weld artefact) and ``slid_off`` (the
garment's mean height dropped more than ``Thresholds.drop`` cm from where it was placed: with no
floor, a garment that slides off the body falls until the frame budget or its attachment springs
stop it, and may end static, uncrossed and closed - a success by every other test).
Every kind is reported separately; a sample succeeds only if it has none.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .panel_mesh import mesh_edges

KINDS = ("build", "diverged", "not_static", "body_penetration", "self_intersection", "seams_open", "slid_off")


@dataclass
class Thresholds:
    resolution: float = 2.0
    body_edges_1cm: float = 35.0
    self_edges_1cm: float = 300.0
    seam_gap: float = 1.0       # cm
    inside_tol_1cm: float = 0.1  # cm below the body surface counts as inside (at 1 cm)
    drop: float = 15.0          # cm of mean height lost since placement (the shoulder lift is at most 10)
    contact_distance: float = 2.0  # cm: vertices this close to the body count as touching it (reported)

    @property
    def inside_tol(self) -> float:
        """Chords of h-cm edges sag ``h^2 / (8 r)`` inside a limb of radius r ~ 5 cm."""
        return max(self.inside_tol_1cm, self.resolution**2 / 40.0)

    @property
    def body_edges(self) -> float:
        return self.body_edges_1cm / self.resolution

    @property
    def self_edges(self) -> float:
        return self.self_edges_1cm / self.resolution


def crossing_edges(v: np.ndarray, faces: np.ndarray, sdf_grid, tol: float = 0.1, points: int = 5) -> np.ndarray:
    """(C, 2) cloth edges that cross the body surface: of ``points`` evenly spaced points of the
    edge (5: its ends, quarter points and midpoint), some are inside the body (SDF < -tol) and
    some are not (GarmentCodeData casts the edge as a ray). ``benchmarks/recount_crossings.py``
    recounts saved drapes with more points, for edges stretched far beyond the mesh size."""
    e = mesh_edges(faces)
    a, b = v[e[:, 0]], v[e[:, 1]]
    inside = np.stack([sdf_grid.query(a + t * (b - a), with_grad=False) < -tol
                       for t in np.linspace(0.0, 1.0, points)], 1)
    return e[inside.any(1) & ~inside.all(1)]


def body_crossings(v: np.ndarray, faces: np.ndarray, sdf_grid, tol: float = 0.1) -> int:
    """How many cloth edges cross the body surface (:func:`crossing_edges`)."""
    return len(crossing_edges(v, faces, sdf_grid, tol))


REGIONS = ("armpit", "shoulder", "arm", "torso", "legs")


def main_region(row, prefix: str = "body_edges_") -> str:
    """The region with most body-crossing edges in ``row`` (a mapping with ``<prefix><region>``
    counts; the first of :data:`REGIONS` on a tie): where a body-penetration failure is filed."""
    return max(REGIONS, key=lambda g: row.get(f"{prefix}{g}", 0))


def body_regions(p: np.ndarray, arm: np.ndarray, crotch: float, near: float = 12.0, reach: float = 10.0) -> np.ndarray:
    """Body region of each point, for telling where a drape crosses the body: within ``near`` cm
    of a shoulder joint ``armpit`` (below the joint) or ``shoulder`` (above it); ``arm`` within
    ``reach`` cm of the shoulder-elbow-wrist chain beyond the joint; ``legs`` below the crotch;
    ``torso`` otherwise. ``arm``: (>= 3, 3) left-arm joints (:func:`sewnb.sim.placement.arm_chain`),
    mirrored for points at x < 0."""
    q = np.asarray(p, float).copy()
    q[:, 0] = np.abs(q[:, 0])
    sh = arm[0]
    out = np.full(len(q), "torso", dtype=object)
    out[q[:, 1] < crotch] = "legs"
    d_chain = np.full(len(q), np.inf)
    for a, b in ((arm[0], arm[1]), (arm[1], arm[2])):
        t = np.clip((q - a) @ (b - a) / max(float((b - a) @ (b - a)), 1e-12), 0.0, 1.0)
        d_chain = np.minimum(d_chain, np.linalg.norm(q - (a + t[:, None] * (b - a)), axis=1))
    out[(d_chain < reach) & (q[:, 0] > sh[0])] = "arm"
    close = np.linalg.norm(q - sh, axis=1) < near
    out[close] = np.where(q[close, 1] < sh[1], "armpit", "shoulder")
    return out.astype(str)


def self_intersections(v: np.ndarray, faces: np.ndarray) -> int:
    """Cloth edges that pierce a cloth triangle not sharing a vertex with them (ray casting)."""
    import trimesh

    mesh = trimesh.Trimesh(v, faces, process=False)
    try:
        from trimesh.ray.ray_pyembree import RayMeshIntersector
        ray = RayMeshIntersector(mesh)
    except Exception:  # noqa: BLE001
        ray = trimesh.ray.ray_triangle.RayMeshIntersector(mesh)
    e = mesh_edges(faces)
    o, d = v[e[:, 0]], v[e[:, 1]] - v[e[:, 0]]
    length = np.linalg.norm(d, axis=1)
    ok = length > 1e-9
    e, o, d, length = e[ok], o[ok], d[ok] / length[ok, None], length[ok]
    tri, rid, loc = ray.intersects_id(o, d, multiple_hits=True, return_locations=True)
    if len(tri) == 0:
        return 0
    dist = ((loc - o[rid]) * d[rid]).sum(1)
    f = faces[tri]
    adjacent = (f == e[rid, 0:1]).any(1) | (f == e[rid, 1:2]).any(1)
    hit = ~adjacent & (dist > 1e-6) & (dist < length[rid] - 1e-6)
    return int(len(np.unique(rid[hit])))


def check(gm, result, sdf_grid, th: Thresholds | None = None, body=None) -> dict:
    """Failure counts and kinds of one drape (``result`` from :mod:`sewnb.sim.drape`), and where the
    cloth crosses the body (``body_edges_<region>``, :func:`body_regions`; ``body``: the draped
    body, for its arm joints)."""
    th = th or Thresholds(resolution=gm.resolution)
    row = {"vertices": gm.n_vertices, "frames": result.frames, "seconds": round(result.seconds, 2),
           "moving_fraction": result.moving_fraction, "seam_gap_max": result.seam_gap_max,
           "seam_gap_closed": round(result.seam_gap_closed, 3)}
    kinds = []
    if result.diverged or not np.isfinite(result.x).all():
        kinds.append("diverged")
        row.update(body_edges=-1, self_edges=-1)
        row["failures"] = kinds
        return row
    if not result.static:
        kinds.append("not_static")
    v, f, _ = gm.welded(result.x)
    cross = crossing_edges(v, f, sdf_grid, th.inside_tol)
    row["body_edges"] = len(cross)
    if len(cross):
        from .placement import BodySections, arm_chain

        reg = body_regions(0.5 * (v[cross[:, 0]] + v[cross[:, 1]]), arm_chain(body), BodySections(sdf_grid).crotch)
    else:
        reg = np.zeros(0, str)
    row.update({f"body_edges_{r}": int((reg == r).sum()) for r in REGIONS})
    row["self_edges"] = self_intersections(v, f)
    # and where the drape started (after the pre-wrap): garments that start crossing themselves fail
    # more often (reported, not a failure kind)
    v0, f0, _ = gm.welded(gm.x0)
    row["self_edges_start"] = self_intersections(v0, f0)
    if row["body_edges"] > th.body_edges:
        kinds.append("body_penetration")
    if row["self_edges"] > th.self_edges:
        kinds.append("self_intersection")
    if result.seam_gap_max > th.seam_gap:
        kinds.append("seams_open")
    row["drop_cm"] = round(float(np.mean(gm.x0[:, 1]) - np.mean(result.x[:, 1])), 2)
    row["contact"] = round(float(np.mean(sdf_grid.query(result.x, with_grad=False) < th.contact_distance)), 4)
    if row["drop_cm"] > th.drop:
        kinds.append("slid_off")
    row["failures"] = kinds
    return row


def sample_name(path) -> str:
    """A sample's name: its folder's for ``<name>/<name>_specification.json``, else the file's stem."""
    from pathlib import Path

    path = Path(path)
    return path.parent.name if path.name.endswith("_specification.json") else path.stem


def drape_file(path, body=None, cfg=None, out_dir=None, grid_spacing: float = 1.0) -> dict:
    """Load, triangulate, drape and check one GarmentCode spec; never raises for bad input
    (a build failure is a failed sample). Writes the welded mesh to ``out_dir`` if given."""
    from pathlib import Path

    from ..core.errors import SewnbError
    from ..pattern import load_pattern
    from .body import drape_body
    from .config import DrapeConfig
    from .drape import place_and_drape
    from .panel_mesh import garment_mesh

    cfg = cfg or DrapeConfig()
    path = Path(path)
    name = sample_name(path)
    row = {"name": name}
    t0 = time.time()
    try:
        pattern = load_pattern(path)
        too_big = [p for p in pattern.validate() if p.kind in ("out_of_range", "bad_number")]
        if too_big:  # meshing a panel of kilometres would run for hours: refuse it first
            raise too_big[0].error()
        gm = garment_mesh(pattern, cfg.resolution)
    except (SewnbError, ValueError, KeyError, IndexError) as e:
        row.update(panels=-1, failures=["build"], error=str(e)[:200], seconds=round(time.time() - t0, 2))
        return row
    body = drape_body(gm.panel_names, body, cfg.pants_apart)
    grid = body.grid(grid_spacing)
    try:
        gm, result = place_and_drape(gm, body, grid, cfg)
    except SewnbError as e:
        row.update(panels=pattern.n_panels, failures=["diverged"], error=str(e)[:200])
        return row
    row["panels"] = pattern.n_panels
    row.update(check(gm, result, grid, Thresholds(resolution=cfg.resolution), body=body))
    if out_dir is not None and "diverged" not in row["failures"]:
        import trimesh

        v, f, _ = gm.welded(result.x)
        d = Path(out_dir) / name
        d.mkdir(parents=True, exist_ok=True)
        from ..core.fileio import atomic_write_bytes

        atomic_write_bytes(d / f"{name}_sim.ply", trimesh.Trimesh(v, f, process=False).export(file_type="ply"))
    return row


def summarize(rows: list[dict]) -> dict:
    """DSR and the count of each failure kind (a sample may fail several ways)."""
    n = len(rows)
    ok = sum(1 for r in rows if not r.get("failures"))
    out = {"samples": n, "succeeded": ok, "dsr": ok / n if n else float("nan")}
    for k in KINDS:
        out[f"fail_{k}"] = sum(1 for r in rows if k in r.get("failures", []))
    # body-penetration failures by the region with most of their crossing edges
    main = [main_region(r) for r in rows if "body_penetration" in r.get("failures", [])]
    out.update({f"penetration_{reg}": main.count(reg) for reg in REGIONS})
    secs = [r["seconds"] for r in rows if "seconds" in r]
    if secs:
        out["seconds_median"] = float(np.median(secs))
        out["seconds_max"] = float(np.max(secs))
    return out

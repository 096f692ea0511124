"""Implicit panel fields (paper §3.1, Eq. 1–2): normalization, exact SDF/UDF, query samples, cache.

A panel is mapped into the unified square [-1, 1]^2 by a :class:`PanelFrame`. sewnb's choice is a
*per-panel isotropic* frame: the bounding-box centre goes to the origin and the longest bbox side
to ``2 * FILL`` (= 1.8), so a 10 cm cuff and a 120 cm skirt panel both span ~230 grid cells at
resolution 256. The scale (cm per normalized unit) leaves the latent, so every stored latent keeps
``frame.as_array() = [cx, cy, scale]`` next to it (it travels in the flow token). A global frame
(``normalize_panel(panel, scale=S)``) is available for comparison (notebook 02 measures both).

Fields, in normalized units, for a query point x:
- ``d_c(x)``: signed distance to the closed boundary C (negative inside) — Eq. 1;
- ``d_p(x) = min_{o in O} ||x - o||``: unsigned distance to the edge endpoints O — Eq. 2.
"""
from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..pattern.folders import find_specs

FILL = 0.9          # the longest half-side of a panel's bbox maps to 0.9 (margin for the mesher)
DENSITY = 0.004     # boundary sampling step in normalized units for curved edges (~0.1 cm on a 50 cm panel)
_PAIR_BUDGET = 1 << 21  # point x segment pairs per chunk (memory ~ 16 MB of float64 per array)


# ----------------------------------------------------------------------------- normalization
@dataclass
class PanelFrame:
    """Similarity map cm -> normalized square: ``x_norm = (x_cm - center) / scale``."""

    center: np.ndarray  # (2,) cm
    scale: float        # cm per normalized unit

    def to_norm(self, pts_cm):
        return (np.asarray(pts_cm, float) - self.center) / self.scale

    def to_cm(self, pts_norm):
        return np.asarray(pts_norm, float) * self.scale + self.center

    def as_array(self) -> np.ndarray:
        return np.array([self.center[0], self.center[1], self.scale], dtype=np.float64)

    @classmethod
    def from_array(cls, a) -> PanelFrame:
        a = np.asarray(a, dtype=np.float64)
        return cls(center=a[:2].copy(), scale=float(a[2]))


def frame_from_bbox(xmin, ymin, xmax, ymax, scale: float | None = None) -> PanelFrame:
    """Centre the bbox; ``scale=None`` -> per-panel (longest side -> 2*FILL), else a global cm/unit."""
    center = np.array([(xmin + xmax) / 2.0, (ymin + ymax) / 2.0])
    if scale is None:
        scale = max(xmax - xmin, ymax - ymin, 1e-9) / (2.0 * FILL)
    return PanelFrame(center=center, scale=float(scale))


def normalize_panel(panel, scale: float | None = None) -> PanelFrame:
    """The frame of a :class:`sewnb.pattern.Panel` (per-panel unless a global ``scale`` in cm is given)."""
    return frame_from_bbox(*panel.bbox(), scale=scale)


# ----------------------------------------------------------------------------- exact distances
def _closed_segments(boundary: np.ndarray):
    a = np.asarray(boundary, dtype=np.float64)
    return a, np.roll(a, -1, axis=0)


def _chunks(n_points: int, n_segments: int):
    step = max(1, _PAIR_BUDGET // max(1, n_segments))
    for i in range(0, n_points, step):
        yield slice(i, min(n_points, i + step))


def _brute_closest(p, a, b):
    """Index of the closest segment [a_j, b_j] and the distance, for each point (chunked)."""
    ab = b - a
    ab2 = np.maximum((ab ** 2).sum(1), 1e-300)
    idx, dist = np.empty(len(p), np.int64), np.empty(len(p))
    for sl in _chunks(len(p), len(a)):
        ap = p[sl, None, :] - a[None]                              # (n, M, 2)
        t = np.clip((ap * ab[None]).sum(-1) / ab2[None], 0.0, 1.0)
        d2 = ((ap - t[..., None] * ab[None]) ** 2).sum(-1)
        idx[sl] = d2.argmin(1)
        dist[sl] = np.sqrt(d2[np.arange(len(d2)), idx[sl]])
    return idx, dist


def _seg_dist(p, a, b):
    ab = b - a
    t = np.clip(((p - a) * ab).sum(-1) / np.maximum((ab ** 2).sum(-1), 1e-300), 0.0, 1.0)
    return np.linalg.norm(p - a - t[..., None] * ab, axis=-1)


def densify(poly, step: float, closed: bool = True) -> np.ndarray:
    """The same polyline with extra points so no segment is longer than ``step`` (vertices kept)."""
    a = np.asarray(poly, dtype=np.float64)
    b = np.roll(a, -1, 0) if closed else a[1:]
    a0 = a if closed else a[:-1]
    m = np.maximum(1, np.ceil(np.linalg.norm(b - a0, axis=1) / step).astype(int))
    seg = np.repeat(np.arange(len(a0)), m)
    t = (np.arange(m.sum()) - np.repeat(np.cumsum(m) - m, m)) / np.repeat(m, m)
    out = a0[seg] + t[:, None] * (b - a0)[seg]
    return out if closed else np.vstack([out, a[-1:]])


class Polyline:
    """A polyline (closed by default) with a KD-tree over its densified samples, for exact
    closest-segment queries (:meth:`closest`). Build once, query many times."""

    def __init__(self, points, closed: bool = True):
        from ..core.spatial import kdtree

        poly = np.asarray(points, dtype=np.float64)
        loop = np.vstack([poly, poly[:1]]) if closed else poly
        step = max(np.linalg.norm(np.diff(loop, axis=0), axis=1).sum() / 128.0, 1e-12)
        self.dense = densify(poly, step, closed)
        self.closed = closed
        self.a = self.dense if closed else self.dense[:-1]
        self.b = np.roll(self.dense, -1, 0) if closed else self.dense[1:]
        self.step = float(np.linalg.norm(self.b - self.a, axis=1).max(initial=0.0))  # bounds the ball
        self.tree = kdtree(self.dense)

    def closest(self, points):
        """Exact ``(dist (N,), a (N,2), b (N,2))``: distance and closest segment of every point.

        With r the distance to the nearest sample, the closest curve point lies on a piece with
        an end within ``r + step/2``; only pieces next to samples in that ball are candidates.
        """
        p = np.asarray(points, dtype=np.float64)
        r0, _ = self.tree.query(p)
        balls = self.tree.query_ball_point(p, r0 + 0.5 * self.step * (1 + 1e-9) + 1e-12)
        lens = np.fromiter((len(b) for b in balls), np.int64, len(p))
        flat = np.fromiter(itertools.chain.from_iterable(balls), np.int64, int(lens.sum()))
        owner = np.repeat(np.arange(len(p)), 2 * lens)
        cand = np.stack([flat, flat - 1], 1).ravel()     # grouped by point (owner ascending)
        cand = cand % len(self.a) if self.closed else np.clip(cand, 0, len(self.a) - 1)
        d = _seg_dist(p[owner], self.a[cand], self.b[cand])
        starts = np.concatenate([[0], np.cumsum(2 * lens)[:-1]])
        dmin = np.minimum.reduceat(d, starts)
        hit = np.flatnonzero(d <= dmin[owner])
        oh = owner[hit]
        first = hit[np.flatnonzero(np.r_[True, oh[1:] != oh[:-1]])]  # first minimum of each point
        best = cand[first]
        return dmin, self.a[best], self.b[best]


class Outline:
    """A closed outline built once for repeated exact SDF queries (Eq. 1): the k-d tree of
    :class:`Polyline` and a matplotlib path for the sign. ``max_segment`` densifies the loop first
    (collinear points: same outline, smaller k-d tree balls)."""

    def __init__(self, loop, max_segment: float | None = 0.01):
        loop = np.asarray(loop, dtype=np.float64)
        self.loop = loop if max_segment is None else densify(loop, max_segment)
        self.polyline = Polyline(self.loop)
        from matplotlib.path import Path as MplPath

        self.path = MplPath(np.vstack([self.loop, self.loop[:1]]), closed=True)

    def distance(self, points) -> np.ndarray:
        """Exact unsigned distance to the outline."""
        return self.polyline.closest(points)[0]

    def sdf(self, points) -> np.ndarray:
        """Signed distance (negative inside), Eq. 1."""
        points = np.asarray(points, dtype=np.float64)
        d = self.distance(points)
        return np.where(self.path.contains_points(points), -d, d)


def closest_segments(points, boundary, closed: bool = True):
    """Exact closest segment of a polyline for every point: ``(dist (N,), a (N,2), b (N,2))``."""
    return Polyline(boundary, closed).closest(points)


def polyline_distance(points, boundary, closed: bool = True) -> np.ndarray:
    """Unsigned distance of points (N,2) to a polyline (M,2) (closed loop by default), exact."""
    return closest_segments(points, boundary, closed)[0]


def inside(points, boundary) -> np.ndarray:
    """Point-in-polygon test of points (N,2) against the closed loop (matplotlib's C++ Path)."""
    from matplotlib.path import Path as MplPath

    return MplPath(np.asarray(boundary, dtype=np.float64)).contains_points(np.asarray(points, dtype=np.float64))


def sdf(points, boundary) -> np.ndarray:
    """Exact signed distance to the closed polyline ``boundary`` (Eq. 1), negative inside."""
    return Outline(boundary, max_segment=None).sdf(points)


def udf(points, endpoints, truncate: float | None = None) -> np.ndarray:
    """Eq. 2: ``d_p(x) = min_o ||x - o||``; ``truncate`` clips it (a truncated UDF for training)."""
    p = np.asarray(points, dtype=np.float64)
    o = np.asarray(endpoints, dtype=np.float64)
    d = np.sqrt(((p[:, None, :] - o[None]) ** 2).sum(-1).min(1))
    return d if truncate is None else np.minimum(d, truncate)


def lattice_points(n: int) -> np.ndarray:
    """The n x n nodes over [-1, 1]^2 (both ends included), (n*n, 2) as (x, y), row-major by y:
    node ``(i, j)`` is ``(x_j, y_i)``, the layout ``torch.nn.functional.grid_sample`` reads with
    ``align_corners=True``."""
    t = np.linspace(-1.0, 1.0, int(n))
    yy, xx = np.meshgrid(t, t, indexing="ij")
    return np.column_stack([xx.ravel(), yy.ravel()])


def field_grid(outline, endpoints, n: int, truncate: float | None = None) -> np.ndarray:
    """Exact (d_c, d_p) of one panel at the :func:`lattice_points` nodes, (2, n, n) float32.

    ``outline`` is the panel's :class:`Outline` (normalised units), ``endpoints`` (K, 2) its
    corners; ``truncate`` clips d_p. The grid decoder's training target and the grid encoder's input
    (:mod:`sewnb.models.vae`); a k-d tree query and a point-in-polygon test per node, ~50 ms per
    panel at 64^2 on one thread (so training caches them, :func:`sewnb.implicit.train.field_grids`).
    """
    pts = lattice_points(n)
    dc = outline.sdf(pts)
    dp = udf(pts, endpoints, truncate)
    return np.stack([dc, dp]).reshape(2, int(n), int(n)).astype(np.float32)


# ----------------------------------------------------------------------------- sampling
@dataclass
class QueryMix:
    """Fractions of query points: uniform in [-1,1]^2, Gaussian around the boundary, around endpoints.

    Near-boundary offsets use two standard deviations (half the points each): a tight one that
    pins the zero level and a wide one for the far field.
    """

    uniform: float = 0.25
    near_boundary: float = 0.5
    near_endpoint: float = 0.25
    sigma_boundary: tuple = (0.01, 0.08)
    sigma_endpoint: float = 0.03

    def counts(self, n: int) -> tuple[int, int, int]:
        w = np.array([self.uniform, self.near_boundary, self.near_endpoint], float)
        if (w < 0).any() or w.sum() <= 0:
            from ..core.errors import ConfigError

            raise ConfigError(f"query mix fractions must be >= 0 and not all zero, got {w.tolist()}")
        c = np.floor(w / w.sum() * n).astype(int)
        c[int(np.argmax(w))] += n - c.sum()
        return int(c[0]), int(c[1]), int(c[2])


def boundary_points(boundary, n: int, rng=None, endpoints=None, per_edge: float = 0.0) -> np.ndarray:
    """n points on the closed polyline (the encoder's input set), uniform in arc length.

    With the panel's ``endpoints`` and ``per_edge = f > 0``, a fraction f of the points is split
    equally among the edges (uniform in each edge's own arc length), the rest stays uniform. The
    points are still positions only (Sec. 3.1), but their density now changes at every endpoint,
    so the encoder can see an endpoint where the outline runs straight or smoothly through it
    (collinear splits, tangent-continuous curves), which uniform samples hide. ``f = 0`` draws
    exactly the uniform points of earlier versions.
    """
    rng = np.random.default_rng(rng)
    a, b = _closed_segments(boundary)
    seg = np.linalg.norm(b - a, axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    total = cum[-1]
    ends = None if endpoints is None else np.asarray(endpoints, float).reshape(-1, 2)
    k = int(round(n * per_edge)) if per_edge > 0 and ends is not None and len(ends) >= 2 else 0
    s = rng.uniform(0.0, total, n - k)
    if k:
        # arc-length position of each endpoint (its nearest outline vertex), edges between them
        at = np.sort(cum[np.argmin(((a[None] - ends[:, None]) ** 2).sum(-1), axis=1)])
        length = np.diff(np.r_[at, at[0] + total])
        K = len(at)
        count = np.full(K, k // K)
        count[rng.choice(K, k % K, replace=False)] += 1
        e = np.repeat(np.arange(K), count)
        s = np.concatenate([s, (at[e] + rng.uniform(0.0, 1.0, k) * length[e]) % total])
    i = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(a) - 1)
    t = ((s - cum[i]) / np.maximum(seg[i], 1e-300))[:, None]
    return a[i] + t * (b[i] - a[i])


def sample_queries(boundary, endpoints, n: int, mix: QueryMix | None = None, rng=None) -> np.ndarray:
    """Query points (n,2) in [-1,1]^2 mixing uniform, near-boundary and near-endpoint samples."""
    mix = mix or QueryMix()
    rng = np.random.default_rng(rng)
    nu, nb, ne = mix.counts(n)
    parts = [rng.uniform(-1.0, 1.0, (nu, 2))]
    if nb:
        sig = np.where(np.arange(nb) % 2 == 0, mix.sigma_boundary[0], mix.sigma_boundary[1])
        parts.append(boundary_points(boundary, nb, rng) + rng.normal(size=(nb, 2)) * sig[:, None])
    if ne:
        o = np.asarray(endpoints, float)
        parts.append(o[rng.integers(0, len(o), ne)] + rng.normal(size=(ne, 2)) * mix.sigma_endpoint)
    q = np.concatenate(parts)
    return np.clip(q, -1.0, 1.0)[rng.permutation(n)]


# ----------------------------------------------------------------------------- per panel
@dataclass
class PanelSamples:
    """Training samples of one panel, all in normalized units (frame maps back to cm)."""

    boundary: np.ndarray   # (Nb,2) encoder input points on the boundary
    query: np.ndarray      # (Nq,2)
    sdf: np.ndarray        # (Nq,)
    udf: np.ndarray        # (Nq,)
    endpoints: np.ndarray  # (K,2)
    frame: PanelFrame
    polygon: np.ndarray = field(repr=False, default=None)  # dense closed boundary (M,2), normalized


def panel_outline(panel, frame: PanelFrame | None = None, density: float = DENSITY):
    """(frame, dense boundary (M,2) normalized, endpoints (K,2) normalized) of a Panel."""
    frame = frame or normalize_panel(panel)
    poly = frame.to_norm(panel.polygon(spacing=density * frame.scale))
    return frame, poly, frame.to_norm(panel.endpoints())


def panel_fields(panel, n_boundary: int = 512, n_query: int = 4096, mix: QueryMix | None = None,
                 rng=None, scale: float | None = None, density: float = DENSITY) -> PanelSamples:
    """Boundary points, query points and exact (d_c, d_p) of one :class:`Panel`."""
    rng = np.random.default_rng(rng)
    frame, poly, ends = panel_outline(panel, normalize_panel(panel, scale), density)
    q = sample_queries(poly, ends, n_query, mix, rng)
    return PanelSamples(boundary=boundary_points(poly, n_boundary, rng), query=q, sdf=sdf(q, poly),
                        udf=udf(q, ends), endpoints=ends, frame=frame, polygon=poly)


# ----------------------------------------------------------------------------- exact torch field
class ExactField:
    """The ground-truth field of B panels as a torch callable ``x (B,N,2) -> (B,N,2) [d_c, d_p]``.

    Differentiable in x: the nearest boundary segment / endpoint is found without grad (chunked),
    then the distance to it is recomputed with autograd, so ``∇_x d_c`` is the exact unit normal
    direction. Accepts Panels (normalized per panel unless ``scale``) or ``(polygon, endpoints)``
    array pairs already in normalized units.
    """

    def __init__(self, panels, scale: float | None = None, density: float = DENSITY):
        self.polygons, self.endpoints, self.frames = [], [], []
        self._lines = None
        for p in panels:
            if isinstance(p, (tuple, list)):
                poly, ends = np.asarray(p[0], float), np.asarray(p[1], float)
                frame = None
            else:
                frame, poly, ends = panel_outline(p, normalize_panel(p, scale), density)
            self.polygons.append(poly)
            self.endpoints.append(ends)
            self.frames.append(frame)

    @property
    def n_panels(self) -> int:
        return len(self.polygons)

    def subset(self, idx) -> ExactField:
        f = ExactField([])
        f.polygons = [self.polygons[i] for i in idx]
        f.endpoints = [self.endpoints[i] for i in idx]
        f.frames = [self.frames[i] for i in idx]
        if self._lines is not None:
            f._lines = [self._lines[i] for i in idx]
        return f

    @staticmethod
    def _one(x, poly, ends):
        import torch

        xd = x.detach().double().numpy()
        _, a, b = poly.closest(xd)
        a, b = torch.as_tensor(a, dtype=x.dtype), torch.as_tensor(b, dtype=x.dtype)
        sign = torch.as_tensor(np.where(inside(xd, poly.dense), -1.0, 1.0), dtype=x.dtype)
        ab = b - a
        t = (((x - a) * ab).sum(-1) / (ab ** 2).sum(-1).clamp_min(1e-30)).clamp(0, 1)
        dc = ((x - a - t[:, None] * ab) ** 2).sum(-1).clamp_min(1e-24).sqrt() * sign
        o = torch.as_tensor(ends, dtype=x.dtype)
        with torch.no_grad():
            j = ((x.detach()[:, None, :] - o[None]) ** 2).sum(-1).argmin(1)
        dp = ((x - o[j]) ** 2).sum(-1).clamp_min(1e-24).sqrt()
        return torch.stack([dc, dp], -1)

    accepts_rows = True  # see sewnb.implicit.field_eval: ``field(x (R, C, 2), rows (R,))``

    def __call__(self, x, rows=None):
        """``x (B, N, 2) -> (B, N, 2)``; with ``rows``, row r of x holds queries of panel ``rows[r]``."""
        import torch

        from ..core.errors import ConfigError

        if rows is None:
            if x.shape[0] != self.n_panels:
                raise ConfigError(f"ExactField holds {self.n_panels} panels but got a batch of {x.shape[0]}")
            rows = torch.arange(self.n_panels)
        elif len(rows) != x.shape[0] or (len(rows) and not 0 <= int(rows.min()) <= int(rows.max()) < self.n_panels):
            raise ConfigError(f"ExactField holds {self.n_panels} panels; rows must index them, one per row of x")
        if self._lines is None or len(self._lines) != self.n_panels:
            self._lines = [Polyline(p) for p in self.polygons]
        out = x.new_zeros(x.shape[:-1] + (2,))
        for i in torch.unique(rows).tolist():  # all rows of one panel in one call
            r = torch.nonzero(rows == i).ravel()
            out[r] = self._one(x[r].reshape(-1, 2), self._lines[i], self.endpoints[i]).reshape(len(r), -1, 2)
        return out


# ----------------------------------------------------------------------------- dataset cache
CACHE_VERSION = 1


def iter_panels(patterns):
    """(pattern name, panel name, Panel) for Patterns, a directory of specs, or spec paths."""
    from ..pattern import load_pattern

    if isinstance(patterns, (str, Path)):
        patterns = find_specs(patterns)
    for p in patterns:
        pat = load_pattern(p) if isinstance(p, (str, Path)) else p
        for name in pat.panel_order:
            yield pat.name, name, pat.panels[name]


def _pad(arrays, width: int) -> np.ndarray:
    out = np.zeros((len(arrays), width, 2))
    for i, a in enumerate(arrays):
        out[i, : len(a)] = a
    return out


ROW_KEYS = ("boundary", "query", "sdf", "udf", "endpoints", "frame", "pattern", "panel")


def parts_dir(out_npz) -> Path:
    """The folder of a :func:`build_cache` run's partial files: ``.<name>.parts`` beside the cache."""
    out_npz = Path(out_npz)
    return out_npz.parent / f".{out_npz.name}.parts"


def _write_part(path: Path, rows: dict, config_json: str, rng, first: int, count: int) -> None:
    """One chunk's rows, the generator's state after it and the chunk's patterns, written atomically."""
    from ..core.fileio import atomic_open

    n_end = np.array([len(e) for e in rows["endpoints"]], dtype=np.int64)
    arrays = {k: np.asarray(rows[k]) for k in ("boundary", "query", "sdf", "udf", "frame")}
    arrays.update(endpoints=_pad(rows["endpoints"], int(n_end.max(initial=1))), n_endpoints=n_end,
                  pattern=np.asarray(rows["pattern"], dtype=str), panel=np.asarray(rows["panel"], dtype=str),
                  config=np.asarray(config_json), rng=np.asarray(json.dumps(rng.bit_generator.state)),
                  first=np.asarray(first), count=np.asarray(count))
    with atomic_open(path, "wb") as f:  # uncompressed: written often, removed soon
        np.savez(f, **arrays)


def _resume(parts: Path, config_json: str, rows: dict, rng) -> int:
    """Read the partial files of an earlier run with the same config in chunk order into ``rows``
    and restore the generator's state after the last one; returns the number of patterns they
    cover. Files of another config, unreadable ones and those after a gap are removed."""
    done, ok = 0, True
    for f in sorted(parts.glob("part_*.npz")):
        if ok:
            try:
                with np.load(f, allow_pickle=False) as z:
                    ok = str(z["config"]) == config_json and int(z["first"]) == done
                    part = {k: z[k] for k in z.files} if ok else None
            except (OSError, ValueError, KeyError, EOFError):
                ok = False
        if not ok:
            f.unlink(missing_ok=True)
            continue
        for k in ("boundary", "query", "sdf", "udf", "frame", "pattern", "panel"):
            rows[k] += [str(v) for v in part[k]] if k in ("pattern", "panel") else list(part[k])
        rows["endpoints"] += [e[:n] for e, n in zip(part["endpoints"], part["n_endpoints"])]
        rng.bit_generator.state = json.loads(str(part["rng"]))
        done += int(part["count"])
    return done


def build_cache(patterns, out_npz, n_boundary: int = 512, n_query: int = 4096, mix: QueryMix | None = None,
                seed: int = 0, scale: float | None = None, progress: bool = True, chunk: int = 25) -> dict:
    """Exact samples of every panel in a dataset, written atomically to one ``.npz``.

    Arrays: ``boundary (P,Nb,2)``, ``query (P,Nq,2)``, ``sdf/udf (P,Nq)``, ``endpoints (P,Kmax,2)``
    zero-padded with ``n_endpoints (P,)``, ``frame (P,3)`` = [cx, cy, scale], ``pattern``/``panel``
    names and ``config`` (JSON). If ``out_npz`` already holds the same config and sources, it is
    reused (the command is cheap to rerun).

    Resumable: every ``chunk`` patterns, the rows so far are saved as a partial file (with the
    random generator's state) in :func:`parts_dir`; a killed build run again with the same
    config reads them and goes on from there, so it ends with the arrays of an uninterrupted
    build. The partial files are removed once the cache is written.
    """
    import shutil
    import sys

    from tqdm.auto import tqdm

    from ..core.fileio import atomic_open

    mix = mix or QueryMix()
    if isinstance(patterns, (str, Path)):
        patterns = find_specs(patterns)
    patterns = list(patterns)
    sources = [str(p) if isinstance(p, (str, Path)) else p.name for p in patterns]
    config = dict(version=CACHE_VERSION, n_boundary=n_boundary, n_query=n_query, mix=mix.__dict__,
                  seed=seed, scale=scale, density=DENSITY,
                  sources_sha=hashlib.sha256("\n".join(sources).encode()).hexdigest())
    config_json = json.dumps(config, sort_keys=True, default=list)
    out_npz = Path(out_npz)
    parts = parts_dir(out_npz)
    if out_npz.exists():
        try:
            old = load_cache(out_npz)
            if str(old["config"]) == config_json:
                shutil.rmtree(parts, ignore_errors=True)
                return old
        except Exception:  # unreadable/old cache: rebuild
            pass
    rng = np.random.default_rng(seed)
    rows = {k: [] for k in ROW_KEYS}
    done = 0
    if parts.is_dir():
        for stale in parts.glob("*.tmp"):  # a partial file whose write was killed
            stale.unlink(missing_ok=True)
        done = _resume(parts, config_json, rows, rng)
        if done:
            print(f"fields: resuming at pattern {done} of {len(patterns)} ({len(rows['panel'])} panels "
                  f"from {parts})", file=sys.stderr)
    chunk = max(1, int(chunk))
    bar = tqdm(total=len(patterns), initial=done, desc="fields", unit="pattern", disable=not progress)
    for first in range(done, len(patterns), chunk):
        new = {k: [] for k in ROW_KEYS}
        for src in patterns[first: first + chunk]:
            for pat_name, name, panel in iter_panels([src]):
                s = panel_fields(panel, n_boundary, n_query, mix, rng, scale)
                for k, v in (("boundary", s.boundary), ("query", s.query), ("sdf", s.sdf), ("udf", s.udf),
                             ("endpoints", s.endpoints), ("frame", s.frame.as_array()),
                             ("pattern", pat_name), ("panel", name)):
                    new[k].append(v)
            bar.update(1)
        count = min(chunk, len(patterns) - first)
        if first + count < len(patterns):  # the last chunk goes straight into the cache
            _write_part(parts / f"part_{first:07d}.npz", new, config_json, rng, first, count)
        for k in ROW_KEYS:
            rows[k] += new[k]
    bar.close()
    n_end = np.array([len(e) for e in rows["endpoints"]], dtype=np.int64)
    arrays = dict(
        boundary=np.asarray(rows["boundary"], np.float32), query=np.asarray(rows["query"], np.float32),
        sdf=np.asarray(rows["sdf"], np.float32), udf=np.asarray(rows["udf"], np.float32),
        endpoints=_pad(rows["endpoints"], int(n_end.max(initial=1))).astype(np.float32),
        n_endpoints=n_end, frame=np.asarray(rows["frame"], np.float64).reshape(-1, 3),
        pattern=np.asarray(rows["pattern"], dtype=str), panel=np.asarray(rows["panel"], dtype=str),
        config=np.asarray(config_json))
    with atomic_open(out_npz, "wb") as f:
        np.savez_compressed(f, **arrays)
    shutil.rmtree(parts, ignore_errors=True)
    return arrays


def load_cache(path) -> dict:
    """The arrays of a :func:`build_cache` file as a dict (``config`` as its JSON string)."""
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def demo_panel(name: str = "demo_sleeve"):
    """A curved 50 x 40 cm panel built in code (line, circle, cubic, quadratic edges, CCW) for
    notebooks and tests when no pattern files are around."""
    from ..pattern import Edge, Panel

    v = np.array([[0.0, 0.0], [50.0, 0.0], [44.0, 32.0], [22.0, 40.0], [4.0, 30.0]])
    edges = [Edge(0, 1), Edge(1, 2, "circle", (40.0, False, False)),
             Edge(2, 3, "cubic", ((0.3, 0.15), (0.7, -0.1))), Edge(3, 4, "quadratic", ((0.5, 0.2),)), Edge(4, 0)]
    return Panel(name, v, edges)

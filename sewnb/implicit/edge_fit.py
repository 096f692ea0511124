"""Fit a polyline (one detected edge of a meshed boundary loop) with a GarmentCode edge.

Candidates, simplest first: ``line``, ``circle`` (an arc through both endpoints: one free
parameter, the centre offset along the chord's bisector), ``quadratic`` and ``cubic`` Béziers
(least-squares control points with the endpoints fixed, refined by re-projecting the points
onto the curve). The first candidate whose symmetric Hausdorff distance to the points is within
``max(tol, rel_tol * chord)`` wins; if none does, the candidate with the smallest error is kept
(usually the cubic, the closest the format offers to a polyline; a line when the points are
noise the cubic would chase). Parameters use GarmentCode's *relative* convention (docs/ARCHITECTURE.md §4), so
``sewnb.pattern.geometry.curve_points(kind, params, s, e, t)`` reproduces the fitted curve.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..pattern import geometry as G
from .fields import polyline_distance

ORDER = ("line", "circle", "quadratic", "cubic")


@dataclass
class EdgeFit:
    kind: str
    params: tuple
    error: float  # symmetric Hausdorff distance of the fitted curve to the points (input units)


def curve_error(kind: str, params, points: np.ndarray, n: int = 200) -> float:
    """Symmetric Hausdorff distance between the points (as a polyline) and the curve."""
    c = G.curve_points(kind, params, points[0], points[-1], np.linspace(0, 1, n))
    a = polyline_distance(points, c, closed=False).max()
    b = polyline_distance(c, points, closed=False).max() if len(points) > 1 else 0.0
    return float(max(a, b))


def _chord_t(points: np.ndarray) -> np.ndarray:
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    return cum / max(cum[-1], 1e-300)


def _basis(degree: int, t: np.ndarray):
    """Bernstein basis (m, deg+1) and its derivative in t."""
    from math import comb

    k = np.arange(degree + 1)
    binom = np.array([comb(degree, i) for i in k], float)
    tt = t[:, None]
    B = binom * tt ** k * (1 - tt) ** (degree - k)
    dB = binom * (k * tt ** np.maximum(k - 1, 0) * (1 - tt) ** (degree - k)
                  - (degree - k) * tt ** k * (1 - tt) ** np.maximum(degree - k - 1, 0))
    return B, dB


def fit_bezier(points: np.ndarray, degree: int, max_points: int = 32) -> tuple:
    """Interior control points of a Bézier of ``degree`` (2 or 3) with fixed ends.

    Linear least squares at chord-length parameters, then a joint Gauss-Newton
    (``scipy.optimize.least_squares``) over the control points and every point's parameter, which
    escapes the slow alternating "fit, re-project" iteration on S-shaped or skewed curves.
    At most ``max_points`` evenly spaced points (by index) enter the fit.
    """
    from scipy.optimize import least_squares

    p = np.asarray(points, float)
    if len(p) > max_points:
        p = p[np.unique(np.linspace(0, len(p) - 1, max_points).round().astype(int))]
    s, e, m = p[0], p[-1], len(p)
    t0 = _chord_t(p)
    B, _ = _basis(degree, t0)
    ctrl, *_ = np.linalg.lstsq(B[:, 1:-1], p - B[:, :1] * s - B[:, -1:] * e, rcond=None)
    nc = degree - 1

    def unpack(theta):
        c = np.vstack([s, theta[: 2 * nc].reshape(nc, 2), e])
        t = np.concatenate([[0.0], theta[2 * nc:], [1.0]])
        return c, t

    def resid(theta):
        c, t = unpack(theta)
        return (_basis(degree, t)[0] @ c - p).ravel()

    def jac(theta):
        c, t = unpack(theta)
        Bt, dBt = _basis(degree, t)
        J = np.zeros((2 * m, 2 * nc + m - 2))
        for j in range(nc):
            J[0::2, 2 * j] = Bt[:, j + 1]
            J[1::2, 2 * j + 1] = Bt[:, j + 1]
        d = dBt @ c                                      # (m, 2) curve derivative
        rows = np.arange(1, m - 1)
        J[2 * rows, 2 * nc + rows - 1] = d[1:-1, 0]
        J[2 * rows + 1, 2 * nc + rows - 1] = d[1:-1, 1]
        return J

    theta0 = np.concatenate([ctrl.ravel(), t0[1:-1]])
    sol = least_squares(resid, theta0, jac=jac, method="lm", max_nfev=100, x_scale="jac")
    ctrl = unpack(sol.x)[0][1:-1]
    rel = G.abs_to_rel(ctrl, s, e)
    return tuple(tuple(float(x) for x in uv) for uv in rel)


def fit_circle(points: np.ndarray) -> tuple:
    """``(radius, large_arc, right)`` of the arc through both endpoints closest to the points."""
    from scipy.optimize import minimize_scalar

    p = np.asarray(points, float)
    s, e = p[0], p[-1]
    d = e - s
    L = float(np.linalg.norm(d))
    n = G.perp(d) / max(L, 1e-300)           # unit normal to the left of travel
    m = (s + e) / 2

    def cost(k):                             # centre m + k L n, radius sqrt(L^2/4 + k^2 L^2)
        c = m + k * L * n
        return float(((np.linalg.norm(p - c, axis=1) - L * np.sqrt(0.25 + k * k)) ** 2).sum())

    k = minimize_scalar(cost, bounds=(-50.0, 50.0), method="bounded", options={"xatol": 1e-9}).x
    side = float(np.sum((p - s) @ n))        # > 0: the arc bulges to the left of travel
    right = side < 0
    large = (k > 0) == (side > 0)            # centre on the bulge's side: more than half a circle
    return (float(L * np.sqrt(0.25 + k * k)), bool(large), bool(right))


def fit_edge(points, tol: float = 0.3, rel_tol: float = 0.005, kinds=ORDER) -> EdgeFit:
    """The simplest GarmentCode edge through ``points[0]`` and ``points[-1]`` that follows the points."""
    p = np.asarray(points, float)
    chord = float(np.linalg.norm(p[-1] - p[0]))
    thr = max(tol, rel_tol * chord)
    best = None
    for kind in kinds:
        if kind == "line":
            params = ()
        elif len(p) < 3 or chord <= 1e-12:
            continue
        elif kind == "circle":
            params = fit_circle(p)
        else:
            params = fit_bezier(p, 2 if kind == "quadratic" else 3)
        fit = EdgeFit(kind, params, curve_error(kind, params, p))
        if fit.error <= thr:
            return fit
        best = fit if best is None or fit.error < best.error else best
    return best

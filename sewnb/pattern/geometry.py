"""Vectorised geometry of GarmentCode edges (docs/ARCHITECTURE.md §4) and of rigid panel placement.

Curvature parameters stay in GarmentCode's *relative* convention; with the endpoints ``s, e``,
``d = e - s`` and ``d⊥ = (-d_y, d_x)`` (not normalised):

- ``quadratic`` ``((u, v),)``: control point ``s + u d + v d⊥`` (v > 0 is left of travel);
- ``cubic`` ``((u1, v1), (u2, v2))``: two control points, same mapping, in order s → e;
- ``circle`` ``(radius, large_arc, right)``: SVG endpoint arc in the panel frame (no y-flip),
  sweep = ``right`` (1 bulges to the right of travel); a radius below half the chord is scaled
  up as SVG does (F.6.6);
- ``line`` ``()``.

Every function broadcasts over a leading batch of edges: ``s, e`` are ``(..., 2)`` and the
parameters ``(..., k, 2)`` (Béziers) or ``(..., 3)`` (circle).
"""
from __future__ import annotations

import numpy as np

KINDS = ("line", "quadratic", "cubic", "circle")
N_CONTROL = {"quadratic": 1, "cubic": 2}
MAX_POINTS_PER_EDGE = 4096  # spacing-based sampling never exceeds this (absurd edges stay cheap)

# Gauss-Legendre nodes on [0, 1] for composite arc-length quadrature (8 panels x 8 nodes).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_GL_PANELS = 8
_GL_T = ((np.arange(_GL_PANELS)[:, None] + (_GL_X[None, :] + 1) / 2) / _GL_PANELS).ravel()
_GL_WT = np.tile(_GL_W / 2 / _GL_PANELS, _GL_PANELS)


def perp(d: np.ndarray) -> np.ndarray:
    """``d⊥ = (-d_y, d_x)``: ``d`` rotated by +90° (to the left of travel)."""
    d = np.asarray(d, dtype=float)
    return np.stack([-d[..., 1], d[..., 0]], axis=-1)


def rel_to_abs(uv, s, e) -> np.ndarray:
    """Relative control coordinates ``(..., k, 2)`` → absolute points ``s + u d + v d⊥``."""
    uv = np.asarray(uv, dtype=float)
    s = np.asarray(s, dtype=float)[..., None, :]
    d = np.asarray(e, dtype=float)[..., None, :] - s
    return s + uv[..., :1] * d + uv[..., 1:2] * perp(d)


def abs_to_rel(points, s, e) -> np.ndarray:
    """Inverse of :func:`rel_to_abs` (absolute control points → ``(u, v)``)."""
    points = np.asarray(points, dtype=float)
    s = np.asarray(s, dtype=float)[..., None, :]
    d = np.asarray(e, dtype=float)[..., None, :] - s
    dd = np.sum(d * d, axis=-1, keepdims=True)
    q = points - s
    return np.concatenate([np.sum(q * d, -1, keepdims=True), np.sum(q * perp(d), -1, keepdims=True)], -1) / dd


def bezier_controls(kind: str, params, s, e) -> np.ndarray:
    """All Bézier control points ``(..., k+2, 2)`` (s, controls, e) of a line/quadratic/cubic."""
    s = np.asarray(s, dtype=float)
    e = np.asarray(e, dtype=float)
    if kind == "line":
        return np.stack([s, e], axis=-2)
    c = rel_to_abs(np.asarray(params, dtype=float).reshape(*np.shape(params)[:-2], N_CONTROL[kind], 2), s, e)
    return np.concatenate([s[..., None, :], c, e[..., None, :]], axis=-2)


def _bernstein(n: int, t: np.ndarray) -> np.ndarray:
    from math import comb

    k = np.arange(n + 1)
    binom = np.array([comb(n, i) for i in k], dtype=float)
    t = t[:, None]
    return binom * t**k * (1 - t) ** (n - k)  # (m, n+1)


def _bezier_eval(ctrl: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.einsum("mk,...kd->...md", _bernstein(ctrl.shape[-2] - 1, t), ctrl)


def _bezier_deriv(ctrl: np.ndarray, t: np.ndarray) -> np.ndarray:
    n = ctrl.shape[-2] - 1
    return n * _bezier_eval(np.diff(ctrl, axis=-2), t)


def arc_center(params, s, e):
    """SVG endpoint → centre parameterisation (SVG 1.1 F.6.5, rx = ry, φ = 0).

    Returns ``(center (..., 2), radius (...), theta1 (...), dtheta (...))``; the radius is
    the one actually used (scaled up when smaller than half the chord).
    """
    p = np.asarray(params, dtype=float)
    s = np.asarray(s, dtype=float)
    e = np.asarray(e, dtype=float)
    r = np.abs(p[..., 0])
    large = p[..., 1] != 0
    sweep = p[..., 2] != 0
    h = (s - e) / 2  # x1' of F.6.5.1
    h2 = np.sum(h * h, axis=-1)
    r = np.maximum(r, np.sqrt(h2))  # F.6.6: scale the radius up to reach both endpoints
    with np.errstate(divide="ignore", invalid="ignore"):
        coef = np.sqrt(np.clip((r * r - h2) / h2, 0.0, None))
    coef = np.where(large == sweep, -coef, coef)
    coef = np.nan_to_num(coef)
    c = coef[..., None] * np.stack([h[..., 1], -h[..., 0]], axis=-1) + (s + e) / 2
    a = s - c
    b = e - c
    theta1 = np.arctan2(a[..., 1], a[..., 0])
    dtheta = np.arctan2(b[..., 1], b[..., 0]) - theta1
    dtheta = np.where(sweep & (dtheta < 0), dtheta + 2 * np.pi, dtheta)
    dtheta = np.where(~sweep & (dtheta > 0), dtheta - 2 * np.pi, dtheta)
    return c, r, theta1, dtheta


def curve_points(kind: str, params, s, e, t) -> np.ndarray:
    """Points at curve parameter ``t`` ``(m,)`` → ``(..., m, 2)``.

    Béziers use their polynomial parameter; circle arcs use the angle, which is proportional
    to arc length.
    """
    t = np.asarray(t, dtype=float).ravel()
    if kind == "circle":
        c, r, th1, dth = arc_center(params, s, e)
        ang = th1[..., None] + t * dth[..., None]
        return c[..., None, :] + r[..., None, None] * np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    if kind not in KINDS:
        raise ValueError(f"unknown curve kind {kind!r}")
    return _bezier_eval(bezier_controls(kind, params, s, e), t)


def curve_length(kind: str, params, s, e) -> np.ndarray:
    """Arc length ``(...)``: exact for lines and arcs, composite Gauss-Legendre for Béziers."""
    s = np.asarray(s, dtype=float)
    e = np.asarray(e, dtype=float)
    if kind == "line":
        return np.linalg.norm(e - s, axis=-1)
    if kind == "circle":
        _, r, _, dth = arc_center(params, s, e)
        return r * np.abs(dth)
    speed = np.linalg.norm(_bezier_deriv(bezier_controls(kind, params, s, e), _GL_T), axis=-1)
    return speed @ _GL_WT


def _circle_deriv(params, s, e, t):
    c, r, th1, dth = arc_center(params, s, e)
    ang = th1[..., None] + t * dth[..., None]
    return (r * dth)[..., None, None] * np.stack([-np.sin(ang), np.cos(ang)], axis=-1)


def curve_area_term(kind: str, params, s, e) -> np.ndarray:
    """Green's-theorem term ``∫ (x y' - y x') dt`` of one edge; half the loop sum is the
    signed area enclosed (exact for Béziers: the integrand is a polynomial)."""
    if kind == "line":
        s = np.asarray(s, dtype=float)
        e = np.asarray(e, dtype=float)
        return s[..., 0] * e[..., 1] - s[..., 1] * e[..., 0]
    p = curve_points(kind, params, s, e, _GL_T)
    if kind == "circle":
        dp = _circle_deriv(params, s, e, _GL_T)
    else:
        dp = _bezier_deriv(bezier_controls(kind, params, s, e), _GL_T)
    return (p[..., 0] * dp[..., 1] - p[..., 1] * dp[..., 0]) @ _GL_WT


def arclength_points(kind: str, params, s, e, idx, fractions, n_table: int = 257) -> np.ndarray:
    """Points at arc-length fractions on a batch of same-kind edges, ragged: point ``j`` lies
    on edge ``idx[j]`` at fraction ``fractions[j]`` in [0, 1] → ``(N, 2)``.

    Lines and arcs are linear in their parameter; Béziers invert the cumulative length of a
    dense ``n_table``-point polyline (all edges at once: each edge's normalised cumulative
    length is offset by ``2 k`` so one ``np.interp`` serves the whole batch).
    """
    s = np.asarray(s, dtype=float).reshape(-1, 2)
    e = np.asarray(e, dtype=float).reshape(-1, 2)
    idx = np.asarray(idx, dtype=np.int64).ravel()
    f = np.clip(np.asarray(fractions, dtype=float).ravel(), 0.0, 1.0)
    if kind == "line":
        return s[idx] + f[:, None] * (e - s)[idx]
    if kind == "circle":
        c, r, th1, dth = arc_center(np.asarray(params, dtype=float).reshape(-1, 3), s, e)
        ang = th1[idx] + f * dth[idx]
        return c[idx] + r[idx, None] * np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    ctrl = bezier_controls(kind, np.asarray(params, dtype=float).reshape(len(s), N_CONTROL[kind], 2), s, e)
    tt = np.linspace(0.0, 1.0, n_table)
    table = _bezier_eval(ctrl, tt)  # (k, n_table, 2)
    cum = np.concatenate([np.zeros((len(s), 1)),
                          np.cumsum(np.linalg.norm(np.diff(table, axis=1), axis=-1), axis=1)], axis=1)
    total = cum[:, -1:]
    cum = cum / np.where(total > 0, total, 1.0) + 2.0 * np.arange(len(s))[:, None]
    t = np.interp(f + 2.0 * idx, cum.ravel(), np.tile(tt, len(s)))
    return np.einsum("nk,nkd->nd", _bernstein(ctrl.shape[1] - 1, t), ctrl[idx])


# ----------------------------------------------------------------------------------- placement
def euler_xyz_matrix(deg) -> np.ndarray:
    """``R = Rz · Ry · Rx`` from Euler angles in degrees (scipy ``from_euler('xyz', deg)``)."""
    ax, ay, az = np.radians(np.asarray(deg, dtype=float))
    cx, sx, cy, sy, cz, sz = np.cos(ax), np.sin(ax), np.cos(ay), np.sin(ay), np.cos(az), np.sin(az)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def matrix_to_quaternion(m: np.ndarray) -> np.ndarray:
    """Unit quaternion ``(w, x, y, z)`` of a rotation matrix, sign chosen with ``w >= 0``."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(m).as_quat()
    q = np.array([w, x, y, z])
    return -q if q[0] < 0 else q


def quaternion_distance(q1, q2) -> float:
    """Sign-invariant distance ``min(|q - q'|, |q + q'|)`` (docs/ARCHITECTURE.md §3)."""
    q1 = np.asarray(q1, dtype=float)
    q2 = np.asarray(q2, dtype=float)
    return float(min(np.linalg.norm(q1 - q2), np.linalg.norm(q1 + q2)))


def polygon_signed_area(points: np.ndarray) -> float:
    """Shoelace area of a closed loop ``(m, 2)`` (last point not repeated); > 0 for CCW."""
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))

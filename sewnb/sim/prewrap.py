"""Pre-wrapping flat panels around the body before the drape (Berthouzoz et al. 2013 style).

GarmentCode places every panel flat, in a plane in front of or behind the body. Closing the
seams from there drags cloth straight through the body (a shoulder or underarm seam has to cross
the torso), and the collision pins it. :func:`prewrap` instead bends each panel around the axis
of the body part it dresses, preserving arc length across the axis, so the seams start nearly
closed and never have to cross the body:

* every panel is assigned a body part (:func:`sewnb.sim.placement.panel_parts`): ``arm_l``/``arm_r``
  (sleeves and cuffs), ``pants``, ``flat`` (left as placed) or ``torso``;
* a vertex at axial coordinate ``s`` and lateral coordinate ``u`` (in its panel's plane, from
  the axis) goes to ``axis(s) + r(s) (cos(u / r) n + sin(u / r) w)`` where ``n`` points from
  the axis to the panel's plane and ``w`` is the group's common lateral direction, so a front
  panel's right edge meets a back panel's right edge;
* ``r(s) = max(W(s) / 2 pi, R_body(s) + margin)``: ``W(s)`` is the summed panel width of the
  group at that height (the garment's girth there), ``R_body`` the radius of a disc with the
  area of the body's cross-section (arms: the round cones; legs: sections of the SDF grid);
* where a sleeve group's girth is shorter than that circle (a cuff smaller than the arm), arc
  length leaves its seams open across the limb, and closing them drags the cloth through it;
  ``WrapConfig.fill_tight`` instead stretches ``u`` by ``P / W`` (at most that factor, tapering
  to none for the short girths of a sleeve cap's top), so the ring starts closed and evenly
  stretched;
* the torso instead uses an ellipse, half-axes the section's half-width and half-depth plus
  ``margin``, scaled up until its perimeter is the girth (``WrapConfig.ellipse``; a torso is
  wider than deep, so the circle of its area cut into the body at the sides);
* the tops of bodice panels are folded over the shoulders along quarter ellipses, after the
  whole garment is lifted so that its shoulder seams can reach over the body
  (:func:`bend_shoulders`, ``WrapConfig.shoulders`` and ``WrapConfig.lift``);
* sleeves and pant legs are first centred on their limb's axis at every height (GarmentCode lays
  a sleeve half with its top seam on the arm's line, and the legs beside each other), and a wrapped
  sleeve is then slid along and turned about its arm onto the bodice's armhole
  (:func:`fit_along_axis`); with ``WrapConfig.armhole_bend`` its armhole is then bent onto the
  bodice's, the sleeve behind it following less and less over that many cm
  (:func:`_bend_onto_partners`: a tube round the arm and a bodice's armhole differ near the
  shoulder and the underarm, where the two cloths started crossing).

Torso and leg axes come from cross-sections of the body's SDF grid (centre of the inside
cells); arm axes from the parametric body's shoulder-wrist chain (``FIT_MEAN_ALL`` for a mesh
body). The drape then starts from the wrapped positions (its first step pushes anything inside
the body out along the SDF normal).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .placement import BodySections, WrapConfig, arm_chain, arm_radii, panel_frame, panel_parts


# --------------------------------------------------------------------------- wrapping
def _girth(s, c, pid, bins):
    """Girth W(s) per height bin: the length of the union of the panels' extents along the
    circumferential coordinate ``c`` (panels overlapping in the flat layout, e.g. a waistband
    over a bodice's hem, count once), interpolated over empty bins."""
    k = np.clip(np.digitize(s, bins) - 1, 0, len(bins) - 2)
    nb = len(bins) - 1
    W = np.zeros(nb)
    iv = []  # per panel: (lo, hi) per bin
    for p in np.unique(pid):
        m = pid == p
        lo = np.full(nb, np.inf)
        hi = np.full(nb, -np.inf)
        np.minimum.at(lo, k[m], c[m])
        np.maximum.at(hi, k[m], c[m])
        iv.append((lo, hi))
    lo = np.stack([a for a, _ in iv], 1)  # (nb, P)
    hi = np.stack([b for _, b in iv], 1)
    order = np.argsort(lo, axis=1)
    lo = np.take_along_axis(lo, order, 1)
    hi = np.take_along_axis(hi, order, 1)
    for b in range(nb):
        ok = np.isfinite(lo[b])
        total, cur_lo, cur_hi = 0.0, None, None
        for a, e in zip(lo[b, ok], hi[b, ok]):
            if cur_hi is None or a > cur_hi:
                if cur_hi is not None:
                    total += cur_hi - cur_lo
                cur_lo, cur_hi = a, e
            else:
                cur_hi = max(cur_hi, e)
        if cur_hi is not None:
            total += cur_hi - cur_lo
        W[b] = total
    centres = 0.5 * (bins[1:] + bins[:-1])
    ok = W > 0
    if not ok.any():
        return np.zeros(len(centres))
    return np.interp(centres, centres[ok], W[ok])


def _ellipse_perimeter(a, b):
    """Ramanujan's approximation of the perimeter of an ellipse with half-axes a, b."""
    return np.pi * (3 * (a + b) - np.sqrt((3 * a + b) * (a + 3 * b)))


def _limit_slope(rb, inside, step, monotone=None):
    """Raise ``rb`` so it changes by at most ``step`` per bin (within ``inside``), and, on the
    bins ``monotone``, so it never shrinks upwards."""
    rb = rb.copy()
    if monotone is not None and len(monotone):
        rb[monotone] = np.maximum.accumulate(rb[monotone])
    for i in range(1, len(rb)):
        rb[i] = max(rb[i], rb[i - 1] - step) if inside[i] and inside[i - 1] else rb[i]
    for i in range(len(rb) - 2, -1, -1):
        rb[i] = max(rb[i], rb[i + 1] - step) if inside[i] and inside[i + 1] else rb[i]
    return rb


def _ellipse_arc_angle(t, a, b, phi_max, n=129):
    """Per point: the angle phi in [0, phi_max] at arc length ``t >= 0`` from phi = 0 along the
    ellipse ``(a cos phi, b sin phi)`` (half-axes per point, or ``b`` a scalar), clamped at
    phi_max; and the arc length up to phi_max. (N,) arrays."""
    phi = np.linspace(0.0, phi_max, n)
    b = np.broadcast_to(b, np.shape(t))
    seg = np.hypot(a[:, None] * np.diff(np.cos(phi))[None], b[:, None] * np.diff(np.sin(phi))[None])
    L = np.concatenate([np.zeros((len(t), 1)), np.cumsum(seg, 1)], 1)  # (N, n)
    tt = np.clip(t, 0.0, L[:, -1])
    k = np.clip((L < tt[:, None]).sum(1) - 1, 0, n - 2)
    r = np.arange(len(t))
    frac = (tt - L[r, k]) / np.maximum(L[r, k + 1] - L[r, k], 1e-12)
    return phi[k] + frac * (phi[1] - phi[0]), L[:, -1]


# a radius (cm) larger than any garment's: panels facing different directions get disjoint
# ranges of the circumferential coordinate R phi0 + u that the girth is measured in
_R_APART = 100.0


def _ellipse_around(phi0, u, A, B, n=257):
    """Per point: the angle phi in [-pi, pi] at arc length ``u`` (|u| at most half the
    perimeter) along the ellipse ``(A sin phi, B cos phi)`` (half-axes per point) from the
    point at the share ``(phi0 + pi) / 2 pi`` of its perimeter from phi = -pi: panels facing
    evenly spaced directions get evenly spaced arcs (on an ellipse equal angles would not),
    and phi0 = 0, pi (front, back) stay at angles 0, pi by symmetry."""
    phi = np.linspace(-np.pi, np.pi, n)
    dphi = phi[1] - phi[0]
    seg = np.hypot(A[:, None] * np.diff(np.sin(phi))[None], B[:, None] * np.diff(np.cos(phi))[None])
    L = np.concatenate([np.zeros((len(u), 1)), np.cumsum(seg, 1)], 1)  # (N, n) arc length from -pi
    P = L[:, -1]
    r = np.arange(len(u))
    t0 = (phi0 + np.pi) / (2 * np.pi) * P  # the share of the perimeter phi0 is around it
    t = np.mod(t0 + np.clip(u, -P / 2, P / 2), P)
    k = np.clip((L < t[:, None]).sum(1) - 1, 0, n - 2)
    frac = (t - L[r, k]) / np.maximum(L[r, k + 1] - L[r, k], 1e-12)
    return phi[k] + frac * dphi


def _wrap(p, pid, normals, axis_fn, e, w, radius_fn, bins, slope=0.35, monotone_above=None, ellipse_fn=None,
          fill: float = 0.0):
    """Wrap points ``p`` (N, 3) of panels ``pid`` around the axis ``axis_fn(s)`` (direction e),
    ``w`` the lateral direction of the group (across the body); returns the wrapped points.
    Each panel keeps the direction it faces (angle phi0 of its outward normal about the axis:
    front and back panels, or the panels of a many-panel skirt placed all around) and its
    lateral coordinate u (in its plane, perpendicular to the axis) becomes arc length from
    phi0 along an ellipse ``A sin(phi) w + B cos(phi) (w x e)`` around the axis. The circle
    (``ellipse_fn`` None) has ``A = B = max(W / 2 pi, radius_fn)``: ``W(s)`` is the girth, the
    summed panel width at that height, and the profile only ever grows from there: its slope is
    limited to ``slope`` (abrupt radius changes would shear the cloth) and above
    ``monotone_above`` it does not shrink upwards (bodice straps keep the angle of the chest
    below them). ``ellipse_fn(s) -> (A, B)`` gives the half-axes across and deep, both scaled
    up where the girth exceeds the perimeter. ``fill`` (> 1): where the girth falls short of the
    perimeter, ``u`` is stretched to go all round (``WrapConfig.fill_tight``)."""
    a0 = axis_fn(np.zeros(1))[0]
    s = (p - a0) @ e
    a = axis_fn(s)
    d = p - a
    nrm = normals[pid]
    nrm = nrm - (nrm @ e)[:, None] * e  # in the plane perpendicular to the axis
    side = np.sign((d * nrm).sum(1))
    side[side == 0] = 1.0
    nout = nrm * side[:, None]
    nout /= np.maximum(np.linalg.norm(nout, axis=1, keepdims=True), 1e-12)
    zh = np.cross(w, e)
    u = (d * np.cross(e, nout)).sum(1)  # lateral coordinate in the panel's plane
    phi0 = np.arctan2(nout @ w, nout @ zh)  # the direction the panel faces: 0 along w x e, pi/2 along w
    Wb = _girth(s, _R_APART * phi0 + u, pid, bins)
    centres = 0.5 * (bins[1:] + bins[:-1])
    lo_s, hi_s = s.min() - bins[1] + bins[0], s.max() + bins[1] - bins[0]
    inside = (centres >= lo_s) & (centres <= hi_s)
    up = np.where(inside & (centres > monotone_above))[0] if monotone_above is not None else None
    step = slope * (bins[1] - bins[0])
    if ellipse_fn is not None:
        A0, B0 = ellipse_fn(centres)
        f = np.maximum(1.0, Wb / np.maximum(_ellipse_perimeter(A0, B0), 1e-9))
        A = np.interp(s, centres, _limit_slope(f * A0, inside, step, up))
        B = np.interp(s, centres, _limit_slope(f * B0, inside, step, up))
    else:
        A = B = np.interp(s, centres, _limit_slope(np.maximum(Wb / (2 * np.pi), radius_fn(centres)), inside, step, up))
    if fill:  # a girth W short of the perimeter P is stretched by P / W to go all round, up to
        # ``fill``; shorter girths (a sleeve cap's top) less and less, back to none at 2 fill - 1
        q = _ellipse_perimeter(A, B) / np.maximum(np.interp(s, centres, Wb), 1e-9)
        u = u * np.clip(np.where(q <= fill, q, 2 * fill - q), 1.0, None)
    ph = _ellipse_around(phi0, u, A, B)
    return a + (A * np.sin(ph))[:, None] * w + (B * np.cos(ph))[:, None] * zh


# --------------------------------------------------------------------------- shoulders
def _quarter_ellipse(a, b, n=65):
    """Arc length table of ``(a cos phi, b sin phi)``, phi in [0, pi/2]: (phi, cumulative length)."""
    phi = np.linspace(0, np.pi / 2, n)
    p = np.stack([a * np.cos(phi), b * np.sin(phi)], 1)
    return phi, np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])


def _solve_b(a, delta):
    """Vertical half-axis ``b`` of the quarter ellipse (a across) whose arc exceeds ``b`` by
    ``delta`` (0 < delta < a; the excess decreases from a at b = 0 to 0 as b grows)."""
    lo, hi = 0.0, 400.0
    for _ in range(40):
        b = 0.5 * (lo + hi)
        if _quarter_ellipse(a, b)[1][-1] - b > delta:
            lo = b
        else:
            hi = b
    return 0.5 * (lo + hi)


def bend_shoulders(x, pov, idx_panels, grid, sec, margin=1.5, col=1.5, min_top=135.0, max_lift=10.0, bend=True):
    """Bend the tops of bodice panels over the shoulders, in vertical planes ``x = const``:
    above ``y_b`` the cloth at depth ``a`` from the torso axis follows a quarter ellipse (half
    axes ``a`` across, ``b`` up) that ends on the body's centre plane at the first height
    ``y_peak`` with ``margin`` clearance above the body, its arc length equal to the cloth's
    length above ``y_b``; front and back panels then meet over the shoulder. ``y_b`` and ``b``
    are found per 1.5 cm column of a panel, smoothed across columns and interpolated in x, so
    the map is continuous; columns whose top is below ``min_top`` (armholes) or that cannot
    reach over stay unbent. If most shoulder columns sit too low for this body, the whole
    garment is first lifted (at most ``max_lift``; gravity settles it later). ``bend=False``
    only lifts, so that the shoulder seams lie above the body (they then close over it). The
    ellipse does not know the body: bent vertices closer than ``margin`` to it are moved out
    along the panel's side (front panels to +z, back panels to -z; :func:`_clear_along`)."""
    x = x.copy()
    panels = [_shoulder_columns(x, pov, q, grid, sec, margin, col, min_top) for q in idx_panels]
    over = 0.3 if bend else 0.0
    need = np.concatenate([c[:, 3] + over * c[:, 2] - c[:, 1] for _, _, c in panels]) if panels else np.zeros(0)
    need = need[np.isfinite(need)]
    if not len(need):
        return x
    lift = float(np.clip(np.percentile(need, 75), 0.0, max_lift))
    x[:, 1] += lift  # the whole garment: no seam opens
    for vid, sign, cols in (panels if bend else []):
        _bend_panel(x, vid, sign, cols, lift, grid, sec, margin)
    return x


def _shoulder_columns(x, pov, q, grid, sec, margin, col, min_top):
    """Panel ``q``'s vertex ids, the side of the torso axis it is on (``sign``: +1 front, -1 back)
    and its ``col`` cm wide columns in x, (C, 4) rows ``(xc, y_top, a, y_peak)``: the column's
    centre, the height of its top vertex, that vertex's depth from the torso axis, and the first
    height with ``margin`` clearance above the body at that x (nan where the top is below
    ``min_top`` or shallower than 2 cm, or where no height is clear), for :func:`bend_shoulders`."""
    vid = np.where(pov == q)[0]
    p = x[vid]
    sign = np.sign(np.median(p[:, 2] - sec.at("zc", p[:, 1])))
    k = np.floor(p[:, 0] / col).astype(int)
    cols = []
    for c in np.unique(k):
        pc = p[k == c]
        top = int(np.argmax(pc[:, 1]))
        y_top, xc = pc[top, 1], (c + 0.5) * col
        a = abs(pc[top, 2] - sec.at("zc", np.array([y_top]))[0])
        y_peak = np.nan
        if y_top >= min_top and a >= 2.0:
            ys = np.arange(y_top - 20.0, y_top + 15.0, 0.5)
            d = grid.query(np.stack([np.full(len(ys), pc[top, 0]), ys, sec.at("zc", ys)], 1), with_grad=False)
            ok = d >= margin
            clear = np.array([ok[i:i + 5].all() for i in range(len(ys))])
            if clear.any():
                y_peak = ys[np.argmax(clear)]
        cols.append((xc, y_top, a, y_peak))
    return vid, sign, np.array(cols, float).reshape(-1, 4)


def _bend_panel(x, vid, sign, cols, lift, grid, sec, margin):
    """One panel's top (vertex ids ``vid``, columns ``cols`` of :func:`_shoulder_columns`, measured
    before the garment was lifted by ``lift``) bent over the shoulder in place in ``x``; a panel
    none of whose columns can reach over is left as it is."""
    xc, y_top, a, y_peak = cols.T
    y_top = y_top + lift
    ok = np.isfinite(y_peak) & (y_top - y_peak > 0.05 * a)
    if not ok.any():
        return
    # one hinge per panel (a smooth map): the median shoulder column sets the quarter
    # ellipse's height b and the hinge y_b = y_peak - b; every vertex above the hinge
    # follows the ellipse with its own depth as the horizontal half-axis
    am = float(np.median(a[ok]))
    yp = float(np.median(y_peak[ok]))
    dm = float(np.median(np.minimum(y_top[ok] - y_peak[ok], 0.95 * a[ok])))
    bb = _solve_b(am, dm)
    y_b = yp - bb
    p = x[vid]
    above = p[:, 1] > y_b
    if not above.any():
        return
    pa = p[above]
    zcb = sec.at("zc", np.array([y_b]))[0]
    av = np.maximum(np.abs(pa[:, 2] - zcb), 1e-3)
    t = pa[:, 1] - y_b
    ph, arc = _ellipse_arc_angle(t, av, bb, np.pi / 2, 65)
    over = np.clip(t - arc, 0.0, 1.0)  # past the centre plane: at most 1 cm further
    pa[:, 1] = y_b + bb * np.sin(ph)
    pa[:, 2] = zcb + sign * (av * np.cos(ph) - over)
    p[above] = _clear_along(pa, np.array([0.0, 0.0, sign]), grid, margin)
    x[vid] = p


def _clear_along(p, direction, grid, margin, reach=12.0, step=0.25):
    """Points closer than ``margin`` to the body moved along ``direction`` to the first point at
    ``margin`` (at most ``reach`` cm; unchanged if none is). The quarter ellipse of
    :func:`bend_shoulders` ignores the body's shape: a GCD back bodice hinged low was bent into
    the upper back (240 vertices of its two back panels more than 1.5 cm inside at y = 122-144), and the drape
    pushed them out along the SDF normal, partly at the front, tearing the panel across the shoulder."""
    d = grid.query(p, with_grad=False)
    bad = np.flatnonzero(d < margin)
    if not len(bad):
        return p
    ts = np.arange(step, reach + step / 2, step)
    pts = p[bad, None, :] + ts[None, :, None] * direction[None, None, :]
    dd = grid.query(pts.reshape(-1, 3), with_grad=False).reshape(len(bad), len(ts))
    ok = dd >= margin
    p = p.copy()
    hit = ok.any(1)
    p[bad[hit]] = pts[hit, ok[hit].argmax(1)]
    return p


# --------------------------------------------------------------------------- the pre-wrap
def prewrap(gm, body=None, grid=None, cfg: WrapConfig | None = None):
    """A copy of ``gm`` whose ``x0`` is wrapped around the body (see the module docstring)."""
    from .body import load_body

    cfg = cfg or WrapConfig()
    body = load_body() if body is None and grid is None else body
    grid = body.grid(1.0) if grid is None else grid
    sec = BodySections(grid)
    parts = panel_parts(gm, cfg)
    normals = np.array([panel_frame(gm, i)[2] for i in range(len(gm.panel_names))])
    pov = gm.panel_of_vertex
    part_v = np.array(parts)[pov]
    bins = np.arange(-10.0, 250.0, cfg.bin)
    x = _wrap_torso(gm, part_v, normals, sec, bins, cfg)
    if cfg.shoulders or cfg.lift:
        bodice = [i for i, pt in enumerate(parts) if pt == "torso" and x[pov == i, 1].min() < 125.0
                  and x[pov == i, 1].max() > 125.0]
        x = bend_shoulders(x, pov, bodice, grid, sec, max_lift=cfg.max_lift if cfg.lift else 0.0, bend=cfg.shoulders)
    _wrap_legs(gm, x, part_v, normals, sec, bins, cfg)
    chain = arm_chain(body)
    radii = arm_radii(body)
    for part, sgn in (("arm_l", 1.0), ("arm_r", -1.0)):
        m = part_v == part
        if m.any():
            _wrap_arm(gm, x, m, sgn, normals, chain, radii, bins, cfg)
    return dataclasses.replace(gm, x0=x)


def _wrap_torso(gm, part_v, normals, sec, bins, cfg):
    """``gm.x0`` with the torso and pants panels (``part_v``: the part of each vertex) wrapped
    around the torso's axis: an ellipse fitted to the body's section (``cfg.ellipse``) or the
    circle of its area, ``cfg.margin`` outside it."""
    pov = gm.panel_of_vertex
    x = gm.x0.copy()
    ey, ex = np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])

    def torso_axis(s):
        return np.stack([np.zeros_like(s), s, sec.at("zc", s)], 1)

    def torso_r(s):
        return sec.at("r", s) + cfg.margin

    def torso_ellipse(s):
        return sec.at("hw", s) + cfg.margin, sec.at("hd", s) + cfg.margin

    tor = (part_v == "torso") | (part_v == "pants")
    if tor.any():
        x[tor] = _wrap(gm.x0[tor], pov[tor], normals, torso_axis, ey, ex, torso_r, bins, monotone_above=cfg.chest_y,
                       ellipse_fn=torso_ellipse if cfg.ellipse else None)
    return x


def _wrap_legs(gm, x, part_v, normals, sec, bins, cfg):
    """The pants panels of ``x`` (in place) wrapped around each leg's axis below the crotch,
    blending into their torso wrap over ``cfg.blend`` cm around it; a leg's panels are those
    whose centre is on its side of x = 0, each first centred on the leg at every height."""
    pov = gm.panel_of_vertex
    ey, ex = np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])
    pants = part_v == "pants"
    if not pants.any():
        return
    for sgn in (1.0, -1.0):
        # a leg's panels: pants vertices on this side of x = 0 (by panel centre)
        cx = np.array([gm.x0[pov == i, 0].mean() for i in range(len(gm.panel_names))])
        m = pants & (np.sign(cx[pov]) == sgn)
        if not m.any():
            continue

        def leg_axis(s, sgn=sgn):
            return np.stack([sgn * sec.at("leg_x", s), s, sec.at("leg_z", s)], 1)

        def leg_r(s):
            return sec.at("leg_r", s) + cfg.margin

        # centre each panel on the leg axis at every height (GarmentCode lays the legs
        # out beside each other, not around the leg)
        pid = pov[m]
        p = _centre_across(gm.x0[m], pid, gm.x0[m, 1], gm.x0[m, 0], sgn * sec.at("leg_x", gm.x0[m, 1]), ex, bins)
        leg = _wrap(p, pid, normals, leg_axis, ey, ex, leg_r, bins)
        t = np.clip((gm.x0[m, 1] - (sec.crotch - cfg.blend)) / (2 * cfg.blend), 0.0, 1.0)[:, None]
        x[m] = t * x[m] + (1 - t) * leg


def _wrap_arm(gm, x, m, sgn, normals, chain, radii, bins, cfg):
    """The vertices ``m`` of one arm's panels (``sgn`` +1: left, -1: right) of ``x``, in place,
    wrapped around the arm (shoulder-wrist line of ``chain``, cones of ``radii``), each panel
    first centred on the arm (``cfg.centre_sleeves``), then fitted onto the bodice's armhole
    (``cfg.armhole_fit``, ``cfg.armhole_bend``)."""
    pov = gm.panel_of_vertex
    mirror = np.array([sgn, 1.0, 1.0])
    sh, wr = chain[0] * mirror, chain[2] * mirror
    L = np.linalg.norm(wr - sh)
    e = (wr - sh) / L
    # the lateral direction: in the panels' (common) plane, perpendicular to the arm
    n0 = normals[pov[m]].mean(0)
    n0 /= max(np.linalg.norm(n0), 1e-12)
    ep = e - (e @ n0) * n0
    ep /= np.linalg.norm(ep)
    w = np.cross(n0, ep)
    if w[1] < 0:  # consistent for both arms: w points up-ish
        w = -w

    def arm_axis(s, sh=sh, ep=ep):
        return sh[None, :] + s[:, None] * ep[None, :]

    def arm_r(s, L=L):
        return np.interp(s, [0.0, 0.5 * L, L], radii[:3]) + cfg.margin

    p = gm.x0[m]
    if cfg.centre_sleeves:  # each panel's width at every s centred on the arm (GarmentCode
        # may place a sleeve half with its top seam on the arm's line, not its middle)
        s_arm = (p - sh) @ ep
        p = _centre_across(p, pov[m], s_arm, (p - sh) @ w, np.zeros(len(p)), w, bins - 50.0)
    x[m] = _wrap(p, pov[m], normals, arm_axis, ep, w, arm_r, bins - 50.0, fill=cfg.fill_tight)
    # the wrap ran about ep, the arm's direction in the panels' plane (so that s and u are
    # in-plane coordinates); turn it about the shoulder onto the arm itself (the A-pose arm
    # points ~7 degrees out of GarmentCode's sleeve plane: 6 cm off at the wrist)
    x[m] = sh + (x[m] - sh) @ _rotation_between(ep, e).T
    if cfg.armhole_fit:
        x[m] = _fit_to_partners(gm, x, m, sh, e)
    if cfg.armhole_bend > 0:
        x[m] = _bend_onto_partners(gm, x, m, sh, e, cfg.armhole_bend)


# --------------------------------------------------------------------------- sleeves onto the armhole
def fit_along_axis(p, q, origin, e):
    """The rigid motion about the line ``origin + t e`` (a turn by ``phi`` about it and a slide
    ``t`` along it) that takes points ``p`` closest to ``q`` in least squares (closed form: the
    slide is the mean axial offset, the angle that of the 2D Procrustes problem about the axis).
    Returns ``(R, t)``: a point y maps to ``origin + R (y - origin) + t e``."""
    P, Q = p - origin, q - origin
    t = float(np.mean((Q - P) @ e))
    Pp, Qp = P - np.outer(P @ e, e), Q - np.outer(Q @ e, e)
    phi = np.arctan2(float(np.einsum("ij,ij->i", np.cross(Pp, Qp), e[None]).sum()), float((Pp * Qp).sum()))
    K = _skew(e)
    R = np.eye(3) + np.sin(phi) * K + (1.0 - np.cos(phi)) * K @ K
    return R, t


def _fit_to_partners(gm, x, m, origin, e):
    """Positions of the vertices ``m`` (one arm's panels) moved along and about the arm axis so
    that their stitches to the rest of the garment (the armhole) are as short as possible. The
    sleeve is wrapped where GarmentCode placed it along the arm, the bodice where the torso wrap
    and the shoulder lift put it: their armhole seams started 5-15 cm apart."""
    p, q = _stitch_pairs(gm, x, m)
    if len(p) < 3:
        return x[m]
    R, t = fit_along_axis(p, q, origin, e)
    return origin + (x[m] - origin) @ R.T + t * e


def _stitch_pairs(gm, x, m):
    """Stitched points across the border of the vertex set ``m``: (P on the ``m`` side, Q their
    partners on the rest), both (K, 3); empty without seams."""
    if not len(gm.seams):
        return np.zeros((0, 3)), np.zeros((0, 3))
    i, j, k = gm.seams.T
    tt = gm.seam_t
    partner = (1 - tt)[:, None] * x[j] + tt[:, None] * x[k]
    a = m[i] & ~m[j] & ~m[k]          # m's vertex i stitched to the rest
    b = ~m[i] & m[j] & m[k]           # the rest's vertex i stitched to m
    return np.concatenate([x[i[a]], partner[b]]), np.concatenate([partner[a], x[i[b]]])


def _bend_onto_partners(gm, x, m, origin, e, length):
    """Positions of the vertices ``m`` (one wrapped sleeve) with its armhole moved onto its stitch
    partners (the bodice's armhole) and the sleeve behind it following, less and less: a vertex
    at angle ``theta`` about the arm axis (``origin``, ``e``) and ``s`` cm along it from the armhole
    there moves by the armhole's gap at ``theta`` times ``max(0, 1 - s / length)``. A sleeve wrapped
    round its arm and slid onto the armhole (:func:`_fit_to_partners`) still crosses the bodice near
    the shoulder and the underarm, where the cap's tube and the bodice's armhole differ."""
    P, Q = _stitch_pairs(gm, x, m)
    if len(P) < 3:
        return x[m]
    u1 = np.cross(e, [0.0, 0.0, 1.0])
    u1 /= max(np.linalg.norm(u1), 1e-12)
    u2 = np.cross(e, u1)

    def angle(p):
        d = p - origin
        return np.arctan2(d @ u2, d @ u1)

    th = angle(P)
    order = np.argsort(th)
    th, gap, s_ring = th[order], (Q - P)[order], ((P - origin) @ e)[order]
    th_p = np.concatenate([th - 2 * np.pi, th, th + 2 * np.pi])  # periodic interpolation

    def at(values, t):
        return np.interp(t, th_p, np.concatenate([values] * 3))

    p = x[m]
    tv = angle(p)
    s = (p - origin) @ e - at(s_ring, tv)
    w = np.clip(1.0 - s / length, 0.0, 1.0)
    return p + w[:, None] * np.stack([at(gap[:, c], tv) for c in range(3)], 1)


def _centre_across(p, pid, s, u, target, w, bins):
    """``p`` with each panel shifted along ``w`` at every height so that the middle of its
    extent in the lateral coordinate ``u`` (per bin of the axial coordinate ``s``, interpolated
    between bins) lies at ``target``."""
    p = p.copy()
    k = np.clip(np.digitize(s, bins) - 1, 0, len(bins) - 2)
    centres = 0.5 * (bins[:-1] + bins[1:])
    for q in np.unique(pid):
        mq = pid == q
        lo = np.full(len(bins) - 1, np.inf)
        hi = np.full(len(bins) - 1, -np.inf)
        np.minimum.at(lo, k[mq], u[mq])
        np.maximum.at(hi, k[mq], u[mq])
        ok = np.isfinite(lo)
        mid = np.interp(s[mq], centres[ok], 0.5 * (lo[ok] + hi[ok]))
        p[mq] += (target[mq] - mid)[:, None] * w
    return p


def _rotation_between(a, b) -> np.ndarray:
    """The 3x3 rotation taking unit vector ``a`` to unit vector ``b`` about ``a x b`` (Rodrigues)."""
    v, c = np.cross(a, b), float(np.dot(a, b))
    if np.linalg.norm(v) < 1e-12:
        return np.eye(3)
    K = _skew(v)
    return np.eye(3) + K + K @ K / (1.0 + c)


def _skew(v) -> np.ndarray:
    """The cross-product matrix ``[v]x`` (``[v]x y = v x y``)."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


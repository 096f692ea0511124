"""Torso halves of shirts, tees and bodices: ``left/right_ftorso`` and ``left/right_btorso``.

Each half is drawn in world-aligned coordinates (x across the body, y up, cm) as a front-style
CCW loop from the centre of the hem: hem (optionally split by a waist dart), side seam,
armhole (``left_armhole``), shoulder, neckline (``left_collar``), centre line. The back half
is the same outline with a shallower neckline, travelled CW. Front and back share the side
and shoulder vectors, so those seams match exactly; the right halves are mirror images.
"""
from __future__ import annotations

import numpy as np

from ..pattern import geometry as G
from .builder import Garment, Piece, add_mirrored, right_name, split_curve

FRONT_Z, BACK_Z = 30.0, -25.0

# front necklines N → C: control points as fractions of the box [0, Nx] x [Cy, Ny] they stay in
# (so a deep, wide neckline never reaches the armhole)
NECKLINES = {"scoop": ("quadratic", [(1.0, 0.0)]), "square": ("cubic", [(1.0, 0.15), (0.15, 0.0)]),
             "boat": ("cubic", [(0.55, 0.8), (0.2, 0.0)])}


def neckline(kind: str, n, c) -> tuple:
    """``(kind, params)`` of a front neckline from the neck point ``n`` to the centre ``c``."""
    n, c = np.asarray(n, dtype=float), np.asarray(c, dtype=float)
    if kind == "v":
        return "line", ()
    if kind == "crew":  # circle arc; its apex kept inside the box
        d = c - n
        chord = float(np.linalg.norm(d))
        normal = np.array([-d[1], d[0]]) / chord
        sag = min(0.35 * chord, 0.9 * (n[0] / 2) / abs(normal[0]), 0.9 * ((n[1] - c[1]) / 2) / abs(normal[1]))
        return "circle", ((chord**2 / 4 + sag**2) / (2 * sag), False, False)
    curve, fracs = NECKLINES[kind]
    ctrl = np.array([[fx * n[0], c[1] + fy * (n[1] - c[1])] for fx, fy in fracs])
    return curve, tuple(map(tuple, G.abs_to_rel(ctrl, n, c)))


def _scoop(kind: str, depth: float, chord: float) -> tuple:
    """Curvature params of an inward scoop (armhole/neck) of relative depth ``depth``."""
    if kind == "cubic":
        return ("cubic", ((0.2, depth), (0.5, 0.6 * depth)))
    if kind == "quadratic":
        return ("quadratic", ((0.35, 0.8 * depth),))
    sag = max(0.5 * depth, 0.05) * chord  # circle through both ends with this sagitta
    return ("circle", ((chord**2 / 4 + sag**2) / (2 * sag), False, False))


def torso_frame(design: dict, body: dict, at_waist: bool) -> dict:
    """Key points and widths of the torso (cm, world-aligned)."""
    t = design["top"]
    waist_y = body["_waist_level"]
    neck_y = body["height"] - body["head_l"]
    below = 0.0 if at_waist else t["length"]
    e = t["ease"]
    wb = (body["bust"] + e) / 4
    ww = (body["waist"] + e) / 4
    whip = (body["hips"] + e) / 4
    fitted = bool(t["fitted"]) and below < 3.0
    hem_w = wb if (fitted or below < 0.5 * body["hips_line"]) else max(wb, whip)
    dart = float(np.clip(wb - ww, 0.0, 0.3 * wb)) if fitted else 0.0
    sx = body["shoulder_w"] / 2 + 1.0
    nx = min(body["neck_w"] / 2 + t["neck_width"], sx - 4.0)
    sy = neck_y - np.tan(np.radians(body["shoulder_incl"])) * (sx - nx)
    return {
        "hem_y": waist_y - below, "waist_y": waist_y, "hem_w": hem_w, "dart": dart,
        "armpit": np.array([wb, neck_y - body["_armscye_depth"] - 4.0]),
        "shoulder": np.array([sx, sy]), "neck": np.array([nx, neck_y]),
        "depth_front": t["neck_depth"], "depth_back": 1.5 + 0.12 * t["neck_depth"],
        "bust_y": neck_y - body["bust_line"],
    }


def torso_half(name: str, design: dict, f: dict, back: bool) -> Piece:
    """One front-style (CCW) left torso half; the caller reverses the back one."""
    t = design["top"]
    h = f["hem_y"]
    p = Piece(name, (0.0, h), "body", translation=(0, 0, BACK_Z if back else FRONT_Z))
    if f["dart"] > 0:
        dx, dw = 0.5 * f["hem_w"], f["dart"]
        apex = h + 0.75 * max(f["bust_y"] - h, 6.0)
        p.to((dx - dw / 2, h), key="hem0").to((dx, apex), key="dart_a").to((dx + dw / 2, h), key="dart_b")
        p.to((f["hem_w"], h), key="hem1")
    else:
        p.to((f["hem_w"], h), key="hem")
    a, s, n = f["armpit"], f["shoulder"], f["neck"]
    p.to(a, key="side")
    if t["strapless"]:
        return p.to((0.0, a[1] + 3.0), "quadratic", ((0.5, -0.06),), key="top",
                    label="strapless_top").close(key="center")
    depth = t["armhole_depth"] * (0.6 if back else 1.0)
    kind, params = _scoop(t["armhole"], depth, float(np.linalg.norm(s - a)))
    m, p0, p1 = split_curve(a, s, kind, params, 0.35)  # GarmentCode splits the armhole too
    p.to(m, kind, p0, key="armhole0", label="left_armhole").to(s, kind, p1, key="armhole1", label="left_armhole")
    p.to(n, key="shoulder")
    c = np.array([0.0, n[1] - (f["depth_back"] if back else f["depth_front"])])
    if back:
        kind, params = _scoop("quadratic", 0.35, 0) if t["neckline"] in ("crew", "scoop") else ("line", ())
    else:
        kind, params = neckline(t["neckline"], n, c)
    p.to(c, kind, params, key="neck", label="left_collar")
    return p.close(key="center")


def build_torso(design: dict, body: dict, at_waist: bool) -> tuple[Garment, dict]:
    """The four torso halves and their seams → ``(garment, hem interface)``.

    The interface lists the hem edges from the body's right (−X) to its left (+X), front and
    back: ``{"front": [(panel, key, length)], "back": [...]}`` (what a skirt or pants sew to).
    """
    f = torso_frame(design, body, at_waist)
    g = Garment("torso")
    front = torso_half("left_ftorso", design, f, back=False)
    back = torso_half("left_btorso", design, f, back=True).reversed()
    add_mirrored(g, front, back)
    for a, b in (("side", "side"), ("shoulder", "shoulder")):
        if a in front.keys():
            g.sew_mirrored("left_ftorso", a, "left_btorso", b)
    for left in ("left_ftorso", "left_btorso"):
        g.sew(left, "center", right_name(left), "center")
        if "dart_a" in front.keys():
            for name in (left, right_name(left)):
                g.sew(name, "dart_a", name, "dart_b")
    hem_keys = ["hem0", "hem1"] if "hem0" in front.keys() else ["hem"]
    iface = {}
    for side, left in (("front", "left_ftorso"), ("back", "left_btorso")):
        right = right_name(left)
        iface[side] = [(right, k, g.pieces[right].chord(k)) for k in reversed(hem_keys)] + \
                      [(left, k, g.pieces[left].chord(k)) for k in hem_keys]
    return g, iface

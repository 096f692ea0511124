"""Sleeves ``left/right_sleeve_f/_b`` and cuffs (``sl_left_cuff_f`` bands, ``sl_left_cuff_skirt_f``
flared cuffs), sewn into the torso's armholes.

A sleeve is drawn in its own frame: x along the arm from the top of the shoulder (origin) to
the wrist, y across the arm (the panel lies below y = 0). Its cap is the armhole curve itself
(the same relative curvature on a chord of the same length), travelled the other way, so the
seam lengths agree exactly; the front and back halves share the top and underarm seams. The
sleeve sits at the shoulder point rotated about Z by the body's arm angle (GarmentCode's
A-pose), x = ±shoulder_w/2, front z = +17.5, back z = −12.5.
"""
from __future__ import annotations

import numpy as np

from .builder import Garment, Piece, add_mirrored, arc, reverse_params, rigid_map

FRONT_Z, BACK_Z = 17.5, -12.5


def sleeve_half(name: str, design: dict, body: dict, armhole: list, at, back: bool) -> list[Piece]:
    """Front-style (CCW) left sleeve half (+ its cuff) from the torso's two armhole edges
    ``(start, end, kind, params)`` (armpit → middle → shoulder)."""
    s = design["sleeve"]
    (a, m, k0, p0), (_, sh, k1, p1) = armhole
    chord = float(np.linalg.norm(sh - a))
    phi = np.radians(s["cap_angle"])
    q = chord * np.array([np.sin(phi), -np.cos(phi)])
    w = -q[1]
    length = max(body["arm_length"] * s["length"], q[0] + 6.0)
    wc = max(w * s["end_width"], body["wrist"] / 2 + 1.5)
    place = dict(translation=(at[0], at[1], BACK_Z if back else FRONT_Z),
                 rotation=(0.0, 0.0, -body["arm_pose_angle"]))
    p = Piece(name, (0.0, 0.0), "arm", **place)
    to_sleeve = rigid_map(sh, a, (0.0, 0.0), q)  # the armhole moved onto the cap's chord
    p.to(to_sleeve(m), k1, reverse_params(k1, p1), key="cap0").to(q, k0, reverse_params(k0, p0), key="cap1")
    p.to((length, -wc), key="under").to((length, 0.0), key="wrist").close(key="top")
    pieces = [p]
    if s["cuff"] != "none":
        cl = s["cuff_length"]
        cname = name.replace("left_sleeve_", "sl_left_cuff_skirt_" if s["cuff"] == "flared" else "sl_left_cuff_")
        c = Piece(cname, (length, -wc), "arm", **place)
        if s["cuff"] == "band":
            c.to((length + cl, -wc), key="bottom").to((length + cl, 0.0), key="end")
        else:  # flared: the bottom fans out, the open end is an arc about the top-seam point
            ang = np.arctan2(-wc * 1.5, cl)
            e0, e1, arc_p = arc((length, 0.0), np.hypot(cl, 1.5 * wc), ang, 0.0)
            c.to(e0, key="bottom").to(e1, "circle", arc_p, key="end")
        c.to((length, 0.0), key="top").close(key="join")
        pieces.append(c)
    return pieces


def add_sleeves(g: Garment, design: dict, body: dict) -> None:
    """Sleeves (and cuffs) on both sides of a torso already in ``g``."""
    front = g.pieces["left_ftorso"]
    back_ccw = g.pieces["left_btorso"].reversed()
    shoulder = front.edge("armhole1")[1]
    holes = {k: [p.edge("armhole0"), p.edge("armhole1")] for k, p in (("f", front), ("b", back_ccw))}
    f = sleeve_half("left_sleeve_f", design, body, holes["f"], shoulder, back=False)
    b = [p.reversed() for p in sleeve_half("left_sleeve_b", design, body, holes["b"], shoulder, back=True)]
    add_mirrored(g, *f, *b)
    for side, torso in (("f", "left_ftorso"), ("b", "left_btorso")):
        g.sew_mirrored(f"left_sleeve_{side}", "cap0", torso, "armhole1")
        g.sew_mirrored(f"left_sleeve_{side}", "cap1", torso, "armhole0")
    for k in ("top", "under"):
        g.sew_mirrored("left_sleeve_f", k, "left_sleeve_b", k)
    if len(f) > 1:
        cf, cb = f[1].name, b[1].name
        g.sew_mirrored(cf, "join", "left_sleeve_f", "wrist")
        g.sew_mirrored(cb, "join", "left_sleeve_b", "wrist")
        for k in ("top", "bottom"):
            g.sew_mirrored(cf, k, cb, k)

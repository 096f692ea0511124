"""Collars (``left/right_collar_front/_back`` bands) and hoods (``left/right_hood``).

Both start from the torso necklines: a collar band's lower edge is the neckline curve itself
(same relative curvature and chord, travelled the other way), so the seam length matches
exactly; a hood's lower edge chains the front and the (mirrored) back neckline. The band
stands up from the neckline; the hood is a side panel rotated ±90° about Y (GarmentCode's
placement) with the two halves sewn along the crown.
"""
from __future__ import annotations

import numpy as np

from .builder import Garment, Piece, add_mirrored, mirror_params, reverse_params

COLLAR_Z = {"front": 10.0, "back": -10.0}


def collar_band(name: str, neck: tuple, height: float, z: float) -> Piece:
    """CCW band on the neckline ``neck = (N, C, kind, params)`` (neck point → centre)."""
    n, c, kind, params = neck
    up = np.array([0.0, height])
    p = Piece(name, c, "body", translation=(0, 0, z))
    p.to(n, kind, reverse_params(kind, params), key="neck")
    return p.to(n + up, key="side").to(c + up, key="top").close(key="center")


def add_collar(g: Garment, design: dict, body: dict) -> None:
    """A band collar or a hood on a torso already in ``g`` (not for strapless tops)."""
    kind = design["collar"]["kind"]
    front = g.pieces["left_ftorso"].edge("neck")
    back = g.pieces["left_btorso"].reversed().edge("neck")
    if kind == "band":
        h = design["collar"]["height"]
        cf = collar_band("left_collar_front", front, h, COLLAR_Z["front"])
        cb = collar_band("left_collar_back", back, h, COLLAR_Z["back"]).reversed()
        add_mirrored(g, cf, cb)
        g.sew_mirrored("left_collar_front", "neck", "left_ftorso", "neck")
        g.sew_mirrored("left_collar_back", "neck", "left_btorso", "neck")
        g.sew_mirrored("left_collar_front", "side", "left_collar_back", "side")
        g.sew("left_collar_back", "center", "right_collar_back", "center")
    elif kind == "hood":
        g.add(*add_hood(g, front, back, body))
        g.sew_mirrored("left_hood", "neck_f", "left_ftorso", "neck")
        g.sew_mirrored("left_hood", "neck_b", "left_btorso", "neck")
        for k in ("back", "crown"):
            g.sew("left_hood", k, "right_hood", k)


def add_hood(g: Garment, front: tuple, back: tuple, body: dict) -> list:
    """Left hood in its side frame (x from the front neck towards the back, y up) + mirror."""
    n_f, c_f, kf, pf = front
    n_b, c_b, kb, pb = back
    nprime = n_f - c_f  # the front neckline, translated: centre front at the origin
    vb = (c_b - n_b) * [-1, 1]  # the back neckline, mirrored to run on towards the back
    cb = nprime + vb
    hh = body["head_l"] + 6.0
    p = Piece("left_hood", (0.0, 0.0), "body", translation=(0.8 * n_f[0], c_f[1], COLLAR_Z["front"] + 2),
              rotation=(0.0, 90.0, 0.0))
    p.to(nprime, kf, reverse_params(kf, pf), key="neck_f")
    p.to(cb, kb, mirror_params(kb, pb), key="neck_b")
    p.to(cb + (4.0, 0.6 * hh), key="back")
    p.to((2.0, hh), "quadratic", ((0.45, -0.18),), key="crown")
    p.close(key="face")
    mirror = p.mirrored("right_hood")
    return [p, mirror]

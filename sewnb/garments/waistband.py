"""Waistbands ``wb_front``/``wb_back``: the adapter between a lower garment and what is above.

The band's bottom is cut into the lower garment's waist edges and its top into the upper
garment's hem edges (or one edge labelled ``lower_interface`` when nothing is above), so any
skirt or pants can be sewn to any bodice. When the front takes more of the lower waist than
of the upper one the bands become trapezoids whose side seams still match (the front and back
slants are opposite).
"""
from __future__ import annotations

import numpy as np

from .builder import Garment, Piece, arc

FRONT_Z, BACK_Z = 20.0, -15.0


def band_piece(name: str, bottom: list, top: list, y_bottom: float, height: float, back: bool,
               curved: bool = True) -> Piece:
    """Front-style (CCW) band cut into ``bottom``/``top`` lengths listed −X → +X. ``curved``
    (only when top and bottom are equally long): both are arcs of one radius, as GarmentCode's
    curved bands; otherwise straight (a rectangle or trapezoid)."""
    b, t = sum(bottom), sum(top)
    if not curved or abs(b - t) > 1e-9:
        p = Piece(name, (-b / 2, y_bottom), "body", translation=(0, 0, BACK_Z if back else FRONT_Z))
        x = -b / 2
        for i, length in enumerate(bottom):
            x += length
            p.to((x, y_bottom), key=f"bottom{i}")
        p.to((t / 2, y_bottom + height), key="side_l")
        x = t / 2
        for i in reversed(range(len(top))):
            x -= top[i]
            p.to((x, y_bottom + height), key=f"top{i}", label="lower_interface")
        return p.close(key="side_r")
    radius = 1.5 * max(b, t)
    cb, ct = np.array([0.0, y_bottom + radius]), np.array([0.0, y_bottom + height + radius])
    ang = -np.pi / 2 - b / radius / 2
    p = Piece(name, cb + radius * np.array([np.cos(ang), np.sin(ang)]), "body",
              translation=(0, 0, BACK_Z if back else FRONT_Z))
    for i, length in enumerate(bottom):
        _, e, prm = arc(cb, radius, ang, ang + length / radius)
        ang += length / radius
        p.to(e, "circle", prm, key=f"bottom{i}")
    ang = -np.pi / 2 + t / radius / 2
    p.to(ct + radius * np.array([np.cos(ang), np.sin(ang)]), key="side_l")
    for i in reversed(range(len(top))):
        _, e, prm = arc(ct, radius, ang, ang - top[i] / radius)
        ang -= top[i] / radius
        p.to(e, "circle", prm, key=f"top{i}", label="lower_interface")
    return p.close(key="side_r")


def build_waistband(design: dict, lower: dict, upper: dict | None, y_top: float) -> tuple[Garment, dict]:
    """Bands sewn to the ``lower`` interface; returns the top interface (to sew to ``upper``)."""
    # an odd number of gores gives the front one gore more than half the waist: the bands turn
    # into trapezoids, kept at least as tall as their side slant
    slant = max(abs(sum(l for *_, l in lower[side]) - sum(l for *_, l in (upper or lower)[side])) / 2
                for side in ("front", "back"))
    h = max(design["waistband"]["width"], 1.5 * slant)
    g = Garment("waistband")
    out = {}
    for side, back in (("front", False), ("back", True)):
        bottom = [l for _, _, l in lower[side]]
        top = [l for _, _, l in upper[side]] if upper else [sum(bottom)]
        p = band_piece(f"wb_{side}", bottom, top, y_top - h, h, back, design["waistband"]["curved"])
        g.add(p.reversed() if back else p)
        for i, (name, key, _) in enumerate(lower[side]):
            g.sew(f"wb_{side}", f"bottom{i}", name, key)
        out[side] = [(f"wb_{side}", f"top{i}", l) for i, l in enumerate(top)]
    for k in ("side_l", "side_r"):
        g.sew("wb_front", k, "wb_back", k)
    return g, out

"""Pants: ``pant_f_l``/``pant_b_l`` (+ mirrored ``_r``) with crotch curves, and cuffs
(``pant_l_cuff_f``/``_b``).

A leg half is drawn front-style (CCW) in world-aligned coordinates: hem, outer side seam
(hem → hip → waist, curved at the hip), waist, centre rise line, crotch curve (reaching
across the centre), inseam. Front and back share the outer side and inseam vectors (the back
has a longer crotch extension and a wider hem), so those seams match exactly; left and right
halves are sewn along the rise and crotch.
"""
from __future__ import annotations

import numpy as np

from ..pattern.geometry import abs_to_rel
from .builder import Garment, Piece, add_mirrored, right_name

FRONT_Z, BACK_Z = 25.0, -20.0


def own_waist(body: dict, ease: float) -> dict:
    q = (body["waist"] + ease) / 4
    return {"front": [q, q], "back": [q, q]}


def leg_half(name, design, body, lengths, y_top, back: bool, xi_front=None) -> Piece:
    """One front-style (CCW) left leg half; ``lengths`` = its waist edges, centre → side."""
    d = design["pants"]
    hq = (body["hips"] + d["ease"]) / 4
    ce_front, ce = 0.2 * hq, (0.35 if back else 0.2) * hq
    y_hip = y_top - body["hips_line"]
    y_cr = y_top - body["hips_line"] - body["crotch_hip_diff"]
    y_hem = max(y_top - max(d["length"] * (y_top - 2.0), (y_top - y_cr) + 6.0),
                2.0 + (d["cuff_length"] if d["cuff"] else 0))
    xw = sum(lengths)
    hq = max(hq, xw + 1.0)
    cx = (hq - ce_front) / 2
    hw = d["hem_width"] * (hq + ce_front) / 2
    xi, xo = cx - hw - (ce - ce_front), cx + hw
    p = Piece(name, (xi, y_hem), "leg", translation=(0, 0, BACK_Z if back else FRONT_Z))
    p.to((xo, y_hem), key="hem").to((hq, y_hip), key="side")
    p.to((xw, y_top), "quadratic", ((0.5, -0.1),), key="side_top")
    x = xw
    for i in reversed(range(len(lengths))):
        x -= lengths[i]
        p.to((x, y_top), key=f"waist{i}")
    y_rise = y_hip - 0.3 * (y_hip - y_cr)
    p.to((0.0, y_rise), key="center")
    start, end = np.array([0.0, y_rise]), np.array([-ce, y_cr])
    ctrl = abs_to_rel(np.array([[0.0, y_cr + 0.25 * (y_rise - y_cr)]]), start, end)[0]
    if back:
        p.to(end, "quadratic", ((float(ctrl[0]), float(ctrl[1])),), key="crotch")
    else:
        c2 = abs_to_rel(np.array([[-0.5 * ce, y_cr]]), start, end)[0]
        p.to(end, "cubic", ((float(ctrl[0]), float(ctrl[1])), (float(c2[0]), float(c2[1]))), key="crotch")
    return p.close(key="inseam")


def cuff_piece(name: str, leg: Piece, length: float) -> Piece:
    xi, y = leg.points[0]
    xo = leg.points[1][0]
    c = Piece(name, (xi, y - length), "leg", translation=leg.translation)
    return c.to((xo, y - length), key="hem").to((xo, y), key="side").to((xi, y), key="join").close(key="inner")


def build_pants(design: dict, body: dict, lengths: dict | None, y_top: float, own: bool = False
                ) -> tuple[Garment, dict]:
    """Four leg halves (+ cuffs) → ``(garment, waist interface −X → +X)``; ``own``: split each
    side's total into two halves."""
    lengths = lengths or own_waist(body, design["pants"]["ease"])
    if own:
        lengths = {k: [sum(v) / 2, sum(v) / 2] for k, v in lengths.items()}
    g = Garment("pants")
    halves = {}
    for side, back in (("front", False), ("back", True)):
        ls = lengths[side]
        left = ls[len(ls) // 2:]  # the left leg holds the +X half, listed centre → side
        p = leg_half(f"pant_{side[0]}_l", design, body, left, y_top, back)
        halves[side] = p.reversed() if back else p
    pieces = [halves["front"], halves["back"]]
    if design["pants"]["cuff"]:
        cl = design["pants"]["cuff_length"]
        cf = cuff_piece("pant_l_cuff_f", halves["front"], cl)
        cb = cuff_piece("pant_l_cuff_b", halves["back"].reversed(), cl).reversed()
        pieces += [cf, cb]
    add_mirrored(g, *pieces)
    for k in ("side", "side_top", "inseam"):
        g.sew_mirrored("pant_f_l", k, "pant_b_l", k)
    for left in ("pant_f_l", "pant_b_l"):
        for k in ("center", "crotch"):
            g.sew(left, k, right_name(left), k)
    if design["pants"]["cuff"]:
        g.sew_mirrored("pant_l_cuff_f", "join", "pant_f_l", "hem")
        g.sew_mirrored("pant_l_cuff_b", "join", "pant_b_l", "hem")
        for k in ("side", "inner"):
            g.sew_mirrored("pant_l_cuff_f", k, "pant_l_cuff_b", k)
    iface = {}
    for side in ("front", "back"):
        n = len(lengths[side]) // 2
        left, right = f"pant_{side[0]}_l", f"pant_{side[0]}_r"
        iface[side] = [(right, f"waist{i}", lengths[side][n - 1 - i]) for i in reversed(range(n))] + \
                      [(left, f"waist{i}", lengths[side][n + i]) for i in range(n)]
    return g, iface

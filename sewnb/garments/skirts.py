"""Skirts: straight / A-line / pencil (``skirt_front``/``skirt_back``, darts, slits), circle and
half-circle (arcs), many-gore (``skirt_panel_K``, 4–15 panels), godets (``ins_skirt_front_K``
inserts) and tiered levels (``skirt_front_K``, gathered).

Every builder takes the waist lengths it must match, ``{"front": [...], "back": [...]}`` in
cm from the body's right (−X) to its left (+X), or ``None`` to choose its own, and returns
``(garment, interface)`` with the waist edges in the same order. Front panels are CCW, back
panels the same outline travelled CW; side-seam vectors are shared so seams match exactly.
"""
from __future__ import annotations

import numpy as np

from .builder import Garment, Piece, arc

FRONT_Z, BACK_Z = 25.0, -20.0


def own_waist(body: dict, ease: float = 2.0) -> dict:
    w = (body["waist"] + ease) / 2
    return {"front": [w], "back": [w]}


def top_items(lengths: list, darts: float = 0.0, depth: float = 0.0) -> list:
    """Waist items −X → +X: ``("waist{i}", length)`` segments, with ``("dart{j}", width, depth)``
    between them when ``darts`` > 0 (a single own waist is then cut 1/4, 1/2, 1/4)."""
    if darts <= 0:
        return [(f"waist{i}", l) for i, l in enumerate(lengths)]
    w = sum(lengths)
    return [("waist0", w / 4), ("dart0", darts, depth), ("waist1", w / 2), ("dart1", darts, depth), ("waist2", w / 4)]


def top_width(items: list) -> float:
    return sum(it[1] for it in items)


def draw_top(p: Piece, x_right: float, y: float, items: list) -> None:
    """Waist edges (and V darts) at height ``y``, travelled +X → −X."""
    x = x_right
    for it in reversed(items):
        x -= it[1]
        if len(it) == 3:
            p.to((x + it[1] / 2, y - it[2]), key=it[0] + "a").to((x, y), key=it[0] + "b")
        else:
            p.to((x, y), key=it[0])


def _sides(body: dict, s: dict, half_top: float, y_top: float, kind: str) -> tuple:
    """Hip and hem offsets beyond the waist corner, shared by front and back (``half_top`` is
    the wider of the two half waists): ``(dx_hip, y_hip, dx_hem, y_hem)``."""
    length = min(s["length"], y_top - 3.0)
    y_hem = y_top - length
    y_hip = y_top - min(body["hips_line"], 0.6 * length)
    dx_hip = max((body["hips"] + 4) / 4 - half_top, 1.0)
    flare = {"straight": 0.0, "pencil": -min(3.0, 0.1 * half_top), "aline": s["flare"]}.get(kind, s["flare"] * 0.5)
    return dx_hip, y_hip, dx_hip + flare, y_hem


def straight_panel(name, s, body, items, y_top, kind, back, hem=None, half_ref=None) -> Piece:
    """A skirt front (CCW) spanning the whole front: hem, left side (+X), waist, right side."""
    half = top_width(items) / 2
    dx_hip, y_hip, dx_hem, y_hem = _sides(body, s, half_ref or half, y_top, kind)
    p = Piece(name, (-(half + dx_hem), y_hem), "leg", translation=(0, 0, BACK_Z if back else FRONT_Z))
    if hem is None:
        hem_kind = ("quadratic", ((0.5, -0.04),)) if kind == "aline" else ("line", ())
        p.to((half + dx_hem, y_hem), *hem_kind, key="hem")
    else:
        hem(p, half + dx_hem, y_hem)
    slit = (np.array([dx_hem - dx_hip, y_hem - y_hip]) * 0.25) if (kind == "pencil" and s["slit"]) else None
    if slit is not None:
        p.to((half + dx_hem - slit[0], y_hem - slit[1]), key="slit_l")
    p.to((half + dx_hip, y_hip), key="side_l")
    hip = ("quadratic", ((0.5, -0.12),)) if kind == "pencil" else ("line", ())
    p.to((half, y_top), *hip, key="hip_l")
    draw_top(p, half, y_top, items)
    p.to((-(half + dx_hip), y_hip), *hip, key="hip_r")
    if slit is not None:
        p.to((-(half + dx_hem - slit[0]), y_hem - slit[1]), key="side_r")
        return p.close(key="slit_r")
    return p.close(key="side_r")


def _pair(g: Garment, front: Piece, back: Piece, items: dict) -> dict:
    """Add a front/back pair, sew their sides (and darts) → waist interface."""
    g.add(front, back)
    for k in ("side_l", "side_r", "hip_l", "hip_r"):
        g.sew(front.name, k, back.name, k)
    for p in (front, back):
        for k in p.keys():
            if k.startswith("dart") and k.endswith("a"):
                g.sew(p.name, k, p.name, k[:-1] + "b")
    return {side: [(pc.name, it[0], it[1]) for it in items[side] if len(it) == 2]
            for side, pc in (("front", front), ("back", back))}


def build_basic(design, body, lengths, y_top, kind, own) -> tuple[Garment, dict]:
    """Straight, A-line and pencil skirts (darts only when the skirt may split its own waist)."""
    s = design["skirt"]
    lengths = lengths or own_waist(body)
    darts = kind in ("pencil", "straight") and own and s["darts"]
    dw = min(0.04 * sum(lengths["front"]), 2.5) if darts else 0.0
    items = {side: top_items(lengths[side], dw, 0.4 * body["hips_line"]) for side in ("front", "back")}
    g = Garment("skirt")
    ref = max(top_width(v) for v in items.values()) / 2
    f = straight_panel("skirt_front", s, body, items["front"], y_top, kind, back=False, half_ref=ref)
    b = straight_panel("skirt_back", s, body, items["back"], y_top, kind, back=True, half_ref=ref).reversed()
    return g, _pair(g, f, b, items)


def build_godet(design, body, lengths, y_top) -> tuple[Garment, dict]:
    """A-line skirt whose hem has V slits filled by triangular godets (arc hems)."""
    s = design["skirt"]
    lengths = lengths or own_waist(body)
    items = {side: top_items(lengths[side]) for side in ("front", "back")}
    g = Garment("skirt")
    n = s["n_godets"]
    inserts = []

    def hem(p: Piece, x_end: float, y: float, side: str):
        dx_hip, y_hip, _, _ = _sides(body, s, ref, y_top, "aline")
        span = top_width(items[side]) / 2 + dx_hip  # notches stay inside the hip width
        height = min(0.45 * s["length"], 35.0, 0.85 * (y_hip - y))
        nw = 1.0
        if x_end - span > 0.5:
            p.to((-span, y), key="hem_side")
        for j in range(n):
            xj = -span + (j + 1) * (2 * span) / (n + 1)
            p.to((xj - nw, y), key=f"hem{j}")
            p.to((xj, y + height), key=f"gd{j}a").to((xj + nw, y), key=f"gd{j}b")
            leg = float(np.hypot(nw, height))
            half = np.radians(min(np.degrees(np.arcsin(min(s["godet_width"] / 2 / leg, 0.8))), 40.0))
            ins = Piece(f"ins_skirt_{side}_{j}", (0.0, 0.0), "leg",
                        translation=(xj, y + height, (BACK_Z - 5) if side == "back" else (FRONT_Z + 5)))
            l0, r0, arc_p = arc((0.0, 0.0), leg, -np.pi / 2 - half, -np.pi / 2 + half)
            ins.points = [l0]
            ins.to(r0, "circle", arc_p, key="hem").to((0.0, 0.0), key="right").close(key="left")
            inserts.append((p.name, j, ins))
        p.to((x_end, y), key=f"hem{n}")

    ref = max(top_width(v) for v in items.values()) / 2
    f = straight_panel("skirt_front", s, body, items["front"], y_top, "aline", False,
                       hem=lambda p, x, y: hem(p, x, y, "front"), half_ref=ref)
    b = straight_panel("skirt_back", s, body, items["back"], y_top, "aline", True,
                       hem=lambda p, x, y: hem(p, x, y, "back"), half_ref=ref).reversed()
    iface = _pair(g, f, b, items)
    for panel, j, ins in inserts:
        ins = ins if panel == "skirt_front" else ins.reversed()
        g.add(ins)
        g.sew(panel, f"gd{j}a", ins.name, "left")
        g.sew(panel, f"gd{j}b", ins.name, "right")
    return g, iface


def build_circle(design, body, lengths, y_top) -> tuple[Garment, dict]:
    """Circle / half-circle skirt: two ring sectors; the waist arcs split to match ``lengths``."""
    s = design["skirt"]
    lengths = lengths or own_waist(body)
    total = sum(lengths["front"]) + sum(lengths["back"])
    r = total / (2 * np.pi * min(s["circle"], 0.95))
    length = min(s["length"], y_top - 3.0)
    g = Garment("skirt")
    iface = {}
    for side in ("front", "back"):
        theta = sum(lengths[side]) / r
        c = np.array([0.0, y_top + r])
        a0, a1 = -np.pi / 2 - theta / 2, -np.pi / 2 + theta / 2
        h0, h1, hem_p = arc(c, r + length, a0, a1)
        p = Piece(f"skirt_{side}", h0, "leg", translation=(0, 0, BACK_Z if side == "back" else FRONT_Z))
        p.to(h1, "circle", hem_p, key="hem")
        p.to(c + r * np.array([np.cos(a1), np.sin(a1)]), key="side_l")
        a = a1
        for i in reversed(range(len(lengths[side]))):
            _, e, wp = arc(c, r, a, a - lengths[side][i] / r)
            a -= lengths[side][i] / r
            p.to(e, "circle", wp, key=f"waist{i}")
        p.close(key="side_r")
        iface[side] = p if side == "front" else p.reversed()
        g.add(iface[side])
    g.sew("skirt_front", "side_l", "skirt_back", "side_l")
    g.sew("skirt_front", "side_r", "skirt_back", "side_r")
    return g, {side: [(f"skirt_{side}", f"waist{i}", l) for i, l in enumerate(lengths[side])]
               for side in ("front", "back")}


def gore_angles(n: int) -> np.ndarray:
    """Gore centre angles about Y (deg), 0 = centre front; a seam falls on each side when n % 4 == 0."""
    off = 180.0 / n if n % 4 == 0 else 0.0
    b = (360.0 * np.arange(n) / n + off + 180.0) % 360.0 - 180.0
    return b


def build_gores(design, body, lengths, y_top) -> tuple[Garment, dict]:
    """``skirt_panel_K``: n trapezoid gores around the body, rotated about Y (needs a waistband
    to sew to a bodice, since it sets its own waist split)."""
    s = design["skirt"]
    n = s["n_gores"]
    total = sum(sum(v) for v in (lengths or own_waist(body)).values())
    top = total / n
    hem = top + 6.0 * s["flare"] / n
    length = min(s["length"], y_top - 3.0)
    rho = total / (2 * np.pi) + 2.0
    g = Garment("skirt")
    angles = gore_angles(n)
    for k, b in enumerate(angles):
        rad = np.radians(b)
        # GarmentCode writes back-facing gores as [180, 180 - b, -180] (the same matrix as Ry(b))
        rot = (0.0, b, 0.0) if abs(b) <= 90 else (180.0, (360.0 - b) % 360.0 - 180.0, -180.0)
        p = Piece(f"skirt_panel_{k}", (-hem / 2, 0.0), "leg",
                  translation=(rho * np.sin(rad), y_top - length, rho * np.cos(rad)), rotation=rot)
        p.to((hem / 2, 0.0), key="hem").to((top / 2, length), key="right")
        p.to((-top / 2, length), key="waist0").close(key="left")
        g.add(p)
    for k in range(n):
        g.sew(f"skirt_panel_{k}", "right", f"skirt_panel_{(k + 1) % n}", "left")
    front = [k for k in np.argsort(np.sin(np.radians(angles)), kind="stable") if np.cos(np.radians(angles[k])) > 0]
    back = [k for k in np.argsort(np.sin(np.radians(angles)), kind="stable") if np.cos(np.radians(angles[k])) <= 0]
    return g, {side: [(f"skirt_panel_{k}", "waist0", top) for k in ks]
               for side, ks in (("front", front), ("back", back))}


def build_tiered(design, body, lengths, y_top) -> tuple[Garment, dict]:
    """``skirt_front_K``/``skirt_back_K`` levels; each level's top is gathered (ratio ``gather``)
    onto the hem of the level above."""
    s = design["skirt"]
    lengths = lengths or own_waist(body)
    n = s["n_tiers"]
    length = min(s["length"], y_top - 3.0)
    h = length / n
    g = Garment("skirt")
    y = y_top
    for side in ("front", "back"):
        y = y_top
        half = sum(lengths[side]) / 2
        bottom = max(half, (body["hips"] + 6) / 4) if h < body["hips_line"] else (body["hips"] + 6) / 4 + 2.0
        for t in range(n):
            name = f"skirt_{side}_{t}"
            p = Piece(name, (-bottom, y - h), "leg", translation=(0, 0, (BACK_Z if side == "back" else FRONT_Z)))
            p.to((bottom, y - h), key="hem").to((half, y), key="side_l")
            if t == 0:
                draw_top(p, half, y, top_items(lengths[side]))
            else:
                p.to((-half, y), key="top")
            p.close(key="side_r")
            g.add(p if side == "front" else p.reversed())
            if t > 0:
                g.sew(f"skirt_{side}_{t - 1}", "hem", name, "top", ratio=1.0 / s["gather"])
            y -= h
            half, bottom = bottom * s["gather"], bottom * s["gather"]
    for t in range(n):
        for k in ("side_l", "side_r"):
            g.sew(f"skirt_front_{t}", k, f"skirt_back_{t}", k)
    return g, {side: [(f"skirt_{side}_0", f"waist{i}", l) for i, l in enumerate(lengths[side])]
               for side in ("front", "back")}


def build_skirt(design: dict, body: dict, lengths: dict | None, y_top: float, own: bool = False
                ) -> tuple[Garment, dict]:
    """Dispatch on ``design["skirt"]["kind"]``. ``lengths=None``: the body's waist; ``own``: the
    skirt may re-split the waist (darts, gores) as long as each side's total is kept."""
    kind = design["skirt"]["kind"]
    if kind in ("straight", "aline", "pencil"):
        return build_basic(design, body, lengths, y_top, kind, own or lengths is None)
    if kind == "circle":
        return build_circle(design, body, lengths, y_top)
    if kind == "godet":
        return build_godet(design, body, lengths, y_top)
    if kind == "tiered":
        return build_tiered(design, body, lengths, y_top)
    if kind == "gores":
        return build_gores(design, body, lengths, y_top)
    raise ValueError(kind)


def needs_own_waist(design: dict) -> bool:
    """Skirts that set their own waist split (gores; darted straight/pencil)."""
    s = design["skirt"]
    return s["kind"] == "gores"

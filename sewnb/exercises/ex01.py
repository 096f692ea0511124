"""Notebook 01 (sewing patterns): a Bézier control point, a panel's area, sewn and free edges."""
from __future__ import annotations

import numpy as np

from .base import Exercise, Mistake, close_to, count, parts, register


def _ctrl_given():
    return {"s": np.array([3.0, 1.0]), "e": np.array([23.0, 6.0]), "u": 0.4, "v": 0.25}


def _ctrl(s, e, u, v):
    from ..pattern import geometry as G

    return G.bezier_controls("quadratic", [[u, v]], s, e)[1]


def _perp_right(s, e, u, v):
    d = e - s
    return s + u * d + v * np.array([d[1], -d[0]])


def _perp_unit(s, e, u, v):
    d = e - s
    return s + u * d + v * np.array([-d[1], d[0]]) / np.linalg.norm(d)


register(Exercise(
    "01.1", "The control point c = s + u d + v d⊥ of a quadratic edge from its relative (u, v).",
    _ctrl_given, _ctrl, close_to("the control point", rtol=1e-9),
    mistakes=(
        Mistake("d⊥ is d turned 90° to the left (counter-clockwise); yours turns right.", _perp_right),
        Mistake("d⊥ is not normalised: it is as long as d, so v scales with the edge.", _perp_unit),
        Mistake("(u, v) are relative to the edge, not offsets in cm: use d and d⊥.",
                lambda s, e, u, v: s + np.array([u, v])),
    ),
    note="Because c is relative to s and e, rotating or scaling the panel keeps the curve's shape.",
))


def _top():
    from ..garments import generate_garment

    return generate_garment("top")


def _area_given():
    poly = _top().panels["left_btorso"].polygon(spacing=2.0)
    return {"polygon": poly + np.array([12.0, 7.5])}     # moved on the table: the area does not change


def _area(polygon):
    from ..pattern import geometry as G

    return G.polygon_signed_area(polygon)


def _open_loop(polygon):
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * float(np.dot(x[:-1], y[1:]) - np.dot(x[1:], y[:-1]))


register(Exercise(
    "01.2", "The signed area of a back panel's outline with the shoelace formula (cm²).",
    _area_given, _area, close_to("the signed area", rtol=1e-9),
    mistakes=(
        Mistake("Keep the sign: it tells the loop's direction, and back panels run clockwise.",
                lambda polygon: abs(_area(polygon))),
        Mistake("The shoelace sum counts every triangle twice: A = ½ Σ (x_i y_(i+1) − x_(i+1) y_i).",
                lambda polygon: 2 * _area(polygon)),
        Mistake("Close the loop: the last point connects back to the first (np.roll helps).", _open_loop),
    ),
    note="Panel.signed_area() computes the same from the exact curves (Green's theorem).",
))


def _edges_given():
    return {"pattern": _top()}


def _sewn_free(pattern):
    sewn = {side for st in pattern.stitches for side in st.sides}
    return len(sewn), sum(p.n_edges for p in pattern.panels.values()) - len(sewn)


register(Exercise(
    "01.3", "How many edges of the shirt are sewn (in a stitch), and how many are free (hems, openings)?",
    _edges_given, _sewn_free, parts(("sewn", count("the number of sewn edges")),
                                    ("free", count("the number of free edges"))),
    mistakes=(
        Mistake("One stitch sews two edges: count the edges on both sides of every stitch.",
                lambda pattern: (len(pattern.stitches),
                                 sum(p.n_edges for p in pattern.panels.values()) - len(pattern.stitches))),
    ),
    note="The free edges are the garment's openings: hems, neckline, cuffs.",
))

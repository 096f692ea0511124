"""A small hand-made pattern with every edge kind, for docs, tests and notebooks that must
run without the real GarmentCode data.

``example_pattern()``: a front panel (CCW, at z = +15), a back panel (the same outline with
a CW loop, at z = −15, rotation 0 — GarmentCode's convention for back panels), and a strap
turned 90° about Y, sewn ``right_wrong``. Side seams join front and back.
"""
from __future__ import annotations

from .model import Edge, Panel, Pattern, Stitch

_OUTLINE = [(0.0, 0.0), (40.0, 0.0), (35.0, 50.0), (5.0, 50.0)]


def example_pattern() -> Pattern:
    front = Panel(
        "front", _OUTLINE,
        [Edge(0, 1, "quadratic", ((0.5, -0.08),), label="hem"),  # bulges down (right of travel)
         Edge(1, 2),
         Edge(2, 3, "circle", (40.0, False, True), label="lower_interface"),
         Edge(3, 0, "cubic", ((0.3, 0.1), (0.7, 0.1)))],
        translation=(-20.0, 80.0, 15.0), label="body")
    back = Panel(
        "back", _OUTLINE,
        [Edge(0, 3, "cubic", ((0.3, -0.1), (0.7, -0.1))),
         Edge(3, 2, "circle", (40.0, False, False), label="lower_interface"),
         Edge(2, 1),
         Edge(1, 0, "quadratic", ((0.5, 0.08),), label="hem")],
        translation=(-20.0, 80.0, -15.0), label="body")
    strap = Panel(
        "strap", [(0.0, 0.0), (4.0, 0.0), (4.0, 30.0), (0.0, 30.0)],
        [Edge(0, 1), Edge(1, 2), Edge(2, 3), Edge(3, 0)],
        translation=(22.0, 85.0, 2.0), rotation=(0.0, 90.0, 0.0))
    stitches = [Stitch(("front", 1), ("back", 2)),  # right side seam
                Stitch(("front", 3), ("back", 0)),  # left side seam
                Stitch(("strap", 1), ("front", 2), right_wrong=True)]
    meta = {"parameters": {}, "parameter_order": [],
            "properties": {"curvature_coords": "relative", "units_in_meter": 100}}
    return Pattern("example", {"front": front, "back": back, "strap": strap}, stitches, meta)

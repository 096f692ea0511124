"""Checks of generated garments beyond :meth:`Pattern.validate`: stitch length ratios, stitch
orientation in 3D, and loop direction (front CCW, back CW).

Orientation: with the default pairing the end of side 0 meets the start of side 1
(``right_wrong``: start meets start). In the flat 3D placement two tests can tell which ends
correspond: (a) the paired world endpoints are closer than the swapped ones; (b) the two world
chords point in opposite directions (same direction for ``right_wrong``), which ignores the
gap between a front panel at z = +30 and a back one at z = −25. Seams between parallel panels
pass both; mirrored crotch curves only (a), hood necklines (rotated 90°) only (b). A stitch is
flagged when it fails both.
"""
from __future__ import annotations

import numpy as np

RATIO_TOL = 0.01  # relative tolerance on the intended length ratio


def intended_ratios(pattern) -> list[float]:
    r = pattern.meta.get("extra", {}).get("sewnb", {}).get("stitch_ratios")
    return list(r) if r is not None and len(r) == len(pattern.stitches) else [1.0] * len(pattern.stitches)


def stitch_table(pattern) -> list[dict]:
    """Per stitch: lengths, ratio vs intended, and the orientation dot product (cm²)."""
    rows = []
    for st, want in zip(pattern.stitches, intended_ratios(pattern)):
        la, lb = (pattern.panels[n].edge_length(i) for n, i in st.sides)
        ends = []
        for n, i in st.sides:
            p = pattern.panels[n]
            ends.append(p.to_world(np.stack(p.edge_ends(i))))
        (sa, ea), (sb, eb) = ends
        if st.right_wrong:
            sb, eb = eb, sb
        dot = float((ea - sa) @ (eb - sb))
        closer = np.linalg.norm(ea - sb) + np.linalg.norm(sa - eb) <= np.linalg.norm(sa - sb) + np.linalg.norm(ea - eb)
        rows.append({"a": st.a, "b": st.b, "len_a": la, "len_b": lb, "ratio": la / lb, "intended": want,
                     "ratio_error": abs(la / lb / want - 1), "dot": dot, "ends_closer": bool(closer),
                     "orientation_ok": bool(closer or dot < 0)})
    return rows


def loop_direction_problems(pattern) -> list[str]:
    """Unrotated panels in front of the body (T.z > 0) must be CCW, those behind CW."""
    out = []
    for name, p in pattern.panels.items():
        if np.allclose(p.rotation, 0) and abs(p.translation[2]) > 1:
            if (p.translation[2] > 0) != p.is_ccw:
                out.append(f"{name}: z={p.translation[2]:.0f} but loop is {'CCW' if p.is_ccw else 'CW'}")
    return out


def garment_problems(pattern, tol: float = RATIO_TOL) -> dict:
    """``{"invalid": [...], "ratio": [...], "orientation": [...], "loop": [...]}`` (empty = fine)."""
    rows = stitch_table(pattern)
    return {
        "invalid": [str(p) for p in pattern.validate()],
        "ratio": [f"{r['a']}–{r['b']}: ratio {r['ratio']:.4f}, intended {r['intended']:.4f}"
                  for r in rows if r["ratio_error"] > tol],
        "orientation": [f"{r['a']}–{r['b']}: chords dot {r['dot']:.1f}" for r in rows if not r["orientation_ok"]],
        "loop": loop_direction_problems(pattern),
    }

"""From generated tokens to a sewing pattern: VAE decode → mesh → endpoints → fitted edges →
panel in cm → 3D placement → stitches.

Each real slot (``exist > threshold``) of a sample becomes one panel:

1. its latent z is decoded by the VAE into the fields (d_c, d_p) and meshed on a grid, the
   boundary loop split at the endpoints the d_p field shows, and each edge fitted by a line,
   arc or Bézier (:func:`sewnb.implicit.meshing.mesh_to_panel`);
2. the frame ``[cx, cy, scale]`` maps the normalised outline back to cm;
3. T and q place it in 3D (q → GarmentCode Euler degrees, ``R = Rz·Ry·Rx``);
4. a fitted curve that makes the outline cross itself becomes a straight edge
   (:func:`sewnb.implicit.meshing.untangle`; counted in ``straightened``);
5. the loop direction, which GarmentCode uses for the outward normal (front panels
   counter-clockwise, back panels clockwise), follows from the placement: the loop is
   counter-clockwise when the panel's normal ``R·ẑ`` points away from the body's vertical axis.
   On 6,142 panels of generated garments this rule gives the stored direction every time.

Stitches come from :mod:`sewnb.stitching`: the ``stitch`` argument is a function that adds them
(:func:`sewnb.stitching.predict.stitcher`: the learned stitch model, or the geometric baseline).
"""
from __future__ import annotations

import numpy as np
import torch

from ..core.errors import SewnbError
from ..implicit.roundtrip import DECODE_MESH
from .tokens import TokenLayout, TokenStats, quaternion_to_euler_xyz, unpack


def outward_ccw(frame, T, euler_deg) -> bool:
    """Whether a panel placed by ``(T, euler_deg)`` is written counter-clockwise: its normal
    ``R·ẑ`` points away from the body's vertical axis at the panel's centre."""
    from ..pattern import geometry as G

    R = G.euler_xyz_matrix(euler_deg)
    centre = R @ np.array([frame[0], frame[1], 0.0]) + np.asarray(T, float)
    return float(R[0, 2] * centre[0] + R[2, 2] * centre[2]) >= 0.0


def decode_tokens(x1, vae, stats: TokenStats, layout: TokenLayout, threshold: float = 0.0,
                  mesh_kw: dict | None = None, stitch=True, names=None) -> list[dict]:
    """Patterns of standardised token sets ``x1`` (G, N, D).

    ``stitch``: a function ``pattern -> pattern with stitches``, ``True`` for the geometric
    baseline, ``False`` for none.

    Returns one dict per garment: ``pattern`` (a :class:`sewnb.pattern.Pattern`, or None when no
    panel could be built), ``n_slots`` (real slots), ``failed`` (panel errors, text), ``parts``
    (the unpacked tokens), ``straightened`` (curves made straight by :func:`untangle`)."""
    from ..implicit.evaluate import mesh_settings
    from ..implicit.fields import PanelFrame
    from ..implicit.meshing import extract_meshes, mesh_to_panel, untangle
    from ..pattern import Pattern

    parts = unpack(x1, stats, layout, threshold)
    z = np.concatenate([p["z"] for p in parts]) if parts else np.zeros((0, layout.z_dim))
    kw = {**mesh_settings(vae), **DECODE_MESH, **(mesh_kw or {})}
    meshes = []
    if len(z):
        with torch.enable_grad():
            meshes = extract_meshes(vae.field_fn(torch.as_tensor(z, dtype=torch.float32)), len(z), **kw)
    out, k = [], 0
    for g, part in enumerate(parts):
        panels, failed, straightened = {}, [], 0
        for j in range(len(part["z"])):
            mesh, frame, T = meshes[k], part["frame"][j], part["T"][j]
            k += 1
            euler = quaternion_to_euler_xyz(part["q"][j])
            name = f"panel_{j:02d}"
            try:
                panel = mesh_to_panel(mesh, PanelFrame.from_array(frame), name, fit=True,
                                      ccw=outward_ccw(frame, T, euler), translation=T, rotation=euler)
            except SewnbError as e:
                failed.append(f"{name}: {e}")
                continue
            panels[name], n_lines = untangle(panel)
            straightened += n_lines
        gname = names[g] if names is not None else f"sample_{g:04d}"
        pattern = Pattern(gname, panels, []) if panels else None
        if pattern is not None and stitch:
            pattern = stitch(pattern) if callable(stitch) else add_stitches(pattern)
        out.append({"pattern": pattern, "n_slots": len(part["z"]), "failed": failed, "straightened": straightened,
                    "parts": part})
    return out


def add_stitches(pattern):
    """The pattern with stitches from the geometric baseline (:mod:`sewnb.stitching.heuristic`)."""
    from ..stitching.heuristic import predict_stitches

    return predict_stitches(pattern)

"""The refit loss (paper §4.2, Eq. 8) and the measures the evaluation reports with it.

    L = λ_c L_CD(M, M_t) + λ_l L_lap(M) + λ_s L_seam

* ``L_CD``: the symmetric Chamfer distance between the draped garment's surface M and the target
  shape's surface M_t, both sampled on their triangles (:func:`surface_samples`), each direction
  the mean squared distance to the nearest sample (cm²);
* ``L_lap``: the Laplacian of the draped surface, ``mean_i |x_i - mean_{j~i} x_j|²`` over the
  welded mesh (seam vertex pairs merged), divided by the mean squared edge length (unitless), so a
  smooth drape costs little whatever its size;
* ``L_seam``: seam-length consistency. Each stitch keeps the length ratio of its two edges in the
  source pattern (1 for a plain seam; a gather keeps its gather), ``((L_a − r_0 L_b) / L_a0)²``
  summed over stitches. The reported mismatch of a stitch is ``|L_a / L_b − r_0| / r_0``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

SAMPLES = 4  # splits per triangle side of the surface samples (1 cm apart on 4 cm triangles)


@dataclass(frozen=True)
class LossWeights:
    """λ_c, λ_l, λ_s of Eq. 8 (the defaults are the ones ``evaluate refit`` measures)."""

    chamfer: float = 1.0
    laplacian: float = 1.0
    seam: float = 100.0


def barycentric_samples(n: int = 3) -> np.ndarray:
    """(K, 3) barycentric weights of the points of a triangle split ``n`` times along each side."""
    w = [(i, j, n - i - j) for i in range(n + 1) for j in range(n + 1 - i)]
    return np.array(w, float) / n


def surface_samples(x, faces: np.ndarray, n: int = SAMPLES):
    """Points on every triangle of a mesh (``x`` (V, 3), ``faces`` (F, 3)) at the barycentric
    weights of :func:`barycentric_samples`: (F * K, 3), torch in (differentiable), torch out; numpy
    in, numpy out."""
    w = barycentric_samples(n)
    if isinstance(x, torch.Tensor):
        wt = torch.as_tensor(w, dtype=x.dtype)
        return torch.einsum("kc,fcd->fkd", wt, x[torch.as_tensor(faces, dtype=torch.long)]).reshape(-1, 3)
    return np.einsum("kc,fcd->fkd", w, np.asarray(x, float)[faces]).reshape(-1, 3)


def chamfer(x: torch.Tensor, faces: np.ndarray, target: np.ndarray) -> torch.Tensor:
    """Symmetric Chamfer distance (cm²) between the surface of the drape (``x`` (V, 3) on
    ``faces``) and target surface points (M, 3): each direction the mean squared distance to the
    nearest point. Both surfaces are sampled (:func:`surface_samples`), so the distance has no
    floor at the triangle size; the nearest points are found by k-d trees (no gradient needed)."""
    from ..core.spatial import kdtree

    s = surface_samples(x, faces)
    t = torch.as_tensor(target, dtype=x.dtype)
    sn = s.detach().numpy()
    i = kdtree(target).query(sn)[1]
    j = kdtree(sn).query(target)[1]
    return ((s - t[i]) ** 2).sum(1).mean() + ((s[j] - t) ** 2).sum(1).mean()


def chamfer_cm(x, faces, target) -> float:
    """The reported Chamfer distance (cm): the mean of both directions' mean nearest distance
    between the sampled drape surface and the target points."""
    from ..core.spatial import kdtree

    s, target = surface_samples(np.asarray(x, float), faces), np.asarray(target, float)
    a = kdtree(target).query(s)[0].mean()
    b = kdtree(s).query(target)[0].mean()
    return float(0.5 * (a + b))


def welded_laplacian(x: torch.Tensor, weld: np.ndarray, faces: np.ndarray) -> torch.Tensor:
    """``L_lap`` of positions ``x`` (V, 3) of a garment mesh whose vertex ``i`` is welded into
    ``weld[i]`` (:meth:`sewnb.sim.panel_mesh.GarmentMesh.weld_map`)."""
    uniq, inv = np.unique(weld, return_inverse=True)
    n = len(uniq)
    inv_t = torch.as_tensor(inv, dtype=torch.long)
    cnt = torch.bincount(inv_t, minlength=n).to(x.dtype)
    xw = torch.zeros(n, 3, dtype=x.dtype).index_add(0, inv_t, x) / cnt[:, None]
    f = inv[faces]
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    e = np.unique(np.sort(e[e[:, 0] != e[:, 1]], 1), axis=0)
    a, b = torch.as_tensor(e[:, 0]), torch.as_tensor(e[:, 1])
    deg = torch.zeros(n, dtype=x.dtype).index_add(0, a, torch.ones(len(e), dtype=x.dtype)).index_add(
        0, b, torch.ones(len(e), dtype=x.dtype))
    acc = torch.zeros(n, 3, dtype=x.dtype).index_add(0, a, xw[b]).index_add(0, b, xw[a])
    lap = xw - acc / deg.clamp_min(1)[:, None]
    edge2 = ((xw[a] - xw[b]) ** 2).sum(1).mean().detach()
    return (lap ** 2).sum(1).mean() / edge2.clamp_min(1e-12)


def chain_length(rest2d: torch.Tensor, chain: np.ndarray) -> torch.Tensor:
    """Length (cm) of a vertex chain of the rest mesh."""
    p = rest2d[torch.as_tensor(np.asarray(chain), dtype=torch.long)]
    return (p[1:] - p[:-1]).norm(dim=1).sum()


def seam_lengths(pattern, rest2d: torch.Tensor, chains: dict) -> torch.Tensor:
    """(S, 2) lengths of both sides of every stitch; ``chains[(panel, edge)]`` are vertex chains
    into ``rest2d`` (global indices)."""
    rows = [torch.stack([chain_length(rest2d, chains[st.a]), chain_length(rest2d, chains[st.b])])
            for st in pattern.stitches]
    return torch.stack(rows) if rows else torch.zeros(0, 2, dtype=rest2d.dtype)


def source_ratios(pattern) -> np.ndarray:
    """(S,) the length ratio L_a / L_b of every stitch of the source pattern, and (S,) L_a."""
    la = np.array([pattern.panels[st.a[0]].edge_length(st.a[1]) for st in pattern.stitches])
    lb = np.array([pattern.panels[st.b[0]].edge_length(st.b[1]) for st in pattern.stitches])
    return la / np.maximum(lb, 1e-9), la


def seam_term(lengths: torch.Tensor, ratio0: np.ndarray, la0: np.ndarray) -> torch.Tensor:
    """``L_seam`` (module docstring) of stitch lengths (S, 2)."""
    if not len(lengths):
        return lengths.sum()
    r = torch.as_tensor(ratio0, dtype=lengths.dtype)
    return (((lengths[:, 0] - r * lengths[:, 1]) / torch.as_tensor(la0, dtype=lengths.dtype)) ** 2).sum()


def seam_mismatch(lengths, ratio0) -> np.ndarray:
    """(S,) relative change of every stitch's length ratio, ``|L_a / L_b − r_0| / r_0``."""
    lengths = np.asarray(lengths.detach() if hasattr(lengths, "detach") else lengths, float).reshape(-1, 2)
    return np.abs(lengths[:, 0] / np.maximum(lengths[:, 1], 1e-9) - ratio0) / np.maximum(ratio0, 1e-9)

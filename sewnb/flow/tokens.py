"""Panel tokens: one vector per panel, a garment as a zero-padded set of them (paper §3.2).

A token holds, in this order (:class:`TokenLayout`):

* ``z`` — the panel VAE's posterior mean (the panel's shape in the normalised square);
* ``frame`` — ``[cx, cy, log scale]`` of the panel's normalisation frame (docs/ARCHITECTURE.md §3):
  sewnb's per-panel frame keeps position and size outside z, so they travel in the token; the
  scale is stored as a logarithm so any sample decodes to a positive size;
* ``T`` — the panel's 3D translation (cm);
* ``q`` — its rotation as a unit quaternion ``(w, x, y, z)`` with ``w >= 0`` (the sign
  convention of :func:`sewnb.pattern.geometry.matrix_to_quaternion`; q and −q are one rotation);
* ``exist`` — +1 for a real panel, −1 for a padding slot.

Every channel but ``exist`` is standardised with the mean and standard deviation over the real
tokens of the training garments (:class:`TokenStats`, stored with the flow checkpoint). A
garment is ``max_panels`` slots (the largest panel count of the training data); padding slots
hold zeros in standardised units (the training mean) and ``exist = −1``.

How a sample says which slots are real: the panel count of a sample is drawn first, from the
panel-count distribution of the training garments (stored with the flow checkpoint); the first
that many slots are real, the model attends only over them (an attention mask) and their
``exist`` is +1. The channel stays in the token so that a token set alone says which slots hold
panels (:func:`unpack` keeps the slots with ``exist > threshold``). Generating the count through
``exist`` as well, with every slot in attention, gives samples with about three times too many
panels (benchmarks/RESULTS.md, "Latent flow").
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import ConfigError
from ..pattern import geometry as G

PARTS = ("z", "frame", "T", "q", "exist")


@dataclass(frozen=True)
class TokenLayout:
    """Where each part sits in a token of ``z_dim + 11`` channels."""

    z_dim: int

    @property
    def sizes(self) -> dict:
        return {"z": self.z_dim, "frame": 3, "T": 3, "q": 4, "exist": 1}

    @property
    def dim(self) -> int:
        return sum(self.sizes.values())

    def slice(self, part: str) -> slice:
        if part not in PARTS:
            raise ConfigError(f"unknown token part {part!r}; parts are {PARTS}")
        start = 0
        for p in PARTS:
            if p == part:
                return slice(start, start + self.sizes[p])
            start += self.sizes[p]
        raise AssertionError  # unreachable

    @property
    def exist(self) -> int:
        return self.dim - 1


@dataclass
class TokenStats:
    """Mean and standard deviation of every channel over the real training tokens (``exist`` is
    left as it is: mean 0, std 1)."""

    mean: np.ndarray
    std: np.ndarray

    @classmethod
    def fit(cls, raw_tokens: np.ndarray) -> TokenStats:
        """From raw (unstandardised) real tokens (M, D)."""
        raw = np.asarray(raw_tokens, np.float64)
        mean, std = raw.mean(0), raw.std(0)
        mean[-1], std[-1] = 0.0, 1.0
        return cls(mean, np.maximum(std, 1e-6))

    def to_dict(self) -> dict:
        return {"mean": self.mean.tolist(), "std": self.std.tolist()}

    @classmethod
    def from_dict(cls, d: dict) -> TokenStats:
        return cls(np.asarray(d["mean"], np.float64), np.asarray(d["std"], np.float64))


def panel_placement(panel) -> tuple[np.ndarray, np.ndarray]:
    """``(T, q)`` of a panel: translation (cm) and the ``w >= 0`` unit quaternion of R."""
    return np.asarray(panel.translation, np.float64), panel.quaternion()


def quaternion_to_euler_xyz(q) -> np.ndarray:
    """Euler degrees (GarmentCode's ``R = Rz·Ry·Rx``) of a quaternion ``(w, x, y, z)`` (normalised first)."""
    from scipy.spatial.transform import Rotation

    q = np.asarray(q, np.float64)
    n = np.linalg.norm(q)
    q = np.array([1.0, 0.0, 0.0, 0.0]) if not np.isfinite(n) or n < 1e-9 else q / n
    return Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_euler("xyz", degrees=True)


def raw_tokens(z: np.ndarray, frames: np.ndarray, T: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(P, D) unstandardised tokens of one garment's P panels (``frames`` as ``[cx, cy, scale]``)."""
    z, frames = np.asarray(z, np.float64), np.asarray(frames, np.float64)
    frame3 = np.column_stack([frames[:, 0], frames[:, 1], np.log(frames[:, 2])])
    return np.column_stack([z, frame3, np.asarray(T, np.float64), np.asarray(q, np.float64), np.ones(len(z))])


def pack(garments: list[np.ndarray], stats: TokenStats, max_panels: int) -> tuple[np.ndarray, np.ndarray]:
    """Standardised, padded tokens ``(G, max_panels, D)`` and the real-slot mask ``(G, max_panels)``
    of a list of raw token arrays (P_g, D)."""
    D = len(stats.mean)
    out = np.zeros((len(garments), max_panels, D), np.float32)
    mask = np.zeros((len(garments), max_panels), bool)
    out[:, :, -1] = -1.0
    for g, raw in enumerate(garments):
        if len(raw) > max_panels:
            raise ConfigError(f"garment {g} has {len(raw)} panels, more than max_panels = {max_panels}")
        out[g, : len(raw)] = (raw - stats.mean) / stats.std
        mask[g, : len(raw)] = True
    return out, mask


def unpack(tokens, stats: TokenStats, layout: TokenLayout, threshold: float = 0.0) -> list[dict]:
    """Per garment, the real slots of standardised tokens ``(G, N, D)`` (``exist > threshold``) as
    ``{"z": (P, z_dim), "frame": (P, 3) [cx, cy, scale], "T": (P, 3), "q": (P, 4) unit}``."""
    x = np.asarray(tokens, np.float64)
    out = []
    for g in range(len(x)):
        real = x[g][x[g, :, -1] > threshold]
        raw = real * stats.std + stats.mean
        frame = raw[:, layout.slice("frame")].copy()
        frame[:, 2] = np.exp(frame[:, 2])
        q = raw[:, layout.slice("q")]
        q = q / np.maximum(np.linalg.norm(q, axis=1, keepdims=True), 1e-9)
        out.append({"z": raw[:, layout.slice("z")], "frame": frame, "T": raw[:, layout.slice("T")], "q": q})
    return out


def quaternion_of_euler(deg) -> np.ndarray:
    """The ``w >= 0`` quaternion of GarmentCode Euler degrees (``R = Rz·Ry·Rx``)."""
    return G.matrix_to_quaternion(G.euler_xyz_matrix(deg))

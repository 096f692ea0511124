"""Training and test sets for estimation: each pair's view sheet with its pattern's tokens.

A pair's pattern is encoded into the flow checkpoint's token space (the VAE's posterior mean per
panel, then the flow's standardisation and slot count; :func:`sewnb.flow.generate.tokens_of_patterns`),
so the image-conditioned flow starts from the unconditional flow's weights and decodes with the
same VAE. The tokens of a pair folder are cached under ``SEWNB_CACHE/pair_tokens/`` (one file per
folder and flow) with the sha256 of the VAE weights they were encoded with; a cache from other
weights is rebuilt, and a pair folder is only read, never written.
Garments with more panels than the flow's slots are left out and counted.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from .pairs import PairSet, load_pairs, sheet_channels


@dataclass
class EstimationSet(torch.utils.data.Dataset):
    """Items ``{"sheet": uint8 (2s, 2s, 3), "x1": (N, D), "mask": (N,)}``."""

    names: list
    sheets: torch.Tensor   # uint8 (G, 2s, 2s, 3)
    x1: torch.Tensor       # (G, N, D) standardised tokens
    mask: torch.Tensor     # (G, N) bool
    specs: list
    dropped: int = 0       # garments left out: more panels than slots

    def __len__(self) -> int:
        return len(self.names)

    def __getitem__(self, i: int) -> dict:
        return {"sheet": self.sheets[i], "x1": self.x1[i], "mask": self.mask[i]}


def concat(sets: list[EstimationSet]) -> EstimationSet:
    """One set of the pairs of several (names stay unique per folder)."""
    sets = [s for s in sets if len(s)] or sets[:1]
    return EstimationSet(sum((s.names for s in sets), []), torch.cat([s.sheets for s in sets]),
                         torch.cat([s.x1 for s in sets]), torch.cat([s.mask for s in sets]),
                         sum((s.specs for s in sets), []), sum(s.dropped for s in sets))


def images_of(sheets: torch.Tensor) -> torch.Tensor:
    """A batch of uint8 sheets (B, 2s, 2s, 3) as the encoder's float input (B, 12, s, s)."""
    return torch.as_tensor(np.stack([sheet_channels(s) for s in np.asarray(sheets)]))


def shifted(images: torch.Tensor, max_shift: int, generator=None) -> torch.Tensor:
    """Each image moved by a random whole-pixel offset of at most ``max_shift`` in x and y (the
    border pixels repeated): the training images' augmentation, since every render puts the body
    at the same place and a few hundred pairs are easily memorised."""
    if max_shift <= 0:
        return images
    import torch.nn.functional as F

    B, _, H, W = images.shape
    k = int(max_shift)
    padded = F.pad(images, (k, k, k, k), mode="replicate")
    off = torch.randint(0, 2 * k + 1, (B, 2), generator=generator)
    return torch.stack([padded[b, :, dy:dy + H, dx:dx + W] for b, (dy, dx) in enumerate(off.tolist())])


def _cached_tokens(pairs: PairSet, folder, bundle, progress: bool) -> dict:
    """``{name: raw-standardised tokens (N, D)}`` for every pair (cached on disk, see module doc)."""
    import hashlib

    from tqdm.auto import tqdm

    from ..core.config import cache_dir
    from ..core.fileio import atomic_open
    from ..flow.generate import tokens_of_patterns
    from ..pattern import load_pattern

    sha = bundle.info.config["tokens"]["vae_sha256"]
    where = hashlib.sha256(str(Path(folder).resolve()).encode()).hexdigest()[:16]
    f = cache_dir() / "pair_tokens" / f"{Path(folder).name}_{where}_{bundle.info.name}.npz"
    f.parent.mkdir(parents=True, exist_ok=True)
    have = {}
    if f.is_file():
        with np.load(f, allow_pickle=False) as d:
            if str(d["vae_sha256"]) == sha:
                have = {n: (d[f"x_{n}"] if f"x_{n}" in d.files else None) for n in d["names"].tolist()}
    todo = [(n, s) for n, s in zip(pairs.names, pairs.specs) if n not in have]
    for n, s in tqdm(todo, desc="encode pairs", disable=not progress or not todo):
        p = load_pattern(s)
        have[n] = tokens_of_patterns([p], bundle)[0] if p.n_panels <= bundle.max_panels else None
    if todo:
        arrays = {f"x_{n}": x for n, x in have.items() if x is not None}
        with atomic_open(f, "wb") as fh:
            np.savez_compressed(fh, names=np.array(sorted(have)), vae_sha256=np.array(sha), **arrays)
    return have


def estimation_set(folder, split: str, bundle, limit: int | None = None, progress: bool = True) -> EstimationSet:
    """The pairs of ``folder`` in ``split`` with their tokens in ``bundle``'s (a FlowBundle) token space."""
    pairs = load_pairs(folder, split, limit)
    tok = _cached_tokens(pairs, folder, bundle, progress)
    keep = [i for i, n in enumerate(pairs.names) if tok.get(n) is not None]
    N, D = bundle.max_panels, bundle.layout.dim
    x = np.stack([tok[pairs.names[i]][:N] for i in keep]) if keep else np.zeros((0, N, D), np.float32)
    x = torch.as_tensor(x, dtype=torch.float32)
    sheets = torch.as_tensor(pairs.sheets[keep]) if keep else torch.zeros((0, 2, 2, 3), dtype=torch.uint8)
    return EstimationSet([pairs.names[i] for i in keep], sheets, x, x[..., -1] > 0,
                         [pairs.specs[i] for i in keep], dropped=len(pairs) - len(keep))

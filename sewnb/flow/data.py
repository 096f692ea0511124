"""The token cache: every garment of a GCD-layout folder encoded once into raw panel tokens.

``python -m sewnb encode --data DIR --out CACHE [--checkpoint vae_tutorial]`` runs
:func:`build_token_cache`: garments are read in chunks, every panel is encoded by the VAE's encoder
(the posterior mean, :func:`sewnb.implicit.evaluate.encode_panels`), and each chunk is written as
its own ``chunk_XXXXX.npz`` (atomically), so a killed run resumes at the first missing chunk.
Garments whose spec is broken (:meth:`sewnb.learn.data.GCDDataset.load_valid`) are left out and
named in their chunk (``skipped``, ``skipped_why``; :attr:`TokenCache.skipped`).
``manifest.json`` names the VAE checkpoint (and its weights' sha256) and the data folder's
fingerprint; a cache built from other weights or other garments is refused, never mixed.

The splits are the folder's own (``sewnb_split.json``, by garment), so the flow model's test
garments are garments it never saw.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.errors import ConfigError
from .tokens import panel_placement, raw_tokens

CHUNK = 200  # garments per chunk file


def _manifest(data_dir, vae_name: str) -> dict:
    from ..learn import checkpoints
    from ..pattern.folders import fingerprint

    info = checkpoints.read_info(vae_name)
    return {"data": str(Path(data_dir).resolve()), "data_sha256": fingerprint(data_dir), "vae": vae_name,
            "vae_sha256": info.sha256["model.pt"]}


def build_token_cache(data_dir, out_dir, vae_name: str = "vae_tutorial", progress: bool = True) -> Path:
    """Encode every garment of ``data_dir`` into ``out_dir`` (chunked, resumable); returns ``out_dir``."""
    from tqdm.auto import tqdm

    from ..core.fileio import atomic_open, atomic_write_json
    from ..implicit.evaluate import encode_panels, load_vae
    from ..learn.data import GCDDataset

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    manifest = _manifest(data_dir, vae_name)
    mpath = out / "manifest.json"
    if mpath.is_file():
        old = json.loads(mpath.read_text())
        if {k: old.get(k) for k in manifest} != manifest:
            raise ConfigError("the token cache was built from other garments or another VAE; "
                              "choose a new --out or delete it", file=str(mpath))
    else:
        atomic_write_json(mpath, manifest)
    ds = GCDDataset(data_dir)
    split_of = {sid: name for name, ids in ds.splits.items() for sid in ids}
    model, info = load_vae(vae_name)
    chunks = range(0, len(ds.ids), CHUNK)
    for c in tqdm(chunks, desc="encode", unit="chunk", disable=not progress):
        path = out / f"chunk_{c // CHUNK:05d}.npz"
        if path.is_file():
            continue
        patterns, bad = ds.load_valid(ds.ids[c: c + CHUNK])
        ids = [p.name for p in patterns]
        panels = [p.panels[n] for p in patterns for n in p.panel_order]
        if panels:
            z, frames = encode_panels(model, panels, info.config)
            T, q = (np.array(a) for a in zip(*(panel_placement(pn) for pn in panels)))
            tokens = raw_tokens(z, frames, T, q)
        else:
            tokens = np.zeros((0, 0))
        counts = np.array([p.n_panels for p in patterns], dtype=np.int64)
        with atomic_open(path, "wb") as f:
            np.savez(f, tokens=tokens.astype(np.float32), counts=counts, ids=np.array(ids, dtype=str),
                     split=np.array([split_of.get(sid, "train") for sid in ids], dtype=str),
                     skipped=np.array(list(bad), dtype=str), skipped_why=np.array([str(e) for e in bad.values()],
                                                                                  dtype=str))
    return out


@dataclass
class TokenCache:
    """The garments of a token cache: ``tokens[g]`` is garment g's raw tokens (P_g, D)."""

    ids: list
    split: np.ndarray
    tokens: list
    manifest: dict
    skipped: dict = field(default_factory=dict)  # {id: why} of garments left out for a broken spec

    def select(self, split: str) -> list[np.ndarray]:
        return [t for t, s in zip(self.tokens, self.split) if s == split]

    def ids_of(self, split: str) -> list[str]:
        return [i for i, s in zip(self.ids, self.split) if s == split]

    @property
    def max_panels(self) -> int:
        return max(len(t) for t in self.tokens)


def load_token_cache(out_dir) -> TokenCache:
    """Read every chunk of a cache built by :func:`build_token_cache`."""
    out = Path(out_dir)
    mpath = out / "manifest.json"
    files = sorted(out.glob("chunk_*.npz"))
    if not mpath.is_file() or not files:
        raise ConfigError("not a token cache (python -m sewnb encode --data DIR --out CACHE)", file=str(out))
    ids, split, tokens, skipped = [], [], [], {}
    for f in files:
        with np.load(f) as d:
            if "skipped" in d.files:
                skipped.update(zip(d["skipped"].tolist(), d["skipped_why"].tolist()))
            if not len(d["counts"]):
                continue
            cut = np.cumsum(d["counts"])[:-1]
            tokens += np.split(d["tokens"].astype(np.float64), cut)
            ids += d["ids"].tolist()
            split += d["split"].tolist()
    if not tokens:
        raise ConfigError("the token cache holds no garment (every spec was broken)", file=str(out))
    return TokenCache(ids, np.array(split), tokens, json.loads(mpath.read_text()), skipped)

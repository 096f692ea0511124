"""Drawing new garments: load a flow checkpoint with the VAE it belongs to, integrate the flow
from noise, decode the tokens to sewing patterns.

``python -m sewnb sample --n N --seed S --out DIR`` is :func:`sample_patterns` plus writing each
pattern as GarmentCode JSON in GarmentCodeData's layout.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from ..core.errors import CheckpointError
from .decode import decode_tokens
from .path import sample
from .tokens import TokenLayout, TokenStats


@dataclass
class FlowBundle:
    """A flow model with everything needed to turn its samples into patterns."""

    model: torch.nn.Module
    info: object          # the flow checkpoint's CheckpointInfo (config, metrics)
    vae: torch.nn.Module
    stats: TokenStats
    layout: TokenLayout
    max_panels: int
    stitcher: object = True  # pattern -> pattern with stitches (sewnb.stitching.predict.stitcher)

    @property
    def sampling(self) -> dict:
        return self.info.config["sampling"]


def load_flow(name: str = "flow_tutorial", root=None, stitch: str = "stitch_tutorial") -> FlowBundle:
    """The flow checkpoint ``name`` and its VAE; the VAE's weights must be the ones the tokens were
    encoded with (their sha256 is stored with the flow), else a :class:`CheckpointError`. Samples
    are sewn by ``stitch``: a stitch checkpoint, or ``"heuristic"`` for the geometric baseline."""
    from ..implicit.evaluate import load_vae
    from ..learn import checkpoints
    from ..models.dit import build_dit

    model, info = checkpoints.load(name, build_dit, root=root)
    tok = info.config["tokens"]
    vae, vae_info = load_vae(tok["vae"])
    if vae_info.sha256.get("model.pt") != tok["vae_sha256"]:
        raise CheckpointError(f"flow checkpoint {name!r} was trained on tokens of other {tok['vae']!r} weights "
                              f"(sha256 {tok['vae_sha256'][:12]}…, now {vae_info.sha256.get('model.pt', '')[:12]}…); "
                              "re-encode the data and retrain the flow", file=info.path / "config.json")
    from ..stitching.predict import stitcher

    return FlowBundle(model, info, vae, TokenStats.from_dict(tok["stats"]), TokenLayout(tok["z_dim"]),
                      int(tok["max_panels"]), stitcher(stitch))


def panel_counts(bundle: FlowBundle, n: int, seed: int = 0) -> np.ndarray:
    """``n`` panel counts drawn from the training garments' panel-count distribution."""
    hist = bundle.info.config["tokens"]["panel_counts"]
    ks = np.array([int(k) for k in hist])
    p = np.array([hist[k] for k in hist], float)
    return np.random.default_rng([int(seed), 17]).choice(ks, size=int(n), p=p / p.sum())


def slot_mask(counts, max_panels: int) -> torch.Tensor:
    """(n, max_panels) bool: the first ``counts[g]`` slots of garment g are real."""
    return torch.arange(max_panels)[None, :] < torch.as_tensor(np.asarray(counts))[:, None]


def finish(x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mark the slots: ``exist`` +1 on real slots, the empty token (zeros, ``exist`` −1) elsewhere."""
    x = x.clone()
    x[~mask] = 0.0
    x[..., -1] = torch.where(mask, 1.0, -1.0)
    return x


def sample_tokens(bundle: FlowBundle, n: int, seed: int = 0, steps: int | None = None, method: str | None = None,
                  callback=None, counts=None) -> torch.Tensor:
    """``n`` standardised token sets (n, max_panels, D): a panel count per garment (drawn from the
    training distribution unless ``counts`` is given), then the flow integrated from noise over
    those slots."""
    counts = panel_counts(bundle, n, seed) if counts is None else np.asarray(counts)
    mask = slot_mask(counts, bundle.max_panels)
    g = torch.Generator().manual_seed(int(seed))
    shape = (int(n), bundle.max_panels, bundle.layout.dim)
    x = sample(bundle.model, shape, steps=steps or bundle.sampling["steps"],
               method=method or bundle.sampling["method"], generator=g, mask=mask, callback=callback)
    return finish(x, mask)


def random_tokens(bundle: FlowBundle, n: int, seed: int = 0) -> torch.Tensor:
    """The no-learning reference: the same panel counts as :func:`sample_tokens`, every channel of
    a real slot drawn from N(0, I) in standardised units (each part at its training mean ± one
    standard deviation)."""
    mask = slot_mask(panel_counts(bundle, n, seed), bundle.max_panels)
    g = torch.Generator().manual_seed(int(seed) + 1)
    return finish(torch.randn((int(n), bundle.max_panels, bundle.layout.dim), generator=g), mask)


def sample_patterns(bundle: FlowBundle, n: int, seed: int = 0, steps: int | None = None, method: str | None = None,
                    stitch: bool = True, prefix: str = "sample") -> list[dict]:
    """``n`` decoded samples (:func:`sewnb.flow.decode.decode_tokens` dicts, named ``<prefix>_<seed>_<i>``)."""
    x1 = sample_tokens(bundle, n, seed, steps, method)
    names = [f"{prefix}_{seed}_{i:04d}" for i in range(int(n))]
    return decode_tokens(x1.numpy(), bundle.vae, bundle.stats, bundle.layout,
                         bundle.sampling.get("threshold", 0.0), stitch=bundle.stitcher if stitch else False,
                         names=names)


def tokens_of_patterns(patterns, bundle: FlowBundle) -> np.ndarray:
    """The standardised, padded tokens of existing patterns (the round trip's encoder half)."""
    from ..implicit.evaluate import encode_panels
    from .tokens import pack, panel_placement, raw_tokens

    raws = []
    for p in patterns:
        panels = [p.panels[k] for k in p.panel_order]
        z, frames = encode_panels(bundle.vae, panels, _vae_config(bundle))
        T, q = (np.array(a) for a in zip(*(panel_placement(pn) for pn in panels)))
        raws.append(raw_tokens(z, frames, T, q))
    x, _ = pack(raws, bundle.stats, max(bundle.max_panels, max(len(r) for r in raws)))
    return x


def _vae_config(bundle: FlowBundle) -> dict:
    from ..learn import checkpoints

    return checkpoints.read_info(bundle.info.config["tokens"]["vae"]).config

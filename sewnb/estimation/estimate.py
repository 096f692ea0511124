"""Estimating sewing patterns from images (paper 4.1): sample the image-conditioned flow, decode, sew.

For one view sheet (:mod:`sewnb.estimation.pairs`) the estimate is a *distribution*: the count
head gives a probability per panel count, the flow integrates noise to panel tokens conditioned
on the image, the VAE decodes each token to a panel (:mod:`sewnb.flow.decode`) and the stitch
model sews them. ``count="argmax"`` takes the most likely count (what the evaluation scores);
``count="sample"`` draws it, so several samples of one image can differ in their panels too.

The regression baseline (:class:`sewnb.models.regressor.PatternRegressor`) returns one pattern per
image: the slots whose existence logit is positive, decoded the same way.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from ..core.errors import CheckpointError, ConfigError
from ..flow.decode import decode_tokens
from ..flow.generate import FlowBundle, finish, load_flow, slot_mask
from ..flow.path import sample
from ..models.image_flow import Conditioned, build_image_flow
from ..models.regressor import build_regressor
from .data import images_of

COUNT_RULES = ("argmax", "sample")


@dataclass
class Estimator:
    """An image model (the flow or the baseline) with the flow bundle that decodes its tokens."""

    model: torch.nn.Module
    info: object
    bundle: FlowBundle
    kind: str  # "flow" | "regressor"


def _is_regressor(config: dict) -> bool:
    return "max_panels" in config.get("model", {})  # the regressor's config names its slots; the flow's DiT does not


def _build(config: dict) -> torch.nn.Module:
    return (build_regressor if _is_regressor(config) else build_image_flow)(config)


def load_estimator(name: str = "estimate_tutorial", stitch: str = "stitch_tutorial", root=None) -> Estimator:
    """The checkpoint ``name`` (an image flow or a regressor, from its config) with its decoding bundle."""
    from ..learn import checkpoints

    model, info = checkpoints.load(name, _build, root=root)
    kind = "regressor" if _is_regressor(info.config) else "flow"
    init = info.config["init"]  # the flow it started from: beside it, else in the default store
    bundle = load_flow(init, stitch=stitch, root=root if checkpoints.exists(init, root) else None)
    if info.config["tokens"]["stats"] != bundle.info.config["tokens"]["stats"]:
        raise CheckpointError(f"{name!r} was trained in another token space than its flow {info.config['init']!r} "
                              "(their standardisations differ); retrain it", file=info.path / "config.json")
    model.eval()
    return Estimator(model, info, bundle, kind)


@torch.no_grad()
def count_probabilities(est: Estimator, sheets) -> np.ndarray:
    """(B, max_panels + 1) panel-count probabilities of the flow's count head."""
    feats = est.model.features(images_of(sheets))
    return torch.softmax(est.model.count_logits(feats), -1).numpy()


@torch.no_grad()
def estimate_tokens(est: Estimator, sheets, n_samples: int = 1, seed: int = 0, count: str = "argmax",
                    steps: int | None = None, callback=None) -> torch.Tensor:
    """Standardised token sets (B * n_samples, N, D): image b's samples are rows b*n .. b*n + n - 1."""
    if count not in COUNT_RULES:
        raise ConfigError(f"unknown count rule {count!r}; choose from {COUNT_RULES}")
    images = images_of(sheets)
    n = int(n_samples)
    if n < 1:
        raise ConfigError(f"n_samples must be at least 1, got {n_samples}")
    if est.kind == "regressor":
        tokens, logits = est.model(images)
        return torch.cat([tokens, logits[..., None]], -1).repeat_interleave(n, 0)
    feats = est.model.features(images)
    probs = torch.softmax(est.model.count_logits(feats), -1)
    g = torch.Generator().manual_seed(int(seed))
    probs = probs.repeat_interleave(n, 0)
    counts = probs.argmax(-1) if count == "argmax" else torch.multinomial(probs, 1, generator=g)[:, 0]
    counts = counts.clamp_min(1)
    feats = tuple(f.repeat_interleave(n, 0) for f in feats)
    N, n = est.bundle.max_panels, int(counts.max())  # integrate only the slots some garment uses
    mask = slot_mask(counts.numpy(), n)
    sampling = est.info.config["sampling"]
    x = sample(Conditioned(est.model, feats), (len(counts), n, est.bundle.layout.dim),
               steps=steps or sampling["steps"], method=sampling["method"], generator=g, mask=mask, callback=callback)
    pad = torch.zeros(len(counts), N - n, x.shape[-1], dtype=x.dtype)
    return finish(torch.cat([x, pad], 1), slot_mask(counts.numpy(), N))


def estimate_patterns(est: Estimator, sheets, names=None, n_samples: int = 1, seed: int = 0, count: str = "argmax",
                      stitch: bool = True) -> list[dict]:
    """Decoded estimates (:func:`sewnb.flow.decode.decode_tokens` dicts), ``n_samples`` per sheet."""
    sheets = np.asarray(sheets)
    x = estimate_tokens(est, sheets, n_samples, seed, count)
    names = names or [f"image_{i:04d}" for i in range(len(sheets))]
    full = [f"{nm}_est{k}" if n_samples > 1 else f"{nm}_est" for nm in names for k in range(n_samples)]
    return decode_tokens(x.numpy(), est.bundle.vae, est.bundle.stats, est.bundle.layout,
                         est.info.config.get("sampling", {}).get("threshold", 0.0),
                         stitch=est.bundle.stitcher if stitch else False, names=full)
